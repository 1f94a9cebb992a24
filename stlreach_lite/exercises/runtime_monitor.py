"""Notebook 09's exercises: what a coarse BRT says on a map of one's own, and the monitor's verdict
from a value and its two margins (Build it)."""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import monitor, reach, scenarios
from . import one_of, register, register_function

#: notebook 09's own map as given ("Your own map and mission"): visit A and the goal, never the wall
OVER_THE_WALL = scenarios.Scenario(
    "over_the_wall", "Over the wall", regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
    roles={"A": "target", "wall": "obstacle", "goal": "goal"},
    state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
    spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)
#: the coarse grid notebook 09 verifies and monitors its own map on
COARSE_GRID = (21, 21, 9, 9)
#: the mission time of exercise 09.2, and the accuracy its tube is solved at (named, so that the key is
#: the same at every fidelity): the grid's value at the start is about +0.33, two thirds of a cell from 0
T_081, ACCURACY_081 = 14, "medium"


def _own_map_start_in_coarse_brt() -> str:
    """Whether notebook 09's own map's start (1, 1) at rest is inside the coarse grid's BRT at T = 14 s (read
    from the T = 20 s tube at t = 6 s: every window of the spec starts at 0 and ends at T)."""
    own = dataclasses.replace(OVER_THE_WALL, default_T=T_081)
    tube = reach.feasible_set(own, own.spec(), grid_points=COARSE_GRID, accuracy=ACCURACY_081, progress=False)
    return "yes" if tube.value([1.0, 1.0, 0.0, 0.0]) < 0 else "no"


register(
    "09.2", "On notebook 09's own map at T = 14 s, where the MILP still plans from (1, 1) at rest (rho about 0): is "
            "the start inside the coarse grid's BRT, 'yes' or 'no'?",
    key=_own_map_start_in_coarse_brt, compare=one_of("yes", "no"),
    hint="Which way does the grid err: are its sets inside the true ones, or around them? A cell here is "
         "10 m / 21 = 0.48 m. A plan with rho about 0 puts the start on the true set's boundary (at the plan's "
         "samples): where does that leave it on the grid?",
    explanation="no: the coarse grid's value at the start is about +0.33 (outside its BRT), while the MILP still "
                "plans, with rho about 0: the true set's boundary passes near the start. The grid's sets lie inside "
                "the true ones, here by about two thirds of a cell (0.48 m): it errs on the safe side, and calls "
                "the start infeasible where a plan exists. At T = 20 s (the cell above) the start is inside.",
    wrong=("yes",),
)


# Build it: the monitor's verdict from a value and its two margins (09.1) -------------------------

def _verdict(v, delta, delta_u):
    """A teacher's answer to 09.1."""
    if v < -delta:
        return "certified"
    if v < 0:
        return "feasible"
    return "certified infeasible" if v > delta_u else "infeasible"


def _verdict_variant(swapped: bool = False, sign: bool = False, inclusive: bool = False):
    """A wrong verdict: the two margins swapped, ``v < delta`` for ``v < -delta``, or ``<=`` for ``<``."""
    def verdict(v, delta, delta_u):
        safe, unsafe = (delta_u, delta) if swapped else (delta, delta_u)
        bound = safe if sign else -safe
        if (v <= bound) if inclusive else (v < bound):
            return "certified"
        if v < 0:
            return "feasible"
        return "certified infeasible" if ((v >= unsafe) if inclusive else (v > unsafe)) else "infeasible"
    return verdict


def _verdict_cases() -> list[tuple]:
    """Values at and around both margins (a value exactly at one), an unsafe margin of +inf (no alarm
    may be raised), and values and margins drawn at random."""
    rng = np.random.default_rng(802)
    fixed = [(-0.2, 0.1, 0.3), (-0.1, 0.1, 0.3), (-0.05, 0.1, 0.3), (0.0, 0.1, 0.3), (0.2, 0.1, 0.3),
             (0.3, 0.1, 0.3), (0.31, 0.1, 0.3), (-0.25, 0.3, 0.1), (5.0, 0.1, np.inf)]
    drawn = [(float(rng.uniform(-0.6, 0.6)), float(rng.uniform(0.02, 0.3)), float(rng.uniform(0.02, 0.3)))
             for _ in range(12)]
    return fixed + drawn


register_function(
    "09.1", "Write verdict(v, delta, delta_u): the monitor's verdict on a stage value v with the safe margin delta "
            "and the unsafe margin delta_u: 'certified', 'feasible', 'infeasible' or 'certified infeasible'.",
    solution=_verdict, reference=monitor.verdict, cases=_verdict_cases,
    hint="Test in this order: certified feasible (below minus the safe margin), feasible (below 0), then the alarm "
         "(above the unsafe margin), else infeasible. The inequalities are strict: a value exactly at a margin is "
         "not certified. And which margin goes with which side?",
    explanation="v < -delta: certified feasible; v < 0: feasible; v > delta_u: certified infeasible, the alarm; "
                "else infeasible (not shown feasible, no alarm). The safe margin delta bounds, at the promised "
                "rate, how far the network may read a state lower than its HJ teacher, the unsafe margin how far "
                "higher, so each certificate needs the value beyond its own margin. Where no alarm may be raised "
                "(a dwell under way, a stage read from one with more to do) the monitor passes delta_u = +inf.",
    wrong=(_verdict_variant(swapped=True), _verdict_variant(sign=True), _verdict_variant(inclusive=True)),
    describe=lambda case: f"v = {case[0]:+.3f}, delta = {case[1]:.3f}, delta_u = {case[2]:.3f}",
)
