"""Notebook 04's exercises: stage counts of multiple reach-avoid, reading a programme, time coupling
by hand on the conflict toy, and the union over orderings built from the stages' tubes."""

from __future__ import annotations

import functools

import numpy as np

from .. import closed_form, mra, mra_pieces, reach, scenarios
from ..programme import Stage, TubeRead
from ..regions import Box
from . import register, register_function

SCHEMES = ("one stage per subset", "one per obligation and subset", "full enumeration")


def _counts(n: int = 4) -> tuple[int, int, int]:
    return (mra.solves_with_sharing(n, one_per_subset=True), mra.solves_with_sharing(n),
            mra.solves_full_enumeration(n))


def _same_ints(answer, key) -> bool:
    answer = tuple(answer)
    if len(answer) != len(key) or not all(float(a).is_integer() for a in answer):
        raise ValueError(f"answer {len(key)} whole numbers, in the order asked")
    return tuple(int(a) for a in answer) == tuple(key)


register(
    "04.2", "Stage solves for a conjunction of 4 reach obligations, as (one stage per subset, one per "
            "obligation and subset, full enumeration)?",
    key=_counts, compare=_same_ints,
    hint="count on the lattice: a node per non-empty subset; an edge per (subset, obligation in it); and "
         "for enumeration, every ordering solved on its own, one stage per obligation along it.",
    explanation="(15, 32, 96): 2^4 - 1 = 15 non-empty subsets; sum_k k C(4, k) = 4 * 2^3 = 32 edges; "
                "4! = 24 orderings of 4 stages each, 96. The shared programme grows like 2^n, "
                "enumeration like n!.",
    wrong=((16, 32, 96), (15, 32, 24), (15, 24, 96)),
)

#: three unit boxes on the conflict toy (the geometry of notebook 04's three-obligation example; the
#: structure of the programme does not depend on it)
THREE_TARGETS = {"A": Box.from_extent(-4, -3, 2, 3), "B": Box.from_extent(2.5, 3.5, 2, 3),
                 "C": Box.from_extent(-0.5, 0.5, -4, -3)}
THREE_SPEC = "F[0,12] A & F[0,12] B & F[0,12] C"


#: the stage of exercise 04.3: A and C still to do
STAGE_0302 = "W{A,C}"


def _tubes_read_by_stage() -> frozenset[str]:
    """The tubes that the targets of stage ``STAGE_0302`` of the three-obligation programme read (the
    tubes it can end in)."""
    programme = reach.programme(scenarios.get("conflict").with_regions(THREE_TARGETS), THREE_SPEC)
    stage = next(node for node in programme.nodes if isinstance(node, Stage) and node.name == STAGE_0302)
    return frozenset(term.source.node for r in stage.reaches for term in r.targets
                     if isinstance(term.source, TubeRead))


def _same_names(answer, key) -> bool:
    if isinstance(answer, str) or not hasattr(answer, "__iter__"):
        raise ValueError('answer a set of tube names, e.g. {"keep", "W{B}"}')
    return {"".join(str(e).split()).lower() for e in answer} == {e.lower() for e in key}


register(
    "04.3", f"In the programme of {THREE_SPEC} (three targets on the conflict toy), which tubes do the targets "
            f"of the stage {STAGE_0302} read?",
    key=_tubes_read_by_stage, compare=_same_names,
    hint="a tube is named by what is still to do. W{A,C} may reach either of its two obligations first: "
         "after each, what is left?",
    explanation="W{C} and W{A}: reaching A first leaves C to do, so that reach's target is A & W{C}(t); "
                "reaching C first leaves A, so C & W{A}(t). Each is read at the arrival time t (time "
                "coupling). keep is read only by W{A}, W{B} and W{C}, the stages with one obligation left.",
    wrong=({"W{B}"}, {"W{A,B,C}"}, {"W{A}", "W{C}", "keep"}),
)

#: the state of exercise 04.4: the time-invariant variant accepts it, the time-coupled MRA does not
STATE_0303 = (-1.0, 3.0)


def _visit_time_and_verdict() -> tuple[float, bool]:
    """The single integrator's least time to visit A and B from STATE_0303 in the better order, and
    whether it exceeds the toy's T = 7 s."""
    toy = scenarios.get("conflict")
    a, b = toy.regions["A"], toy.regions["B"]
    x = np.array([STATE_0303])
    best = float(min(closed_form.visit_in_order(x, a, b)[0], closed_form.visit_in_order(x, b, a)[0]))
    return best, best > toy.default_T


def _same_time_and_verdict(answer, key) -> bool:
    if isinstance(answer, str) or len(answer) != 2 or not isinstance(answer[1], (bool, np.bool_)):
        raise ValueError("answer a pair: (time in seconds, True or False)")
    return abs(float(answer[0]) - key[0]) <= 0.05 and bool(answer[1]) == key[1]


