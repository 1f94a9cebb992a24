"""Notebook 08's exercises: a receding horizon on one axis and the discrete-time barrier condition
(Build it), how cautious a barrier's gamma is, room in the plan for a moving obstacle, and whose fault
a failure is (the clairvoyant check)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .. import barriers, clairvoyant, mpc, scenarios
from . import one_of, register, register_function

#: the gammas of exercise 08.4: the boundary (least distance 0) lies near 0.13, and each option is
#: at least 0.15 m from it (0.03: +0.15 m, 0.2: -0.26 m; tests/test_lessons_07_08.py checks it)
GAMMAS = (0.01, 0.03, 0.2, 0.3, 0.6)


def _least_distances() -> dict[float, float]:
    """The greedy agent's least distance to O (1 m left of it at rest, the plain distance as barrier)
    for each of ``GAMMAS`` (``barriers.greedy_approach``: a few milliseconds each)."""
    sc = scenarios.get("either_or")
    return {g: barriers.greedy_approach(sc, g, obstacle="O", gap=1.0).min_distance for g in GAMMAS}


def _largest_safe_gamma() -> float:
    """The largest of ``GAMMAS`` whose greedy agent keeps a positive least distance from O."""
    return max(g for g, least in _least_distances().items() if least > 0)


def _same_gamma(answer, key) -> bool:
    value = float(answer)
    if not any(abs(value - g) < 1e-9 for g in GAMMAS):
        raise ValueError(f"answer one of {', '.join(f'{g:g}' for g in GAMMAS)}")
    return abs(value - float(key)) < 1e-9


register(
    "08.4", "Of gamma = 0.01, 0.03, 0.2, 0.3, 0.6: the largest that keeps the greedy agent (1 m from O, at rest, "
            "the plain distance as barrier) outside O over its 6 s?",
    key=_largest_safe_gamma, compare=_same_gamma,
    hint="Look at the least distance (min_distance) of barriers.greedy_approach for each gamma, with the gap of the "
         "figure (1 m). Does it fall smoothly with gamma, or jump once the agent arrives too fast to brake?",
    explanation="0.03: its least distance is +0.15 m, and at 0.2 it is already -0.26 m (0.1, in the figure, keeps "
                "out by only 3 mm). The condition looks one step ahead only: a larger gamma lets the agent arrive "
                "faster, and from some speed on no input in |u| <= 0.5 keeps h(x_k+1) >= (1 - gamma) h(x_k), so the "
                "agent crosses into O. Caution costs time: a small gamma slows every approach, and every detour.",
    wrong=(0.2, 0.3, 0.01),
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
                "spec fails (rho about -0.17). The plan made around O grown by 1 m leaves room for the detour and "
                "meets the spec: a missed deadline, not a contact, and room in the plan is the cure.",
    wrong=("meets the spec", "contact with O"),
)


@lru_cache(maxsize=1)
def _clairvoyant_avoidable() -> bool:
    """Whether the clairvoyant control (one NLP, the true motion known) keeps out of O for 08.3's motion."""
    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    return bool(clairvoyant.avoidable(sc, case.plan(), {case.obstacle: heading_motion()}, dt=0.1,
                                      duration=case.T).avoidable)


BLAME = ("the controller", "the plan", "no one", "nothing failed")


def _blame() -> str:
    """What 08.3's outcome blames, given the clairvoyant check: no avoiding control -> no one; contact that a
    control could avoid -> the controller; kept out but missed the spec -> the plan; else nothing failed."""
    if not _clairvoyant_avoidable():
        return "no one"
    return {"contact with O": "the controller", OUTCOMES[2]: "the plan"}.get(_paper_plan_outcome(), "nothing failed")


