"""A value tube ``h(t, x)`` on a grid, how it was computed, and its slices.

Sign convention: ``h(t, x) < 0`` means the spec can still be satisfied from ``x`` at ``t``; the BRT
is the feasible set ``{h < 0}``. :data:`BIG` marks an inactive target (``+BIG``) or constraint
(``-BIG``); real values are distances of the order of the map.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .grid import GridSpec

if TYPE_CHECKING:
    from . import stl
    from .scenarios import Scenario

BIG = 1e4


def at_time(times: np.ndarray, values: np.ndarray, t: float, beyond: float | None = None) -> np.ndarray:
    """``values[k] = v(times[k])`` at time ``t``: exact at a stored time, linear in between.

    After the last stored time the answer is ``beyond`` everywhere if it is given (a tube read past its
    end: ``+BIG``, nothing is feasible any more), else ``t`` must lie within the times."""
    if t > times[-1] + 1e-9 and beyond is not None:
        return np.full(values.shape[1:], beyond, values.dtype)
    if not (times[0] - 1e-9 <= t <= times[-1] + 1e-9):
        raise ValueError(f"t = {t} is outside the tube's times [{times[0]}, {times[-1]}]")
    k = int(np.clip(np.searchsorted(times, t - 1e-9), 0, len(times) - 1))
    if abs(times[k] - t) < 1e-9 or k == 0:
        return values[k]
    w = (t - times[k - 1]) / (times[k] - times[k - 1])
    return ((1 - w) * values[k - 1] + w * values[k]).astype(values.dtype)


@dataclass(frozen=True)
class SolveRecord:
    """One HJ solve of a stage (or a cache hit): its name, wall-clock seconds, CFL steps (summed over a
    batch), the seconds spent on the host (terms, projections, copies) and the grid points solved on."""

    name: str
    seconds: float
    steps: int
    cached: bool = False
    host_seconds: float = 0.0
    points: int = 0


@dataclass(frozen=True)
class MRARecord:
    """How a conjunction of reach obligations was solved (section 3.2.1)."""

    spec: str
    obligations: tuple[str, ...]
    orderings: int
    stage_solves: int
    with_sharing: int  # with suffix sharing: one stage per subset, or per obligation and subset ("own" scope)
    full_enumeration: int


@dataclass(frozen=True)
class Provenance:
    """Everything a tube was computed with and what it cost."""

    grid: GridSpec
    accuracy: str
    time_step: float
    dynamics: str
    state_bounds: tuple[tuple[float, ...], tuple[float, ...]]
    mra_options: object  # mra.MRAOptions
    solves: tuple[SolveRecord, ...] = ()
    mra: tuple[MRARecord, ...] = ()
    solve_seconds: float = 0.0
    engine_revision: int = 0
    #: the cache key of the tube's inputs (:func:`stlreach_lite.reach.tube_key`): what a network trained
    #: on the tube is cached under
    inputs_key: str = ""
    #: wall seconds of the whole solve when it ran with nothing cached (this call, or the one that
    #: stored the cache entry; JAX's compilation included where that was the process's first solve on
    #: the grid); ``None`` when no such run is on record
    cold_seconds: float | None = None
    #: for a tube read from a longer horizon's, which ("the T = 10 s tube from t = 2 s"); else empty
    read_from: str = ""

    @property
    def from_cache(self) -> bool:
        return all(s.cached for s in self.solves)

    @property
    def solver_steps(self) -> int:
        return sum(s.steps for s in self.solves)


def accepts_one_state(value):
    """Let ``value(self, x, ...)``, written for states ``x`` of shape ``(m, n)``, take one state ``(n,)``
    too and answer it with one number."""

    @functools.wraps(value)
    def wrapper(self, x, *args, **kwargs):
        x = np.asarray(x, dtype=float)
        return value(self, x[None], *args, **kwargs)[0] if x.ndim == 1 else value(self, x, *args, **kwargs)

    return wrapper


@dataclass
class Tube:
    """A value tube on a grid: ``values[k]`` is ``h(times[k], .)``; ``< 0`` is feasible."""

    values: np.ndarray
    times: np.ndarray
    axes: tuple[np.ndarray, ...]
    spec: str
    scenario: Scenario  # the map it was solved for (its content is in the cache key)
    state_names: tuple[str, ...]
    provenance: Provenance
    #: named time-0 values behind the result, e.g. one per MRA ordering ("order A -> B"); empty for a
    #: tube read from a longer horizon's (``use_cache="refresh"`` solves it with them)
    parts: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def state_bounds(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return self.provenance.state_bounds

    @property
    def formula(self) -> stl.Formula:
        """The spec, parsed against the tube's own scenario."""
        from . import stl

        return stl.parse(self.spec, self.scenario.regions)

    @accepts_one_state
    def value(self, x, t=0.0) -> np.ndarray:
        """``h(t, x)`` for states ``x`` of shape ``(n,)`` or ``(m, n)``, multilinear in space and linear in
        time; ``t`` is one time or one per state. Outside the grid the state bounds are violated, so the
        answer is ``+inf`` (infeasible)."""
        from scipy.interpolate import RegularGridInterpolator

        x = np.atleast_2d(x)
        if x.shape[-1] != len(self.axes):
            raise ValueError(f"states must have {len(self.axes)} components {self.state_names}, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"states must be finite numbers; state {int(np.argwhere(~np.isfinite(x))[0][0])} is not")
        if np.ndim(t) == 0:
            interp = RegularGridInterpolator(self.axes, at_time(self.times, self.values, float(t)),
                                             bounds_error=False, fill_value=np.inf)
            out = interp(x)
        else:
            t = np.asarray(t, dtype=float)
            if t.shape != x.shape[:1]:
                raise ValueError(f"give one time per state: {t.shape[0]} times for {x.shape[0]} states")
            if t.min() < self.times[0] - 1e-9 or t.max() > self.times[-1] + 1e-9:
                raise ValueError(f"times must lie in the tube's [{self.times[0]:g}, {self.times[-1]:g}] s")
            interp = RegularGridInterpolator((self.times, *self.axes), self.values, bounds_error=False,
                                             fill_value=np.inf)
            out = interp(np.column_stack([np.clip(t, self.times[0], self.times[-1]), x]))
        return out

    def contains(self, x, t: float = 0.0) -> np.ndarray:
        return self.value(x, t) < 0

    def slice(self, t: float = 0.0, **fixed: float) -> TubeSlice:
        """The value on the plane of the two state names not fixed, e.g. ``slice(vx=0, vy=0)``."""
        i, j = free_pair(self.state_names, fixed)
        return slice_of(self.value, t, self.state_names, self.axes[i], self.axes[j], fixed)

    def feasible_fraction(self, t: float = 0.0, inside=None) -> float:
        """Fraction of grid points (inside the state bounds unless ``inside`` is given) that are feasible."""
        values = at_time(self.times, self.values, t)
        mask = inside if inside is not None else self.inside_bounds()
        return float(np.mean(values[mask] < 0))

    def rest_fraction(self, t: float = 0.0) -> float:
        """Fraction of the ``(p_x, p_y)`` plane at rest (``v = 0``), inside the position bounds, that is
        feasible: the share of the map the paper's figures draw."""
        cut = self.slice(t, vx=0, vy=0)
        lo, hi = self.state_bounds
        gx, gy = np.meshgrid(cut.x, cut.y)
        inside = (gx >= lo[0]) & (gx <= hi[0]) & (gy >= lo[1]) & (gy <= hi[1])
        return float(cut.feasible[inside].mean())

    def inside_bounds(self) -> np.ndarray:
        lo, hi = self.state_bounds
        grids = np.meshgrid(*self.axes, indexing="ij")
        mask = np.ones(self.values.shape[1:], bool)
        for g, low, high in zip(grids, lo, hi):
            mask &= (g >= low - 1e-9) & (g <= high + 1e-9)
        return mask

    def describe(self) -> str:
        """How the tube was computed: grid, times, MRA orderings and every HJ solve."""
        p = self.provenance
        lines = [
            f"spec: {self.spec}",
            f"scenario: {self.scenario.name}; grid {p.grid.describe()} ({np.prod(self.values.shape[1:]):,} points), "
            f"{len(self.times)} stored times over [0, {self.times[-1]:g}] s, accuracy {p.accuracy}, "
            f"engine revision {p.engine_revision}",
        ]
        for m in p.mra:
            lines.append(f"MRA over {len(m.obligations)} obligations ({'; '.join(m.obligations)}): "
                         f"{m.orderings} orderings, {m.stage_solves} stage solves "
                         f"(with sharing: {m.with_sharing}, full enumeration: {m.full_enumeration})")
        groups: dict[str, list[SolveRecord]] = {}
        for s in p.solves:
            groups.setdefault(s.name + (" (cached)" if s.cached else ""), []).append(s)
        lines.append(f"{len(p.solves)} HJ solve(s), {p.solve_seconds:.1f} s in all"
                     + (f" (read from {p.read_from})" if p.read_from else " (loaded from the cache)" if p.from_cache
                        else ""))
        for name, runs in groups.items():
            count = f"{len(runs)} x " if len(runs) > 1 else ""
            lines.append(f"  - {count}{name}: {sum(r.seconds for r in runs):.2f} s, "
                         f"{sum(r.steps for r in runs)} solver steps")
        lines += ["resolution: " + line if n == 0 else line for n, line in enumerate(self.resolution().lines())]
        return "\n".join(lines)

    def resolution(self):
        """What this tube's grid resolves of its map (:func:`stlreach_lite.resolution.resolution`)."""
        from .resolution import resolution

        return resolution(self.scenario, self.spec, grid_points=self.provenance.grid.points,
                          accuracy=self.provenance.accuracy)


def free_pair(state_names: tuple[str, ...], fixed: dict[str, float]) -> tuple[int, int]:
    """The indices of the two states a slice leaves free, checking the names of the fixed ones."""
    unknown = set(fixed) - set(state_names)
    if unknown:
        raise ValueError(f"unknown state names {sorted(unknown)}; the states are {state_names}")
    free = [i for i, n in enumerate(state_names) if n not in fixed]
    if len(free) != 2:
        raise ValueError(f"fix all but two of {state_names}, got {sorted(fixed)}")
    return free[0], free[1]


def slice_of(value, t, state_names: tuple[str, ...], xs: np.ndarray, ys: np.ndarray, fixed: dict[str, float]):
    """The :class:`TubeSlice` of ``value(states, t)`` (a tube's or a network's) on the plane ``xs x ys``
    of the two free states, the others at ``fixed``."""
    i, j = free_pair(state_names, fixed)
    gx, gy = np.meshgrid(xs, ys)  # (len(y), len(x))
    query = np.zeros(gx.shape + (len(state_names),))
    query[..., i], query[..., j] = gx, gy
    for name, v in fixed.items():
        query[..., state_names.index(name)] = v
    values = value(query.reshape(-1, len(state_names)), t).reshape(gx.shape)
    return TubeSlice(xs, ys, values, state_names[i], state_names[j])


@dataclass(frozen=True)
class TubeSlice:
    x: np.ndarray
    y: np.ndarray
    values: np.ndarray  # values[iy, ix], ready for matplotlib's contour(x, y, values)
    xlabel: str
    ylabel: str

    @property
    def feasible(self) -> np.ndarray:
        return self.values < 0
