"""Notebook 06's exercises: which predicates bind in a small MILP, the sign of a sampled plan's robustness on
its continuous path, and whether a state just outside scenario 1's computed BRT has a plan."""

from __future__ import annotations

import numpy as np

from .. import milp, scenarios, stl
from . import one_of, register

SMALL_X0 = (1.0, 1.5, 0.5, 0.0)
SMALL_SPEC = "F[0,2] px >= 2 & G[0,2] vx <= 1 & F[0,2] py <= 1"
#: each predicate of the small spec and the same predicate loosened by 0.05
LOOSENED = {"px >= 2": "px >= 1.95", "vx <= 1": "vx <= 1.05", "py <= 1": "py <= 1.05"}


def _free():
    return scenarios.free_space({}, hi=(8.0, 5.0))


def _rho(spec: str) -> float:
    return milp.plan(_free(), spec, SMALL_X0, dt=1.0).rho


def _binding() -> frozenset:
    """The predicates that bind: loosening one by 0.05 and planning again raises the optimal rho.
    (A margin equal to rho on the solver's plan is not enough: the optimum can be degenerate.)"""
    rho = _rho(SMALL_SPEC)
    return frozenset(p for p, loose in LOOSENED.items() if _rho(SMALL_SPEC.replace(p, loose)) > rho + 1e-6)


def _norm(text) -> str:
    return "".join(str(text).split()).lower()


def _same_predicates(answer, key) -> bool:
    """The same predicates as the key, in any order and spacing; a single text names one predicate."""
    answer = [answer] if isinstance(answer, str) else list(answer)
    known = {_norm(p) for p in LOOSENED}
    for text in answer:
        if _norm(text) not in known:
            raise ValueError(f"name predicates among {', '.join(repr(p) for p in LOOSENED)}")
    return {_norm(t) for t in answer} == {_norm(t) for t in key}


register(
    "06.1", "With the speed limit raised to vx <= 1, which predicates of the small spec bind?",
    key=_binding, compare=_same_predicates,
    hint="a predicate binds when loosening it raises the optimal rho: plan again with px >= 1.95 (or vx <= 1.05, "
         "or py <= 1.05) and compare the rho. Which two predicates does the first input u0 trade against "
         "each other? (A margin equal to rho on the solver's plan is a hint, not a proof.)",
    explanation="the same two as at vx <= 0.8: v_x1 = 0.5 + u0 <= 1 - rho and p_x2 = 2 + 1.5 u0 >= 2 + rho meet at "
                "u0 = 0.2, rho = 0.30 (v_x1 = 0.7 = 1 - rho, p_x2 = 2.3). Raising the limit raises rho, but the speed "
                "limit still binds. p_y <= 1 does not: loosening it leaves rho at 0.30 (any p_y2 up to 1 - rho "
                "that the inputs reach is as good, so the solver's plan may show its margin at rho by chance).",
    wrong=({"px >= 2", "py <= 1"}, {"px >= 2", "vx <= 1", "py <= 1"}, {"vx <= 1"}),
)

DOOR_X0 = (6.0, 5.0, 0.0, 0.0)


def _sampled_rho_on_path() -> float:
    """rho of door_key's T = 20 s spec on the paper's sampled plan's continuous path, at 0.1 s."""
    door = scenarios.get("door_key")
    plan = milp.plan(door, door.spec(20), x0=DOOR_X0, dt=1.0, between_samples=False, brake_inside=False)
    path = plan.path(np.arange(201) * 0.1)
    return float(stl.robustness(door.spec(20), path, 0.1))


def _sign(value: float, tol: float = 1e-6) -> str:
    return "positive" if value > tol else "negative" if value < -tol else "zero"


def _sampled_sign_on_path() -> str:
    """The sign of rho on the sampled plan's 0.1 s path (the robustness itself: ``_sampled_rho_on_path``)."""
    return _sign(_sampled_rho_on_path())


register(
    "06.2", "The sign of the door puzzle's rho on the sampled T = 20 s plan's path, sampled every 0.1 s: "
            "'positive', 'zero' or 'negative'?",
    key=_sampled_sign_on_path, compare=one_of("positive", "zero", "negative"),
    hint="the keep-out conjuncts are minima over every sample of the signal: what do the samples that the "
         "0.1 s path adds between the plan's 1 s steps see near the walls' corners? Compare "
         "sampled_062.clearance() too.",
    explanation="negative (about -0.23): between its 1 s samples the held inputs carry the path through two wall "
                "corners, and G !wall takes its minimum over the fine samples too, so rho is about minus the "
                "depth of the deepest cut (sampled_062.clearance()). Its positive rho counted the 1 s "
                "samples only: rho(path sampled every 0.1 s) = stl.robustness(door.spec(20), "
                "sampled_062.path(np.arange(201) * 0.1), 0.1).",
    wrong=("positive", "zero"),
)

#: near a "boundary" state of the fast run's Monte Carlo of scenario 1 at T = 10 s (at rest, right of T2),
#: where the fast BRT's value is about +0.12: outside the computed set
BOUNDARY_STATE = (8.9, 5.1, 0.0, 0.0)


def _boundary_state_plans() -> str:
    sc = scenarios.get("either_or")
    return "yes" if milp.plan(sc, sc.spec(10), BOUNDARY_STATE, dt=1.0).feasible else "no"


register(
    "06.3", "(8.9, 5.1) at rest lies just outside the fast T = 10 s BRT: does the MILP find a plan from it?",
    key=_boundary_state_plans, compare=one_of("yes", "no"),
    hint="compare +0.12 with the fast grid's cell (about 0.5 m), and recall which way notebook 04 found the "
         "computed set's error to go (inside or outside the true set), and what the Monte Carlo's boundary "
         "stratum showed.",
    explanation="yes (rho about +0.07): the computed BRT is conservative (obstacles grown by half a cell, the "
                "scheme's dissipation, about two cells of error on the fast grid), so a state just outside it can "
                "still be feasible, and the MILP, exact for its 1 s steps, shows one plan. Within a cell or so of "
                "the zero level the grid cannot answer: that is why these states are counted apart.",
    wrong=("no",),
)
