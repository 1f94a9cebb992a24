r"""Grid-refinement studies against a closed form: how fast the engine's value approaches the truth as
the cell shrinks (notebook 05's Build it; ``benchmarks/bench_convergence.py`` runs the same study
further and on the full map).

**The observed order.** If the error at cell size :math:`\Delta` behaves like
:math:`e(\Delta) \approx C \Delta^p`, then :math:`\log e = \log C + p \log \Delta`, a line in log-log
coordinates: the order :math:`p` is the least-squares slope of :math:`\log e` against
:math:`\log \Delta` over the levels of a refinement (:func:`observed_order`).

**The rate to expect.** The value of a reach-avoid problem is Lipschitz but not smooth: it has kinks
where the speed limit binds and where the min of targets or the max with a constraint switches from
one argument to the other (eq. HJ-VI's projection). For such values the classical bound of a
monotone, consistent scheme is :math:`\|V_\Delta - V\|_\infty \le C \Delta^{1/2}` (Crandall & Lions
1984, *Two approximations of solutions of Hamilton-Jacobi equations*, Math. Comp. 43), and a
higher-order scheme (ENO, WENO) gains nothing at a kink: its reconstruction falls back to first order
there.

**Scenario 1's p_y axis** (:func:`axis_refinement`): :func:`stlreach_lite.scenarios.either_or_vertical`,
solved for ``spec(10)`` and read at ``t = 2`` s, i.e. with 8 s to go (the full map's ``T = 8`` s reading
of its ``T = 10`` s tube), at the rest states of T2's lattice (:data:`HEIGHTS`). The truth is
``-r``, ``r`` the closed form's robustness (:func:`axis_truth`: 0.1 inside, 0.05 on the outer
heights), so the error ``value - (-r)`` is positive where the engine is conservative.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import re
import time
from dataclasses import dataclass

import numpy as np

from . import closed_form, reach, scenarios
from .meta import project_root
from .regions import Box

#: T2's lattice of rest states in p_y (``benchmarks/bench_dwell_crop.py``'s), 0.05 m from its faces at the ends
HEIGHTS = np.round(np.arange(4.55, 5.5, 0.1), 2)
#: the lattice in p_x (every rest state of the 10 x 10 lattice in T2 is feasible at T = 8 s)
WIDTHS = np.round(np.arange(7.05, 8.0, 0.1), 2)
#: (p_y cells, v_y cells) of the lesson's refinement: 41 x 21 has the paper grid's lines in p_y; each level
#: halves the cell
AXIS_LEVELS = ((41, 21), (81, 41), (161, 81))
#: the scheme and the spacing of stored times of the study: the paper fidelity's for the double integrator
#: at every fidelity (the axis is cheap), the scheme of the figures whose T = 8 s set is explained with it
AXIS_ACCURACY, AXIS_TIME_STEP = "very_high", 0.25
SOLVED_HORIZON, TIME_LEFT = 10.0, 8.0
DWELL = 5.0


def observed_order(cell_sizes, errors) -> float:
    r"""The least-squares slope of :math:`\log e` against :math:`\log \Delta`: ``p`` in
    :math:`e \approx C \Delta^p` (1 for an error that halves with the cell, 1/2 for one that falls like
    its square root). Needs at least two distinct cell sizes and positive errors."""
    cells, errs = np.asarray(cell_sizes, float).ravel(), np.asarray(errors, float).ravel()
    if cells.shape != errs.shape or len(cells) < 2:
        raise ValueError(f"need one error per cell size, at least two: got {len(cells)} cells, {len(errs)} errors")
    if np.any(cells <= 0) or np.any(errs <= 0) or not np.all(np.isfinite(cells) & np.isfinite(errs)):
        raise ValueError("cell sizes and errors must be positive and finite (an error of 0 has no logarithm)")
    if np.ptp(cells) == 0:
        raise ValueError("the cell sizes must not all be the same")
    slope, _ = np.polyfit(np.log(cells), np.log(errs), 1)
    return float(slope)


def axis_truth(heights=HEIGHTS, time_left: float = TIME_LEFT) -> np.ndarray:
    """The true value at rest at ``heights`` on scenario 1's p_y axis with ``time_left`` seconds to go:
    minus :func:`~stlreach_lite.closed_form.dwell_then_touch_margin` (NaN where infeasible). Each height's
    bisection is remembered (a lattice repeats the same heights)."""
    heights = np.asarray(heights, float)
    return np.array([_axis_truth_at(float(h), float(time_left)) for h in heights.ravel()]).reshape(heights.shape)


@functools.lru_cache(maxsize=4096)
def _axis_truth_at(height: float, time_left: float) -> float:
    sc = scenarios.either_or_vertical()
    t2, goal = sc.regions["T2"], sc.regions["goal"]
    a_max, v_max = float(sc.input_bounds[1][0]), float(sc.state_bounds[1][1])
    return -float(closed_form.dwell_then_touch_margin(height, t2.lo[0], t2.hi[0], DWELL, goal.lo[0], goal.hi[0],
                                                      time_left, a_max, v_max))


@dataclass(frozen=True)
class AxisLevel:
    """One level of :func:`axis_refinement`: the engine's values at the heights, and the truth there."""

    points: tuple[int, int]  # (p_y cells, v_y cells)
    cell: float  # the p_y cell in metres (the v_y cell shrinks with it)
    heights: np.ndarray
    values: np.ndarray
    truth: np.ndarray
    seconds: float  # of the feasible_set call (a cached tube: its read)
    cached: bool

    @property
    def errors(self) -> np.ndarray:
        """Value minus truth at each height: positive where the engine is conservative."""
        return self.values - self.truth

    @property
    def worst(self) -> float:
        """The largest error over the heights (the sup norm, where the values are conservative)."""
        return float(self.errors.max())

    @property
    def lowest(self) -> float:
        """The smallest error: negative would be a value below the truth (more feasible than it is)."""
        return float(self.errors.min())

    @property
    def feasible(self) -> int:
        return int(np.count_nonzero(self.values < 0))


