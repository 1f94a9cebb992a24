r"""The discrete-time barrier of the MPC (section 3.3.2, eq. (mpc_cbf_single)) and what it does on
one step.

``h^j`` is a log-sum-exp smoothing of a box's L-infinity signed distance ``max_i d_i(p)`` (the four face
distances ``d_i``, positive outside),

.. math::  h^j(p) = \tfrac1\kappa \log \textstyle\sum_{i=1}^4 e^{\kappa d_i(p)} - \tfrac{\ln 4}{\kappa}
           \;\le\; \max_i d_i(p),

so ``h^j >= 0`` implies being outside the box (:func:`barrier`). :func:`greedy_approach` shows what the
condition ``h(x_{k+1}) >= (1 - gamma) h(x_k)`` alone does: a greedy agent that looks one step ahead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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
    xmin, xmax, ymin, ymax = sc.position_bounds
    margin = margin if margin is not None else 0.01 * min(xmax - xmin, ymax - ymin)
    return math.log(4.0) / margin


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
                    dt: float = 0.1, inputs: int = 201, margin: float | None = None) -> GreedyApproach:
    r"""The discrete-time barrier condition on one step, seen by a greedy controller.

    The agent starts at rest ``gap`` metres left of ``obstacle``'s left face, level with its centre,
    and at every sample takes, among ``inputs`` accelerations ``u_x`` scanned over the input bound
    (``u_y = 0``), the one that brings it closest, subject only to

    .. math::  h(x_{k+1}) \ge (1 - \gamma)\, h(x_k)

    (:func:`barrier`'s ``h``). Where no scanned input meets it the agent brakes fully (``u_x`` at its
    lower bound) and the sample is recorded in ``stuck``. The condition alone gives
    ``h_k \ge (1-\gamma)^k h_0 > 0`` while it can be met; looking one step ahead only, it cannot see
    that a fast agent will be unable to brake in time.
    """
    box = sc.regions[obstacle]
    kappa = barrier_sharpness(sc, margin)
    a_max = float(sc.input_limit[0])
    ux = np.linspace(-a_max, a_max, inputs)
    x = np.array([box.lo[0] - gap, box.center[1], 0.0, 0.0])
    distances, speeds, stuck = [], [], []
    for k in range(steps):
        h_now = float(barrier(box.lo, box.hi, x[:2], kappa))
        distances.append(h_now)
        speeds.append(x[2])
        u = np.column_stack([ux, np.zeros_like(ux)])
        nexts = np.column_stack([x[:2] + x[2:] * dt + 0.5 * u * dt**2, x[2:] + u * dt])
        allowed = barrier(box.lo, box.hi, nexts[:, :2].T, kappa) >= (1 - gamma) * h_now
        if allowed.any():
            x = nexts[allowed][np.argmax(nexts[allowed, 0])]
        else:  # the one-step condition has painted the agent into a corner
            stuck.append(k)
            x = nexts[0]
    return GreedyApproach(float(gamma), np.arange(steps) * dt, np.array(distances), np.array(speeds),
                          np.array(stuck, dtype=int))
