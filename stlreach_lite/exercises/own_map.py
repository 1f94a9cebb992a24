"""Notebook 10's exercise: the shortest mission a coarse BRT certifies on a map of one's own."""

from __future__ import annotations

import numpy as np

from .. import reach, scenarios
from . import close_to, register

#: lesson 10's map as given: visit A and the goal, never the wall
OVER_THE_WALL = scenarios.Scenario(
    "over_the_wall", "Over the wall", regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
    roles={"A": "target", "wall": "obstacle", "goal": "goal"},
    state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
    spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)
#: the coarse grid lesson 10 verifies and monitors its map on
COARSE_GRID = (21, 21, 9, 9)
#: the accuracy exercise 10.1's tube is solved at (named, so that the key is the same at every fidelity)
ACCURACY_101 = "medium"


def _shortest_mission_the_grid_certifies() -> float:
    """The shortest mission time T' (s) whose coarse-grid BRT holds the own map's start (1, 1) at rest. Every
    window of the spec starts at 0 and ends at T, so the set with T' s to go is the T = 20 s tube read at
    t = 20 - T'; the tube is linear in time between its stored times, so the zero crossing of the start's
    value over t is exact within its segment."""
    tube = reach.feasible_set(OVER_THE_WALL, OVER_THE_WALL.spec(), grid_points=COARSE_GRID, accuracy=ACCURACY_101,
                              progress=False)
    start = np.array([1.0, 1.0, 0.0, 0.0])
    times = np.asarray(tube.times, dtype=float)
    values = np.array([float(tube.value(start, t)) for t in times])
    i = int(np.argmax(values >= 0))  # the first stored time at which the start is outside
    crossing = times[i - 1] + (0.0 - values[i - 1]) / (values[i] - values[i - 1]) * (times[i] - times[i - 1])
    return float(OVER_THE_WALL.default_T - crossing)


register(
    "10.1", "On lesson 10's map the MILP plans from (1, 1) at rest for missions down to 14 s. What is the "
            "shortest mission time T' (s) whose coarse-grid BRT (the T = 20 s tube read at t = 20 - T') still "
            "holds the start?",
    key=_shortest_mission_the_grid_certifies, compare=close_to(0.35),  # a scan of the stored times (17, 17.5) is right
    hint="read the start's value at the tube's stored times, given_tube.value(given_start, t) for t in "
         "given_tube.times: it rises with t (less time left). The set with T' s to go is the tube at t = 20 - T', "
         "so find the t at which the value crosses 0 (the tube is linear in time between stored times) and turn "
         "it into a mission time.",
    explanation="about 17.2 s: the start's value crosses 0 at t of about 2.8 s of the T = 20 s tube. The MILP plans "
                "down to 14 s, so the coarse grid (10 m / 21 = 0.48 m a cell) gives away about 3 s of this "
                "mission: its sets lie inside the true ones, the safe way to err, and a shorter mission is "
                "certified only on a finer grid. (At 14 s the grid's value at the start is about +0.33, two "
                "thirds of a cell, while the MILP still plans with rho = 0.)",
    wrong=(14.0, 2.8, 20.0),
)
