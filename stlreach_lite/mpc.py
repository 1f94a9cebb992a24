r"""Local planning and control: MPC with discrete-time barrier constraints (section 3.3.2).

The MPC of eq. (mpc_single), solved with CasADi (ipopt) at every sample ``k`` of period ``dt``:

.. math::

    \min_{\mathbf u}\; \|x_{N|k} - \bar x_{N|k}\|_P^2
        + \sum_{l=0}^{N-1} \|x_{l|k} - \bar x_{l|k}\|_Q^2 + \|u_{l|k} - u_{l-1|k}\|_R^2

subject to eq. (mpc_init_single) ``x_{0|k} = x_k``; eq. (mpc_dyn_single) the exact zero-order-hold
discretisation of ``p' = v, v' = u`` at ``dt`` (:func:`~stlreach_lite.dynamics.zoh_discretisation`);
eq. (mpc_const_single) the scenario's state and input bounds; eq. (mpc_terminal_single) the
terminal set ``Gamma = {x : p_i + v_i |v_i| / (2 a_max) in [p_min, p_max]}``, the states that can
brake to rest inside the map (rest is then kept with ``u = 0``, so ``Gamma`` is control invariant
for the bounds); and eq. (mpc_cbf_single) one discrete-time barrier constraint per obstacle ``j``
and prediction step (Zeng et al. 2021),

.. math::  h^j(x_{l+1|k}) \ge (1 - \gamma)\, h^j(x_{l|k}), \qquad 0 < \gamma \le 1 .

``u_{-1|k}`` is the input applied at the previous sample, and ``\bar x`` is the MILP plan's own
continuous trajectory (its inputs held over each of its steps) sampled at the MPC's ``dt``.

**The smooth shape around a box obstacle.** ``h^j`` is a log-sum-exp smoothing of the box's
L-infinity signed distance ``max_i d_i(p)`` (the four face distances ``d_i``, positive outside),

.. math::  h^j(p) = \tfrac1\kappa \log \textstyle\sum_{i=1}^4 e^{\kappa d_i(p)} - \tfrac{\ln 4}{\kappa}
           \;\le\; \max_i d_i(p),

so ``h^j >= 0`` implies being outside the box: the excluded set ``{h^j < 0}`` is a convex rounded
box that contains the obstacle and reaches at most ``ln 4 / kappa`` (the ``margin``) beyond its faces.
It is smooth (ipopt needs gradients) and, unlike an ellipse, stays tight around long walls.

**Moving obstacles.** A :class:`Motion` translates a region over time. The plan does not know about
it; the controller sees each obstacle's current position and velocity at every sample and predicts
it at constant velocity over its horizon. The plant is simulated with the exact continuous dynamics
(the input held over ``[k dt, (k+1) dt)``), and the clearance is checked on ``substeps`` points per
sample interval, not only at the samples.

**Recovery.** If the barrier-constrained problem has no solution (ipopt reports infeasibility or does
not converge), the step solves it again with the least restrictive barrier, softened:
``h^j(x_{l+1|k}) + s_l^j \ge 0`` (``gamma = 1``: outside the shape at every predicted sample),
``s \ge 0``, with ``slack_weight * sum(s + s^2)`` added to the cost (an exact penalty: no slack
when some prediction keeps out), and records the largest slack. If that fails too: inside a
keep-out region the step accelerates out by the nearest face (the shortest way out); elsewhere it
applies the next input of the previous solution (shifted by one step) while one remains, and
otherwise brakes (``u = -clip(v / dt, a_max)``). Every such step is recorded in
:attr:`Run.events`, tagged ``relaxed``, ``escape``, ``shifted`` or ``braking``. A run never raises
for an infeasible step.

**Replanning** (``mpc_cbf``). At each of the plan's own samples, if the agent is more than
``Settings.replan_error`` from the reference, the MILP plans the rest of the mission from where the
agent is (:func:`stlreach_lite.milp.plan` with ``executed``: the states visited so far stay fixed, so
the obligations already met count), with each moving region where it was at the executed samples
and held where it is now afterwards. The new plan's trajectory replaces the reference from then on.
If the MILP finds no plan with ``rho >= 0`` the mission cannot be completed as far as it can tell:
the step says so and the controller keeps the plan it had (a negative-margin plan gives up on part
of the spec, where tracking the old one may still recover). At most ``Settings.max_replans`` per run.
Each is recorded in :attr:`Run.events` (``replanned`` or ``replan failed``) and the plans in
:attr:`Run.replans`.

**Acting on an alarm** (``alarm=``, beyond the paper). A runtime monitor
(:func:`stlreach_lite.monitor.alarm`) is asked at every sample whether what remains of the mission is
*certified infeasible*. On its first alarm the MILP replans the rest at the plan's next sample, as
above; if it finds no plan with ``rho >= 0`` either (or no plan sample is left, or the plan's step is
no multiple of ``dt``), the run aborts: the reference becomes the point where full braking stops, at
rest, and the controller (with its barriers, for ``mpc_cbf``) brakes there and holds, for the rest
of the run. Each is an event: ``alarm``, then ``replanned`` or ``abort``.

**A mission longer than the plan** (``mission=``): a replan first asks for a plan that ends when the
old one did (keeping the slack), then for one that ends at the mission's deadline.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from . import stl
from .barriers import barrier, barrier_sharpness, condition_margin
from .dynamics import braking_path, plant_step, stopping_point, zoh_discretisation
from .scenarios import Scenario

CONTROLLERS = ("mpc_cbf", "mpc", "open_loop")
#: the events of a step whose barrier problem had no solution, by how the controller recovered (module docstring)
RECOVERY_EVENTS = ("relaxed", "shifted", "escape", "braking")


# --------------------------------------------------------------------------------------------
# Moving regions


@dataclass(frozen=True)
class Motion:
    """A region displaced by ``initial`` (m) at ``t = 0``, then translating at ``velocity`` (m/s) from
    ``start`` for ``duration`` seconds, and still otherwise."""

    velocity: tuple[float, float]
    start: float = 0.0
    duration: float = math.inf
    initial: tuple[float, float] = (0.0, 0.0)

    def offset(self, t) -> np.ndarray:
        """The translation at times ``t`` (shape ``(len(t), 2)``)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        moving = np.clip(t - self.start, 0.0, self.duration)
        velocity = np.asarray(self.velocity, dtype=float)
        return np.asarray(self.initial, dtype=float)[None, :] + moving[:, None] * velocity[None, :]

    def velocity_at(self, t: float) -> np.ndarray:
        if self.start <= t < self.start + self.duration:
            return np.asarray(self.velocity, dtype=float)
        return np.zeros(2)

    def describe(self) -> str:
        speed = float(np.hypot(*self.velocity))
        heading = math.degrees(math.atan2(self.velocity[1], self.velocity[0]))
        end = "" if math.isinf(self.duration) else f" for {self.duration:g} s"
        shifted = f"shifted by ({self.initial[0]:g}, {self.initial[1]:g}) m, " if any(self.initial) else ""
        return f"{shifted}{speed:.2f} m/s heading {heading:.0f} deg from t = {self.start:g} s{end}"


