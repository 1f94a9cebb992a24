r"""STL to value tubes with hj-reachability (section 2.2 of the paper, after Chen et al. 2018).

Sign convention (``DESIGN.md``): ``h(t, x) < 0`` means the spec can still be satisfied from ``x`` at
``t``; the BRT is the feasible set ``{h < 0}``. For an atom ``h = -rho`` (a box: the L-infinity
signed distance; a half-plane ``a.x <= b``: ``(a.x - b) / |a|``); ``and`` is ``max``, ``or`` is ``min``.

Each temporal operator is one HJ problem solved backward over its horizon with eq. (Bellman),

.. math::

    h(t,x) = \inf_u \min_{s\in[t,T]} \max\{h_T(s, \xi(s)), \max_{\tau\in[t,s]} h_C(\tau, \xi(\tau))\},

computed by hj-reachability's upwind schemes and TVD Runge-Kutta integrators, followed after every
CFL step by the reach-avoid projection ``v <- max(min(v, h_T(t)), h_C(t))``:

- ``phi1 U_[a,b] phi2``, eq. (until): target ``h_phi2`` active on ``[a, b]``, constraint ``h_phi1``
  on ``[0, b]``; ``F_[a,b] phi`` is the same without constraint.
- ``G_[a,b] phi``: the states that can *keep* ``phi`` on ``[a, b]`` (the complement of the paper's
  minimal BRT of the complement, eq. (always_target)): constraint ``h_phi`` on ``[a, b]``, no target,
  control minimising.
- The state bounds (positions and ``|v_i| <= v_max``) are a constraint of every problem, not only
  the grid's edge; the grid extends two cells past them so that the constraint is resolved.
- Regions to keep out of (``!O``, a closed door) are inflated by half a grid cell, so that a thin
  wall cannot leak between grid nodes: the computed sets err on the safe (smaller) side.
- A region's faces on or outside the map's edge are moved out to the grid's edge
  (:func:`box_beyond_bounds`), so that a wall along the edge stays deep there and the grid's padding
  outside the map is no way around it; inside a region to keep out of the value is at least
  :data:`KEEP_OUT_FLOOR` of the map, so that the seam where two walls meet is no way through. Both
  change values only where the spec is infeasible anyway, never a sign.
- A nested temporal subformula (``F(G[0,5] T1 | G[0,5] T2)``) is compiled inside-out to the
  time-invariant set ``{x : h_sub(0, x) < 0}``, which then serves as a target or constraint.
- Top-level ``G`` formulas are constraints of the reach problem over their windows, and after the
  target is reached they (and the state bounds) must still hold until their windows end: the
  target at arrival time ``s`` is ``max(h_T(x), W_G(s, x))``, with ``W_G`` the invariance tube of the
  ``G`` constraints.

A conjunction of several reach obligations (``F``/``U``) is the conflict of section 3.2.1; until the
MRA module exists such a spec is solved naively, ``max`` of the obligations' tubes, with a
:class:`NaiveConjunctionWarning` that names them.

hj-reachability's own ``solve`` takes the postprocessor as a compile-time constant, so time-varying
targets (tubes) would be baked into the program; here the same integrator runs inside a
``lax.while_loop`` per stored time interval and the target and constraint arrays at the interval's
ends are passed as arguments (linearly interpolated in time in between). Window edges are stored
times, so they are hit exactly.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import cache, mra, stl
from .config import by_fidelity
from .regions import Box
from .scenarios import Scenario

#: Bumped when a change to the engine changes tubes (the cache keys change with the settings
#: themselves); report rows record it. 2 (2026-12-15): walls along the map's edge extended through the
#: padding, a floor inside keep-out regions, WENO5 at the paper fidelity.
ENGINE_REVISION = 2
BIG = 1e4  # "inactive" target (+BIG) or constraint (-BIG); values are distances of order 10

#: Grid cells across the state bounds per axis, per fidelity: by scenario where its map asks for it,
#: else by dynamics. The intersection's map is small and its speeds low (|v| <= 0.3 with |u| <= 1: the
#: velocity settles in 0.3 s), so few velocity cells suffice; the door puzzle's map is 15 x 10.
RESOLUTION = {
    "double_integrator": {"fast": (31, 31, 11, 11), "paper": (41, 41, 21, 21)},
    "single_integrator": {"fast": (51, 51), "paper": (101, 101)},
    "intersection": {"fast": (21, 41, 7, 7), "paper": (31, 61, 11, 11)},
    "door_key": {"fast": (31, 21, 9, 9), "paper": (46, 31, 15, 15)},
}
#: hj-reachability accuracy per dynamics and fidelity, chosen against the closed forms
#: (``benchmarks/bench_reach.py``: free-space ``F[0,4] B``, the boundary's distance from the true one in
#: cells; all errors conservative). Double integrator, 45 x 45 x 25 x 25 (the paper grid): "medium"
#: (ENO2, RK2) and "high" (WENO3) 2 cells on the figures' (p_x, p_y) plane at rest, "very_high" (WENO5,
#: RK3) 1 cell (2 in 4D) at 1.3 to 1.9 times medium's time. The error shrinks only like the square
#: root of the cell (0.43 -> 0.33 m from 35 to 61 position cells with medium), so a finer grid is
#: further off in cells: the paper fidelity takes the higher-order scheme, the fast one the cheaper.
#: WENO5 let a closed door be passed only while walls thinned out at the map's edge and seams (see
#: :data:`KEEP_OUT_FLOOR`); with both fixed the closed-door test finds nothing behind the door with
#: either scheme at either grid. "low" is too dissipative (1024 free-space points wrong more than two
#: cells from the boundary). 2D problems are cheap enough for "high", which chained MRA stages need
#: (WENO5 leaked through a wall of tests/test_mra.py, measured before the edge fix, not re-measured).
ACCURACY = {
    "double_integrator": {"fast": "medium", "paper": "very_high"},
    "single_integrator": {"fast": "high", "paper": "high"},
}
#: Spacing of a tube's stored times (seconds): time-coupled targets are interpolated between them.
TIME_STEP = {
    "double_integrator": {"fast": 0.5, "paper": 0.25},
    "single_integrator": {"fast": 0.02, "paper": 0.02},
}
PAD_CELLS = 2
#: Strictly inside a region to keep out of (``!O``; its half-cell inflation keeps the plain distance,
#: so that the zero level is a ramp, not a jump), the value is at least this share of the map's
#: shorter side. Where two walls meet (stlpy's door overlaps the walls beside it by 0.01
#: m) the ``max`` of their distances is only a few centimetres deep along the seam, and over a long
#: horizon the scheme's dissipation, about ``|v| dx / 2`` in the positions (0.33 m^2/s at |v| = 2 on
#: the door grid), wears such small positive values down: on the 50 x 35 x 19 x 19 door grid 57,297
#: states left of a door closed for good were feasible, none with the floor (``tests/test_reach.py``).
#: The sign, hence every set, is unchanged. A steeper wall (10 x the distance) leaked on the fast grid,
#: and a floor from the inflated face on (a jump at the zero level) put one MRA point outside the naive
#: intersection (tests/test_mra.py).
KEEP_OUT_FLOOR = 0.1


class NaiveConjunctionWarning(UserWarning):
    """A spec conjoins several reach obligations; their tubes were intersected (over-approximation)."""


class GridTooLargeError(MemoryError):
    """A solve would need more memory than the machine has free."""


@dataclass(frozen=True)
class GridSpec:
    """A cell-centred grid: ``points[i]`` cells across the state bounds ``[lo[i], hi[i]]``, their centres
    the grid points, plus ``pad`` points outside on each side.

    No grid point lies on a bound, where the state-bounds value is exactly 0 and a closed bound would
    read as infeasible; the padding lets the bounds constraint be resolved inside the grid.
    """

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


# --------------------------------------------------------------------------------------------
# Memory


def estimate_bytes(grid: GridSpec, n_times: int, tubes: int = 3) -> int:
    """Peak bytes of a solve: hj-reachability's working arrays (gradients, dissipation, Runge-Kutta
    stages, about ``12 d + 20`` floats a point) plus ``tubes`` float32 tubes alive at once (a stage,
    its target and the invariance tube; MRA keeps a level of its subset programme besides)."""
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


# --------------------------------------------------------------------------------------------
# The tube


@dataclass
class Tube:
    """A value tube ``h(t, x)`` on a grid: ``values[k]`` is ``h(times[k], .)``; ``< 0`` is feasible."""

    values: np.ndarray
    times: np.ndarray
    axes: tuple[np.ndarray, ...]
    spec: str
    scenario: str
    state_names: tuple[str, ...]
    settings: dict = field(default_factory=dict)
    #: named time-0 values behind the result, e.g. one per MRA ordering ("order A -> B")
    parts: dict[str, np.ndarray] = field(default_factory=dict)

    def _at_time(self, t: float) -> np.ndarray:
        if not (self.times[0] - 1e-9 <= t <= self.times[-1] + 1e-9):
            raise ValueError(f"t = {t} is outside the tube's times [{self.times[0]}, {self.times[-1]}]")
        k = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2))
        w = (t - self.times[k]) / (self.times[k + 1] - self.times[k]) if len(self.times) > 1 else 0.0
        w = float(np.clip(w, 0.0, 1.0))
        if len(self.times) == 1 or w == 0.0:
            return self.values[k]
        if w == 1.0:
            return self.values[k + 1]
        return (1 - w) * self.values[k] + w * self.values[k + 1]

    def value(self, x, t=0.0) -> np.ndarray:
        """``h(t, x)`` for states ``x`` of shape ``(n,)`` or ``(m, n)``, multilinear in space and linear in
        time; ``t`` is one time or one per state. Outside the grid the state bounds are violated, so the
        answer is ``+inf`` (infeasible)."""
        from scipy.interpolate import RegularGridInterpolator

        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        x = np.atleast_2d(x)
        if x.shape[-1] != len(self.axes):
            raise ValueError(f"states must have {len(self.axes)} components {self.state_names}, got shape {x.shape}")
        if np.ndim(t) == 0:
            interp = RegularGridInterpolator(self.axes, self._at_time(float(t)), bounds_error=False, fill_value=np.inf)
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
        return out[0] if single else out

    def contains(self, x, t: float = 0.0) -> np.ndarray:
        return self.value(x, t) < 0

    def slice(self, t: float = 0.0, **fixed: float) -> TubeSlice:
        """The value on the plane of the two state names not fixed, e.g. ``slice(vx=0, vy=0)``."""
        i, j = free_pair(self.state_names, fixed)
        return slice_of(self.value, t, self.state_names, self.axes[i], self.axes[j], fixed)

    def feasible_fraction(self, t: float = 0.0, inside=None) -> float:
        """Fraction of grid points (inside the state bounds unless ``inside`` is given) that are feasible."""
        values = self._at_time(t)
        mask = inside if inside is not None else self.inside_bounds()
        return float(np.mean(values[mask] < 0))

    def inside_bounds(self) -> np.ndarray:
        lo, hi = self.settings["state_bounds"]
        grids = np.meshgrid(*self.axes, indexing="ij")
        mask = np.ones(self.values.shape[1:], bool)
        for g, low, high in zip(grids, lo, hi):
            mask &= (g >= low - 1e-9) & (g <= high + 1e-9)
        return mask

    def describe(self) -> str:
        """How the tube was computed: grid, times, MRA orderings and every HJ solve."""
        s = self.settings
        lines = [
            f"spec: {self.spec}",
            f"scenario: {self.scenario}; grid {s['grid']} ({np.prod(self.values.shape[1:]):,} points), "
            f"{len(self.times)} stored times over [0, {self.times[-1]:g}] s, accuracy {s['accuracy']}",
        ]
        for m in s.get("mra", []):
            lines.append(f"MRA over {len(m['obligations'])} obligations ({'; '.join(m['obligations'])}): "
                         f"{m['orderings']} orderings, {m['stage_solves']} stage solves "
                         f"(suffix sharing: {m['with_sharing']}, full enumeration: {m['full_enumeration']})")
        groups: dict[str, list] = {}
        for name, sec, steps in s["solves"]:
            groups.setdefault(name, []).append((sec, steps))
        lines.append(f"{len(s['solves'])} HJ solve(s), {s['solve_seconds']:.1f} s in all"
                     + (" (loaded from the cache)" if s.get("from_cache") else ""))
        for name, runs in groups.items():
            count = f"{len(runs)} x " if len(runs) > 1 else ""
            lines.append(f"  - {count}{name}: {sum(r[0] for r in runs):.2f} s, {sum(r[1] for r in runs)} solver steps")
        return "\n".join(lines)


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


# --------------------------------------------------------------------------------------------
# Solving one stage


@functools.cache
def _advance_fn():
    import jax
    import jax.numpy as jnp

    @functools.partial(jax.jit, static_argnames=("dynamics",))
    def advance(settings, dynamics, grid, t_from, t_to, values, target_from, target_to, constraint_from,
                constraint_to):
        span = t_from - t_to

        def body(carry):
            t, v, steps = carry
            t_next, v_next = settings.time_integrator(settings, dynamics, grid, t, v, t_to)
            w = (t_next - t_to) / span  # 1 at t_from, 0 at t_to
            target = target_to + w * (target_from - target_to)
            constraint = constraint_to + w * (constraint_from - constraint_to)
            return t_next, jnp.maximum(jnp.minimum(v_next, target), constraint), steps + 1

        _, values, steps = jax.lax.while_loop(lambda c: jnp.abs(t_to - c[0]) > 0, body, (t_from, values, 0))
        return values, steps

    return advance


@dataclass
class _Context:
    """What every solve of one ``feasible_set`` call shares. ``window`` restricts the solver to a box of
    grid indices (a sub-grid whose points are grid points), used for dwell sub-problems."""

    scenario: Scenario
    grid: GridSpec
    accuracy: str
    time_step: float
    progress: bool
    use_cache: bool | str  # True: read and write; "refresh": solve anew and write; False: neither
    mra: MRAOptions = None
    solves: list = field(default_factory=list)
    mra_log: list = field(default_factory=list)
    window: tuple[slice, ...] | None = None
    set_values: dict = field(default_factory=dict)  # formula -> its time-invariant value on this grid

    def sub(self, window: tuple[slice, ...]) -> _Context:
        """The same settings on the grid points ``window`` (their logs are this one's)."""
        return dataclasses.replace(self, window=window, solves=self.solves, mra_log=self.mra_log, set_values={})

    @functools.cached_property
    def axes(self) -> tuple[np.ndarray, ...]:
        full = self.grid.axes()
        return full if self.window is None else tuple(a[w] for a, w in zip(full, self.window))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @functools.cached_property
    def states(self) -> np.ndarray:
        return np.stack(np.meshgrid(*self.axes, indexing="ij"), axis=-1)

    @functools.cached_property
    def hj_grid(self):
        import hj_reachability as hj
        import jax.numpy as jnp

        lo = jnp.array([a[0] for a in self.axes], dtype=jnp.float32)
        hi = jnp.array([a[-1] for a in self.axes], dtype=jnp.float32)
        return hj.Grid.from_lattice_parameters_and_boundary_conditions(hj.sets.Box(lo, hi), self.shape)

    @functools.cached_property
    def settings(self):
        import hj_reachability as hj

        return hj.SolverSettings.with_accuracy(self.accuracy)

    @functools.cached_property
    def dynamics(self):
        from .dynamics import hj_dynamics

        return hj_dynamics(self.scenario.dynamics, tuple(self.scenario.input_bounds[1].tolist()))

    @functools.cached_property
    def h_state(self) -> np.ndarray:
        """The state bounds as a value function (negative strictly inside)."""
        lo, hi = self.scenario.state_bounds
        return np.max(np.maximum(lo - self.states, self.states - hi), axis=-1).astype(np.float32)

    def times(self, horizon: float, edges) -> np.ndarray:
        grid = np.arange(0.0, horizon + 1e-9, self.time_step)
        points = np.concatenate([grid, [horizon], [e for e in edges if 0 <= e <= horizon]])
        points = np.unique(np.round(points, 9))
        keep = np.concatenate([[True], np.diff(points) > 1e-6])
        return points[keep]

    def cache_inputs(self, what: str, regions: dict) -> dict:
        import hj_reachability as hj

        sc = self.scenario
        return {
            "what": what,
            "regions": {name: list(box_beyond_bounds(box, sc).extent) for name, box in sorted(regions.items())},
            "state_bounds": [sc.state_bounds[0].tolist(), sc.state_bounds[1].tolist()],
            "input_bounds": [sc.input_bounds[0].tolist(), sc.input_bounds[1].tolist()],
            "dynamics": sc.dynamics,
            "grid": [self.grid.points, self.grid.pad],
            "accuracy": self.accuracy,
            "time_step": self.time_step,
            "keep_out_floor": KEEP_OUT_FLOOR,
            "mra": dataclasses.asdict(self.mra),
            "hj_reachability": hj.__version__,
        }


@dataclass
class _Term:
    """A target or constraint term: a static array or a tube over the stage's times, active on a window."""

    values: np.ndarray
    window: tuple[float, float]
    tube: bool = False

    def at(self, k: int) -> np.ndarray:
        return self.values[k] if self.tube else self.values

    def active(self, during: tuple[float, float]) -> bool:
        """Whether the window covers the whole of ``during`` (window edges are stored times)."""
        return self.window[0] <= during[0] + 1e-9 and during[1] <= self.window[1] + 1e-9


def _solve_stage(ctx: _Context, name: str, times: np.ndarray, targets: list[_Term],
                 constraints: list[_Term], terminal: np.ndarray | None = None) -> np.ndarray:
    """One backward HJ solve over ``times``; returns the tube ``(len(times), *grid)`` (float32).

    The target at time ``t`` is the ``max`` of the target terms (all share the primary's window) and
    exists only while every target term is active; the constraint is the ``max`` of the active
    constraint terms and of the state bounds. ``terminal`` (default: the target, or for a problem
    without target the constraint alone) is what must hold at the last time.
    """
    import jax.numpy as jnp
    from tqdm.auto import tqdm

    if ctx.window is None:
        check_memory(ctx.grid, len(times))
    shape = ctx.shape
    inactive_target = np.full(shape, BIG, np.float32)

    def target_at(k: int, during: tuple[float, float]) -> np.ndarray:
        if not targets or not all(term.active(during) for term in targets):
            return inactive_target
        return np.max([term.at(k) for term in targets], axis=0).astype(np.float32)

    def constraint_at(k: int, during: tuple[float, float]) -> np.ndarray:
        active = [term.at(k) for term in constraints if term.active(during)]
        return np.max([ctx.h_state, *active], axis=0).astype(np.float32)

    advance = _advance_fn()
    K = len(times)
    out = np.empty((K,) + shape, np.float32)
    start = time.perf_counter()
    at_end = (times[-1], times[-1])
    if terminal is None:  # without a target (an invariance problem) the constraint alone
        terminal = target_at(K - 1, at_end) if targets else np.float32(-BIG)
    v = np.maximum(np.minimum(terminal, target_at(K - 1, at_end)) if targets else terminal,
                   constraint_at(K - 1, at_end)).astype(np.float32)
    out[-1] = v
    values = jnp.asarray(v)
    bar = tqdm(range(K - 2, -1, -1), desc=name, unit="interval", disable=not ctx.progress, leave=False)
    steps = 0
    for k in bar:
        during = (times[k], times[k + 1])
        values, interval_steps = advance(
            ctx.settings, ctx.dynamics, ctx.hj_grid, jnp.float32(times[k + 1]), jnp.float32(times[k]), values,
            jnp.asarray(target_at(k + 1, during)), jnp.asarray(target_at(k, during)),
            jnp.asarray(constraint_at(k + 1, during)), jnp.asarray(constraint_at(k, during)),
        )
        steps += int(interval_steps)
        # point-wise projection at the stored time: window edges are inclusive, point windows count
        point = (times[k], times[k])
        v = np.maximum(np.minimum(np.asarray(values), target_at(k, point)), constraint_at(k, point))
        values = jnp.asarray(v)
        out[k] = v
    bar.close()
    ctx.solves.append((name, time.perf_counter() - start, steps))
    return out


# --------------------------------------------------------------------------------------------
# Compiling a formula


@dataclass
class _Obligation:
    """A reach obligation of a conjunction: ``F``/``U`` with its target and constraint sets."""

    ctx: _Context
    formula: stl.Formula
    window: tuple[float, float]
    target_formula: stl.Formula
    constraint: np.ndarray | None  # an until's left side

    @property
    def target(self) -> np.ndarray:
        """The target as a time-invariant set (nested temporal parts compiled inside-out)."""
        return _set_value(self.ctx, self.target_formula)

    @functools.cached_property
    def dwells(self) -> list[list[stl.Always]] | None:
        """The target as a disjunction of dwells ``G[0,d] psi``, if it is one."""
        return _dwell_disjuncts(self.target_formula)


@dataclass(frozen=True)
class MRAOptions:
    """How conjunctions of reach obligations are solved (section 3.2.1 and ``DESIGN.md``).

    ``time_coupling``: the next stage's *tube* at the arrival time is part of the target (the time
    budget is shared), and a dwell obligation ends in it at the end of the dwell; ``False`` is the
    paper's algorithm, which intersects with the next stage's BRT at time 0. ``until_scope``:
    ``"pending"`` keeps an until's constraint in every stage up to its own target; ``"own"`` (the
    paper) only in its own stage. ``share_suffixes``: orderings with the same remaining obligations
    share one tube (dynamic programming over subsets) instead of being solved one by one.
    """

    time_coupling: bool = True
    until_scope: str = "pending"
    share_suffixes: bool = True

    def __post_init__(self) -> None:
        if self.until_scope not in ("pending", "own"):
            raise ValueError(f"until_scope {self.until_scope!r}: use 'pending' or 'own'")


PAPER_MRA = MRAOptions(time_coupling=False, until_scope="own")


def _is_temporal(node: stl.Formula) -> bool:
    if isinstance(node, (stl.Eventually, stl.Always, stl.Until)):
        return True
    return any(_is_temporal(c) for c in stl._children(node))


def _dwell_disjuncts(node: stl.Formula) -> list[list[stl.Always]] | None:
    """``node`` as a disjunction of conjunctions of ``G[0,d] psi`` (``psi`` without time), or ``None``."""
    out = []
    for disjunct in node.children if isinstance(node, stl.Or) else (node,):
        conj = disjunct.children if isinstance(disjunct, stl.And) else (disjunct,)
        if not all(isinstance(c, stl.Always) and c.a == 0 and not _is_temporal(c.child) for c in conj):
            return None
        out.append(list(conj))
    return out


def box_beyond_bounds(box: Box, sc: Scenario) -> Box:
    """``box`` with every face that lies on or outside the scenario's state bound moved out to
    ``+-BIG``: the box the grid sees.

    Outside the state bounds nothing is feasible, so this changes no sign inside the map; it changes
    the value inside a region that touches the map's edge. Without it a wall along the edge
    (stlpy's obstacles end 0.01 beyond the map) is only as deep as its distance to that edge, and the
    grid's padding outside the map (where only the state bounds, one or two cells' distance, hold)
    is a strip around the wall: the door puzzle's goal was reached around a closed door that way.
    """
    lo, hi = sc.state_bounds
    new_lo = tuple(-BIG if b <= lo[d] + 1e-9 else b for b, d in zip(box.lo, box.dims))
    new_hi = tuple(BIG if b >= hi[d] - 1e-9 else b for b, d in zip(box.hi, box.dims))
    return Box(new_lo, new_hi, box.dims)


def _atom_value(node: stl.Formula, states: np.ndarray, sc: Scenario) -> np.ndarray:
    if isinstance(node, stl.InRegion):
        return box_beyond_bounds(node.box, sc).value(states)
    if isinstance(node, stl.Predicate):
        a = node.vector(states.shape[-1])
        return (states @ a - node.bound) / np.linalg.norm(a)
    raise TypeError(node)


def _set_value(ctx: _Context, node: stl.Formula) -> np.ndarray:
    """A time-invariant value on the grid for ``node`` evaluated at the start of its own horizon."""
    if node not in ctx.set_values:
        ctx.set_values[node] = _compute_set_value(ctx, node)
    return ctx.set_values[node]


def _compute_set_value(ctx: _Context, node: stl.Formula) -> np.ndarray:
    if isinstance(node, (stl.InRegion, stl.Predicate)):
        return _atom_value(node, ctx.states, ctx.scenario).astype(np.float32)
    if isinstance(node, stl.Not):
        # A region to keep out of (an obstacle, a closed door or gate) is inflated by half a grid cell:
        # between grid nodes a wall two or three cells thick is not resolved, and the scheme's
        # overshoot let values leak through its corners (door puzzle, fast grid). Conservative.
        # Inside it the value is floored (KEEP_OUT_FLOOR) so that seams between walls are solid.
        spacing = ctx.grid.spacing
        dims = node.child.box.dims if isinstance(node.child, stl.InRegion) else range(len(spacing))
        depth = -_set_value(ctx, node.child)
        inflated = depth + 0.5 * max(spacing[d] for d in dims)
        lo, hi = ctx.scenario.state_bounds
        floor = KEEP_OUT_FLOOR * float(np.min(hi[:2] - lo[:2]))
        return np.where(depth > 0, np.maximum(inflated, floor), inflated).astype(np.float32)
    if isinstance(node, (stl.And, stl.Or)) and not _is_temporal(node):
        parts = [_set_value(ctx, c) for c in node.children]
        return (np.max if isinstance(node, stl.And) else np.min)(parts, axis=0)
    return _compiled_tube(ctx, node)[1][0]


def _cached(ctx: _Context, what: str, regions: dict, compute, times=None):
    """``compute()`` -> ``(times, values, parts)``, stored under a key of ``what`` (and ``times`` when
    they are given rather than derived from ``what``) and every setting."""
    inputs = ctx.cache_inputs(what, regions)
    if times is not None:
        inputs["times"] = np.round(times, 9).tolist()
    if ctx.use_cache is True:
        hit = cache.load("tubes", inputs)
        if hit is not None:
            ctx.solves.append((f"{what} (cached)", 0.0, 0))
            ctx.mra_log.extend(json.loads(str(hit["mra_log"])))
            parts = {k.removeprefix("part:"): v for k, v in hit.items() if k.startswith("part:")}
            return hit["times"], hit["values"], parts
    logged = len(ctx.mra_log)
    times, values, parts = compute()
    if ctx.use_cache:
        log = np.array(json.dumps(ctx.mra_log[logged:]))
        cache.save("tubes", inputs, {"times": times, "values": values, "mra_log": log,
                                     **{f"part:{k}": v for k, v in parts.items()}})
    return times, values, parts


def _compiled_tube(ctx: _Context, node: stl.Formula):
    """``(times, values, parts)`` of the tube of ``node`` over its own horizon."""
    return _cached(ctx, str(node), node.regions(), lambda: _compile(ctx, node))


def _value_at(times: np.ndarray, tube: np.ndarray, t: float) -> np.ndarray:
    """A tube on ``times`` at time ``t``, linear in between (``+BIG`` after the last time)."""
    if t > times[-1] + 1e-9:
        return np.full(tube.shape[1:], BIG, np.float32)
    k = int(np.clip(np.searchsorted(times, t - 1e-9), 0, len(times) - 1))
    if abs(times[k] - t) < 1e-9 or k == 0:
        return tube[k]
    w = (t - times[k - 1]) / (times[k] - times[k - 1])
    return ((1 - w) * tube[k - 1] + w * tube[k]).astype(np.float32)


def _dwell_window(ctx: _Context, conj: list[stl.Always]) -> tuple[slice, ...] | None:
    """The grid-index box around the states that satisfy every longest-lasting dwell set (they must be
    kept for the whole dwell), with the padding the solver needs; ``None`` if there is none."""
    d = max(g.b for g in conj)
    inside = np.all([_set_value(ctx, g.child) <= 0 for g in conj if g.b == d], axis=0)
    if not inside.any():
        return None
    window = []
    for axis in range(inside.ndim):
        hits = np.flatnonzero(inside.any(axis=tuple(a for a in range(inside.ndim) if a != axis)))
        window.append(slice(max(0, hits[0] - PAD_CELLS - 1), min(inside.shape[axis], hits[-1] + PAD_CELLS + 2)))
    return tuple(window)


def _dwell_targets(ctx: _Context, o: _Obligation, next_tube: np.ndarray, times: np.ndarray,
                   constraints: list[_Term]) -> np.ndarray:
    """Target of a dwell obligation at each arrival time ``s`` in its window: keep every ``psi`` of a
    disjunct over ``[s, s + d]`` (with the stage's constraints) and be in ``next_tube`` at ``s + d``.

    One small HJ solve per arrival time and disjunct, on the sub-grid around the dwell set. Outside
    the sub-grid the dwell is impossible; there the target is the dwell set's own (positive,
    Lipschitz) value rather than a huge constant, which the HJ scheme would smear into the front."""
    out = np.full((len(times),) + ctx.shape, BIG, np.float32)
    for conj in o.dwells:
        d = max(g.b for g in conj)
        kept = np.max([_set_value(ctx, g.child) for g in conj if g.b == d], axis=0)
        window = _dwell_window(ctx, conj)
        sub = ctx.sub(window) if window is not None else None
        rel_times = ctx.times(d, [e for g in conj for e in (g.a, g.b)])
        label = "dwell " + " & ".join(map(str, conj))
        for k, s in enumerate(times):
            if not (o.window[0] - 1e-9 <= s <= o.window[1] + 1e-9) or s + d > times[-1] + 1e-9:
                continue
            value = kept.copy()
            if sub is not None:
                terms = [_Term(_set_value(ctx, g.child)[window], (g.a, g.b)) for g in conj]
                terms += [_Term(c.values[window], (c.window[0] - s, c.window[1] - s)) for c in constraints]
                terminal = _value_at(times, next_tube, s + d)[window]
                value[window] = _solve_stage(sub, label, rel_times, [], terms, terminal=terminal)[0]
            out[k] = np.minimum(out[k], value)
    return out


def _compile(ctx: _Context, node: stl.Formula):
    node = node.nnf()
    horizon = node.horizon()
    conjuncts = list(node.children) if isinstance(node, stl.And) else [node]

    state_parts, always, obligations, other = [], [], [], []
    for c in conjuncts:
        if not _is_temporal(c):
            state_parts.append(_set_value(ctx, c))
        elif isinstance(c, stl.Always):
            always.append(_Term(_set_value(ctx, c.child), (c.a, c.b)))
        elif isinstance(c, stl.Eventually):
            obligations.append(_Obligation(ctx, c, (c.a, c.b), c.child, None))
        elif isinstance(c, stl.Until):
            obligations.append(_Obligation(ctx, c, (c.a, c.b), c.right, _set_value(ctx, c.left)))
        else:  # a disjunction (or nested conjunction) with temporal parts: one tube per disjunct
            other.append(c)

    edges = [0.0, horizon] + [e for t in always for e in t.window] + [e for o in obligations for e in o.window]
    times = ctx.times(horizon, edges)
    K = len(times)

    def tube_of(formula: stl.Formula) -> np.ndarray:
        sub_times, sub_values, _ = _compiled_tube(ctx, formula)
        # a disjunct with a shorter horizon is re-sampled on this conjunction's times (constant after it ends)
        index = np.clip(np.searchsorted(sub_times, times - 1e-9), 0, len(sub_times) - 1)
        return sub_values[index]

    # the invariance tube of the G constraints and the state bounds over the whole horizon: the
    # answer for a spec of G's alone, and what must still hold once every obligation is done
    parts, named = [], {}
    keep = None
    if always or obligations:
        kept = [c for c in conjuncts if isinstance(c, stl.Always)]
        what = f"keep {' & '.join(map(str, kept)) or 'the state bounds'} until {horizon:g} s"
        regions = {k: v for c in kept for k, v in c.regions().items()}
        keep = _cached(ctx, what, regions, lambda: (times, _solve_stage(ctx, what, times, [], always), {}), times)[1]

    if obligations:
        options = ctx.mra

        def stage(i: int, pending: frozenset, next_tube: np.ndarray) -> np.ndarray:
            o = obligations[i]
            scope = pending if options.until_scope == "pending" else {i}
            constraints = list(always) + [_Term(obligations[j].constraint, (0.0, obligations[j].window[1]))
                                          for j in sorted(scope) if obligations[j].constraint is not None]
            rest = len(pending) - 1
            name = f"{o.formula}" + (f" then {rest} more" if rest else "")
            if not options.time_coupling:
                targets = [_Term(o.target, o.window), _Term(next_tube[0], o.window)]
            elif o.dwells is not None:
                targets = [_Term(_dwell_targets(ctx, o, next_tube, times, constraints), o.window, tube=True)]
            else:
                targets = [_Term(o.target, o.window), _Term(next_tube, o.window, tube=True)]
            return _solve_stage(ctx, name, times, targets, constraints)

        if ctx.window is None:  # the widest level of the subset programme is alive with the stage's tubes
            check_memory(ctx.grid, K, tubes=3 + math.comb(len(obligations), len(obligations) // 2))
        result = mra.solve(len(obligations), stage, keep, share_suffixes=options.share_suffixes)
        parts.append(result.tube)
        ctx.mra_log.append({
            "spec": str(node), "obligations": [str(o.formula) for o in obligations],
            "orderings": result.orderings, "stage_solves": result.stage_solves,
            "with_sharing": mra.solves_with_sharing(len(obligations)),
            "full_enumeration": mra.solves_full_enumeration(len(obligations)),
            "options": dataclasses.asdict(options),
        })
        for order, value in result.ordering_values.items():
            named["order " + " -> ".join(str(obligations[i].formula) for i in order)] = value
        for first, value in result.first_values.items():
            named[f"first {obligations[first].formula}"] = value
    elif keep is not None:
        parts.append(keep)
    for formula in other:
        if len(conjuncts) > 1:
            warnings.warn(f"{formula} is solved on its own and intersected with the rest of {node} (max), "
                          "which over-approximates if they conflict", NaiveConjunctionWarning, stacklevel=3)
        parts.append(tube_of(formula) if not isinstance(formula, stl.Or)
                     else np.min([tube_of(d) for d in formula.children], axis=0))
    if not parts:  # a state formula: only the bounds constrain later times
        parts.append(np.broadcast_to(ctx.h_state, (K,) + ctx.shape))
    values = np.max(parts, axis=0) if len(parts) > 1 else parts[0].copy()
    if state_parts:
        values[0] = np.max([values[0], *state_parts], axis=0)
    return times, values.astype(np.float32), named


def _check_spec(sc: Scenario, spec: stl.Formula) -> None:
    dim = spec.state_dim()
    if dim > sc.state_dim:
        raise ValueError(f"the spec uses state index {dim - 1}, but scenario {sc.name} has {sc.state_dim} states")
    for name, box in spec.regions().items():
        if max(box.dims) >= sc.state_dim:
            raise ValueError(f"region {name} constrains state {max(box.dims)}, beyond scenario {sc.name}'s states")


def feasible_set(sc: Scenario, spec: stl.Formula | str, *, grid_points: tuple[int, ...] | None = None,
                 accuracy: str | None = None, time_step: float | None = None, mra_options: MRAOptions | None = None,
                 progress: bool = True, use_cache: bool | str = True) -> Tube:
    """The value tube of ``spec`` for scenario ``sc``: ``tube.contains(x)`` is the BRT of the paper.

    Conjunctions of reach obligations are solved by multiple reach-avoid (:class:`MRAOptions`,
    default time-coupled with suffix sharing; :data:`PAPER_MRA` is the paper's algorithm). Defaults
    come from the fidelity: grid points per axis inside the state bounds (:data:`RESOLUTION`), solver
    accuracy (:data:`ACCURACY`) and the spacing of stored times (:data:`TIME_STEP`). Tubes, nested
    sets included, are cached on disk (:mod:`stlreach_lite.cache`); ``use_cache="refresh"`` solves
    anew and stores the result, ``False`` neither reads nor writes.
    """
    if isinstance(spec, str):
        spec = stl.parse(spec, sc.regions)
    _check_spec(sc, spec)
    grid = default_grid(sc, grid_points)
    accuracy = accuracy or by_fidelity(**ACCURACY[sc.dynamics])
    if accuracy not in ("low", "medium", "high", "very_high"):
        raise ValueError(f"accuracy {accuracy!r}: use low, medium, high or very_high")
    time_step = float(time_step or by_fidelity(**TIME_STEP[sc.dynamics]))
    if use_cache not in (True, False, "refresh"):
        raise ValueError(f"use_cache must be True, False or 'refresh', got {use_cache!r}")
    ctx = _Context(sc, grid, accuracy, time_step, progress, use_cache, mra=mra_options or MRAOptions())
    start = time.perf_counter()
    times, values, parts = _compiled_tube(ctx, spec)
    seconds = time.perf_counter() - start
    names = tuple(stl.STATE_NAMES[: sc.state_dim]) if sc.dynamics == "double_integrator" else ("px", "py")
    settings = {
        "grid": grid.describe(), "grid_points": grid.points, "accuracy": accuracy, "time_step": time_step,
        "dynamics": sc.dynamics, "solves": ctx.solves, "solve_seconds": seconds,
        "from_cache": all(name.endswith("(cached)") for name, _, _ in ctx.solves),
        "solver_steps": sum(steps for _, _, steps in ctx.solves),
        "state_bounds": (sc.state_bounds[0].tolist(), sc.state_bounds[1].tolist()),
        "mra": ctx.mra_log, "mra_options": dataclasses.asdict(ctx.mra),
    }
    return Tube(values, times, grid.axes(), str(spec), sc.name, names, settings, parts)


def time_feasible_set(sc: Scenario, spec: stl.Formula | str, runs: int = 1, **options) -> tuple[list[float], Tube]:
    """Solve ``spec`` ``runs`` times without reading the cache (Table 1's baseline): the wall-clock
    seconds of each run (the first includes JAX's compilation for a new grid) and the tube. The last
    run stores its tube, so that later notebooks load it."""
    seconds = []
    for run in range(runs):
        start = time.perf_counter()
        store = "refresh" if run == runs - 1 else False
        tube = feasible_set(sc, spec, progress=False, use_cache=store, **options)
        seconds.append(time.perf_counter() - start)
    return seconds, tube


# --------------------------------------------------------------------------------------------
# Comparing a computed set with a ground truth


@dataclass(frozen=True)
class SetComparison:
    """Ours against a truth on grid points inside the state bounds; ``far`` excludes a margin of
    ``margin_cells`` around the true set's boundary (where a grid cannot decide)."""

    points: int
    true_feasible: int
    ours_feasible: int
    false_feasible: int  # ours says feasible, the truth does not
    false_infeasible: int
    far_points: int
    far_false_feasible: int
    far_false_infeasible: int
    worst_cells: int  # the farthest disagreement from the true boundary, in cells (chessboard)

    @property
    def disagreement(self) -> float:
        return (self.false_feasible + self.false_infeasible) / self.points

    def summary(self) -> str:
        return (f"{self.points} points: truth {self.true_feasible} feasible, ours {self.ours_feasible}; "
                f"disagree on {self.disagreement:.2%} (false feasible {self.false_feasible}, false infeasible "
                f"{self.false_infeasible}), at most {self.worst_cells} cell(s) from the true boundary; "
                f"away from it: {self.far_false_feasible} false feasible, {self.far_false_infeasible} false "
                f"infeasible of {self.far_points}")


def compare_sets(ours: np.ndarray, truth: np.ndarray, inside: np.ndarray, margin_cells: int = 2) -> SetComparison:
    """Compare boolean grids (same shape): counts overall and farther than ``margin_cells`` from the
    true set's boundary (in every direction)."""
    from scipy import ndimage

    truth = truth & inside
    ball = np.ones((2 * margin_cells + 1,) * truth.ndim, bool)
    near = ndimage.binary_dilation(truth, ball) & ndimage.binary_dilation(~truth, ball)
    far = inside & ~near
    ff, fi = ours & ~truth & inside, ~ours & truth & inside
    # cells from each point to the nearest point of the other true class
    depth = np.where(truth, ndimage.distance_transform_cdt(truth, "chessboard"),
                     ndimage.distance_transform_cdt(~truth, "chessboard"))
    wrong = ff | fi
    worst = int(depth[wrong].max()) if wrong.any() else 0
    return SetComparison(int(inside.sum()), int(truth.sum()), int((ours & inside).sum()), int(ff.sum()),
                         int(fi.sum()), int(far.sum()), int((ff & far).sum()), int((fi & far).sum()), worst)
