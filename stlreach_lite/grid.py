"""The state grid a value tube lives on, the default resolutions, and the memory guard.

A :class:`GridSpec` is cell-centred: ``points[i]`` cells across the state bounds, their centres the
grid points, plus ``pad`` points outside on each side, so that no point lies on a bound (where the
bounds' value is exactly 0) and the bounds constraint is resolved inside the grid.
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
    "intersection": {"fast": (21, 41, 7, 7), "paper": (31, 61, 11, 11)},
    "door_key": {"fast": (31, 21, 9, 9), "paper": (46, 31, 15, 15)},
    "either_or_vertical": {"fast": (41, 21), "paper": (41, 21)},  # scenario 1's paper cells
}
PAD_CELLS = 2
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


def default_grid(sc: Scenario, points: tuple[int, ...] | None = None) -> GridSpec:
    points = points or by_fidelity(**RESOLUTION.get(sc.name, RESOLUTION[sc.dynamics]))
    lo, hi = sc.state_bounds
    if len(points) != sc.state_dim:
        raise ValueError(f"grid points {points} must give one count per state ({sc.state_dim})")
    return GridSpec(tuple(lo.tolist()), tuple(hi.tolist()), tuple(int(n) for n in points))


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
