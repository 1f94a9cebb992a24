"""Notebook 03's exercises: the time to visit both boxes, built from scratch (03.1), an until in the
package's syntax and the paths that satisfy it (03.2), the horizon from which every state can visit
both boxes (03.3), and the horizon from which the intersection wrongly accepts no state (03.4)."""

from __future__ import annotations

import functools

import numpy as np

from .. import closed_form, scenarios, signals, stl
from ..regions import Box
from . import close_to, register, register_function

# Build it: the time to visit both boxes -----------------------------------------------------------

def _to_box(points, box) -> np.ndarray:
    """Single integrator, |u_i| <= 1: the time to reach ``box``, its L-infinity distance."""
    gap = np.maximum(np.subtract(box.lo, points), np.subtract(points, box.hi))
    return np.maximum(gap, 0.0).max(axis=-1)


def _entry_points(box, samples: int = 21) -> np.ndarray:
    axes = [np.linspace(lo, hi, samples) for lo, hi in zip(box.lo, box.hi)]
    return np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 2)


def _visit_both_solution(x, A, B):
    def first_then(first, second):  # min over entry points y of the first box: |x - y|_inf + d_inf(y, second)
        y = _entry_points(first)
        return (np.abs(x[:, None, :] - y[None]).max(axis=-1) + _to_box(y, second)[None]).min(axis=1)
    return np.minimum(first_then(A, B), first_then(B, A))


def _visit_both_library(x, A, B):
    """The library's brute force, on a finer grid of entry points (41 x 41 a box)."""
    return closed_form.visit_both_time(x, A, B, samples=41)


def _intersection_time(x, A, B):  # what max(h_FA, h_FB) believes: each box on its own
    return np.maximum(_to_box(x, A), _to_box(x, B))


def _sum_of_reaches(x, A, B):  # both legs measured from x (as if the path came back between them)
    return _to_box(x, A) + _to_box(x, B)


def _one_order(x, A, B):  # A first, always
    y = _entry_points(A)
    return (np.abs(x[:, None, :] - y[None]).max(axis=-1) + _to_box(y, B)[None]).min(axis=1)


def _euclidean_legs(x, A, B):  # the Euclidean distance: the speed limit is per axis, not on the norm
    def first_then(first, second):
        y = _entry_points(first)
        to_second = np.linalg.norm(np.maximum(np.maximum(np.subtract(second.lo, y), np.subtract(y, second.hi)), 0),
                                   axis=-1)
        return (np.linalg.norm(x[:, None, :] - y[None], axis=-1) + to_second[None]).min(axis=1)
    return np.minimum(first_then(A, B), first_then(B, A))


def _centre_entry(x, A, B):  # the first box entered at its centre only
    def first_then(first, second):
        centre = (np.asarray(first.lo) + np.asarray(first.hi)) / 2
        return np.abs(x - centre).max(axis=-1) + _to_box(centre, second)
    return np.minimum(first_then(A, B), first_then(B, A))


@functools.cache
def _visit_cases() -> tuple[tuple, ...]:
    """The toy's boxes from six states (the map's corners, between the boxes, inside A), then four
    pairs of boxes the student does not see (sides 0.5 to 1.5 m, anywhere on the map, overlapping
    or not) from 30 random states each."""
    toy = scenarios.get("conflict")
    named = np.array([[-1.0, 3.0], [0.0, 0.0], [-5.0, 5.0], [5.0, -5.0], [-3.0, 0.0], [0.0, 4.0]])
    cases = [(named, toy.regions["A"], toy.regions["B"])]
    rng = np.random.default_rng(303)
    for _ in range(4):
        boxes = []
        for _ in range(2):
            centre, half = rng.uniform(-4, 4, 2), rng.uniform(0.25, 0.75, 2)
            boxes.append(Box.from_extent(centre[0] - half[0], centre[0] + half[0], centre[1] - half[1],
                                         centre[1] + half[1]))
        cases.append((rng.uniform(-5, 5, (30, 2)), *boxes))
    return tuple(cases)


