"""The state grid a value tube lives on, the default resolutions, and the memory guard.

A :class:`GridSpec` is cell-centred: ``points[i]`` cells across the state bounds, their centres the
grid points, plus ``pad`` points outside on each side, so that no point lies on a bound (where the
bounds' value is exactly 0) and the bounds constraint is resolved inside the grid.

A scenario of the package has a tuned resolution (:data:`RESOLUTION`). Any other map (a user's own,
stlpy's benchmarks) gets its position cells from its geometry (:func:`geometric_points`): small enough
that every target spans the scheme's stencil (:data:`STENCIL_POINTS`) and every passage between
keep-out regions is at least :data:`MIN_GAP_CELLS` cells wide, never coarser than its dynamics'
default, and capped per fidelity (:data:`GRID_CAP`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .config import by_fidelity
from .scenarios import Scenario

#: Grid cells across the state bounds per axis, per fidelity: by scenario where its map asks for it,
#: else by dynamics. The intersection's map is small and its speeds low (|v| <= 0.3 with |u| <= 1: the
#: velocity settles in 0.3 s), so few velocity cells suffice; the door puzzle's map is 15 x 10.
RESOLUTION = {
    "double_integrator": {"fast": (31, 31, 11, 11), "paper": (41, 41, 21, 21)},
    "single_integrator": {"fast": (51, 51), "paper": (101, 101)},
    "either_or": {"fast": (31, 31, 11, 11), "paper": (41, 41, 21, 21)},
    "conflict": {"fast": (51, 51), "paper": (101, 101)},
    "intersection": {"fast": (21, 41, 7, 7), "paper": (31, 61, 11, 11)},
    "door_key": {"fast": (31, 21, 9, 9), "paper": (46, 31, 15, 15)},
    "either_or_vertical": {"fast": (41, 21), "paper": (41, 21)},  # scenario 1's paper cells
}
PAD_CELLS = 2
#: Grid points a target or dwell set must span on each axis for each hj-reachability accuracy: the
#: width of the scheme's stencil (first-order upwind 2, ENO2 3, ENO3 4, WENO5 5). Narrower, the
#: scheme's interpolant overshoots inside the set and values may lie below the truth: scenario 1's T2,
#: three points wide in p_x at the paper grid (WENO5), keeps rest states the closed form does not
#: reach by up to 0.038 (``benchmarks/bench_convergence.py``).
STENCIL_POINTS = {"low": 2, "medium": 3, "high": 4, "very_high": 5}
#: Position cells a passage between keep-out regions (or between one and the map's edge) must be wide
#: for the grid to keep it open wherever it lies: each wall is inflated by half a cell
#: (``values.keep_out_value``), and ``benchmarks/bench_resolution.py`` finds a slot of 1.5 cells open
#: or closed by where its edges fall between the nodes, and 2 cells open at both placements (ENO2 and
#: WENO5 alike; a wall one cell thick holds for both).
MIN_GAP_CELLS = 2.0
#: Position cells a keep-out region must be thick on each axis: ``benchmarks/bench_resolution.py`` finds a
#: wall one cell thick holding at ENO2 and WENO5, and walls of 0.3 and 0.5 cells letting the value
#: through (the start behind them reads feasible: below the truth).
MIN_WALL_CELLS = 1.0
#: A map without a tuned resolution gets at most this many grid points in all and an estimated solve
#: of at most this many seconds per stage solve (2 cores), per fidelity; past the cap it is solved at
#: the cap, and ``reach.resolution`` names what the cap leaves unresolved.
GRID_CAP = {"fast": {"points": 1_200_000, "stage_seconds": 60.0},
            "paper": {"points": 4_000_000, "stage_seconds": 900.0}}
#: Seconds of hj-reachability per grid point and solver step on 2 idle CPU cores, by accuracy (float32),
#: for :func:`estimate_stage_seconds`, from ``benchmarks/bench_reach.py``'s plain reach-avoid solve of
#: scenario 1 over 10 s: 6.3 s at the fast grid (ENO2, 180 steps of 275,625 points), 54 s at the paper
#: one (WENO5, 223 steps of 1.27 M points); low and high interpolated. A busy machine takes longer.
SECONDS_PER_POINT_STEP = {"low": 5.0e-8, "medium": 1.3e-7, "high": 1.6e-7, "very_high": 1.9e-7}
#: hj-reachability's default CFL number: a solver step is this share of the cell crossing time.
CFL = 0.75
#: Grid cells on each side of a dwell set in its sub-grid by default (WENO5's stencil reaches 3 cells
#: past a point); ``feasible_set(..., dwell_pad_cells=None)`` solves every dwell sub-problem on the whole
#: grid, the reference that ``benchmarks/bench_dwell_window.py`` compares the sub-grid with. Another
#: value enters the tube keys.
DWELL_PAD_CELLS = 3


class GridTooLargeError(MemoryError):
    """A solve would need more memory than the machine has free."""


@dataclass(frozen=True)
class GridSpec:
    """``points[i]`` cells across ``[lo[i], hi[i]]``, their centres the grid points, plus ``pad`` points
    outside on each side."""

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    points: tuple[int, ...]
    pad: int = PAD_CELLS

    @property
    def spacing(self) -> np.ndarray:
        return (np.array(self.hi) - np.array(self.lo)) / np.array(self.points)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(n + 2 * self.pad for n in self.points)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def domain(self) -> tuple[np.ndarray, np.ndarray]:
        """The first and last grid points."""
        offset = (self.pad - 0.5) * self.spacing
        return np.array(self.lo) - offset, np.array(self.hi) + offset

    def axes(self) -> tuple[np.ndarray, ...]:
        lo, hi = self.domain
        return tuple(np.linspace(lo[i], hi[i], n) for i, n in enumerate(self.shape))

    def states(self) -> np.ndarray:
        return np.stack(np.meshgrid(*self.axes(), indexing="ij"), axis=-1)

    def scaled(self, factor: float) -> GridSpec:
        return dataclasses.replace(self, points=tuple(max(5, int(n * factor) | 1) for n in self.points))

    def describe(self) -> str:
        return "x".join(str(n) for n in self.shape)


def has_tuned_resolution(sc: Scenario) -> bool:
    return sc.name in RESOLUTION


def default_grid(sc: Scenario, points: tuple[int, ...] | None = None, accuracy: str | None = None) -> GridSpec:
    """The grid of ``sc``: ``points`` cells per state if given, else its tuned resolution, else
    :func:`geometric_points` for ``accuracy`` (default: the fidelity's for its dynamics)."""
    if points is None:
        if has_tuned_resolution(sc):
            points = by_fidelity(**RESOLUTION[sc.name])
        else:
            points = geometric_points(sc, accuracy or default_accuracy(sc)).points
    lo, hi = sc.state_bounds
    if len(points) != sc.state_dim:
        raise ValueError(f"grid points {points} must give one count per state ({sc.state_dim})")
    return GridSpec(tuple(lo.tolist()), tuple(hi.tolist()), tuple(int(n) for n in points))


def default_accuracy(sc: Scenario) -> str:
    """hj-reachability's accuracy for ``sc`` at this fidelity (``reach.ACCURACY``)."""
    return by_fidelity(**ACCURACY[sc.dynamics])


#: hj-reachability accuracy per dynamics and fidelity, chosen against the closed forms
#: (``benchmarks/bench_reach.py`` measures the boundary's distance from the true one): the paper
#: fidelity takes the most accurate scheme (WENO5, RK3), the fast one the cheapest that stays within
#: two cells (ENO2, RK2); 2-D problems are cheap enough for WENO3, which chained MRA stages need.
ACCURACY = {
    "double_integrator": {"fast": "medium", "paper": "very_high"},
    "single_integrator": {"fast": "high", "paper": "high"},
}


def position_axes(sc: Scenario) -> int:
    return sc.state_dim // 2 if sc.dynamics == "double_integrator" else sc.state_dim


def keep_out_regions(sc: Scenario) -> list[str]:
    """The regions a spec keeps out of on this map (obstacles and doors): the walls of its passages."""
    return [name for name, role in sc.roles.items() if role in ("obstacle", "door")]


def _separation(a, b) -> np.ndarray:
    """Per position axis, the free distance between boxes ``a`` and ``b`` (negative where they overlap)."""
    return np.maximum(np.array(b.lo) - np.array(a.hi), np.array(a.lo) - np.array(b.hi))


def passages(sc: Scenario) -> list[tuple[str, str, int, float]]:
    """``(wall, other, axis, width)`` for every passage of the map: between two keep-out regions whose
    extents overlap on every other position axis, the free width along the one axis where they are apart;
    between a keep-out region and the map's edge (``other = "edge"``) where the region does not touch it.
    Regions over other axes than the positions (a 1-D map's intervals) count on their own axes."""
    walls = [(name, sc.regions[name]) for name in keep_out_regions(sc)]
    lo, hi = sc.state_bounds
    found = []
    for i, (name_a, a) in enumerate(walls):
        for name_b, b in walls[i + 1:]:
            if a.dims != b.dims:
                continue
            gap = _separation(a, b)
            apart = np.flatnonzero(gap > 1e-9)
            if len(apart) == 1:
                found.append((name_a, name_b, a.dims[apart[0]], float(gap[apart[0]])))
        for k, dim in enumerate(a.dims):
            for width in (a.lo[k] - lo[dim], hi[dim] - a.hi[k]):
                if width > 1e-9:
                    found.append((name_a, "edge", dim, float(width)))
    return found


def points_inside(axis: np.ndarray, lo: float, hi: float) -> int:
    """The grid points of ``axis`` in ``[lo, hi]``."""
    return int(np.count_nonzero((axis >= lo - 1e-9) & (axis <= hi + 1e-9)))


def wall_thicknesses(sc: Scenario) -> list[tuple[str, int, float]]:
    """``(wall, axis, metres)``: each keep-out region's thickness on each of its axes, within the map."""
    lo, hi = sc.state_bounds
    walls = [(name, sc.regions[name]) for name in keep_out_regions(sc)]
    return [(name, dim, float(min(box.hi[k], hi[dim]) - max(box.lo[k], lo[dim])))
            for name, box in walls for k, dim in enumerate(box.dims)]


def _requirements(sc: Scenario, accuracy: str, base: np.ndarray) -> list[tuple[int, int]]:
    """``(state, cells)`` pairs: the fewest cells across that state's bounds (at least ``base``) for one
    passage to be :data:`MIN_GAP_CELLS` wide, one wall :data:`MIN_WALL_CELLS` thick, or one target to
    span :data:`STENCIL_POINTS` grid points on that axis as :mod:`stlreach_lite.resolution` counts them."""
    lo, hi = sc.state_bounds
    needs = [(dim, int(np.ceil(MIN_GAP_CELLS * (hi[dim] - lo[dim]) / gap - 1e-9))) for _, _, dim, gap in passages(sc)]
    needs += [(dim, int(np.ceil(MIN_WALL_CELLS * (hi[dim] - lo[dim]) / width - 1e-9)))
              for _, dim, width in wall_thicknesses(sc) if width > 0]
    keep_out = set(keep_out_regions(sc))
    for name, box in sc.regions.items():
        if name in keep_out:
            continue
        for k, dim in enumerate(box.dims):
            for n in range(int(base[dim]), 8 * int(base[dim])):
                axis = GridSpec((float(lo[dim]),), (float(hi[dim]),), (n,)).axes()[0]
                if points_inside(axis, box.lo[k], box.hi[k]) >= STENCIL_POINTS[accuracy]:
                    needs.append((dim, n))
                    break
    return needs


def _cells(base: np.ndarray, needs: list[tuple[int, int]]) -> tuple[int, ...]:
    cells = np.array(base, dtype=int)
    for dim, n in needs:
        cells[dim] = max(cells[dim], n)
    return tuple(int(n) for n in cells)


@dataclass(frozen=True)
class GeometricGrid:
    """What :func:`geometric_points` chose: the grid points, those the geometry asked for, and whether the
    cap (:data:`GRID_CAP`) cut them."""

    points: tuple[int, ...]
    wanted: tuple[int, ...]
    capped: bool


def geometric_points(sc: Scenario, accuracy: str) -> GeometricGrid:
    """Cells per state for a map without a tuned resolution: each position axis fine enough that every
    target spans :data:`STENCIL_POINTS`, every passage is :data:`MIN_GAP_CELLS` and every wall
    :data:`MIN_WALL_CELLS` cells, the velocities at
    their dynamics' default, never coarser than that default. If that grid is over the fidelity's
    :data:`GRID_CAP` (points, or estimated seconds per stage solve), the hardest requirements (the most
    cells asked) are given up one by one until the grid fits: a sliver between a wall and the edge does
    not make the whole map fine; ``reach.resolution`` then names what is left unresolved."""
    base = np.array(by_fidelity(**RESOLUTION[sc.dynamics]))
    needs = sorted(_requirements(sc, accuracy, base), key=lambda need: need[1])
    wanted = _cells(base, needs)
    cap = by_fidelity(**GRID_CAP)
    lo, hi = (tuple(b.tolist()) for b in sc.state_bounds)
    while needs:
        grid = GridSpec(lo, hi, _cells(base, needs))
        if grid.size <= cap["points"] and estimate_stage_seconds(sc, grid, accuracy, sc.default_T) \
                <= cap["stage_seconds"]:
            break
        needs.pop()
    points = _cells(base, needs)
    return GeometricGrid(points, wanted, points != wanted)


def solver_steps(sc: Scenario, grid: GridSpec, horizon: float) -> int:
    """hj-reachability's CFL steps over ``horizon`` seconds: a step is :data:`CFL` over the sum, over the
    states, of the fastest rate at which the state crosses its cell (the double integrator: the largest
    speed on the grid, padding included, over a position cell; the input limit over a velocity cell)."""
    spacing = grid.spacing
    if sc.dynamics == "double_integrator":
        n = position_axes(sc)
        first, last = grid.domain
        speed = np.maximum(np.abs(first[n:]), np.abs(last[n:]))
        rates = np.concatenate([speed / spacing[:n], sc.input_limit / spacing[n:]])
    else:
        rates = sc.input_limit / spacing
    return int(np.ceil(horizon * float(rates.sum()) / CFL))


def estimate_stage_seconds(sc: Scenario, grid: GridSpec, accuracy: str, horizon: float) -> float:
    """Estimated seconds of one stage solve over ``horizon`` on 2 CPU cores (:data:`SECONDS_PER_POINT_STEP`)."""
    return SECONDS_PER_POINT_STEP[accuracy] * grid.size * solver_steps(sc, grid, horizon)


def estimate_bytes(grid: GridSpec, n_times: int, tubes: int = 3) -> int:
    """Peak bytes of a solve: hj-reachability's working arrays (gradients, dissipation, Runge-Kutta
    stages, about ``12 d + 20`` floats a point) plus ``tubes`` float32 tubes alive at once."""
    d = len(grid.shape)
    return int(grid.size * 4 * (12 * d + 20) + tubes * n_times * grid.size * 4)


def free_bytes() -> int:
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except ImportError:  # pragma: no cover - psutil comes with the notebook dependencies
        with open("/proc/meminfo") as f:
            info = dict(line.split(":", 1) for line in f)
        return int(info["MemAvailable"].split()[0]) * 1024


def check_memory(grid: GridSpec, n_times: int, tubes: int = 3) -> None:
    """Raise :class:`GridTooLargeError`, naming a grid that would fit, if a solve would not fit."""
    need, free = estimate_bytes(grid, n_times, tubes), free_bytes()
    if need <= 0.8 * free:
        return
    factor = (0.8 * free / need) ** (1 / len(grid.shape))
    smaller = grid.scaled(factor * 0.95)
    raise GridTooLargeError(
        f"a solve on grid {grid.describe()} ({grid.size / 1e6:.1f} M points) over {n_times} stored times "
        f"needs about {need / 2**30:.1f} GiB, but {free / 2**30:.1f} GiB is free; grid points "
        f"{smaller.points} (grid {smaller.describe()}) would fit: pass grid_points={smaller.points}"
    )
