"""Notebook 03's exercises: an until in the package's syntax (03.1), the horizon from which the
conflict vanishes (03.2), and the intersection with the two targets on top of each other (03.3)."""

from __future__ import annotations

import numpy as np

from .. import closed_form, scenarios, signals, stl
from ..regions import Box
from . import close_to, equal, register


def _test_signals() -> list[np.ndarray]:
    """Paths on the toy map that tell the spec variants apart: A then B, B then A, neither, and
    random waypoints."""
    rng = np.random.default_rng(0)
    dt = 0.5
    paths = [
        signals.waypoint_signal([[-1, 0], [-3, 0], [3, 0], [3, 0]], [0, 2, 5.5, 8], dt),   # A, then B
        signals.waypoint_signal([[1, 0], [3, 0], [-3, 0], [-3, 0]], [0, 2, 5.5, 8], dt),   # B, then A
        signals.waypoint_signal([[0, 4], [1, 4], [1, 4], [1, 4]], [0, 2, 5.5, 8], dt),     # neither
    ]
    for _ in range(60):
        points = rng.uniform(-5, 5, size=(4, 2))
        paths.append(signals.waypoint_signal(points, [0, 2.5, 5, 8], dt))
    return [path[:, :2] for path in paths]


def _same_meaning(answer, key) -> bool:
    """The same robustness as the key on every test path (so the same satisfaction, and more)."""
    regions = scenarios.get("conflict").regions
    ours, theirs = stl.parse(str(answer), regions), stl.parse(str(key), regions)
    return all(abs(stl.robustness(ours, path, 0.5) - stl.robustness(theirs, path, 0.5)) < 1e-9
               for path in _test_signals())


register(
    "03.1", "Reach A within 7 s, keeping out of B until then, in the package's syntax.",
    key=lambda: "!B U[0,7] A", compare=_same_meaning,
    hint="'keep out of B until A' is an until: its left side holds on the way, its right side is the "
         "target. G[0,7] !B would keep out of B even after A is reached.",
    explanation="!B U[0,7] A: the reach-avoid BRT with target A on [0, 7] and constraint !B, held only until "
                "A is reached (a path may visit B afterwards).",
    wrong=("F[0,7] A & G[0,7] !B", "A U[0,7] !B"),
)


def _worst_visit_both_time() -> float:
    """The largest time any state of the toy's map needs to visit both A and B (either order)."""
    toy = scenarios.get("conflict")
    axis = np.linspace(-5, 5, 41)
    points = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    return float(closed_form.visit_both_time(points, toy.regions["A"], toy.regions["B"], samples=41).max())


register(
    "03.2", "From which T on can every state of the toy's map visit both A and B?",
    key=_worst_visit_both_time, compare=close_to(0.15),
    hint="a time here is an L-infinity distance. Which state of the map is worst off? It must cover the way "
         "to the nearer box, then the way from that box to the other.",
    explanation="4.5 s from a corner such as (-5, 5) to the nearer box (the y distance dominates), then 5 s "
                "from A's right edge to B's left edge: 9.5 s. From then on both BRTs and the truth are the "
                "whole map, and the intersection has nothing left to get wrong.",
    wrong=(7.0, 10.0),
)


def _wrongly_feasible_with_b_on_a(T: float = 7.0) -> int:
    """Grid states of the toy at which max(h_FA, h_FB) says feasible and the truth does not, B = A
    (closed forms on the toy's grid of points)."""
    toy = scenarios.get("conflict")
    a = toy.regions["A"]
    b = Box.from_extent(*a.extent)
    axis = np.linspace(-5, 5, 41)
    points = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    reach_a, reach_b = (closed_form.linf_distance_to_box(points, box) <= T for box in (a, b))
    intersection = reach_a & reach_b
    truth = closed_form.visit_both_time(points, a, b, samples=21) <= T
    return int(np.sum(intersection & ~truth))


register(
    "03.3", "With B exactly on A, how many states does the intersection wrongly call feasible?",
    key=_wrongly_feasible_with_b_on_a, compare=equal,
    hint="with the two boxes on top of each other, how many visits does a trajectory need to satisfy both "
         "obligations?",
    explanation="none: one visit serves both obligations, so reaching A in time is reaching B in time, and "
                "there is no competition for the max to miss.",
    wrong=(1, 500),
)
