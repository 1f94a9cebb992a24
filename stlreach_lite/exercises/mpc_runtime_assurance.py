"""Notebook 08's exercises: a receding horizon on one axis and the braking barrier of one axis
(Build it), the distance beyond which the one-step condition on a plain distance admits speeds that cannot be
stopped (08.4), and what a moving obstacle does to the paper's plan (08.3) and to a plan with room (08.5)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .. import barriers, mpc, scenarios
from . import close_to, one_of, register, register_function

#: exercise 08.4: the greedy agent's gamma (the figure's middle one) and the plant's numbers
GAMMA_084, DT_084, A_MAX_084 = 0.3, 0.1, 0.5


def greedy_084():
    """The greedy agent of exercise 08.4: 1 m left of O at rest, the condition on the plain distance."""
    return barriers.greedy_approach(scenarios.get("either_or"), GAMMA_084, obstacle="O", gap=1.0, dt=DT_084)


def condition_fails_below(speed: float, gamma: float = GAMMA_084, dt: float = DT_084, a_max: float = A_MAX_084):
    """The distance h below which no |u| <= a_max meets h(x_k+1) >= (1 - gamma) h(x_k) for an agent closing
    at ``speed``: at best (full braking) h(x_k+1) = h(x_k) - v dt + a_max dt^2 / 2, so the condition fails
    where v dt - a_max dt^2 / 2 > gamma h."""
    return (speed * dt - a_max * dt**2 / 2) / gamma


def _threshold_at_top_speed() -> float:
    return condition_fails_below(float(greedy_084().speeds.max()))


def admits_unstoppable_beyond(gamma: float = GAMMA_084, dt: float = DT_084, a_max: float = A_MAX_084) -> float:
    """Exercise 08.4's distance: the condition admits closing speeds up to about gamma h / dt (the a_max dt^2 / 2
    the input adds is dropped), a full stop within h needs v <= sqrt(2 a_max h), and gamma h / dt exceeds
    sqrt(2 a_max h) beyond h = 2 a_max dt^2 / gamma^2."""
    return 2 * a_max * dt**2 / gamma**2


register(
    "08.4", "Beyond which distance h does the condition on the plain distance with gamma = 0.3 admit closing speeds "
            "(about gamma h / dt) from which no full stop within h is possible (within 0.005 m)?",
    key=admits_unstoppable_beyond, compare=close_to(0.005),
    hint="a full stop from v at a_max takes v^2 / (2 a_max): within h it needs v <= sqrt(2 a_max h). Set gamma h / dt "
         "equal to it and solve for h (dt = 0.1 s, a_max = 0.5 m/s^2).",
    explanation="2 a_max dt^2 / gamma^2 = 0.01 / 0.09, about 0.11 m: farther out the condition lets the agent close "
                "faster than it can stop, and the condition, looking one step ahead, finds out only when no input "
                "meets it. At gamma = 0.1 the same distance is 1 m, more than the 0.85 m the agent starts at: it is "
                "never admitted a speed it cannot stop from, which is why gamma = 0.1 stays out. Keeping the input's "
                "a_max dt^2 / 2 moves it to about 0.09 m.",
    wrong=(0.0556, 0.3333, 1.0),
)

OUTCOMES = ("meets the spec", "contact with O", "keeps out of O, misses the spec")


def heading_motion(heading: float = -45.0, speed: float = 0.5, start: float = 0.0, duration: float = 3.0) -> mpc.Motion:
    """O's motion of exercises 08.3 and 08.5: ``speed`` m/s at ``heading`` degrees from ``start`` for ``duration``."""
    a = np.radians(heading)
    return mpc.Motion((speed * np.cos(a), speed * np.sin(a)), start, duration)


def _outcome(run) -> str:
    return "contact with O" if run.collided else "meets the spec" if run.rho >= 0 else OUTCOMES[2]


@lru_cache(maxsize=1)  # about 3 s: computed once per session, then each answer is compared with it
def _paper_plan_outcome() -> str:
    """One closed-loop run of the MPC with barriers on the paper's plan (no margin), O at -45 deg."""
    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    run = mpc.simulate(sc, case.plan(), {case.obstacle: heading_motion()}, dt=0.1, controller="mpc_cbf",
                       progress=False)
    return _outcome(run)


register(
    "08.3", "O moves at 0.5 m/s heading -45 deg for 3 s: what does the MPC with barriers do on the paper's plan?",
    key=_paper_plan_outcome, compare=one_of(*OUTCOMES),
    hint="Look at where O's path crosses the plan's way to T2, and at how long the dwell in T2 leaves for a "
         "detour; in a run, read min_clearance (contact if <= 0), rho (the spec with O where it was) and events "
         "(the replans).",
    explanation="it keeps out of O (the barrier holds), but O moves across the plan's path toward T2 and the "
                "detour costs the dwell its time: the replans at 6 and 7 s find no plan with rho >= 0, and the "
                "spec fails (rho about -0.17).",
    wrong=("meets the spec", "contact with O"),
)