@dataclass(frozen=True)
class Case:
    """A runtime-assurance experiment: a scenario, the plan's horizon ``T``, start, and how an obstacle
    moves. ``deadline`` (default ``T``) is the mission's when it allows more time than the plan takes;
    ``speed_limit`` (default the scenario's) is the ``|v_i|`` the plan and the MPC keep to."""

    scenario: str
    T: float
    x0: tuple[float, ...]
    obstacle: str
    motion: Motion
    plan_dt: float = 1.0
    deadline: float | None = None
    speed_limit: float | None = None

    @property
    def mission_T(self) -> float:
        """The mission's horizon: what a monitor watches (``sc.spec(case.mission_T)``)."""
        return self.T if self.deadline is None else self.deadline

    def controlled(self) -> Scenario:
        """The scenario the plan is made and the MPC runs on: the case's, with ``|v_i| <=
        speed_limit`` when one is set (the map and the spec are the same)."""
        import dataclasses

        from . import scenarios

        sc = scenarios.get(self.scenario)
        if self.speed_limit is None:
            return sc
        lo, hi = (np.array(b, dtype=float) for b in sc.state_bounds)
        if not 0 < self.speed_limit <= hi[2:].min():
            raise ValueError(f"the case's speed limit must lie in (0, {hi[2:].min():g}], got {self.speed_limit}")
        lo[2:], hi[2:] = -self.speed_limit, self.speed_limit
        return dataclasses.replace(sc, state_bounds=(lo, hi))

    def plan(self, margin: float = 0.0):
        """The MILP plan of the case (the paper's), or one made around ``obstacle`` grown by ``margin``
        metres (:meth:`~stlreach_lite.scenarios.Scenario.grown`), on the map as it is at ``t = 0`` (the
        obstacle displaced by its motion's ``initial``); execute either on :meth:`controlled`."""
        from . import milp

        planning = self.controlled()
        if any(self.motion.initial):
            planning = planning.moved({self.obstacle: self.motion.initial})
        planning = planning.grown({self.obstacle: margin})
        return milp.plan(planning, planning.spec(self.T), x0=self.x0, dt=self.plan_dt)


