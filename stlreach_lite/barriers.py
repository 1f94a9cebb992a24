r"""The discrete-time barrier of the MPC (section 3.3.2, eq. (mpc_cbf_single)) and what it does on
one step.

``h^j`` is a log-sum-exp smoothing of a box's L-infinity signed distance ``max_i d_i(p)`` (the four face
distances ``d_i``, positive outside),

.. math::  h^j(p) = \tfrac1\kappa \log \textstyle\sum_{i=1}^4 e^{\kappa d_i(p)} - \tfrac{\ln 4}{\kappa}
           \;\le\; \max_i d_i(p),

so ``h^j >= 0`` implies being outside the box (:func:`barrier`).

**The discrete-time condition.** A set ``C = {x : h(x) >= 0}`` is *forward invariant* if every state
in it stays in it. In discrete time (Zeng et al. 2021) the input at ``x_k`` is asked to meet

.. math::  h(x_{k+1}) \;\ge\; (1 - \gamma)\, h(x_k), \qquad 0 < \gamma \le 1

(:func:`condition_margin` ``>= 0``, :func:`condition_holds`): then ``h(x_k) >= (1 - gamma)^k h(x_0) > 0``
for as long as some admissible input meets it. That "as long as" is the catch. ``h^j`` depends on the
position only, and for the double integrator ``p' = v, v' = u`` the input reaches the position through
the velocity: ``d h / dt = grad h . v`` does not contain ``u`` (relative degree 2). Over one sample the
input moves the next position by ``u dt^2 / 2`` only (2.5 mm at 0.5 m/s^2 and 0.1 s), so an agent
closing fast on the box reaches states where no input meets the condition, and it enters the box
(:func:`greedy_approach`). :func:`braking_barrier` is ``h^j`` at the point where full braking stops
(relative degree 1: its rate contains ``u``): braking at full input never lowers it, so from any state
where it is ``>= 0`` some input meets the condition, and its set is forward invariant. The MPC keeps ``h^j``
but imposes the condition at every step of a horizon long enough to stop from the speed limit
(:class:`stlreach_lite.mpc.Settings`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .dynamics import stopping_point
from .scenarios import Scenario


def barrier(box_lo, box_hi, p, kappa: float, xp=np):
    """``h^j(p)`` of the module docstring for an axis-aligned box (positions first in ``p``).
    ``xp`` is the array module: numpy, or casadi inside the MPC (both have ``fmax``, ``log``, ``exp``)."""
    d = [box_lo[0] - p[0], p[0] - box_hi[0], box_lo[1] - p[1], p[1] - box_hi[1]]
    top = xp.fmax(xp.fmax(d[0], d[1]), xp.fmax(d[2], d[3]))
    total = sum(xp.exp(kappa * (di - top)) for di in d)  # shifted by the max for numerical stability
    return top + xp.log(total) / kappa - math.log(4.0) / kappa


def barrier_sharpness(sc: Scenario, margin: float | None = None) -> float:
    """``kappa = ln 4 / margin`` (:attr:`stlreach_lite.mpc.Settings.margin`), the margin defaulting to
    1 % of the map's shorter side."""
    if margin is None:
        xmin, xmax, ymin, ymax = sc.position_bounds
        margin = 0.01 * min(xmax - xmin, ymax - ymin)
    return math.log(4.0) / margin


def braking_barrier(box_lo, box_hi, x, kappa: float, a_max, xp=np):
    """The smaller of :func:`barrier` at the position and at the point where full braking from
    ``x = (p, v)`` stops (:func:`~stlreach_lite.dynamics.stopping_point`, per axis). Closing on a face
    along one axis (the lesson's case) the braking path is a segment of that axis, and the smaller of
    its two ends is its least distance: below the plain ``h^j(p)`` by about the stopping distance
    ``v^2 / (2 a_max)``. The full input away from the face (braking, while closing on it) keeps the
    agent on that segment and its stopping point where it is (exactly, under the zero-order hold, while
    the speed does not pass zero within the step; otherwise both move back, away from the face), so it
    never lowers this barrier: where it is ``>= 0``, that input meets the condition
    ``h(x_{k+1}) >= (1 - gamma) h(x_k)`` on every step. That holds on one axis only: in 2-D an oblique
    braking path can pass closer to the box (near a corner) than either of its ends, and a barrier
    with the same guarantee must take the minimum of ``h^j`` along the whole braking path."""
    half = len(x) // 2
    stop = stopping_point(x[:half], x[half:], a_max)
    return xp.fmin(barrier(box_lo, box_hi, x[:half], kappa, xp), barrier(box_lo, box_hi, stop, kappa, xp))