register(
    "04.4", "From the state (-1, 3) of the conflict toy, the least time to visit A and B in the better order, "
            "and is it above T = 7 s? Answer (time, True/False).",
    key=_visit_time_and_verdict, compare=_same_time_and_verdict,
    hint="closed_form.visit_in_order(x, first, second) gives one order's time; compute both orders and "
         "keep the smaller. Each leg alone is short: is the sum?",
    explanation="7.5 s (A first: 2.5 s to A's top-right corner, then 5 s across to B), above T = 7 s; B first "
                "takes 8.5 s. Each target alone is within 3.5 s, which is all the time-invariant variant "
                "checks: it gives the second leg the full 7 s again.",
    wrong=((8.5, True), (7.5, False), (3.5, False)),
)


# Build it: the union over orderings from the stages' tubes ----------------------------------------

def _box(centre) -> Box:
    return Box.from_extent(centre[0] - 0.5, centre[0] + 0.5, centre[1] - 0.5, centre[1] + 0.5)


@functools.cache
def _union_pieces() -> tuple[mra_pieces.TwoObligations, ...]:
    """The conflict toy at T = 7 s (the notebook's case), then three maps the student does not see: two
    unit boxes at random places, 3 to 6 m apart along an axis, with 2 to 3 s more than the leg between
    them takes (``|u_i| <= 1``: the leg takes the larger gap between their faces along an axis)."""
    toy = scenarios.get("conflict")
    rng = np.random.default_rng(304)
    pieces = [mra_pieces.two_obligations(toy, progress=False)]
    for _ in range(3):
        while True:
            centres = rng.uniform(-3.5, 3.5, (2, 2)).round(1)
            if 3.0 <= np.abs(centres[0] - centres[1]).max() <= 6.0:
                break
        T = float(np.ceil(np.abs(centres[0] - centres[1]).max() - 1.0 + 2.0))
        regions = {"A": _box(centres[0]), "B": _box(centres[1])}
        pieces.append(mra_pieces.two_obligations(toy.with_regions(regions, name="conflict"), T, progress=False))
    return tuple(pieces)


def _union_cases() -> list[tuple]:
    return [p.arguments() for p in _union_pieces()]


def _describe_union(case) -> str:
    reach_stage = case[-1]
    def extent(name: str) -> str:
        x0, x1, y0, y1 = reach_stage.scenario.regions[name].extent
        return f"{name} = [{x0:.3g}, {x1:.3g}] x [{y0:.3g}, {y1:.3g}]"

    boxes = "; ".join(extent(name) for name in ("A", "B"))
    return f"{boxes}; T = {reach_stage.horizon:g} s"


def engine_union(h_A, h_B, W_A, W_B, reach) -> np.ndarray:
    """The engine's MRA value at t = 0 of F[0,T] A & F[0,T] B on the stage solver's map, grid and times, by
    full enumeration of the orderings (``reach.feasible_set(..., MRAOptions(share_suffixes=False))``)."""
    return reach.engine().values[0]


def _union_solution(h_A, h_B, W_A, W_B, reach):
    a_then_b = reach(np.maximum(h_A, W_B))  # reach A at t while B can still be reached from there by T
    b_then_a = reach(np.maximum(h_B, W_A))
    return np.minimum(a_then_b, b_then_a)[0]


def _union_time_invariant(h_A, h_B, W_A, W_B, reach):  # the next stage's set at time 0 (the whole T left)
    return np.minimum(reach(np.maximum(h_A, W_B[0])), reach(np.maximum(h_B, W_A[0])))[0]


def _union_of_intersected_orderings(h_A, h_B, W_A, W_B, reach):  # max over the orderings: both at once
    return np.maximum(reach(np.maximum(h_A, W_B)), reach(np.maximum(h_B, W_A)))[0]


def _union_tubes_swapped(h_A, h_B, W_A, W_B, reach):  # A first, then A's own tube
    return np.minimum(reach(np.maximum(h_A, W_A)), reach(np.maximum(h_B, W_B)))[0]


def _union_one_ordering(h_A, h_B, W_A, W_B, reach):  # only "A, then B"
    return reach(np.maximum(h_A, W_B))[0]


def _union_no_mra(h_A, h_B, W_A, W_B, reach):  # the intersection of the two BRTs, no ordering at all
    return np.maximum(W_A[0], W_B[0])


register_function(
    "04.1", "The MRA value at t = 0 of F[0,T] A & F[0,T] B from the targets h_A, h_B, the last stages' tubes "
            "W_A, W_B and a reach-stage solver: both orderings composed as the paper's step 2, then their union",
    solution=_union_solution, reference=engine_union, cases=_union_cases, describe=_describe_union, atol=1e-5,
    hint="for 'A, then B': which stored time of W_B must the first stage's target at stored time k read? "
         "Then: is the union of the two orderings a min or a max of their values, and at which time do you "
         "return it?",
    explanation="np.minimum(reach(np.maximum(h_A, W_B)), reach(np.maximum(h_B, W_A)))[0]: the paper's step 2 for "
                "each ordering, then the union over the orderings. The engine's full enumeration solves exactly "
                "these stages, so your value is its value to the last bit.",
    wrong=(_union_time_invariant, _union_of_intersected_orderings, _union_tubes_swapped, _union_one_ordering,
           _union_no_mra),
)