#: Beyond the paper: the room a plan can keep around an obstacle that may start to move at 0.5 m/s.
#: An agent closing on it at 0.5 m/s when it starts toward the agent at 0.5 m/s closes 1 m more,
#: relative to it, while braking at 0.5 m/s^2 ((0.5 + 0.5)^2 / (2 * 0.5)) before moving away as fast.
MOVING_OBSTACLE_MARGIN = 1.0

#: Section 4.2's runtime assurance (Fig. 1 right): obstacle O moves downward during the mission.
#: The paper says T = 10; there every feasible start lies within about a metre of T2 and no plan
#: passes near O, so a downward move cannot meet the plan. At T = 15 from (2, 2) the plan passes
#: under O between t = 2 and 4.3 s, 1.4 to 2.5 m below it, and O moving down 1.5 m (0.5 m/s for 3 s)
#: lands on it.
RUNTIME_ASSURANCE = Case("either_or", 15.0, (2.0, 2.0, 0.0, 0.0), "O", Motion((0.0, -0.5), 0.0, 3.0))

#: Beyond the paper: the same start and motion of O, as the online monitor needs a run to be. A plan
#: that uses its whole horizon ends with a value near 0, and a state at the speed limit cannot be
#: certified by much: the state bounds are a constraint of every stage, so at ``|v_i| = v`` the value
#: is at least ``v - 1``. A certificate below ``-delta(t)`` therefore needs ``1 - v > delta(t)``, and the
#: families' safe margins are 0.18 to 0.21 before 5 s. So the mission allows 20 s, the plan aims at
#: 17 s, and plan and MPC keep |v_i| <= 0.8 m/s (at 0.9 the families certify 75 % of the samples after
#: O stops, at 0.8 85 %; benchmarks/bench_monitor_slack.py has the HJ truth of each).
MONITORED = Case("either_or", 17.0, (2.0, 2.0, 0.0, 0.0), "O", Motion((0.0, -0.5), 0.0, 3.0), deadline=20.0,
                 speed_limit=0.8)


#: Beyond the paper: a run whose mission O makes infeasible, for the monitor's alarm. O starts 2 m
#: above its place in the map and, at 2 s, slides 2 m left in 2 s onto T1, which the plan (from
#: (1, 3), T1's dwell from 5 s) is heading for; by then T2 is too far to dwell in and still reach the
#: goal by the 20 s deadline at |v_i| <= 0.8.
ALARMED = Case("either_or", 17.0, (1.0, 3.0, 0.0, 0.0), "O", Motion((-1.0, 0.0), 2.0, 2.0, (0.0, 2.0)),
               deadline=20.0, speed_limit=0.8)


def random_motions(count: int, seed: int = 0, speed=(0.1, 0.5), start=(0.0, 5.0), duration=(2.0, 6.0)) -> list[Motion]:
    """Seeded obstacle motions: uniform speed, direction, start time and duration."""
    rng = np.random.default_rng(seed)
    motions = []
    for _ in range(count):
        s, heading = rng.uniform(*speed), rng.uniform(0, 2 * np.pi)
        motions.append(Motion((s * np.cos(heading), s * np.sin(heading)), float(rng.uniform(*start)),
                              float(rng.uniform(*duration))))
    return motions


# --------------------------------------------------------------------------------------------
# The controller


@dataclass(frozen=True)
class Settings:
    """MPC weights and barrier parameters. ``margin`` (m) is the smoothed shape's reach beyond a box
    (``kappa = ln 4 / margin``); ``None`` picks 1 % of the map's shorter side."""

    horizon_steps: int = 20
    q: tuple[float, ...] = (10.0, 10.0, 1.0, 1.0)
    r: tuple[float, ...] = (1.0, 1.0)
    terminal_scale: float = 10.0  # P = terminal_scale * Q
    gamma: float = 0.3
    margin: float | None = None
    max_iter: int = 100
    slack_weight: float = 1e3  # cost per metre of barrier relaxation (and per square metre)
    replan_error: float | None = 0.5  # m from the reference at a plan sample that triggers a replan; None: never
    max_replans: int = 5


