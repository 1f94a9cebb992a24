"""The double integrator of section 4.1 (and the single integrator of the conflict toy).

Continuous time, used by the HJ solver: ``p' = v``, ``v' = u``, ``|u_i| <= a_max`` per axis, i.e.
``x' = A x + B u`` with ``A = [[0, I], [0, 0]]``, ``B = [[0], [I]]``. The paper writes
``A = [[I, I], [0, I]]``: that is stlpy's *discrete* model at ``dt = 1`` (Euler, no ``dt^2/2`` term),
not a continuous ``A``. The MILP and MPC layers use :func:`zoh_discretisation`, the exact
zero-order-hold discretisation of the continuous model at their ``dt``.
"""

from __future__ import annotations

import functools

import numpy as np


@functools.cache
def hj_dynamics(kind: str, a_max: tuple[float, ...]):
    """An ``hj_reachability`` dynamics object (cached: one instance per setting, so JAX compiles once).

    The control minimises the value (we compute feasible sets, ``h < 0`` good); no disturbance. The
    Hamiltonian ``H(x, p) = min_u p . (A x + B u)`` has a closed form, which hj-reachability's schemes
    call at every grid point and Runge-Kutta stage: ``p_pos . v - a_max . |p_vel|`` for the double
    integrator, ``-a_max . |p|`` for the single one (the generic control-affine form evaluates the
    optimal control and small matrix products instead: the same number, more slowly).
    Its partial derivatives' magnitudes, which set the Lax-Friedrichs dissipation and the CFL step,
    are ``(|v|, a_max)`` and ``a_max``.
    """
    import hj_reachability as hj
    import jax.numpy as jnp

    a_max = tuple(float(a) for a in a_max)
    axes = len(a_max)
    bound = jnp.array(a_max)

    class _Integrator(hj.ControlAndDisturbanceAffineDynamics):
        def __init__(self):
            control_space = hj.sets.Box(-jnp.array(a_max), jnp.array(a_max))
            disturbance_space = hj.sets.Box(jnp.zeros(1), jnp.zeros(1))
            super().__init__("min", "max", control_space, disturbance_space)

        def open_loop_dynamics(self, state, time):
            if kind == "single_integrator":
                return jnp.zeros_like(state)
            return jnp.concatenate([state[axes:], jnp.zeros(axes)])

        def control_jacobian(self, state, time):
            if kind == "single_integrator":
                return jnp.eye(axes)
            return jnp.concatenate([jnp.zeros((axes, axes)), jnp.eye(axes)])

        def disturbance_jacobian(self, state, time):
            return jnp.zeros((state.shape[-1], 1))

        def hamiltonian(self, state, time, value, grad_value):
            if kind == "single_integrator":
                return -jnp.abs(grad_value) @ bound
            return grad_value[:axes] @ state[axes:] - jnp.abs(grad_value[axes:]) @ bound

        def partial_max_magnitudes(self, state, time, value, grad_value_box):
            if kind == "single_integrator":
                return bound
            return jnp.concatenate([jnp.abs(state[axes:]), bound])

    if kind not in ("double_integrator", "single_integrator"):
        raise ValueError(f"unknown dynamics {kind!r}; use double_integrator or single_integrator")
    _Integrator.__name__ = "".join(w.title() for w in kind.split("_"))
    return _Integrator()


def stopping_point(p, v, a_max):
    """Where full braking from position ``p`` at velocity ``v`` stops, per axis: ``p + v |v| / (2 a_max)``
    (numpy arrays, or CasADi expressions: the MPC's terminal set)."""
    return p + v * abs(v) / (2 * a_max)


def braking_path(x: np.ndarray, tau, a_max) -> np.ndarray:
    """The states ``tau`` seconds (an array) into full braking from ``x = (p, v)``: each axis
    decelerates at ``a_max`` until it rests at :func:`stopping_point`, then stays there."""
    tau = np.asarray(tau, dtype=float)[:, None]
    a_max = np.asarray(a_max, dtype=float)
    axes = len(a_max)
    p, v = np.asarray(x[:axes], dtype=float), np.asarray(x[axes:], dtype=float)
    braking = np.minimum(tau, np.abs(v) / a_max)  # how long each axis has braked by then
    decel = np.sign(v) * a_max
    return np.concatenate([p + v * braking - 0.5 * decel * braking**2, v - decel * braking], axis=1)


def plant_step(x: np.ndarray, u: np.ndarray, tau) -> np.ndarray:
    """The exact continuous solution of ``p' = v, v' = u`` from ``x`` after ``tau`` seconds of the input
    ``u`` held (any shape of ``tau``): ``p + v tau + u tau^2 / 2``, ``v + u tau``."""
    tau = np.asarray(tau, dtype=float)[..., None]
    axes = len(u)
    p, v = x[:axes], x[axes:]
    return np.concatenate([p + v * tau + 0.5 * u * tau**2, v + u * tau], axis=-1)


def zoh_discretisation(dt: float, axes: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation at ``dt`` under piecewise-constant input:
    ``x_{k+1} = A_d x_k + B_d u_k`` with ``A_d = [[I, dt I], [0, I]]``, ``B_d = [[dt^2/2 I], [dt I]]``."""
    eye = np.eye(axes)
    zero = np.zeros((axes, axes))
    A = np.block([[eye, dt * eye], [zero, eye]])
    B = np.vstack([0.5 * dt**2 * eye, dt * eye])
    return A, B


def euler_discretisation(dt: float = 1.0, axes: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """stlpy's model (the paper's ``A = [[I, I], [0, I]]`` at ``dt = 1``): no ``dt^2/2`` input term."""
    eye = np.eye(axes)
    zero = np.zeros((axes, axes))
    A = np.block([[eye, dt * eye], [zero, eye]])
    B = np.vstack([zero, dt * eye])
    return A, B
