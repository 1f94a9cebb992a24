"""Notebook 02's exercises: one Bellman step of value iteration (02.1, Build it), one-axis BRTs
(02.2, 02.3), a Hamiltonian by hand (02.4) and the keep stage's fastest start toward the edge (02.5)."""

from __future__ import annotations

import numpy as np

from .. import closed_form, value_iteration
from . import NotAnswered, close_to, register, register_function

register(
    "02.2", "With |u| <= 1 and 4 s to go, how far from the target's edge can the axis start at rest?",
    key=lambda: float(closed_form.axis_position_range(0.0, 0.0, 4.0, 1.0, 1.0)[1]), compare=close_to(0.05),
    hint="from rest, full acceleration first, until the speed limit of 1 m/s.",
    explanation="0.5 m while accelerating for 1 s, then 3 m at 1 m/s: 3.5 m, against 1 + 2 = 3 m with "
                "|u| <= 0.5 (2 s to reach 1 m/s). The set at v = 0 then reaches |p| = 4 instead of 3.5. "
                "closed_form.axis_position_range(p, v, t, a_max, v_max) gives this interval for any state.",
    wrong=(3.0, 8.0),
)


def _forbidden(p, v):
    """Inside the wall 1.75 <= p <= 2.25 and slower than 0.5 m/s: both, so the minimum."""
    return np.minimum(0.25 - np.abs(p - 2.0), 0.5 - np.abs(v))


def _same_set(answer, key) -> bool:
    """``answer(p, v) > 0`` exactly where ``key(p, v) > 0`` on a fine grid that avoids the boundaries."""
    p, v = np.meshgrid(np.linspace(-4, 4, 321) + 1e-3, np.linspace(-1.2, 1.2, 97) + 1e-3, indexing="ij")
    got = answer(p, v)
    if got is Ellipsis:
        raise NotAnswered
    got = np.asarray(got, dtype=float)
    if got.shape != p.shape:
        raise ValueError(f"forbidden(p, v) returned shape {got.shape} for arrays of shape {p.shape}")
    return bool(np.array_equal(got > 0, key(p, v) > 0))


register(
    "02.3", "The wall forbidden only for |v| < 0.5, as a function positive inside the forbidden set.",
    key=lambda: _forbidden, compare=_same_set,
    hint="test your function on a slow state in the wall, a fast one in the wall, and a slow one outside it.",
    explanation="np.minimum(0.25 - |p - 2|, 0.5 - |v|) is positive only where both are: in the wall and "
                "slow. States right of the wall can cross it again at |v| >= 0.5 if they have room to speed "
                "up (v^2 / 2a = 0.25 m from rest); np.maximum would forbid the union: every slow state anywhere.",
    wrong=(lambda p, v: np.maximum(0.25 - np.abs(p - 2.0), 0.5 - np.abs(v)),
           lambda p, v: 0.25 - np.abs(p - 2.0)),
)


# Build it: one backward Bellman step of grid value iteration (the lesson's "Build it" section) ------

def _bellman_step(V_next, p, v, dt, a_max, target):
    """The teacher's few lines: for each input, read V_next where the Euler step lands (clamped onto
    the grid, linear in p and in v), keep the best input, and stop if the target is better."""
    from scipy.interpolate import RegularGridInterpolator

    read = RegularGridInterpolator((p, v), V_next)
    P, V = np.meshgrid(p, v, indexing="ij")
    best = np.inf
    for u in (-a_max, 0.0, a_max):
        landing = np.stack([np.clip(P + V * dt, p[0], p[-1]), np.clip(V + u * dt, v[0], v[-1])], axis=-1)
        best = np.minimum(best, read(landing))
    return np.minimum(target, best)


def _bellman_cases() -> list[tuple]:
    """The lesson's reach problem on a small grid, then random values and targets on random grids,
    steps and input bounds (seeded), so that each input, the clamping and the min with the target matter."""
    p, v = np.linspace(-3, 3, 31), np.linspace(-1.2, 1.2, 13)
    P, V = np.meshgrid(p, v, indexing="ij")
    target = np.abs(P) - 0.5
    cases = [(np.maximum(target, np.abs(V) - 1.0), p, v, 0.1, 0.5, target)]
    rng = np.random.default_rng(206)
    for _ in range(5):
        p = np.linspace(-rng.uniform(1, 4), rng.uniform(1, 4), int(rng.integers(9, 25)))
        v = np.linspace(-rng.uniform(0.5, 1.5), rng.uniform(0.5, 1.5), int(rng.integers(7, 15)))
        shape = (len(p), len(v))
        cases.append((rng.normal(size=shape), p, v, float(rng.uniform(0.05, 0.4)), float(rng.uniform(0.25, 1.5)),
                      rng.normal(size=shape) + 0.5))
    return cases


def _describe_bellman_case(case) -> str:
    V_next, p, v, dt, a_max, _ = case
    return (f"a {len(p)} x {len(v)} grid over p in [{p[0]:.2f}, {p[-1]:.2f}], v in [{v[0]:.2f}, {v[-1]:.2f}], "
            f"dt = {dt:.3f}, a_max = {a_max:.3f}")


def _step_with(V_next, p, v, dt, a_max, target, inputs, sign=1.0, pick=np.minimum, stop=np.minimum):
    """A Bellman step with one thing changed, for the wrong answers below."""
    from scipy.interpolate import RegularGridInterpolator

    read = RegularGridInterpolator((p, v), V_next)
    P, V = np.meshgrid(p, v, indexing="ij")
    values = [read(np.stack([np.clip(P + sign * V * dt, p[0], p[-1]), np.clip(V + sign * u * dt, v[0], v[-1])],
                            axis=-1)) for u in inputs]
    best = values[0]
    for value in values[1:]:
        best = pick(best, value)
    return stop(target, best)