@dataclass(frozen=True)
class AxisRefinement:
    """:func:`axis_refinement`'s answer: one :class:`AxisLevel` per grid, coarse to fine."""

    levels: tuple[AxisLevel, ...]
    accuracy: str
    time_step: float

    @property
    def cell_sizes(self) -> np.ndarray:
        return np.array([level.cell for level in self.levels])

    @property
    def worst_errors(self) -> np.ndarray:
        return np.array([level.worst for level in self.levels])

    def order(self) -> float:
        """:func:`observed_order` of the worst error against the cell."""
        return observed_order(self.cell_sizes, self.worst_errors)

    def table(self) -> str:
        rows = [f"p_y axis, T2 at rest, {TIME_LEFT:g} s to go (accuracy {self.accuracy}, stored times every "
                f"{self.time_step:g} s)",
                f"{'grid':>8} {'cell':>8} {'heights feasible':>17} {'value - truth':>16} {'solve':>8}"]
        for level in self.levels:
            n, m = level.points
            solve = "cached" if level.cached else f"{level.seconds:.1f} s"
            rows.append(f"{f'{n}x{m}':>8} {level.cell:>6.3f} m {level.feasible:>8}/{len(level.heights):<8} "
                        f"{level.lowest:+.3f}..{level.worst:+.3f} {solve:>8}")
        return "\n".join(rows)

    def __str__(self) -> str:
        return self.table()


def axis_refinement(levels=AXIS_LEVELS, *, accuracy: str = AXIS_ACCURACY, time_step: float = AXIS_TIME_STEP,
                    heights=HEIGHTS, use_cache: bool | str = True, progress: bool = False) -> AxisRefinement:
    """Solve scenario 1's p_y axis (:func:`~stlreach_lite.scenarios.either_or_vertical`) for
    ``spec(10)`` at each level ``(p_y cells, v_y cells)`` and read it at ``t = 2`` s at rest at
    ``heights``, beside the closed form's truth (:func:`axis_truth`). Tubes are cached like any other."""
    sc = scenarios.either_or_vertical()
    spec = sc.spec(SOLVED_HORIZON)
    heights = np.asarray(heights, float)
    states = np.stack([heights, np.zeros_like(heights)], axis=1)
    truth = axis_truth(heights)
    span = float(sc.state_bounds[1][0] - sc.state_bounds[0][0])
    found = []
    for n, m in levels:
        start = time.perf_counter()
        tube = reach.feasible_set(sc, spec, grid_points=(int(n), int(m)), accuracy=accuracy, time_step=time_step,
                                  use_cache=use_cache, progress=progress)
        seconds = time.perf_counter() - start
        values = tube.value(states, t=SOLVED_HORIZON - TIME_LEFT)
        found.append(AxisLevel((int(n), int(m)), span / n, heights, values, truth, seconds,
                               bool(tube.provenance.from_cache)))
    return AxisRefinement(tuple(found), accuracy, float(time_step))


# scenario 1 cropped around T2 and the goal: the full map's grid lines at a few per cent of its cost ---------

#: s: the crop's tube is read at this time (the T = 8 s question from a longer tube, as the engine reads it)
CROP_READ_AT = 2.0
#: of the full map's 15 m side: the crop's x 5.5-9.5 m and y 2.9-10.2 m, rounded to the grid's lines
CROP = {"x": (15 / 41, 26 / 41), "y": (8 / 41, 28 / 41)}


def crop_spec(time_left: float) -> str:
    """The crop's spec: its tube, read at :data:`CROP_READ_AT`, asks for the goal within ``time_left`` s
    after a 5 s dwell in T2 that begins within 3 s."""
    return f"F[0,5] G[0,5] T2 & F[0,{CROP_READ_AT + time_left:g}] goal"


