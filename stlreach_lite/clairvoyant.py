r"""Could any control have avoided the moving obstacle? A clairvoyant reference for the MPC's Monte Carlo.

The MPC (:mod:`stlreach_lite.mpc`) sees each obstacle where it is now and predicts it at constant
velocity. The clairvoyant reference knows every :class:`~stlreach_lite.mpc.Motion` in advance and
asks one question per motion: is there an input sequence, over the whole mission at the MPC's
sample period ``dt``, that keeps the agent out of every moving obstacle? It solves one long-horizon
NLP with CasADi (ipopt),

.. math::

    \min_{\mathbf u}\ \sum_{k} \|x_k - \bar x_k\|_Q^2 \quad\text{s.t.}\quad x_{k+1} = A x_k + B u_k,\;
    x_0 = \bar x_0,\; x_k \in \mathcal X,\; u_k \in \mathcal U,\;
    h^j\big(p_k - c^j(k\,dt)\big) \ge 0 \text{ for every obstacle } j,

with the exact zero-order-hold model, the plan's trajectory :math:`\bar x` as the reference (so the
answer stays near the mission), and :func:`barriers.barrier`'s smooth shape around each obstacle at its
true offset :math:`c^j(t)`. Contact only: the spec need not be satisfied.

ipopt is a local solver, so the answer is one-sided. A solution is checked by simulating its inputs
on the plant and measuring the clearance between samples; if the check passes, the motion is
**avoidable** (the inputs are the certificate). If no start (the plan's trajectory, then braking in
place) gives a checked solution, the motion is reported **no avoiding control found**: likely unavoidable,
not proven so.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .barriers import barrier, barrier_sharpness
from .dynamics import plant_step, zoh_discretisation
from .mpc import Motion, Settings
from .scenarios import Scenario


@dataclass(frozen=True)
class Avoidance:
    """The answer for one set of motions: ``avoidable`` is True with a certificate (``inputs``, whose
    executed trajectory keeps ``min_clearance > 0``), False when no start gave one."""

    avoidable: bool
    min_clearance: float
    inputs: np.ndarray | None
    states: np.ndarray | None
    status: str


def avoidable(sc: Scenario, plan, obstacles: Mapping[str, Motion], dt: float = 0.1, *,
              duration: float | None = None, settings: Settings | None = None, substeps: int = 10,
              start: tuple[float, np.ndarray] | None = None) -> Avoidance:
    """Whether some input sequence from the plan's start keeps out of every moving obstacle until
    ``duration``. ``start=(t0, x0)`` asks it from state ``x0`` at time ``t0`` instead (``t0`` a multiple of
    ``dt``): from where a controller was when an obstacle started to move, say, which tells a contact no
    control could have avoided once the motion was visible from one foresight would have avoided.
    The certificate's ``states`` and ``inputs`` then start at ``t0``."""
    import casadi as ca

    settings = settings or Settings()
    duration = float(plan.times[-1]) if duration is None else float(duration)
    t0, x0 = (0.0, plan.states[0]) if start is None else (float(start[0]), start[1])
    x0 = np.asarray(x0, dtype=float)
    N = int(round((duration - t0) / dt))
    n, m = sc.state_dim, len(sc.input_limit)
    A, B = zoh_discretisation(dt, m)
    lo, hi = sc.state_bounds
    u_hi = sc.input_limit
    u_lo = -u_hi
    kappa = barrier_sharpness(sc, settings.margin)
    times = t0 + np.arange(N + 1) * dt
    ref = plan.path(times)

    X = ca.SX.sym("X", n, N + 1)
    U = ca.SX.sym("U", m, N)
    Q = ca.diag(ca.DM(settings.q))
    cost, g, g_lo, g_hi = 0, [X[:, 0] - x0], [0.0] * n, [0.0] * n
    for k in range(N):
        e = X[:, k] - ref[k]
        cost += ca.mtimes([e.T, Q, e])
        g.append(X[:, k + 1] - (ca.mtimes(ca.DM(A), X[:, k]) + ca.mtimes(ca.DM(B), U[:, k])))
        g_lo += [0.0] * n
        g_hi += [0.0] * n
    for name, motion in obstacles.items():
        box = sc.regions[name]
        offsets = motion.offset(times)
        for k in range(1, N + 1):
            lo_k, hi_k = np.array(box.lo) + offsets[k], np.array(box.hi) + offsets[k]
            g.append(barrier(lo_k, hi_k, X[:2, k], kappa, ca))
            g_lo.append(0.0)
            g_hi.append(math.inf)
    solver = ca.nlpsol("clairvoyant", "ipopt", {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "f": cost,
                                                 "g": ca.vertcat(*g)},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 500})
    w_lo = np.concatenate([np.tile(lo, N + 1), np.tile(u_lo, N)])
    w_hi = np.concatenate([np.tile(hi, N + 1), np.tile(u_hi, N)])
    braking = np.tile(x0 * np.r_[np.ones(m), np.zeros(n - m)], (N + 1, 1))
    best = Avoidance(False, -math.inf, None, None, "no start tried")
    for guess in (ref, braking):
        sol = solver(x0=np.concatenate([guess.ravel(), np.zeros(N * m)]), lbx=w_lo, ubx=w_hi,
                     lbg=np.array(g_lo), ubg=np.array(g_hi))
        status = solver.stats()["return_status"]
        w = np.asarray(sol["x"]).ravel()
        inputs = np.clip(w[n * (N + 1):].reshape(N, m), u_lo, u_hi)
        states, clearance = _execute(sc, x0, inputs, dt, obstacles, substeps, t0)
        answer = Avoidance(clearance > 0, clearance, inputs, states, status)
        if answer.avoidable:
            return answer
        if clearance > best.min_clearance:
            best = answer
    return best


