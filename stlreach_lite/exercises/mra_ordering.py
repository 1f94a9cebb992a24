"""Notebook 04's exercises: the union over orderings built from the stages' tubes (04.1), the stage
counts of multiple reach-avoid as formulas in n (04.2), how many stages read a tube (04.3), and time
coupling by hand on the conflict toy (04.4)."""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import closed_form, mra, mra_pieces, reach, scenarios
from ..programme import Stage, TubeRead
from ..regions import Box
from . import register, register_function

# 04.2: the stage counts as formulas in n ------------------------------------------------------------

def _library_counts(n: int) -> tuple[int, int, int]:
    """The library's stage solves for n reach obligations: one per subset, one per obligation and
    subset, full enumeration."""
    return (mra.solves_with_sharing(n, one_per_subset=True), mra.solves_with_sharing(n),
            mra.solves_full_enumeration(n))


def _counts_solution(n):
    return 2 ** n - 1, n * 2 ** (n - 1), math.factorial(n) * n


def _counts_with_empty_subset(n):  # the empty subset counted as a stage (it is keep, shared by every spec)
    return 2 ** n, n * 2 ** (n - 1), math.factorial(n) * n


def _counts_orderings_only(n):  # one solve per ordering, not one per stage along it
    return 2 ** n - 1, n * 2 ** (n - 1), math.factorial(n)


def _counts_edges_squared(n):  # an edge per (obligation, obligation) pair instead of per (subset, obligation)
    return 2 ** n - 1, n ** 2, math.factorial(n) * n


register_function(
    "04.2", "The stage solves for a conjunction of n reach obligations, as formulas in n: (one stage per "
            "subset, one per obligation and subset, full enumeration)",
    solution=_counts_solution, reference=_library_counts, cases=lambda: [(n,) for n in range(1, 9)],
    describe=lambda case: f"n = {case[0]}", atol=0.0,
    hint="count on the lattice: a node per non-empty subset of the n obligations; an edge per subset and "
         "obligation in it (sum over k of k times the number of subsets of size k); and for enumeration, "
         "every ordering solved on its own, one stage per obligation along it.",
    explanation="(2^n - 1, n 2^(n-1), n! n): the non-empty subsets; sum_k k C(n, k) = n 2^(n-1) edges (each "
                "obligation lies in half the subsets); n! orderings of n stages each. For n = 4: 15, 32 and 96. "
                "The shared programme grows like 2^n, enumeration like n!.",
    wrong=(_counts_with_empty_subset, _counts_orderings_only, _counts_edges_squared),
)

# 04.3: which tubes a stage reads, and when ----------------------------------------------------------

#: three unit boxes on the conflict toy (the geometry of notebook 04's three-obligation example; the
#: structure of the programme does not depend on it), and a fourth for exercise 04.3
THREE_TARGETS = {"A": Box.from_extent(-4, -3, 2, 3), "B": Box.from_extent(2.5, 3.5, 2, 3),
                 "C": Box.from_extent(-0.5, 0.5, -4, -3)}
THREE_SPEC = "F[0,12] A & F[0,12] B & F[0,12] C"
FOUR_TARGETS = THREE_TARGETS | {"D": Box.from_extent(3, 4, -4, -3)}
FOUR_SPEC = THREE_SPEC + " & F[0,12] D"

#: the tube of exercise 04.3: A and C still to do, read at the arrival time
TUBE_0403 = "W{A,C}(t)"


def _stages_reading_tube() -> int:
    """How many stages of the four-obligation programme have a target that reads ``TUBE_0403``
    (compiled only, nothing solved)."""
    programme = reach.programme(scenarios.get("conflict").with_regions(FOUR_TARGETS), FOUR_SPEC)
    return sum(any(isinstance(term.source, TubeRead) and str(term.source) == TUBE_0403
                   for r in node.reaches for term in r.targets)
               for node in programme.nodes if isinstance(node, Stage))


def _same_count(answer, key) -> bool:
    if isinstance(answer, (str, bool)) or not isinstance(answer, (int, np.integer, float)):
        raise ValueError("answer a whole number of stages, e.g. 3")
    return float(answer) == key


register(
    "04.3", f"In the programme of {FOUR_SPEC} (four targets on the conflict toy, one stage per subset), how many "
            f"stages have a target that reads the tube {TUBE_0403}?",
    key=_stages_reading_tube, compare=_same_count,
    hint="a stage W_S reads W_{S minus i}(t) for each i in S it may reach first. Which subsets S of {A, B, C, D} "
         "become {A, C} when one obligation is taken out? Once you have derived it, print the programme: "
         "print(reach.programme(three.with_regions(three.regions | {'D': Box.from_extent(3, 4, -4, -3)}), "
         "spec3 + ' & F[0,12] D'))",
    explanation="2: W{A,B,C} (reaching B first leaves A and C) and W{A,C,D} (reaching D first). A stage reads "
                "W{A,C} only if it is {A, C} plus one obligation, and there are n - 2 = 2 of those; each reads it "
                "at the arrival time t, so the obligations left have only the time that is left (step 2).",
    wrong=(1, 3, 4, 6),
)

# 04.4: time coupling by hand ------------------------------------------------------------------------

#: the state of exercise 04.4: the time-invariant variant accepts it, the time-coupled MRA does not
STATE_0404 = (-1.0, 3.0)


def _arrival_and_deadline() -> tuple[float, float]:
    """From STATE_0404 on the conflict toy: the earliest arrival in A, and the latest arrival in A from
    which B can still be reached by T (T minus the shortest leg from a point of A to B)."""
    toy = scenarios.get("conflict")
    a, b = toy.regions["A"], toy.regions["B"]
    earliest = float(closed_form.linf_distance_to_box(np.array([STATE_0404]), a)[0])
    axes = [np.linspace(lo, hi, 41) for lo, hi in zip(a.lo, a.hi)]
    points_of_a = np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 2)
    return earliest, float(toy.default_T - closed_form.linf_distance_to_box(points_of_a, b).min())


def _same_pair(answer, key) -> bool:
    if isinstance(answer, str) or len(answer) != 2:
        raise ValueError("answer a pair of times in seconds: (earliest arrival in A, latest useful arrival in A)")
    return all(abs(float(a) - k) <= 0.05 for a, k in zip(answer, key))


register(
    "04.4", "From (-1, 3) on the conflict toy: the earliest time it can arrive in A, and the latest arrival time "
            "in A from which B can still be reached by T = 7 s. Answer (earliest, latest) in seconds.",
    key=_arrival_and_deadline, compare=_same_pair,
    hint="times are L-infinity distances (each axis at 1 m/s on its own). The earliest arrival: the slower "
         "axis's way from (-1, 3) to A. The latest: T minus the shortest way from any point of A to B.",
    explanation="2.5 s (the y distance from 3 down to A's top, 0.5) and 2 s (7 s minus the 5 m from A's right "
                "face to B's left face): it cannot arrive before its deadline, so 'A, then B' fails (and 'B, then "
                "A' is longer). The time-invariant variant reads W_B at time 0, where A is all inside, and so "
                "sets no deadline but T itself.",
    wrong=((2.5, 7.0), (3.5, 2.0), (2.5, 1.0), (1.5, 2.0)),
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