def crop(n: int, m: int, node_at: float | None = None, y_only: bool = False):
    """Scenario 1 with T2 and the goal only (T1 and O are far from the states asked about), on bounds on
    the full map's grid lines (``n`` position cells per 15 m, ``m`` velocity cells), and its grid points
    ``(px, py, vx, vy)``: its grid points are the full map's. ``node_at``: shift the y bounds so that a grid
    point lies at that height. ``y_only``: T2 and the goal as intervals of ``p_y`` over the whole crop."""
    sc = scenarios.get("either_or")
    h = 15.0 / n
    (x0, x1), (y0, y1) = ((round(a * n) * h, round(b * n) * h) for a, b in CROP.values())
    if node_at is not None:
        shift = node_at - (y0 + (np.floor((node_at - y0) / h - 0.5) + 0.5) * h)
        y0, y1 = y0 + shift, y1 + shift
    regions = {"T2": sc.regions["T2"], "goal": sc.regions["goal"]}
    if y_only:
        regions = {name: Box((box.lo[1],), (box.hi[1],), (1,)) for name, box in regions.items()}
    cropped = sc.with_regions(regions, "either_or_crop")
    cropped = dataclasses.replace(cropped, state_bounds=(np.array([x0, y0, -1.0, -1.0]), np.array([x1, y1, 1.0, 1.0])))
    return cropped, (round((x1 - x0) / h), round((y1 - y0) / h), m, m)


def crop_lattice() -> np.ndarray:
    """The 100 rest states of T2's lattice (``WIDTHS`` x ``HEIGHTS``, p_x major), as states ``(100, 4)``."""
    x, y = np.meshgrid(WIDTHS, HEIGHTS, indexing="ij")
    return np.stack([x.ravel(), y.ravel(), np.zeros(x.size), np.zeros(x.size)], axis=1)


def crop_values(n: int, m: int, time_left: float, *, accuracy: str, time_step: float = 0.5,
                use_cache: bool | str = True, **solve_options) -> np.ndarray:
    """The engine's values at :func:`crop_lattice` with ``time_left`` s to the goal, on the crop of
    ``n x m`` cells (``solve_options`` go to :func:`stlreach_lite.reach.feasible_set`)."""
    sc, points = crop(n, m)
    tube = reach.feasible_set(sc, crop_spec(time_left), grid_points=points, accuracy=accuracy, time_step=time_step,
                              progress=False, use_cache=use_cache, **solve_options)
    return tube.value(crop_lattice(), t=CROP_READ_AT)


# the full map, from the benchmark's stored rows (its solves take most of an hour) ---------------------

def lattice_truth(time_left: float = TIME_LEFT) -> np.ndarray:
    """The closed form's robustness at rest on scenario 1's 10 x 10 lattice in T2 (``WIDTHS`` x
    ``HEIGHTS``, p_x major): the p_y axis's dwell-then-goal margin or the distance to T2's p_x faces
    (p_x stays put inside T2's and the goal's common range), whichever is smaller; NaN where infeasible."""
    t2 = scenarios.get("either_or").regions["T2"]
    x, y = np.meshgrid(WIDTHS, HEIGHTS, indexing="ij")
    y_margin = -axis_truth(y.ravel(), time_left)
    return np.minimum(y_margin, np.minimum(x.ravel() - t2.lo[0], t2.hi[0] - x.ravel()))


@dataclass(frozen=True)
class FullMapLevel:
    """One full-map row of ``benchmarks/bench_convergence.py``: the grid (points with padding), the
    lattice's rest states the engine calls feasible at T = 8 s, and its value minus the truth there."""

    grid: str
    feasible: int
    states: int
    lowest: float
    worst: float


_FULL_MAP = re.compile(r"grid (?P<grid>[0-9x]+):.*")
_OURS = re.compile(r"(?P<kept>\d+)/(?P<of>\d+) / (?P<lo>[-+0-9.]+) to (?P<hi>[-+0-9.]+)")


def benchmark_full_map(path=None) -> list[FullMapLevel]:
    """The full-map levels ``benchmarks/bench_convergence.py`` stored at the paper fidelity
    (``paper_figures/rows/bench_convergence.json``), coarse to fine; ``[]`` if it has not been run."""
    path = project_root() / "paper_figures" / "rows" / "bench_convergence.json" if path is None else path
    try:
        rows = json.loads(path.read_text())["rows"].values()
    except (OSError, ValueError, KeyError):
        return []
    found = []
    for row in rows:
        grid, ours = _FULL_MAP.search(row.get("quantity", "")), _OURS.match(row.get("ours", ""))
        if grid and ours and row.get("quantity", "").startswith("T2 at rest"):
            found.append(FullMapLevel(grid["grid"], int(ours["kept"]), int(ours["of"]), float(ours["lo"]),
                                      float(ours["hi"])))
    return sorted(found, key=lambda level: int(level.grid.split("x")[0]))
