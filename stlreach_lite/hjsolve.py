"""One backward HJ stage solve on hj-reachability: the only module that imports JAX.

hj-reachability's own ``solve`` takes the postprocessor as a compile-time constant, so time-varying
targets (tubes) would be baked into the program; here the same integrator (its upwind schemes and
TVD Runge-Kutta steps) runs inside a ``lax.while_loop`` per stored time interval, and the target
and constraint arrays at the interval's ends are passed as arguments, linearly interpolated in time
in between (a stage with several reaches interpolates each reach's target, then takes their ``min``).
After every CFL step comes the reach-avoid projection
``v <- max(min(v, h_T(t)), h_C(t))``. Window edges are stored times, so they are hit exactly.

From the first solve on, compiled programs are kept in JAX's persistent compilation cache, in ``jax/``
of the tube cache (:func:`stlreach_lite.cache.cache_root`), so a new kernel or process does not
compile the same solver again; a cache directory set for JAX (``JAX_COMPILATION_CACHE_DIR``) wins.
Importing this module changes no setting.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import hj_reachability as hj
import jax
import jax.numpy as jnp
import numpy as np

from .cache import cache_root
from .dynamics import hj_dynamics
from .tube import BIG


@functools.cache
def _use_compilation_cache() -> None:
    """Point JAX's persistent compilation cache at ``jax/`` of the tube cache, unless one is set."""
    if not jax.config.jax_compilation_cache_dir:
        jax.config.update("jax_compilation_cache_dir", str(cache_root() / "jax"))
        jax.config.update("jax_compilation_cache_max_size", 2**30)  # evicts the least recently used; writers lock
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.3)


@dataclass
class ArrayTerm:
    """A target or constraint term on the solve's grid: a static array, or a tube over the stage's
    stored times (``over_time=True``), active on ``window``."""

    values: np.ndarray
    window: tuple[float, float]
    over_time: bool = False

    def at(self, k: int) -> np.ndarray:
        return self.values[k] if self.over_time else self.values

    def active(self, during: tuple[float, float]) -> bool:
        """Whether the window covers the whole of ``during`` (window edges are stored times)."""
        return self.window[0] <= during[0] + 1e-9 and during[1] <= self.window[1] + 1e-9


@functools.cache
def _advance_fn():
    _use_compilation_cache()

    @functools.partial(jax.jit, static_argnames=("dynamics", "static_target", "static_constraint"))
    def advance(settings, dynamics, grid, t_from, t_to, values, target_from, target_to, constraint_from,
                constraint_to, static_target=False, static_constraint=False):
        span = t_from - t_to

        def body(carry):
            t, v, steps = carry
            t_next, v_next = settings.time_integrator(settings, dynamics, grid, t, v, t_to)
            w = (t_next - t_to) / span  # 1 at t_from, 0 at t_to
            # a term equal at both ends of the interval needs no interpolation (and x + w * 0 == x);
            # a moving target is one row per reach, each interpolated before their min
            target = target_to if static_target else jnp.min(target_to + w * (target_from - target_to), axis=0)
            constraint = constraint_to if static_constraint else constraint_to + w * (constraint_from - constraint_to)
            return t_next, jnp.maximum(jnp.minimum(v_next, target), constraint), steps + 1

        _, values, steps = jax.lax.while_loop(lambda c: jnp.abs(t_to - c[0]) > 0, body, (t_from, values, 0))
        return values, steps

    return advance


@functools.cache
def _hj_grid(lo: tuple[float, ...], hi: tuple[float, ...], shape: tuple[int, ...]):
    box = hj.sets.Box(jnp.array(lo, dtype=jnp.float32), jnp.array(hi, dtype=jnp.float32))
    return hj.Grid.from_lattice_parameters_and_boundary_conditions(box, shape)


def hj_grid(axes: tuple[np.ndarray, ...]):
    """The hj-reachability grid whose nodes are ``axes`` (first and last points, counts)."""
    return _hj_grid(tuple(float(a[0]) for a in axes), tuple(float(a[-1]) for a in axes), tuple(len(a) for a in axes))


@dataclass(frozen=True)
class Solver:
    """What a stage solve needs besides its terms: the grid, the scheme and the dynamics."""

    axes: tuple[np.ndarray, ...]
    accuracy: str
    dynamics_kind: str
    input_bound: tuple[float, ...]

    @functools.cached_property
    def grid(self):
        return hj_grid(self.axes)

    @functools.cached_property
    def settings(self):
        return hj.SolverSettings.with_accuracy(self.accuracy)

    @functools.cached_property
    def dynamics(self):
        return hj_dynamics(self.dynamics_kind, self.input_bound)