@lru_cache(maxsize=1)  # about 2 s, as 08.3's
def _margin_plan_outcome() -> str:
    """One closed-loop run of the MPC with barriers on the plan around O grown by mpc.MOVING_OBSTACLE_MARGIN,
    O at -45 deg (08.3's motion)."""
    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    run = mpc.simulate(sc, case.plan(margin=mpc.MOVING_OBSTACLE_MARGIN), {case.obstacle: heading_motion()}, dt=0.1,
                       controller="mpc_cbf", progress=False)
    return _outcome(run)


register(
    "08.5", "The same motion as 08.3, now on the plan around O grown by the margin: what does the MPC with barriers "
            "do?",
    key=_margin_plan_outcome, compare=one_of(*OUTCOMES),
    hint="In 08.3 the detour around O cost the dwell its time. Where does the grown plan pass O, and what does that "
         "leave for a detour?",
    explanation="it meets the spec (rho about +0.06): the plan keeps a margin from O, so O moving across it pushes the "
                "agent only about 0.2 m off its reference, a detour the plan's rho and the dwell absorb. The margin "
                "costs the plan robustness and buys room.",
    wrong=("contact with O", "keeps out of O, misses the spec"),
)


# Build it: a receding horizon on one axis (08.1) ------------------------------------------------

def _zero_order_hold(dt):
    return np.array([[1.0, dt], [0.0, 1.0]]), np.array([0.5 * dt**2, dt])  # exact zero-order hold


def _one_axis_problem(x, u_prev, p_target, N, dt, a_max, bounds=True) -> np.ndarray:
    """The N inputs that solve eq. (mpc_single) on one axis from ``x`` (casadi.Opti): Q = diag(10, 1),
    P = 10 Q, the input change from ``u_prev`` weighed 1, |u| <= a_max (unless ``bounds`` is off)."""
    import casadi

    A, B = _zero_order_hold(dt)
    target, Q = np.array([p_target, 0.0]), np.diag([10.0, 1.0])
    opti = casadi.Opti()
    X, U = opti.variable(2, N + 1), opti.variable(N)
    opti.subject_to(X[:, 0] == x)
    cost = 0
    for step in range(N):
        opti.subject_to(X[:, step + 1] == A @ X[:, step] + B * U[step])
        e = X[:, step] - target
        cost += e.T @ Q @ e + (U[step] - (u_prev if step == 0 else U[step - 1])) ** 2
    cost += 10 * (X[:, N] - target).T @ Q @ (X[:, N] - target)
    if bounds:
        opti.subject_to(opti.bounded(-a_max, U, a_max))
    opti.minimize(cost)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    return np.atleast_1d(np.asarray(opti.solve().value(U), dtype=float))


def _receding_horizon(x0, p_target, steps, N=10, dt=0.1, a_max=0.5):
    """A teacher's answer to 08.1: one problem per sample (:func:`_one_axis_problem`), the first input
    applied."""
    A, B = _zero_order_hold(dt)
    x, u_prev, states = np.asarray(x0, dtype=float), 0.0, [np.asarray(x0, dtype=float)]
    for _ in range(steps):
        u_prev = float(_one_axis_problem(x, u_prev, p_target, N, dt, a_max)[0])  # the first input; u_(-1) next
        x = A @ x + B * u_prev
        states.append(x)
    return np.array(states)


def _rhc_variant(first: bool = True, bounds: bool = True, resolve: bool = True, carry: bool = True):
    """A wrong receding horizon: the last input applied, no input bounds, one solve held, or the
    previous input forgotten (``u_{-1} = 0`` at every sample)."""
    def receding_horizon(x0, p_target, steps, N=10, dt=0.1, a_max=0.5):
        A, B = _zero_order_hold(dt)
        x, u_prev, held, states = np.asarray(x0, dtype=float), 0.0, None, [np.asarray(x0, dtype=float)]
        for _ in range(steps):
            if resolve or held is None:
                inputs = _one_axis_problem(x, u_prev, p_target, N, dt, a_max, bounds)
                held = float(inputs[0] if first else inputs[N - 1])
            x = A @ x + B * held
            u_prev = held if carry else 0.0
            states.append(x)
        return np.array(states)
    return receding_horizon


def _rhc_cases() -> list[tuple]:
    """Starts, targets and step counts: two fixed (one that brakes onto its target), two drawn."""
    rng = np.random.default_rng(407)
    drawn = [((float(rng.uniform(-1, 1)), float(rng.uniform(-0.5, 0.5))), float(rng.uniform(-1, 1)), 6)
             for _ in range(2)]
    return [((0.0, 0.0), 0.3, 8), ((1.8, 0.4), 2.0, 8), *drawn]