class _Controller:
    """One ipopt problem per scenario, horizon and obstacle count, re-solved with new parameters."""

    def __init__(self, sc: Scenario, dt: float, settings: Settings, obstacles: list[str], use_barrier: bool,
                 relaxed: bool = False):
        import casadi as ca

        self.sc, self.dt, self.settings = sc, dt, settings
        self.obstacles = obstacles if use_barrier else []
        N, n, m = settings.horizon_steps, sc.state_dim, len(sc.input_limit)
        self.N, self.n, self.m = N, n, m
        A, B = zoh_discretisation(dt, m)
        lo, hi = sc.state_bounds
        u_hi = sc.input_limit
        u_lo = -u_hi
        self.kappa = barrier_sharpness(sc, settings.margin)

        X = ca.SX.sym("X", n, N + 1)
        U = ca.SX.sym("U", m, N)
        x_now = ca.SX.sym("x_now", n)
        u_prev = ca.SX.sym("u_prev", m)
        ref = ca.SX.sym("ref", n, N + 1)
        centres = ca.SX.sym("centres", 2, (N + 1) * max(len(self.obstacles), 1))
        Q, R = ca.diag(ca.DM(settings.q)), ca.diag(ca.DM(settings.r))
        P = settings.terminal_scale * Q

        cost = 0
        g, g_lo, g_hi = [X[:, 0] - x_now], [0.0] * n, [0.0] * n
        for k in range(N):
            e = X[:, k] - ref[:, k]
            du = U[:, k] - (u_prev if k == 0 else U[:, k - 1])
            cost += ca.mtimes([e.T, Q, e]) + ca.mtimes([du.T, R, du])
            g.append(X[:, k + 1] - (ca.mtimes(ca.DM(A), X[:, k]) + ca.mtimes(ca.DM(B), U[:, k])))
            g_lo += [0.0] * n
            g_hi += [0.0] * n
        e = X[:, N] - ref[:, N]
        cost += ca.mtimes([e.T, P, e])
        # terminal set: able to brake to rest inside the map
        for i in range(m):
            a_max = float(u_hi[i])
            stop = stopping_point(X[i, N], X[m + i, N], a_max)
            g.append(stop)
            g_lo.append(float(lo[i]))
            g_hi.append(float(hi[i]))
        n_slack = N * len(self.obstacles) if relaxed else 0
        S = ca.SX.sym("S", n_slack)
        for j, name in enumerate(self.obstacles):
            box = sc.regions[name]
            half = box.size / 2
            for k in range(N):
                c0, c1 = centres[:, j * (N + 1) + k], centres[:, j * (N + 1) + k + 1]
                h0 = barrier(c0 - half, c0 + half, X[:2, k], self.kappa, ca)
                h1 = barrier(c1 - half, c1 + half, X[:2, k + 1], self.kappa, ca)
                if relaxed:  # the least restrictive barrier (gamma = 1: outside at every sample), softened
                    g.append(h1 + S[j * N + k])
                else:
                    g.append(condition_margin(h0, h1, settings.gamma))
                g_lo.append(0.0)
                g_hi.append(math.inf)
        if relaxed:
            cost += settings.slack_weight * (ca.sum1(S) + ca.sumsqr(S))

        self.n_slack = n_slack
        self.w_lo = np.concatenate([np.tile(lo, N + 1), np.tile(u_lo, N), np.zeros(n_slack)])
        self.w_hi = np.concatenate([np.tile(hi, N + 1), np.tile(u_hi, N), np.full(n_slack, math.inf)])
        self.g_lo, self.g_hi = np.array(g_lo), np.array(g_hi)
        w = ca.vertcat(ca.vec(X), ca.vec(U), S)
        params = ca.vertcat(x_now, u_prev, ca.vec(ref), ca.vec(centres))
        self.n_centres = centres.numel()
        options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                   "ipopt.max_iter": settings.max_iter * (3 if relaxed else 1), "ipopt.tol": 1e-6,
                   "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-3}
        self.solver = ca.nlpsol("mpc", "ipopt", {"x": w, "f": cost, "g": ca.vertcat(*g), "p": params}, options)
        self.warm: dict | None = None

    def solve(self, x_now, u_prev, ref, centres) -> tuple[np.ndarray | None, np.ndarray | None, str]:
        """``(X, U, status)``; ``X`` and ``U`` are ``None`` when ipopt found no solution. A relaxed
        controller's largest slack is :attr:`last_slack` afterwards."""
        N, n, m = self.N, self.n, self.m
        params = np.concatenate([x_now, u_prev, ref.ravel(), centres.ravel() if centres.size else
                                 np.zeros(self.n_centres)])
        if self.warm is None:
            guess = np.concatenate([ref.ravel(), np.zeros(N * m + self.n_slack)])
            args = {"x0": guess}
        else:
            args = self.warm
        sol = self.solver(p=params, lbx=self.w_lo, ubx=self.w_hi, lbg=self.g_lo, ubg=self.g_hi, **args)
        status = self.solver.stats()["return_status"]
        if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            self.warm = None
            return None, None, status
        w = np.asarray(sol["x"]).ravel()
        X = w[: n * (N + 1)].reshape(N + 1, n)
        U = w[n * (N + 1): n * (N + 1) + N * m].reshape(N, m)
        slack = w[n * (N + 1) + N * m:]
        self.last_slack = float(slack.max()) if slack.size else 0.0
        # shift the solution by one step for the next warm start
        X_next = np.vstack([X[1:], X[-1:]])
        U_next = np.vstack([U[1:], U[-1:]])
        self.warm = {"x0": np.concatenate([X_next.ravel(), U_next.ravel(), slack]),
                     "lam_x0": np.asarray(sol["lam_x"]).ravel(), "lam_g0": np.asarray(sol["lam_g"]).ravel()}
        return X, U, status


