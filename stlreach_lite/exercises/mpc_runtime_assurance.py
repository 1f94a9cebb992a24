"""Notebook 07's exercises: how cautious a barrier's gamma is, room in the plan for a moving obstacle,
whose fault a failure is (the clairvoyant check), and what a coarse BRT says on a map of one's own."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .. import barriers, clairvoyant, mpc, reach, scenarios
from . import one_of, register

#: the gammas of exercise 07.1
GAMMAS = (0.05, 0.1, 0.15, 0.2, 0.25)


def _largest_safe_gamma() -> float:
    """The largest of ``GAMMAS`` whose greedy agent (1 m left of O at rest) keeps a positive least
    distance from O over its run (``barriers.greedy_approach``: a few milliseconds each)."""
    sc = scenarios.get("either_or")
    safe = [g for g in GAMMAS if barriers.greedy_approach(sc, g, obstacle="O", gap=1.0).min_distance > 0]
    return max(safe)


def _same_gamma(answer, key) -> bool:
    value = float(answer)
    if not any(abs(value - g) < 1e-9 for g in GAMMAS):
        raise ValueError(f"answer one of {', '.join(f'{g:g}' for g in GAMMAS)}")
    return abs(value - float(key)) < 1e-9


register(
    "07.1", "Of gamma = 0.05, 0.1, 0.15, 0.2, 0.25: the largest that keeps the greedy agent (1 m from O, at rest) "
            "outside O over its 6 s?",
    key=_largest_safe_gamma, compare=_same_gamma,
    hint="look at the least distance (min_distance) of barriers.greedy_approach for each gamma, with the gap of the "
         "figure (1 m). Does it fall smoothly with gamma, or jump once the agent arrives too fast to brake?",
    explanation="0.1: at 0.1 the least distance is +0.003 m, at 0.15 already -0.04 m, and it falls to -0.26 m at 0.2. "
                "The condition is one step ahead only: a larger gamma lets the agent arrive faster, and from some "
                "speed on no input in |u| <= 0.5 keeps h(x_k+1) >= (1 - gamma) h(x_k), so the agent crosses into O. "
                "Caution costs time: a small gamma slows every approach, and every detour around O.",
    wrong=(0.15, 0.2, 0.05),
)

OUTCOMES = ("meets the spec", "contact with O", "keeps out of O, misses the spec")


def heading_motion(heading: float = -45.0, speed: float = 0.5, start: float = 0.0, duration: float = 3.0) -> mpc.Motion:
    """O's motion of exercises 07.2 and 07.3: ``speed`` m/s at ``heading`` degrees from ``start`` for ``duration``."""
    a = np.radians(heading)
    return mpc.Motion((speed * np.cos(a), speed * np.sin(a)), start, duration)


def _outcome(run) -> str:
    return "contact with O" if run.collided else "meets the spec" if run.rho >= 0 else OUTCOMES[2]


@lru_cache(maxsize=1)  # about 3 s: computed once per session, then each answer is compared with it
def _paper_plan_outcome() -> str:
    """One closed-loop run of the MPC with barriers on the paper's plan (no margin), O at -45 deg."""
    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    run = mpc.simulate(sc, case.plan(), {case.obstacle: heading_motion()}, dt=0.1, controller="mpc_cbf",
                       progress=False)
    return _outcome(run)


register(
    "07.2", "O moves at 0.5 m/s heading -45 deg for 3 s: what does the MPC with barriers do on the paper's plan?",
    key=_paper_plan_outcome, compare=one_of(*OUTCOMES),
    hint="look at where O's path crosses the plan's way to T2, and at how long the dwell in T2 leaves for a "
         "detour; in a run, read min_clearance (contact if <= 0), rho (the spec with O where it was) and events "
         "(the replans).",
    explanation="it keeps out of O (the barrier holds), but O moves across the plan's path toward T2 and the "
                "detour costs the dwell its time: the replans at 6 and 7 s find no plan with rho >= 0, and the "
                "spec fails (rho about -0.17). The plan made around O grown by 1 m leaves room for the detour and "
                "meets the spec: a missed deadline, not a contact, and room in the plan is the cure.",
    wrong=("meets the spec", "contact with O"),
)


@lru_cache(maxsize=1)
def _clairvoyant_avoidable() -> bool:
    """Whether the clairvoyant control (one NLP, the true motion known) keeps out of O for 07.2's motion."""
    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    return bool(clairvoyant.avoidable(sc, case.plan(), {case.obstacle: heading_motion()}, dt=0.1,
                                      duration=case.T).avoidable)


BLAME = ("the controller", "the plan", "no one", "nothing failed")


def _blame() -> str:
    """What 07.2's outcome blames, given the clairvoyant check: no avoiding control -> no one; contact that a
    control could avoid -> the controller; kept out but missed the spec -> the plan; else nothing failed."""
    if not _clairvoyant_avoidable():
        return "no one"
    return {"contact with O": "the controller", OUTCOMES[2]: "the plan"}.get(_paper_plan_outcome(), "nothing failed")


register(
    "07.3", "For the motion of 07.2, combining the clairvoyant check with 07.2's outcome: what does the outcome "
            "blame, 'the controller', 'the plan', 'no one' or 'nothing failed'?",
    key=_blame, compare=one_of(*BLAME),
    hint="look at what the clairvoyant check asks (keeping out of O, not meeting the spec) and at its answer "
         "(.avoidable, .min_clearance); then at which part of the promise 07.2's run broke, contact or the spec.",
    explanation="the plan: knowing the motion in advance, some control keeps out of O (the certificate's clearance "
                "is positive), and the MPC kept out too; what failed in 07.2 is the spec's deadline, which the "
                "clairvoyant check does not ask about. So this is not a safety failure of the controller: the plan "
                "left no room for the detour, and the plan made around O grown by 1 m, which leaves that room, "
                "meets the spec.",
    wrong=("the controller", "no one", "nothing failed"),
)


def _own_map_start_in_coarse_brt() -> str:
    """Whether notebook 07's own map's start (1, 1) at rest is inside the coarse grid's BRT at T = 16 s."""
    own = scenarios.Scenario(
        "over_the_wall", "Over the wall", regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
        roles={"A": "target", "wall": "obstacle", "goal": "goal"},
        state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
        spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=16)
    tube = reach.feasible_set(own, own.spec(), grid_points=(21, 21, 9, 9), progress=False)
    return "yes" if tube.value([1.0, 1.0, 0.0, 0.0]) < 0 else "no"


register(
    "07.4", "On notebook 07's own map at T = 16 s, where the MILP plans from (1, 1) with rho about 0.48: is the "
            "start inside the coarse grid's BRT, 'yes' or 'no'?",
    key=_own_map_start_in_coarse_brt, compare=one_of("yes", "no"),
    hint="the grid's BRT is typically an inner approximation: its boundary lies a cell or two inside the true one. "
         "A cell here is 10 m / 21 = 0.48 m (the grid points are cell centres). Compare a cell or two (0.48-0.95 m) "
         "with the plan's margin of 0.48 m: can the grid be trusted to keep the start?",
    explanation="no: the coarse grid's value at the start is +0.08 (positive: outside its BRT), although the MILP "
                "plans with margin 0.48. A cell is 0.48 m here, and the scheme's error of a cell or two (notebook 04) "
                "is as large as the margin. It errs on the safe side: at T = 18 s the start is inside (value -0.05), "
                "and a finer grid generally moves the boundary out, towards the truth.",
    wrong=("yes",),
)