register(
    "08.5", "For the motion of 08.3, combining the clairvoyant check with 08.3's outcome: what does the outcome "
            "blame, 'the controller', 'the plan', 'no one' or 'nothing failed'?",
    key=_blame, compare=one_of(*BLAME),
    hint="Look at what the clairvoyant check asks (keeping out of O, not meeting the spec) and at its answer "
         "(.avoidable, .min_clearance); then at which part of the promise 08.3's run broke, contact or the spec.",
    explanation="the plan: knowing the motion in advance, some control keeps out of O (the certificate's clearance "
                "is positive), and the MPC kept out too; what failed in 08.3 is the spec's deadline, which the "
                "clairvoyant check does not ask about. So this is not a safety failure of the controller: the plan "
                "left no room for the detour, and the plan made around O grown by 1 m, which leaves that room, "
                "meets the spec.",
    wrong=("the controller", "no one", "nothing failed"),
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


# Build it: the discrete-time barrier condition (08.2) --------------------------------------------

def _barrier_holds(h, x_k, x_next, gamma):
    """A teacher's answer to 08.2."""
    return h(x_next) >= (1 - gamma) * h(x_k)


def wall_distance(x):
    """The plain distance of one axis to a wall at p = 1 (the agent at p < 1): ``1 - p``."""
    return 1.0 - np.asarray(x)[..., 0]


def wall_braking(x):
    """The braking barrier of one axis for the wall at p = 1: the smaller of ``1 - p`` and ``1 - p``
    at the point where braking at 0.5 m/s^2 stops (``p + v |v| / (2 * 0.5)``)."""
    x = np.asarray(x)
    p, v = x[..., 0], x[..., 1]
    return np.minimum(1.0 - p, 1.0 - (p + v * np.abs(v) / (2 * 0.5)))


def _box_barrier(x):
    """The library's barrier for scenario 1's O (``barriers.barrier``), on states ``(p_x, p_y, v_x, v_y)``."""
    sc = scenarios.get("either_or")
    box = sc.regions["O"]
    return barriers.barrier(box.lo, box.hi, np.asarray(x)[..., :2].T, barriers.barrier_sharpness(sc))


def _barrier_cases() -> list[tuple]:
    """Five states per case, one step of the double integrator apart (random inputs), some inside the
    obstacle, for the three barriers; gamma drawn in [0.05, 1]."""
    rng = np.random.default_rng(507)
    cases = []
    for h, low, high in ((wall_distance, (0.0, -1.0), (1.5, 1.0)), (wall_braking, (0.0, -1.0), (1.5, 1.0)),
                         (_box_barrier, (2.0, 4.0, -1.0, -1.0), (6.0, 8.0, 1.0, 1.0))):
        for _ in range(2):
            x_k = rng.uniform(low, high, size=(5, len(low)))
            half = len(low) // 2
            u = rng.uniform(-0.5, 0.5, size=(5, half))
            x_next = np.concatenate([x_k[:, :half] + 0.1 * x_k[:, half:] + 0.005 * u, x_k[:, half:] + 0.1 * u], axis=1)
            cases.append((h, x_k, x_next, float(rng.uniform(0.05, 1.0))))
    return cases


register_function(
    "08.2", "Write barrier_holds(h, x_k, x_next, gamma): whether the discrete-time barrier condition holds for the "
            "barrier function h (elementwise over stacked states).",
    solution=_barrier_holds, reference=barriers.condition_holds, cases=_barrier_cases,
    hint="The condition lets h shrink by at most the fraction gamma per step: h at the next state must be at least "
         "(1 - gamma) times h at this one. Which of the two values does (1 - gamma) multiply, and which way does "
         "the inequality point when h > 0 means safe?",
    explanation="h(x_next) >= (1 - gamma) h(x_k): outside (h > 0) the value may fall by at most the fraction gamma "
                "per step, so h_k >= (1 - gamma)^k h_0 > 0 as long as some input meets it; inside (h < 0) it asks the "
                "value to come back up by that fraction. The MPC imposes exactly this at every prediction step "
                "(barriers.condition_margin, eq. (mpc_cbf_single)).",
    wrong=(lambda h, x_k, x_next, gamma: (1 - gamma) * h(x_next) >= h(x_k),
           lambda h, x_k, x_next, gamma: -h(x_next) >= (1 - gamma) * -h(x_k),
           lambda h, x_k, x_next, gamma: h(x_next) >= gamma * h(x_k)),
    describe=lambda case: f"h = {case[0].__name__}, gamma = {case[3]:.2f}, {len(case[1])} states",
)