@dataclass(frozen=True)
class _OneAxis:
    """A stand-in scenario for :class:`_Controller` on one axis: ``x = (p, v)``, ``|u| <= a_max``, and
    state bounds wide enough never to bind (so the terminal set does not either)."""

    a_max: float
    state_dim: int = 2

    @property
    def input_limit(self) -> np.ndarray:
        return np.array([self.a_max])

    @property
    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([-1e6, -1e6]), np.array([1e6, 1e6])


def receding_horizon_1d(x0, p_target: float, steps: int, horizon_steps: int = 10, dt: float = 0.1,
                        a_max: float = 0.5, predictions: list | None = None) -> np.ndarray:
    r"""The receding horizon of eq. (mpc_single) on one axis of the double integrator, without
    obstacles: at every sample ``k`` the library's controller (:class:`_Controller`, the one
    :func:`simulate` runs, with :class:`Settings`' weights) solves

    .. math::  \min_{u_{0|k}, \dots, u_{N-1|k}}\; \|x_{N|k} - \bar x\|_P^2 + \sum_{l=0}^{N-1}
               \|x_{l|k} - \bar x\|_Q^2 + (u_{l|k} - u_{l-1|k})^2
               \quad\text{s.t.}\quad x_{0|k} = x_k,\; x_{l+1|k} = A_d x_{l|k} + B_d u_{l|k},\;
               |u_{l|k}| \le a_{max}

    with ``bar x = (p_target, 0)``, ``Q = diag(10, 1)``, ``P = 10 Q``, ``N = horizon_steps``, the exact
    zero-order-hold model (:func:`~stlreach_lite.dynamics.zoh_discretisation`) and ``u_{-1|k}`` the input
    applied at ``k - 1`` (0 at the start); applies the first input ``u_{0|k}``, steps the model, and
    solves again from the new state. Returns the ``steps + 1`` closed-loop states ``(p, v)``; each
    solve's predicted states ``x_{0|k}, ..., x_{N|k}`` are appended to ``predictions`` if a list is
    given. (The state bounds and the terminal set of the full controller are left wide enough never
    to bind.)"""
    settings = Settings(horizon_steps=horizon_steps, q=(10.0, 1.0), r=(1.0,), margin=1.0)
    controller = _Controller(_OneAxis(float(a_max)), dt, settings, [], use_barrier=False)
    A, B = zoh_discretisation(dt, 1)
    reference = np.tile([float(p_target), 0.0], (horizon_steps + 1, 1))
    x, u_prev = np.asarray(x0, dtype=float), np.zeros(1)
    states = [x]
    for _ in range(steps):
        predicted, inputs, status = controller.solve(x, u_prev, reference, np.zeros((2, 0)))
        if inputs is None:
            raise RuntimeError(f"ipopt found no solution on one axis from {x}: {status}")
        if predictions is not None:
            predictions.append(predicted)
        u_prev = inputs[0]
        x = A @ x + B @ u_prev
        states.append(x)
    return np.array(states)


# --------------------------------------------------------------------------------------------
# Closed loop


