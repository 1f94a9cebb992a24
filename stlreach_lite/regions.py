"""Axis-aligned boxes over the position coordinates, and their signed distances.

Sign convention (the same throughout the package): a region's value function is negative inside.
For a box written as normalised half-spaces ``a_i . x <= b_i`` (``|a_i| = 1``),

    h_box(x) = max_i (a_i . x - b_i),

an L-infinity signed distance: exact inside, a lower bound of the Euclidean distance outside. The
robustness of "being in the box" is ``rho = -h_box`` (eq. (stl_pred) with ``pi(x) = b_i - a_i . x``
per face and eq. (stl_and) over the faces).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Box:
    """``lo[i] <= x[dims[i]] <= hi[i]`` for every ``i``.

    ``Box.from_extent(xmin, xmax, ymin, ymax)`` builds the usual box over ``(p_x, p_y)``, the
    extent order used by stlpy and by the scenario docstrings.
    """

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    dims: tuple[int, ...] = (0, 1)

    def __post_init__(self) -> None:
        if not (len(self.lo) == len(self.hi) == len(self.dims)):
            raise ValueError(f"Box needs one lo, hi and dim per axis; got {self.lo}, {self.hi}, {self.dims}")
        for lo, hi in zip(self.lo, self.hi):
            if lo > hi:
                raise ValueError(f"Box lower bound {lo} exceeds upper bound {hi}")
        object.__setattr__(self, "lo", tuple(float(v) for v in self.lo))
        object.__setattr__(self, "hi", tuple(float(v) for v in self.hi))
        object.__setattr__(self, "dims", tuple(int(d) for d in self.dims))

    @classmethod
    def from_extent(cls, xmin: float, xmax: float, ymin: float, ymax: float) -> Box:
        return cls((xmin, ymin), (xmax, ymax), (0, 1))

    @property
    def extent(self) -> tuple[float, ...]:
        """``(xmin, xmax, ymin, ymax, ...)``: stlpy's bounds order."""
        return tuple(v for pair in zip(self.lo, self.hi) for v in pair)

    @property
    def center(self) -> np.ndarray:
        return (np.array(self.lo) + np.array(self.hi)) / 2

    @property
    def size(self) -> np.ndarray:
        return np.array(self.hi) - np.array(self.lo)

    @property
    def state_dim(self) -> int:
        """The smallest state dimension this box can be evaluated on."""
        return max(self.dims) + 1

    def shifted(self, offset) -> Box:
        """The same box translated by ``offset`` (one number per axis of ``dims``)."""
        offset = np.asarray(offset, dtype=float).reshape(-1)
        return Box(tuple(np.add(self.lo, offset).tolist()), tuple(np.add(self.hi, offset).tolist()), self.dims)

    def halfspaces(self) -> list[tuple[dict[int, float], float]]:
        """The faces as normalised rows ``({index: coefficient}, b)`` meaning ``a . x <= b``."""
        rows = []
        for d, lo, hi in zip(self.dims, self.lo, self.hi):
            rows.append(({d: -1.0}, -lo))
            rows.append(({d: 1.0}, hi))
        return rows

    def value(self, x: np.ndarray) -> np.ndarray:
        """``h_box(x)`` for states ``x`` of shape ``(..., n)``; negative inside."""
        x = np.asarray(x, dtype=float)
        p = x[..., list(self.dims)]
        return np.max(np.maximum(np.array(self.lo) - p, p - np.array(self.hi)), axis=-1)

    def gap(self, other: Box) -> float:
        """L-infinity distance between this box and ``other`` over the same dims (0 if they touch or
        overlap)."""
        if other.dims != self.dims:
            raise ValueError(f"boxes over dims {self.dims} and {other.dims} have no common distance")
        gaps = np.maximum(np.maximum(np.subtract(self.lo, other.hi), np.subtract(other.lo, self.hi)), 0.0)
        return float(gaps.max())

    def contains(self, x: np.ndarray) -> np.ndarray:
        return self.value(x) <= 0
