r"""Grid value iteration for one axis of the double integrator: the dynamic programming principle
before the HJ equation (section 2.2 of the paper, eqs. brt and Bellman).

The state is ``x = (p, v)``, the dynamics ``f(x, u) = (v, u)`` with ``|u| <= a_max``. For a target
``h_T`` and a constraint ``h_C`` (negative inside each), the reach-avoid value of eq. (Bellman),

.. math::

    h(t, x) = \inf_{u(\cdot)} \min_{s \in [t, T]} \max\{h_T(\xi(s)), \max_{\tau \in [t, s]} h_C(\xi(\tau))\},

obeys the dynamic programming principle over one short step ``dt``: stop now (``h_T(x)``) or take
one input for ``dt`` and continue optimally, while never leaving the constraint. With an Euler step
and the input held over ``dt`` this is the Bellman recursion on a grid, backward from ``V_N = max(h_T,
h_C)``,

.. math::

    V_k(x) = \max\Big\{h_C(x),\ \min\big\{h_T(x),\ \min_{u} V_{k+1}(x + f(x, u)\, dt)\big\}\Big\},

with ``V_{k+1}`` between grid nodes read by bilinear interpolation (clamped at the grid's edge). As
``dt -> 0``, ``V_{k+1}(x + f dt) = V(t, x) + dt (\partial_t V + \nabla V \cdot f) + o(dt)`` turns
it into the HJ variational inequality
``max{min{h_T - V, \partial_t V + min_u \nabla V \cdot f}, h_C - V} = 0`` that hj-reachability solves.

The Hamiltonian ``min_u \nabla V \cdot f = \partial_p V\, v - a_{max} |\partial_v V|`` is linear in ``u``,
so its minimum over ``[-a_max, a_max]`` sits at an end (bang-bang), and ``{-a_max, a_max}`` would do
inside the constraint. On its edge (the speed limit) full acceleration leaves it, and the best input
is to cruise, ``u = 0``: hence the inputs ``{-a_max, 0, a_max}`` (:data:`CONTROLS`; more samples of
``[-a_max, a_max]`` change nothing on the lesson's grid). :func:`bellman_step` is one step without the
constraint, :func:`reach_avoid_values` the whole recursion.
"""

from __future__ import annotations

import numpy as np

#: the inputs each step tries, as multiples of ``a_max``
CONTROLS = (-1.0, 0.0, 1.0)


def _bilinear(values: np.ndarray, p: np.ndarray, v: np.ndarray, p_at: np.ndarray, v_at: np.ndarray) -> np.ndarray:
    """``values`` (on the grid ``p x v``) at the points ``(p_at, v_at)``, linear in each axis, the points
    first clamped onto the grid (outside it: the value at the nearest edge, as :func:`numpy.interp`)."""
    p_at, v_at = np.clip(p_at, p[0], p[-1]), np.clip(v_at, v[0], v[-1])
    i = np.clip(np.searchsorted(p, p_at) - 1, 0, len(p) - 2)
    j = np.clip(np.searchsorted(v, v_at) - 1, 0, len(v) - 2)
    wp, wv = (p_at - p[i]) / (p[i + 1] - p[i]), (v_at - v[j]) / (v[j + 1] - v[j])
    return ((1 - wp) * ((1 - wv) * values[i, j] + wv * values[i, j + 1])
            + wp * ((1 - wv) * values[i + 1, j] + wv * values[i + 1, j + 1]))


def bellman_step(V_next: np.ndarray, p: np.ndarray, v: np.ndarray, dt: float, a_max: float,
                 target: np.ndarray, controls: tuple[float, ...] = CONTROLS) -> np.ndarray:
    r"""One backward step of the reach recursion: ``V_k = min(h_T, min_u V_{k+1}(x + f(x, u) dt))``
    on the grid ``p x v`` (``V_next`` and ``target`` of shape ``(len(p), len(v))``, indexed ``[i, j]``
    for ``(p[i], v[j])``), with ``x + f(x, u) dt = (p + v dt, v + u dt)`` for ``u`` in
    ``a_max * controls`` and ``V_next`` read there bilinearly, clamped at the grid's edge."""
    P, V = np.meshgrid(p, v, indexing="ij")
    best = np.min([_bilinear(V_next, p, v, P + V * dt, V + c * a_max * dt) for c in controls], axis=0)
    return np.minimum(target, best)


def reach_avoid_values(p: np.ndarray, v: np.ndarray, a_max: float, target: np.ndarray,
                       constraint: np.ndarray | None, horizon: float, dt: float,
                       times: int = 2, controls: tuple[float, ...] = CONTROLS) -> tuple[np.ndarray, np.ndarray]:
    """The Bellman recursion of the module docstring over ``horizon`` seconds in steps of ``dt``:
    ``(remaining, values)`` with ``values[k]`` the value with ``remaining[k]`` seconds to go at ``times``
    evenly spaced times from 0 to ``horizon`` (each a whole number of steps), as
    :func:`stlreach_lite.hjsolve.plain_reach_avoid` returns them. ``constraint=None``: the plain reach;
    ``controls``: the inputs tried, as multiples of ``a_max``."""
    steps = int(round(horizon / dt))
    if steps < 1 or abs(steps * dt - horizon) > 1e-9 * max(1.0, horizon):
        raise ValueError(f"the horizon {horizon:g} s must be a whole number of steps of {dt:g} s")
    marks = np.linspace(0, steps, times)
    if not np.allclose(marks, np.round(marks)):
        raise ValueError(f"{times} evenly spaced times over {steps} steps do not fall on whole steps")
    keep_out = np.full_like(target, -np.inf) if constraint is None else constraint
    value = np.maximum(target, keep_out)
    out = [value]
    for k in range(1, steps + 1):
        value = np.maximum(bellman_step(value, p, v, dt, a_max, target, controls), keep_out)
        if k in np.round(marks):
            out.append(value)
    return marks * dt, np.array(out)