@dataclass
class Run:
    """A closed-loop (or open-loop) execution. ``states[k]`` is the state at ``times[k] = k dt``."""

    controller: str
    times: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    reference: np.ndarray
    dt: float
    rho: float
    min_clearance: float
    clearance: np.ndarray  # per sample interval: the smallest L-inf distance to any obstacle over its substeps
    step_seconds: np.ndarray
    events: list[tuple[float, str]] = field(default_factory=list)
    obstacle_offsets: dict[str, np.ndarray] = field(default_factory=dict)
    spec: str = ""
    replans: list[tuple[float, object]] = field(default_factory=list)  # (time, milp.Plan) of each replan

    @property
    def collided(self) -> bool:
        return self.min_clearance <= 0.0

    @property
    def unsolved_steps(self) -> list[tuple[float, str]]:
        """The events of the steps at which the barrier problem had no solution and the recovery acted
        (:data:`RECOVERY_EVENTS`)."""
        return [(t, text) for t, text in self.events if text.split(":")[0] in RECOVERY_EVENTS]

    @property
    def success(self) -> bool:
        """No collision (checked between samples too) and the spec satisfied with the obstacles where they were."""
        return not self.collided and self.rho >= 0.0

    def __repr__(self) -> str:
        timing = ""
        if self.step_seconds.size:
            ms = 1e3 * self.step_seconds
            timing = f", step median {np.median(ms):.1f} ms max {ms.max():.1f} ms"
        return (f"Run({self.controller}, rho={self.rho:+.3f}, min clearance {self.min_clearance:+.3f} m, "
                f"{'success' if self.success else 'FAILED'}, {len(self.events)} events{timing})")