def _execute(sc: Scenario, x0: np.ndarray, inputs: np.ndarray, dt: float, obstacles: Mapping[str, Motion],
             substeps: int, t0: float = 0.0) -> tuple[np.ndarray, float]:
    """The plant's states under ``inputs`` and the smallest L-inf clearance, checked between samples."""
    tau = np.linspace(0.0, dt, substeps + 1)
    x, states, clearance = x0, [x0], math.inf
    for k, u in enumerate(inputs):
        fine = plant_step(x, u, tau)
        for name, motion in obstacles.items():
            p = fine[:, :2] - motion.offset(t0 + k * dt + tau)
            clearance = min(clearance, float(sc.regions[name].value(p).min()))
        x = fine[-1]
        states.append(x)
    return np.array(states), clearance


@dataclass
class MotionTrials:
    """:func:`motion_trials`' record. Per motion of ``motions``: ``runs[i]`` maps each label to its
    closed-loop :class:`~stlreach_lite.mpc.Run`, ``avoidable[i]`` says whether the clairvoyant control
    kept out of the obstacle. ``once_visible`` has one entry per contact of the ``watch`` label's runs:
    ``(motion described, the run's clearance, avoidable from the agent's state at the first sample the
    obstacle moves, that control's clearance)``. ``recoveries`` counts each counted label's events by
    kind (``relaxed``, ``replanned``, ...), and ``ended_inside`` its runs that end inside the obstacle."""

    motions: list
    runs: list[dict]
    avoidable: np.ndarray
    once_visible: list[tuple]
    recoveries: dict
    ended_inside: int

    def outcomes(self, label: str) -> np.ndarray:
        """Per motion: success, contact, spec satisfied (booleans, one row each)."""
        return np.array([(r[label].success, r[label].collided, r[label].rho >= 0) for r in self.runs], dtype=bool)

    def success(self, label: str) -> float:
        return float(self.outcomes(label)[:, 0].mean())

    def describe(self, names: Mapping[str, str] | None = None) -> str:
        """The table of outcomes per label (``names`` gives each label's name), the counted labels'
        recovery events and runs ending inside the obstacle, the contacts on avoidable motions and on the
        rest, and each contact of the watched label asked again from when the obstacle starts moving."""
        names = dict(names or {})
        labels = list(self.runs[0]) if self.runs else []
        width = max([len(names.get(label, label)) for label in labels] + [12])
        lines = [f"{f'{len(self.runs)} motions':<{width}}   success   collided   spec satisfied"]
        for label in labels:
            won, hit, met = self.outcomes(label).mean(axis=0)
            lines.append(f"{names.get(label, label):>{width}}   {won:7.0%}   {hit:8.0%}   {met:14.0%}")
        lines.append("recovery steps and replans: " + "; ".join(f"{names.get(label, label)} {dict(c) or 'none'}"
                                                                 for label, c in self.recoveries.items())
                     + f"; runs that end inside the obstacle: {self.ended_inside}")
        for label in self.recoveries:
            split = self.contact_split(label)
            lines.append(f"{names.get(label, label)}: contact on " + ", ".join(
                f"{hits} of {total} {kind}" for kind, (hits, total) in split.items()) + " motions")
        for describe, clearance, avoidable_then, best in self.once_visible:
            lines.append(f"  contact (clearance {clearance:+.3f} m), {describe}: from the agent's state at the first "
                         f"sample it moves, {'avoidable' if avoidable_then else 'no avoiding control found'} "
                         f"(best clearance {best:+.3f} m)")
        return "\n".join(lines)

    def hardest(self, label: str) -> int:
        """The motion whose ``label`` run had the most steps without a solution of the barrier problem
        (:attr:`~stlreach_lite.mpc.Run.unsolved_steps`), ties broken by a failed run first, then by the
        smallest clearance: the counterexample to look at."""
        return max(range(len(self.runs)), key=lambda i: (len(self.runs[i][label].unsolved_steps),
                                                         not self.runs[i][label].success,
                                                         -self.runs[i][label].min_clearance))

    def contact_split(self, label: str) -> dict[str, tuple[int, int]]:
        """Contacts on the motions the clairvoyant control avoids, and on the rest: ``(contacts, motions)``."""
        contact = self.outcomes(label)[:, 1]
        return {"avoidable": (int(contact[self.avoidable].sum()), int(self.avoidable.sum())),
                "the rest": (int(contact[~self.avoidable].sum()), int((~self.avoidable).sum()))}


