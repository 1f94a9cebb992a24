"""Notebook 08's exercises: what a coarse BRT says on a map of one's own."""

from __future__ import annotations

import dataclasses

from .. import reach, scenarios
from . import one_of, register

#: notebook 08's own map as given ("Your own map and mission"): visit A and the goal, never the wall
OVER_THE_WALL = scenarios.Scenario(
    "over_the_wall", "Over the wall", regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
    roles={"A": "target", "wall": "obstacle", "goal": "goal"},
    state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
    spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)
#: the coarse grid notebook 08 verifies and monitors its own map on
COARSE_GRID = (21, 21, 9, 9)


def _own_map_start_in_coarse_brt() -> str:
    """Whether notebook 08's own map's start (1, 1) at rest is inside the coarse grid's BRT at T = 16 s (read
    from the T = 20 s tube at t = 4 s: every window of the spec starts at 0 and ends at T)."""
    own = dataclasses.replace(OVER_THE_WALL, default_T=16)
    tube = reach.feasible_set(own, own.spec(), grid_points=COARSE_GRID, progress=False)
    return "yes" if tube.value([1.0, 1.0, 0.0, 0.0]) < 0 else "no"


register(
    "08.1", "On notebook 08's own map at T = 16 s, where the MILP plans from (1, 1) with rho about 0.48: is the "
            "start inside the coarse grid's BRT, 'yes' or 'no'?",
    key=_own_map_start_in_coarse_brt, compare=one_of("yes", "no"),
    hint="The grid's BRT is typically an inner approximation: its boundary lies a cell or two inside the true one. "
         "A cell here is 10 m / 21 = 0.48 m (the grid points are cell centres). Compare a cell or two (0.48-0.95 m) "
         "with the plan's margin of 0.48 m: can the grid be trusted to keep the start?",
    explanation="no: the coarse grid's value at the start is +0.08 (positive: outside its BRT), although the MILP "
                "plans with margin 0.48. A cell is 0.48 m here, and the scheme's error of a cell or two (notebook 04) "
                "is as large as the margin. It errs on the safe side: at T = 18 s the start is inside (value -0.05), "
                "and a finer grid generally moves the boundary out, towards the truth.",
    wrong=("yes",),
)