register_function(
    "08.1", "Write receding_horizon(x0, p_target, steps): at each sample solve eq. (mpc_single) on one axis "
            "(N = 10, |u| <= 0.5, Q = diag(10, 1), P = 10 Q, (u_l - u_(l-1))^2), apply the first input, repeat; "
            "return the steps + 1 states.",
    solution=_receding_horizon, reference=mpc.receding_horizon_1d, cases=_rhc_cases,
    hint="One casadi.Opti per sample: X = opti.variable(2, N + 1), U = opti.variable(N); X[:, 0] == x; "
         "X[:, l + 1] == A @ X[:, l] + B * U[l]; opti.bounded(-a_max, U, a_max). Apply U[0] (not U[N - 1]), step "
         "x = A @ x + B * u, and keep that u as u_(-1) of the next problem; solve again at every sample.",
    explanation="Only the first input of each solution is applied; the rest of the plan is thrown away and "
                "re-made from the state the plant reached, over a horizon that has moved one step on. That is "
                "what makes it feedback: a disturbance or a moving obstacle is answered at the next sample. The "
                "library's controller (mpc._Controller) solves the same problem with the state bounds, a terminal "
                "set and one barrier constraint per obstacle and prediction step added.",
    wrong=(_rhc_variant(first=False), _rhc_variant(bounds=False), _rhc_variant(resolve=False),
           _rhc_variant(carry=False)),
    atol=1e-4, describe=lambda case: f"x0 = {case[0]}, p_target = {case[1]:g}, {case[2]} steps",
)


# Build it: the braking barrier of one axis (08.2) ------------------------------------------------

#: a wall as a box: its far faces this far away, so that the nearest face is the wall's
_FAR = 1e3
#: a sharpness at which the library's smoothing of the box distance is below 1e-8 m
_SHARP = 1e9


def _braking_barrier_1d(p, v, wall, a_max=0.5):
    """A teacher's answer to 08.2: the wall's distance at the point where full braking stops."""
    return np.minimum(wall - p, wall - (p + v * np.abs(v) / (2 * a_max)))


def _library_wall_barrier(p, v, wall, a_max=0.5):
    """``barriers.braking_barrier`` for the wall ``p_x >= wall`` (the box ``[wall, wall + 1e3] x [-1e3, 1e3]``,
    smoothed so sharply that its value is the distance to the face) at ``p_y = v_y = 0``."""
    p, v = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(v, dtype=float))
    zeros = np.zeros_like(p)
    return barriers.braking_barrier((wall, -_FAR), (wall + _FAR, _FAR), np.stack([p, zeros, v, zeros]), _SHARP,
                                    a_max)


def _braking_cases() -> list[tuple]:
    """Six states per case, positions on both sides of the wall, speeds toward it and away; the wall and
    a_max drawn."""
    rng = np.random.default_rng(508)
    fixed = (np.array([0.0, 0.0, 0.5, 0.9, 1.2, 0.2]), np.array([0.0, 0.5, -0.5, 0.3, 0.4, 1.0]), 1.0, 0.5)
    drawn = []
    for a_max in (0.5, 1.0, 0.5):
        wall = float(rng.uniform(-1, 3))
        drawn.append((wall + rng.uniform(-2, 0.3, size=6), rng.uniform(-1, 1, size=6), wall, a_max))
    return [fixed, *drawn]


register_function(
    "08.2", "Write braking_barrier_1d(p, v, wall, a_max): for a wall at p = wall (free for p < wall), the distance "
            "to the wall left at the point where braking at full input a_max stops (one value per state).",
    solution=_braking_barrier_1d, reference=_library_wall_barrier, cases=_braking_cases,
    hint="Braking at a_max from speed v stops after v^2 / (2 a_max), in the direction of v: at p + v |v| / (2 a_max). "
         "Only a speed toward the wall (v > 0) uses up distance; moving away, the stopping point lies behind you and "
         "the nearest point of the braking path is where you are: take the smaller of the two distances.",
    explanation="h_b = min(h(p), h(p + v|v| / (2 a_max))) = (wall - p) - max(v, 0)^2 / (2 a_max). Its rate contains "
                "the input (relative degree 1): braking at full input keeps the stopping point where it is, so "
                "h_b(x_k+1) >= h_b(x_k) >= (1 - gamma) h_b(x_k) wherever h_b >= 0, and {h_b >= 0} is forward "
                "invariant. barriers.braking_barrier is the same on the smoothed distance of a box; in 2-D it must "
                "be the least distance along the whole braking path (a corner can come closer than either end).",
    wrong=(lambda p, v, wall, a_max=0.5: wall - p,
           lambda p, v, wall, a_max=0.5: wall - p - v**2 / (2 * a_max),
           lambda p, v, wall, a_max=0.5: wall - p - np.maximum(v, 0) ** 2 / a_max),
    describe=lambda case: f"wall = {case[2]:.2f}, a_max = {case[3]:g}, p = {np.round(case[0], 2).tolist()}, "
                          f"v = {np.round(case[1], 2).tolist()}",
)