def condition_margin(h_now, h_next, gamma: float):
    """``h(x_{k+1}) - (1 - gamma) h(x_k)``: the discrete-time barrier condition holds where this is
    ``>= 0``. The MPC's constraint (eq. (mpc_cbf_single)); numpy arrays or CasADi expressions."""
    return h_next - (1 - gamma) * h_now


def condition_holds(h, x_now, x_next, gamma: float):
    """Whether ``h(x_{k+1}) >= (1 - gamma) h(x_k)`` for the barrier function ``h`` (elementwise over
    states stacked along the first axes, if ``h`` takes them)."""
    return np.asarray(condition_margin(np.asarray(h(x_now)), np.asarray(h(x_next)), gamma)) >= 0


@dataclass(frozen=True)
class GreedyApproach:
    """:func:`greedy_approach`'s record: per sample ``times[k]`` the barrier value ``distances[k] = h(x_k)``
    and the speed toward the obstacle, and the samples at which no scanned input met the condition."""

    gamma: float
    times: np.ndarray
    distances: np.ndarray
    speeds: np.ndarray
    stuck: np.ndarray  # sample indices where the one-step condition admitted no input (the agent brakes)

    @property
    def min_distance(self) -> float:
        return float(self.distances.min())


def greedy_approach(sc: Scenario, gamma: float, obstacle: str = "O", gap: float = 1.0, steps: int = 60,
                    dt: float = 0.1, inputs: int = 201, margin: float | None = None, speed: float = 0.0,
                    kind: str | Callable = "distance") -> GreedyApproach:
    r"""The discrete-time barrier condition on one step, seen by a greedy controller.

    The agent starts ``gap`` metres left of ``obstacle``'s left face, level with its centre, moving
    toward it at ``speed``, and at every sample takes, among ``inputs`` accelerations ``u_x`` scanned
    over the input bound (``u_y = 0``), the one that brings it closest, subject only to

    .. math::  h(x_{k+1}) \ge (1 - \gamma)\, h(x_k)

    with ``h`` the plain :func:`barrier` (``kind="distance"``) or :func:`braking_barrier`
    (``kind="braking"``), or ``kind`` itself if it is a function of states ``(p_x, p_y, v_x, v_y)``
    stacked along the first axis (a barrier of the student's). Where no scanned input meets it the agent
    brakes fully (``u_x`` at its lower bound) and the sample is recorded in ``stuck``. ``distances`` is always the plain
    ``h^j(p)``, the distance that says whether the agent is inside. With the plain distance the
    condition gives ``h_k \ge (1-\gamma)^k h_0 > 0`` only while it can be met; looking one step ahead,
    it cannot see that a fast agent will be unable to brake in time. The braking barrier can always
    be met from where it is ``>= 0``.
    """
    if not callable(kind) and kind not in ("distance", "braking"):
        raise ValueError(f"kind is 'distance', 'braking' or a barrier function, got {kind!r}")
    box = sc.regions[obstacle]
    kappa = barrier_sharpness(sc, margin)
    a_max = float(sc.input_limit[0])
    limits = np.array([a_max, float(sc.input_limit[1])])

    def distance(states):
        return barrier(box.lo, box.hi, states[..., :2].T, kappa)

    def braking(states):
        return braking_barrier(box.lo, box.hi, states.T, kappa, limits[:, None] if states.ndim > 1 else limits)

    h = kind if callable(kind) else distance if kind == "distance" else braking
    ux = np.linspace(-a_max, a_max, inputs)
    x = np.array([box.lo[0] - gap, box.center[1], float(speed), 0.0])
    distances, speeds, stuck = [], [], []
    for k in range(steps):
        distances.append(float(distance(x)))
        speeds.append(x[2])
        u = np.column_stack([ux, np.zeros_like(ux)])
        nexts = np.column_stack([x[:2] + x[2:] * dt + 0.5 * u * dt**2, x[2:] + u * dt])
        allowed = condition_holds(h, np.broadcast_to(x, nexts.shape), nexts, gamma)
        if allowed.any():
            x = nexts[allowed][np.argmax(nexts[allowed, 0])]
        else:  # the one-step condition has painted the agent into a corner
            stuck.append(k)
            x = nexts[0]
    return GreedyApproach(float(gamma), np.arange(steps) * dt, np.array(distances), np.array(speeds),
                          np.array(stuck, dtype=int))