def _constraint(h_state: np.ndarray, terms: list[ArrayTerm], k: int, during: tuple[float, float]) -> np.ndarray:
    """The constraint at stored time ``k`` over ``during``: the state bounds and every active term."""
    return np.max([h_state, *(term.at(k) for term in terms if term.active(during))], axis=0).astype(np.float32)


def solve_stage(solver: Solver, h_state: np.ndarray, times: np.ndarray, reaches: list[list[ArrayTerm]],
                constraints: list[ArrayTerm], terminal: np.ndarray | None = None,
                bar=None) -> tuple[np.ndarray, int, float, float]:
    """One backward HJ solve over ``times``: the tube ``(len(times), *grid)`` (float32), the CFL steps,
    the seconds it took and the part of them spent on the host (terms, projections, copies).

    The target at time ``t`` is the ``min`` over ``reaches`` of each reach's target: the ``max`` of its
    terms (they share one window), which exists only while every one of them is active. The
    constraint is the ``max`` of the active constraint terms and of the state bounds ``h_state``.
    ``terminal`` (default: the target, or for a problem without target the constraint alone) is what
    must hold at the last time.
    """
    shape = h_state.shape
    inactive_target = np.full(shape, BIG, np.float32)

    def reach_target(terms: list[ArrayTerm], k: int, during: tuple[float, float]) -> np.ndarray:
        if not all(term.active(during) for term in terms):
            return inactive_target
        return np.max([term.at(k) for term in terms], axis=0).astype(np.float32)

    moving = [terms for terms in reaches if any(term.over_time for term in terms)]
    still = [terms for terms in reaches if not any(term.over_time for term in terms)]

    def target_rows(k: int, during: tuple[float, float]) -> np.ndarray:
        """One row per moving reach, and one for the ``min`` of the static ones (exact: they need no
        interpolation)."""
        rows = [reach_target(terms, k, during) for terms in moving]
        if still:
            rows.append(np.min([reach_target(terms, k, during) for terms in still], axis=0))
        return np.stack(rows)

    def target_at(k: int, during: tuple[float, float]) -> np.ndarray:
        return np.min(target_rows(k, during), axis=0) if reaches else inactive_target

    def constraint_at(k: int, during: tuple[float, float]) -> np.ndarray:
        return _constraint(h_state, constraints, k, during)

    advance = _advance_fn()
    static_target = not moving
    static_constraint = not any(term.over_time for term in constraints)
    K = len(times)
    out = np.empty((K,) + shape, np.float32)
    start = time.perf_counter()
    at_end = (times[-1], times[-1])
    if terminal is None:  # without a target (an invariance problem) the constraint alone
        terminal = target_at(K - 1, at_end) if reaches else np.float32(-BIG)
    v = np.maximum(np.minimum(terminal, target_at(K - 1, at_end)) if reaches else terminal,
                   constraint_at(K - 1, at_end)).astype(np.float32)
    out[-1] = v
    values = jnp.asarray(v)
    steps, in_solver = 0, 0.0
    for k in range(K - 2, -1, -1):
        during = (times[k], times[k + 1])
        constraint_to = jnp.asarray(constraint_at(k, during))
        if static_target:
            target_to = target_from = jnp.asarray(target_at(k, during))
        else:
            target_to, target_from = jnp.asarray(target_rows(k, during)), jnp.asarray(target_rows(k + 1, during))
        constraint_from = constraint_to if static_constraint else jnp.asarray(constraint_at(k + 1, during))
        began = time.perf_counter()
        values, interval_steps = advance(
            solver.settings, solver.dynamics, solver.grid, jnp.float32(times[k + 1]), jnp.float32(times[k]), values,
            target_from, target_to, constraint_from, constraint_to,
            static_target=static_target, static_constraint=static_constraint,
        )
        steps += int(interval_steps)  # waits for the solver
        in_solver += time.perf_counter() - began
        # point-wise projection at the stored time: window edges are inclusive, point windows count
        point = (times[k], times[k])
        v = np.maximum(np.minimum(np.asarray(values), target_at(k, point)), constraint_at(k, point))
        values = jnp.asarray(v)
        out[k] = v
        if bar is not None:
            bar.update(1)
    seconds = time.perf_counter() - start
    return out, steps, seconds, seconds - in_solver