def _describe_visit(case) -> str:
    x, a, b = case
    def extent(name, box):
        x0, x1, y0, y1 = box.extent
        return f"{name} = [{x0:.3g}, {x1:.3g}] x [{y0:.3g}, {y1:.3g}]"
    return f"{extent('A', a)}, {extent('B', b)}, {len(x)} states"


register_function(
    "03.1", "The single integrator's least time to visit both boxes A and B from each state x, in either "
            "order: min over the orders and over entry points y of the first box of |x - y|_inf + d_inf(y, second)",
    solution=_visit_both_solution, reference=_visit_both_library, cases=lambda: list(_visit_cases()),
    describe=_describe_visit, atol=0.1,
    hint="a leg's time is an L-infinity distance: each axis moves at 1 m/s on its own, so the slower axis "
         "decides. For 'A first', take every entry point y of A (a grid of its points), add the time from x "
         "to y and from y to B, keep the smallest; then the same for 'B first', and keep the better order.",
    explanation="for each order, (|x - y|_inf + d_inf(y, second)).min() over a grid of entry points y of the first "
                "box, then np.minimum of the two orders. The intersection of the two BRTs instead believes "
                "max(d_inf(x, A), d_inf(x, B)): each box on its own, the time the other leg takes never counted.",
    wrong=(_intersection_time, _sum_of_reaches, _one_order, _euclidean_legs, _centre_entry),
)


# 03.2: an until in words, and which paths satisfy it -----------------------------------------------

_DT = 0.5
#: the paths of exercise 03.2 on the toy map: name -> (what it does, waypoints, their times [s])
PATHS_0302 = {
    "P1": ("A at 3 s, B never", [[0.0, 2.5], [-2.9, 0.0], [-2.9, 0.0]], [0.0, 3.0, 8.0]),
    "P2": ("A at 1 s, then B at 6.5 s", [[-2.0, 1.3], [-2.8, 0.25], [2.8, 0.25], [2.8, 0.25]], [0.0, 1.05, 6.65, 8.0]),
    "P3": ("B at 1 s, then A at 6.5 s", [[2.0, -1.0], [2.8, -0.25], [-2.8, -0.25], [-2.8, -0.25]],
           [0.0, 0.8, 6.4, 8.0]),
}


def paths_0302() -> dict[str, np.ndarray]:
    """Exercise 03.2's paths as position signals, shape (steps, 2), one sample every 0.5 s."""
    return {name: signals.waypoint_signal(points, times, _DT)[:, :2] for name, (_, points, times) in PATHS_0302.items()}


def _test_signals() -> list[np.ndarray]:
    """Paths on the toy map that tell the spec variants apart: A then B, B then A, neither, and
    random waypoints."""
    rng = np.random.default_rng(0)
    paths = [
        signals.waypoint_signal([[-1, 0], [-3, 0], [3, 0], [3, 0]], [0, 2, 5.5, 8], _DT),   # A, then B
        signals.waypoint_signal([[1, 0], [3, 0], [-3, 0], [-3, 0]], [0, 2, 5.5, 8], _DT),   # B, then A
        signals.waypoint_signal([[0, 4], [1, 4], [1, 4], [1, 4]], [0, 2, 5.5, 8], _DT),     # neither
    ]
    for _ in range(60):
        paths.append(signals.waypoint_signal(rng.uniform(-5, 5, size=(4, 2)), [0, 2.5, 5, 8], _DT))
    return [path[:, :2] for path in paths]


def _satisfying(text: str) -> frozenset[str]:
    formula = stl.parse(text, scenarios.get("conflict").regions)
    return frozenset(name for name, path in paths_0302().items() if stl.robustness(formula, path, _DT) > 0)


def _spec_and_paths() -> tuple[str, frozenset[str]]:
    spec = "!B U[0,7] A"
    return spec, _satisfying(spec)


def _same_spec_and_paths(answer, key) -> bool:
    if isinstance(answer, str) or len(answer) != 2 or isinstance(answer[1], str):
        raise ValueError('answer a pair: (a spec text, a set of path names), e.g. ("F[0,7] A", {"P1"})')
    regions = scenarios.get("conflict").regions
    ours, theirs = stl.parse(str(answer[0]), regions), stl.parse(key[0], regions)
    same_meaning = all(abs(stl.robustness(ours, path, _DT) - stl.robustness(theirs, path, _DT)) < 1e-9
                       for path in _test_signals())
    return same_meaning and {str(p).strip().upper() for p in answer[1]} == set(key[1])