register_function(
    "02.1", "One backward Bellman step of grid value iteration for one axis of the double integrator.",
    solution=_bellman_step, reference=value_iteration.bellman_step, cases=_bellman_cases,
    describe=_describe_bellman_case, atol=1e-9, rtol=1e-9,
    hint="for each u in {-a_max, 0, a_max}, the state lands at (p + v dt, v + u dt) after dt: read V_next "
         "there (np.clip the landing points onto the grid, then interpolate linearly in p and v, for instance with "
         "scipy.interpolate.RegularGridInterpolator((p, v), V_next)), keep the smallest over u (the "
         "best input), then take the smaller of that and the target's value (stopping in the target is "
         "allowed).",
    explanation="V_k = min(l, min_u V_{k+1}(x + f(x, u) dt)) is the dynamic programming principle over one "
                "step: stop now, or take the best input for dt and continue optimally. The inputs are the "
                "ends of [-a_max, a_max] because the Hamiltonian is linear in u, and 0 for the cruise at the "
                "speed limit, where full acceleration would leave the constraint.",
    wrong=(
        lambda V_next, p, v, dt, a_max, target: _step_with(V_next, p, v, dt, a_max, target, (-a_max, 0.0, a_max),
                                                           stop=np.maximum),   # max with the target
        lambda V_next, p, v, dt, a_max, target: _step_with(V_next, p, v, dt, a_max, target, (0.0,)),  # u = 0 only
        lambda V_next, p, v, dt, a_max, target: _step_with(V_next, p, v, dt, a_max, target, (-a_max, 0.0, a_max),
                                                           sign=-1.0),   # x - f dt: traced forward, not backward
        lambda V_next, p, v, dt, a_max, target: _step_with(V_next, p, v, dt, a_max, target, (-a_max, 0.0, a_max),
                                                           pick=np.maximum),   # the worst input
    ),
)


# A Hamiltonian by hand (the HJ section): an input interval that is not symmetric -------------------

#: exercise 02.4's input interval, state and gradient
INPUT_0204, STATE_0204, GRADIENT_0204 = (-0.8, 0.3), (1.0, 0.8), (2.0, 3.0)


def _asymmetric_hamiltonian() -> float:
    """hj-reachability's own Hamiltonian (its generic control-affine form: the optimal control over the
    box, then lambda . f) of one axis p' = v, v' = u with u in INPUT_0204, at STATE_0204, GRADIENT_0204."""
    import hj_reachability as hj
    import jax.numpy as jnp

    class _Axis(hj.ControlAndDisturbanceAffineDynamics):
        def __init__(self):
            super().__init__("min", "max", hj.sets.Box(jnp.array(INPUT_0204[:1]), jnp.array(INPUT_0204[1:])),
                             hj.sets.Box(jnp.zeros(1), jnp.zeros(1)))

        def open_loop_dynamics(self, state, time):
            return jnp.array([state[1], 0.0])

        def control_jacobian(self, state, time):
            return jnp.array([[0.0], [1.0]])

        def disturbance_jacobian(self, state, time):
            return jnp.zeros((2, 1))

    return float(_Axis().hamiltonian(jnp.array(STATE_0204), 0.0, 0.0, jnp.array(GRADIENT_0204)))


register(
    "02.4", "H(x, lambda) = min_u lambda . f(x, u) for p' = v, v' = u, -0.8 <= u <= 0.3, at (p, v) = (1, 0.8) "
            "and lambda = (2, 3)?",
    key=_asymmetric_hamiltonian, compare=close_to(0.01),
    hint="lambda . f = lambda_p v + lambda_v u: the first term does not depend on u, the second is linear in u, so "
         "its minimum over an interval is at an end. Which end, for lambda_v > 0?",
    explanation="-0.8: lambda_p v = 2 x 0.8 = 1.6, and lambda_v u = 3u is smallest at u = -0.8 (full braking), "
                "-2.4. A linear function's minimum over an interval is at an end (bang-bang), and which end "
                "follows the sign of lambda_v = d_v h. With a symmetric |u| <= a this is the lesson's "
                "lambda_p v - a |lambda_v|.",
    wrong=(0.7, 2.5, -2.4),
)


def _fastest_keepable_speed() -> float:
    """The largest v > 0 at p = 1.5 m from which the axis (|u| <= 0.5) keeps |p| <= 2 for 4 s: braking
    excursion p + v^2 / (2 a) = 2, so v = sqrt(2 a (2 - p)), found on the closed form's margin by bisection."""
    from scipy.optimize import brentq

    return float(brentq(lambda v: closed_form.axis_stay_margin(1.5, v, -2.0, 2.0, 4.0, 0.5), 0.0, 1.0))


register(
    "02.5", "At p = 1.5 m, the largest speed toward the edge (v > 0) from which the axis (|u| <= 0.5) can keep "
            "|p| <= 2 for 4 s?",
    key=_fastest_keepable_speed, compare=close_to(0.01),
    hint="full braking from speed v covers v^2 / (2 a) before the axis stops; it must stop before p = 2.",
    explanation="sqrt(2 x 0.5 x 0.5) = 0.71 m/s: braking at 0.5 m/s^2 from v covers v^2 / (2 x 0.5) = v^2 m, and "
                "0.5 m are left to the edge. The braking takes 1.4 s, well within the 4 s; the band narrows with "
                "speed because this distance grows with its square.",
    wrong=(1.0, 0.5, 0.25),
)