def plain_reach_avoid(axes: tuple[np.ndarray, ...], dynamics_kind: str, input_bound: tuple[float, ...],
                      target: np.ndarray, avoid: np.ndarray | None, horizon: float, times: int = 9,
                      accuracy: str = "medium") -> tuple[np.ndarray, np.ndarray]:
    """The textbook reach-avoid problem with hj-reachability's own ``hj.solve``: ``(remaining, values)``
    with ``values[k]`` the value ``V`` with ``remaining[k]`` seconds to go (``remaining[0] = 0``).

    ``V(T, x) = max(h_T, h_C)(x)`` and backward in time the HJ PDE ``dV/dt + H(x, grad V) = 0``
    (hj-reachability's default, identity Hamiltonian postprocessor), each step projected onto the
    reach-avoid constraint ``V <- max(min(V, h_T), h_C)``: keep ``V <= h_T`` (once in the target, done) and ``V >= h_C``
    (never inside the avoid set). ``V(t, x) < 0``: ``x`` can reach the target by ``T`` avoiding.
    Without ``avoid`` it is the plain reach problem. No stages, no tubes: what the engine's stages
    are built from."""
    _use_compilation_cache()
    target = jnp.asarray(target, jnp.float32)
    avoid = jnp.full_like(target, -BIG) if avoid is None else jnp.asarray(avoid, jnp.float32)

    def projection(t, v):
        return jnp.maximum(jnp.minimum(v, target), avoid)

    settings = hj.SolverSettings.with_accuracy(accuracy, value_postprocessor=projection)
    remaining = np.linspace(0.0, horizon, times)
    values = hj.solve(settings, hj_dynamics(dynamics_kind, tuple(input_bound)), hj_grid(axes),
                      jnp.asarray(-remaining), jnp.maximum(target, avoid), progress_bar=False)
    return remaining, np.asarray(values)


def plain_keep(axes: tuple[np.ndarray, ...], dynamics_kind: str, input_bound: tuple[float, ...],
               keep: np.ndarray, horizon: float, times: int = 9,
               accuracy: str = "medium") -> tuple[np.ndarray, np.ndarray]:
    r"""The invariance problem behind ``G_[0,T] phi`` with hj-reachability's own ``hj.solve``:
    ``(remaining, values)`` as in :func:`plain_reach_avoid`, for ``h_phi = keep`` (negative where
    ``phi`` holds).

    ``V(t, x) = min_u max_{s in [t, T]} h_phi(xi(s))``: from ``V(T) = h_phi``, backward with the
    same Hamiltonian (the control minimises), each step projected by ``V <- max(V, h_phi)``.
    ``{V < 0}`` is the set from which some control keeps ``phi`` to the end: with no disturbance,
    the complement of the paper's minimal BRT (eq. minimal_brt) of the target ``{h_phi >= 0}``
    (eq. always_target)."""
    _use_compilation_cache()
    keep = jnp.asarray(keep, jnp.float32)
    settings = hj.SolverSettings.with_accuracy(accuracy, value_postprocessor=lambda t, v: jnp.maximum(v, keep))
    remaining = np.linspace(0.0, horizon, times)
    values = hj.solve(settings, hj_dynamics(dynamics_kind, tuple(input_bound)), hj_grid(axes),
                      jnp.asarray(-remaining), keep, progress_bar=False)
    return remaining, np.asarray(values)


@functools.cache
def _batched_advance_fn():
    advance = _advance_fn()

    def one(settings, dynamics, grid, t_from, t_to, values, constraint):
        return advance(settings, dynamics, grid, t_from, t_to, values, BIG, BIG, constraint, constraint,
                       static_target=True, static_constraint=True)

    return jax.jit(jax.vmap(one, in_axes=(None, None, None, None, None, 0, None)), static_argnames=("dynamics",))


def solve_batch(solver: Solver, h_state: np.ndarray, times: np.ndarray, constraints: list[ArrayTerm],
                terminals: np.ndarray) -> tuple[np.ndarray, int, float]:
    """Backward solves over ``times`` of one problem without target (keep the constraints, then be in
    the terminal), for a stack of ``terminals`` at once: their values at ``times[0]``, the CFL steps of
    one of them and the seconds. The constraint terms are static and their windows the same for every
    member: each member is then :func:`solve_stage` with ``reaches=[]``, batched with ``jax.vmap``."""
    if any(term.over_time for term in constraints):
        raise ValueError("batched solves take static constraint terms only")

    def constraint_at(during: tuple[float, float]) -> np.ndarray:
        return _constraint(h_state, constraints, 0, during)

    advance = _batched_advance_fn()
    start = time.perf_counter()
    K = len(times)
    at_end = (times[-1], times[-1])
    v = np.maximum(terminals, constraint_at(at_end)).astype(np.float32)
    values = jnp.asarray(v)
    steps = 0
    for k in range(K - 2, -1, -1):
        during = (times[k], times[k + 1])
        values, interval_steps = advance(solver.settings, solver.dynamics, solver.grid, jnp.float32(times[k + 1]),
                                         jnp.float32(times[k]), values, jnp.asarray(constraint_at(during)))
        steps += int(interval_steps[0])
        point = (times[k], times[k])
        v = np.maximum(np.minimum(np.asarray(values), np.float32(BIG)), constraint_at(point))
        values = jnp.asarray(v)
    return v, steps, time.perf_counter() - start