register(
    "03.2", "Reach A within 7 s, keeping out of B until then, in the package's syntax; and which of the paths "
            "P1, P2, P3 satisfy it?",
    key=_spec_and_paths, compare=_same_spec_and_paths,
    hint="'keep out of B until A' is an until: its left side holds on the way, its right side is the target. "
         "G[0,7] !B would keep out of B even after A is reached. For the paths: what does each do before it "
         "first enters A, and what after?",
    explanation="(\"!B U[0,7] A\", {P1, P2}): the reach-avoid BRT with target A on [0, 7] and constraint !B, held "
                "only until A is reached. P2 visits B after A, which the until allows and F[0,7] A & G[0,7] !B "
                "does not; P3 enters B before A and satisfies neither.",
    wrong=(("F[0,7] A & G[0,7] !B", {"P1"}), ("!B U[0,7] A", {"P1"}), ("!B U[0,7] A", {"P1", "P2", "P3"}),
           ("A U[0,7] !B", {"P1", "P2"})),
)


# 03.3 and 03.4: horizons, from the geometry ---------------------------------------------------------

def _map_points(per_axis: int = 61) -> np.ndarray:
    axis = np.linspace(-5, 5, per_axis)
    return np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)


def _worst_visit_both_time() -> float:
    """The largest time any state of the toy's map needs to visit both A and B (either order)."""
    toy = scenarios.get("conflict")
    return float(closed_form.visit_both_time(_map_points(41), toy.regions["A"], toy.regions["B"], samples=41).max())


register(
    "03.3", "From which T on can every state of the toy's map visit both A and B?",
    key=_worst_visit_both_time, compare=close_to(0.15),
    hint="a time here is an L-infinity distance. Which state of the map is worst off? It must cover the way "
         "to the nearer box, then the way from that box to the other.",
    explanation="4.5 s from a corner such as (-5, 5) to the nearer box (the y distance dominates), then 5 s "
                "from A's right edge to B's left edge: 9.5 s. From then on both BRTs and the truth are the "
                "whole map, and the intersection has nothing left to get wrong.",
    wrong=(7.0, 10.0),
)


def _error_vanishes_from(b_center: float = 0.0) -> float:
    """With B centred at x = ``b_center``: the horizon from which max(h_FA, h_FB) accepts no state that
    cannot visit both, i.e. the largest visit-both time over the states where it exceeds the time to
    reach the farther box alone (closed forms on points of the map)."""
    toy = scenarios.get("conflict")
    a = toy.regions["A"]
    b = toy.moved({"B": (b_center - toy.regions["B"].center[0], 0.0)}).regions["B"]
    points = _map_points()
    both = closed_form.visit_both_time(points, a, b, samples=21)
    alone = np.maximum(closed_form.linf_distance_to_box(points, a), closed_form.linf_distance_to_box(points, b))
    return float(both[both > alone + 1e-9].max())


register(
    "03.4", "With B centred at x = 0, from which T on does the intersection of the two BRTs wrongly accept no "
            "state?",
    key=_error_vanishes_from, compare=close_to(0.15),
    hint="the intersection wrongly accepts x when it can reach each box in time, max(d(x, A), d(x, B)) <= T, "
         "but not both. Which states need longest to visit both, and do they reach the farther box alone "
         "any sooner? Look at the far corners on both sides, and at the map's top edge.",
    explanation="6.5 s: a state on the map's top or bottom edge left of B, such as (-5, 5), reaches either box in "
                "4.5 s but needs 4.5 + 2 s (the gap between them) for both. The worst states of all, the corners "
                "right of B, need 7.5 s for both, but also 7.5 s to reach A alone, so the intersection rejects "
                "them exactly when the truth does: its error vanishes a second before the whole map is feasible.",
    wrong=(7.5, 4.5, 9.5),
)