def simulate(sc: Scenario, plan, obstacles: Mapping[str, Motion] | None = None, dt: float = 0.1, *,
             controller: str = "mpc_cbf", settings: Settings | None = None, duration: float | None = None,
             substeps: int = 10, alarm=None, mission: str | None = None, progress: bool = True) -> Run:
    """Execute ``plan`` in closed loop with the MPC (``mpc_cbf``: with barrier constraints; ``mpc``:
    tracking only), or open loop (``open_loop``: the plan's inputs, as the MILP computed them).

    ``obstacles`` maps obstacle region names to their :class:`Motion` (regions not named stay put).
    ``mission`` (default the plan's spec) is the spec the run must meet: its robustness, what a replan
    plans for (to its horizon), and ``duration``'s default. A mission longer than the plan brakes to
    rest after the plan ends instead of coasting. The executed trajectory's robustness is evaluated
    at ``dt`` with every moving region where it actually was at each sample. ``alarm(times, states,
    offsets)`` (:func:`stlreach_lite.monitor.alarm`): the runtime assurance acts on its first alarm
    (module docstring).
    """
    from tqdm.auto import tqdm

    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; use one of {', '.join(CONTROLLERS)}")
    stl.check_dt(dt)
    if sc.dynamics != "double_integrator":
        raise ValueError(f"the MPC is written for the double integrator; scenario {sc.name} is {sc.dynamics}")
    if not plan.feasible:
        raise ValueError(f"there is no plan to track: the MILP returned {plan.status}")
    spec = stl.parse(plan.spec if mission is None else str(mission), sc.regions)
    obstacles = dict(obstacles or {})
    names = sc.obstacles
    for name in obstacles:
        if name not in names:
            raise ValueError(f"{name!r} is not an obstacle of the spec; its obstacles are {', '.join(names) or 'none'}")
    settings = settings or Settings()
    duration = spec.horizon() if duration is None else float(duration)
    steps = int(round(duration / dt))
    times = np.arange(steps + 1) * dt
    N = settings.horizon_steps
    still = Motion((0.0, 0.0))
    motions = {name: obstacles.get(name, still) for name in names}
    offsets = {name: motion.offset(times) for name, motion in motions.items()}
    ref = plan.path(np.arange(steps + N + 1) * dt)
    plan_steps = int(round(spec.horizon() / plan.dt)) + 1  # the plan samples a replan spans
    if plan_steps > len(plan.states):  # a longer mission: brake to rest after the plan, do not coast on
        ends = np.arange(steps + N + 1) * dt > plan.times[-1]
        ref[ends] = braking_path(plan.states[-1], np.arange(steps + N + 1)[ends] * dt - plan.times[-1],
                                 sc.input_limit)
    ctrl = relaxed = None
    if controller != "open_loop":
        ctrl = _Controller(sc, float(dt), settings, names, use_barrier=controller == "mpc_cbf")
    if controller == "mpc_cbf" and names:
        relaxed = _Controller(sc, float(dt), settings, names, use_barrier=True, relaxed=True)
    u_hi = sc.input_limit
    u_lo, m = -u_hi, len(u_hi)
    x = np.asarray(plan.states[0], dtype=float)
    states, inputs, seconds, events = [x], [], [], []
    clearance = np.empty(steps)
    u_prev = np.zeros(m)
    spare: np.ndarray | None = None  # the previous solution's remaining inputs, for the fallback
    tau = np.linspace(0.0, dt, substeps + 1)
    replans: list[tuple[float, object]] = []
    ratio = plan.dt / dt
    samples_per_step = int(round(ratio)) if abs(ratio - round(ratio)) < 1e-9 else 0  # 0: no replanning
    can_replan = controller == "mpc_cbf" and settings.replan_error is not None and samples_per_step > 0
    alarmed = respond = aborted = False

    def replan(k: int, t: float, error: float):
        """The MILP from the agent's state at sample ``k``, recorded, and followed if it found a plan."""
        new_plan, text = _replan(sc, spec, plan, np.array(states[::samples_per_step]), offsets, k, samples_per_step,
                                 error, plan_steps)
        replans.append((t, new_plan))
        if new_plan.feasible:
            ref[k:] = new_plan.path(np.arange(k, len(ref)) * dt)
        return new_plan, text

    for k in tqdm(range(steps), desc=f"{sc.name} {controller}", unit="step", disable=not progress, leave=False):
        t = k * dt
        if alarm is not None and not alarmed and ctrl is not None:
            reason = alarm(times[: k + 1], np.array(states), {name: o[: k + 1] for name, o in offsets.items()})
            if reason:
                alarmed = respond = True
                events.append((t, f"alarm: {reason}"))
        if respond and (samples_per_step == 0 or k % samples_per_step == 0):  # at the plan's next sample
            respond = False
            new_plan = None
            why = "no plan step is left to replan" if samples_per_step else "the plan's step is no multiple of dt"
            if samples_per_step and k // samples_per_step < plan_steps - 1:
                new_plan, text = replan(k, t, float(np.linalg.norm(x[:m] - ref[k, :m])))
                why = f"the MILP finds no plan for the rest either ({new_plan.status})"
            if new_plan is not None and new_plan.feasible:
                events.append((t, text))
            else:
                aborted = True
                lo, hi = sc.state_bounds
                stop = np.clip(stopping_point(x[:m], x[m:], sc.input_limit), lo[:m], hi[:m])
                ref[k:] = np.concatenate([stop, np.zeros(m)])
                events.append((t, f"abort: {why}; braking to rest at ({stop[0]:.2f}, {stop[1]:.2f}) and holding"))
        at_plan_sample = (can_replan and not aborted and k and k % samples_per_step == 0
                          and k // samples_per_step < plan_steps - 1 and len(replans) < settings.max_replans)
        error = float(np.linalg.norm(x[:m] - ref[k, :m])) if at_plan_sample else 0.0
        if at_plan_sample and error > settings.replan_error:
            events.append((t, replan(k, t, error)[1]))
        if ctrl is None:
            u = reference_input(plan, t)
        else:
            centres = np.zeros((0, 2))
            if ctrl.obstacles:
                ahead = np.arange(N + 1) * dt
                # what the controller sees now, extrapolated at constant velocity over its horizon
                centres = np.vstack([sc.regions[name].center + offsets[name][k]
                                     + np.outer(ahead, motions[name].velocity_at(t)) for name in ctrl.obstacles])
            start = time.perf_counter()
            _, U, status = ctrl.solve(x, u_prev, ref[k : k + N + 1], centres)
            if U is None and relaxed is not None:
                _, U, relaxed_status = relaxed.solve(x, u_prev, ref[k : k + N + 1], centres)
                if U is not None:
                    events.append((t, f"relaxed: ipopt {status}; barrier relaxed by at most {relaxed.last_slack:.3g}"))
                status = f"{status}, relaxed {relaxed_status}"
            seconds.append(time.perf_counter() - start)
            inside = [] if U is not None else [name for name in names
                                                 if sc.regions[name].shifted(offsets[name][k]).contains(x[:2])]
            if U is not None:
                u, spare = U[0], U[1:]
            elif inside:
                u = _escape_input(sc.regions[inside[0]].shifted(offsets[inside[0]][k]), x, dt, u_lo, u_hi)
                events.append((t, f"escape: ipopt {status}; inside {inside[0]}, leaving by its nearest face"))
            elif spare is not None and len(spare):
                u, spare = spare[0], spare[1:]
                events.append((t, f"shifted: ipopt {status}; applied the shifted previous solution"))
            else:
                u = np.clip(-x[m:] / dt, u_lo, u_hi)
                events.append((t, f"braking: ipopt {status}; no previous solution left"))
        u = np.clip(u, u_lo, u_hi)
        fine = plant_step(x, u, tau)
        fine_times = t + tau
        clearance[k] = min((float(sc.regions[name].value(fine[:, :2] - motions[name].offset(fine_times)).min())
                            for name in names), default=np.inf)
        x = fine[-1]
        states.append(x)
        inputs.append(u)
        u_prev = u
    states = np.array(states)
    rho = stl.robustness(spec, states, dt, region_offsets={n_: o for n_, o in offsets.items() if np.any(o)})
    return Run(controller, times, states, np.array(inputs), ref[: steps + 1], float(dt), rho,
               float(clearance.min()) if steps else math.inf, clearance, np.array(seconds), events, offsets,
               str(spec), replans)


def plan_from(sc: Scenario, spec: stl.Formula | str, run: Run, t: float, plan_dt: float = 1.0):
    """Can ``spec`` still be met from where ``run`` is at ``t`` (a multiple of ``plan_dt``), with every
    moving region held where it is then? The MILP on ``sc`` (its bounds: the case's
    :meth:`Case.controlled` asks of this agent, the scenario of any agent) with the run so far fixed:
    the outside check of an alarm. A :class:`~stlreach_lite.milp.Plan`; ``feasible`` says."""
    from . import milp

    ratio, k = plan_dt / run.dt, t / plan_dt
    if abs(ratio - round(ratio)) > 1e-9 or abs(k - round(k)) > 1e-9 or not 0 <= t <= run.times[-1] + 1e-9:
        raise ValueError(f"t must be a multiple of plan_dt = {plan_dt:g} s within the run and plan_dt a multiple "
                         f"of the run's dt = {run.dt:g} s, got t = {t:g} s")
    every, k = int(round(ratio)), int(round(k))
    spec = stl.parse(spec, sc.regions) if isinstance(spec, str) else spec
    steps = stl.whole_steps(spec.horizon(), plan_dt) + 1
    return milp.plan(sc, spec, x0=run.states[0], dt=plan_dt, executed=run.states[: every * k + 1 : every],
                     region_offsets=_held_offsets(run.obstacle_offsets, every * k, every, steps))


def _held_offsets(offsets: dict[str, np.ndarray], k: int, every: int, steps: int) -> dict[str, np.ndarray]:
    """Each moving region's shift at the plan samples of a MILP over ``steps`` of them: where it was at
    the samples executed up to sample ``k`` (a plan sample, every ``every`` samples), then held where
    it is at ``k``. Regions that never moved are left out."""
    held = {}
    for name, shifts in offsets.items():
        seen = shifts[: k + 1 : every]
        held[name] = np.vstack([seen, np.repeat(shifts[k][None], steps - len(seen), axis=0)])
    return {name: o for name, o in held.items() if np.any(o)}


def _replan(sc: Scenario, spec: stl.Formula, plan, executed: np.ndarray, offsets: dict[str, np.ndarray], k: int,
            samples_per_step: int, error: float, steps: int):
    """The MILP for the rest of the mission from ``executed[-1]`` (module docstring, Replanning): first
    to the old plan's end, where the mission's deadline (``steps`` plan samples) is later, then to it."""
    from . import milp

    own = stl.parse(plan.spec, sc.regions)
    tries = [(f, n) for f, n in ((own, len(plan.states)), (spec, steps)) if n - 1 > k // samples_per_step]
    if len(tries) == 2 and (str(tries[0][0]), tries[0][1]) == (str(tries[1][0]), tries[1][1]):
        tries = tries[:1]  # the plan's own spec is the mission's
    for formula, horizon_steps in tries:
        options = dict(dt=plan.dt, horizon=(horizon_steps - 1) * plan.dt, model=plan.model, solver=plan.solver,
                       executed=executed, region_offsets=_held_offsets(offsets, k, samples_per_step, horizon_steps),
                       time_limit=10.0)
        new_plan = milp.plan(sc, formula, executed[0], **options)
        if new_plan.feasible:
            break
    if not new_plan.feasible:
        return new_plan, (f"replan failed: {error:.2f} m off the reference; MILP {new_plan.status} (no plan with "
                          "rho >= 0 for the rest of the mission from here), keeping the plan")
    return new_plan, f"replanned: {error:.2f} m off the reference; MILP {new_plan.status}, rho {new_plan.rho:+.3f}"


def reference_input(plan, t: float) -> np.ndarray:
    """The plan's input at time ``t`` (held over each of its steps; zero after it ends)."""
    k = int(t / plan.dt + 1e-9)
    return plan.inputs[k] if k < len(plan.inputs) else np.zeros(plan.inputs.shape[1])


def _escape_input(box, x: np.ndarray, dt: float, u_lo: np.ndarray, u_hi: np.ndarray) -> np.ndarray:
    """Full acceleration out of ``box`` through its nearest face; the other axis brakes."""
    m = len(u_lo)
    p, v = x[:m], x[m:]
    u = np.clip(-v / dt, u_lo, u_hi)
    faces = [(p[i] - box.lo[i], i, -1) for i in range(m)] + [(box.hi[i] - p[i], i, 1) for i in range(m)]
    _, axis, direction = min(faces)
    u[axis] = u_hi[axis] if direction > 0 else u_lo[axis]
    return u