def motion_trials(sc: Scenario, runs: Mapping[str, tuple], motions: list, obstacle: str, reference, *,
                  dt: float = 0.1, duration: float | None = None, watch: str = "mpc_cbf",
                  count: tuple[str, ...] = ("mpc_cbf",), progress: bool = True) -> MotionTrials:
    """The Monte Carlo over obstacle motions: for each motion of ``obstacle``, every run of ``runs``
    (label -> ``(plan, controller)``, :func:`stlreach_lite.mpc.simulate`) and the clairvoyant check
    (:func:`avoidable`) on the ``reference`` plan until ``duration``. A contact of the ``watch`` label is
    asked again from the agent's state at the first sample the obstacle moves (could a control that
    sees the obstacle only once it moves have avoided it?). The labels in ``count`` have their recovery
    events counted and their final states checked against the obstacle's final place."""
    from tqdm.auto import tqdm

    from .mpc import simulate

    all_runs, avoid, once_visible = [], [], []
    recoveries = {label: collections.Counter() for label in count}
    ended_inside = 0
    for motion in tqdm(motions, desc="Monte Carlo", unit="motion", disable=not progress):
        moving = {obstacle: motion}
        avoid.append(avoidable(sc, reference, moving, dt=dt, duration=duration).avoidable)
        all_runs.append({})
        for label, (plan, controller) in runs.items():
            run = all_runs[-1][label] = simulate(sc, plan, moving, dt=dt, controller=controller, progress=False)
            if label == watch and run.collided:
                k = int(np.ceil(motion.start / dt - 1e-9))
                seen = avoidable(sc, reference, moving, dt=dt, duration=duration, start=(k * dt, run.states[k]))
                once_visible.append((motion.describe(), run.min_clearance, seen.avoidable, seen.min_clearance))
            if label in recoveries:
                recoveries[label].update(text.split(":")[0] for _, text in run.events)
                final = sc.regions[obstacle].shifted(run.obstacle_offsets[obstacle][-1])
                ended_inside += bool(final.contains(run.states[-1, :2]))
    return MotionTrials(list(motions), all_runs, np.array(avoid, dtype=bool), once_visible, recoveries, ended_inside)
