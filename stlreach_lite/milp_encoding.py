r"""STL to mixed-integer linear rows: the robustness-based big-M encoding of section 3.3.1 (eqs.
(mpc1)-(mpc3)) and the dynamics rows of a plan.

Robustness-based big-M encoding (Raman et al. 2014; Belta et al. 2019). For a predicate
``pi = (a . x <= b)`` at step ``k`` one binary ``z`` with

.. math::

    a^\top x_k + \rho - M (1 - z) \le b, \qquad a^\top x_k + \rho + M z \ge b,

so ``z = 1`` forces the margin ``b - a.x_k >= rho`` and ``z = 0`` forces it ``<= rho``. (The paper
prints the first as ``a.x - M(1 - z + rho) <= b``; the version above is the one whose ``z`` means
what the text says.) ``and`` and ``or`` are encoded recursively on continuous ``z in [0, 1]``
(``z <= z_i, z >= sum z_i - (n - 1)``; ``z >= z_i, z <= sum z_i``), integral because the leaves are;
``F``, ``G`` and ``U`` unroll over the steps of their windows, with the until's running conjunction
of ``phi1`` shared between switching times. The spec holds at step 0 (``z_top = 1``) and the
objective maximises ``rho`` (minus an optional weighted L1 input cost): linear, because HiGHS solves
no MIQP. Eq. (mpc3) asks ``rho >= 0``; ``min_rho`` sets that bound (``None``: free).

The model is compact: one binary per distinct (predicate, step), each subformula encoded once per
step, state and input bounds as variable bounds, and ``M`` per predicate from the bounds (the
largest value ``|a.x + rho - b|`` can take on the state box), not a fixed 1000.

Dynamics: ``model="zoh"`` (default) is the exact zero-order-hold discretisation of the continuous
double integrator at ``dt``; ``model="euler"`` is stlpy's ``A = [[I, dt I], [0, I]], B = [[0], [dt I]]``
(the paper's ``A = [[I, I], [0, I]]`` at ``dt = 1``), offered for comparison with stlpy. The
single-integrator toy uses ``x_{k+1} = x_k + dt u_k`` in both.

**Safe between samples** (``between_samples=True``, beyond the paper's sampled encoding). A
keep-out literal ``!R`` at step ``k`` is encoded on the whole segment from ``x_k`` to ``x_{k+1}``:
one binary per face of ``R`` puts *both* samples beyond that face, by ``rho`` plus the curvature
margin ``c_i = a_max_i dt^2 / 8`` of the face's axis. Under a held input the position is
``p(t) = chord(t) + u (t^2 - t dt) / 2``, at most ``|u| dt^2 / 8`` from the chord between the
samples, and a chord with both ends beyond a face stays beyond it (a half-plane is convex), so
the plan's continuous trajectory keeps out of ``R``, not only its samples. A moving region is at
its step-``k`` place for ``x_k`` and its step-``k+1`` place for ``x_{k+1}`` (a face moving linearly
in between is kept out of the same way). Only the ``z = 1`` half of the predicate rows is written
for a segment (the two samples may lie on different sides of a face the plan does not use).

**Able to stop inside the map** (``brake_inside=True``). Every planned state lies in an inner
approximation of the MPC's terminal set ``Gamma = {x : p_i + v_i |v_i| / (2 a_max) in [p_min, p_max]}``
(section 3.3.2): the braking distance ``v^2 / (2 a)`` is convex, so its piecewise-linear interpolant
over ``|v| <= v_max`` lies above it and equals the largest of its chords; ``p + chord_j(v) <= p_max``
for every chord ``j`` (and the mirrored rows for ``p_min``) are linear rows without binaries. A plan
then never runs at the map's edge faster than it can brake, so the MPC can follow it to the end.

**Replanning** (beyond the paper, for runtime assurance). ``executed`` fixes the states already
visited, ``x_0 .. x_K`` at ``0, dt, .., K dt``, and the dynamics hold from step ``K`` on: the spec is
still encoded over the whole trajectory, so what the executed part achieved counts (a dwell already
begun, a target already reached) and the MILP plans only what remains. ``region_offsets`` moves
regions per step (``{name: shifts}``, one shift per step, as in :func:`stlreach_lite.stl.robustness`):
a keep-out region is where it was for the executed steps and wherever the caller expects it after.
"""

from __future__ import annotations

import math

import numpy as np

from . import stl
from .dynamics import euler_discretisation, zoh_discretisation
from .lp import Model
from .scenarios import Scenario

MODELS = ("zoh", "euler")


class Encoder:
    """The rows of one formula over the steps of a plan: each subformula encoded once per step."""

    def __init__(self, model: Model, x_vars: np.ndarray, state_lo: np.ndarray, state_hi: np.ndarray,
                 rho: int, rho_bounds: tuple[float, float], dt: float, offsets: dict[str, np.ndarray],
                 segment_margin: np.ndarray | None = None, first_planned: int = 0):
        self.m, self.x, self.rho, self.dt, self.offsets = model, x_vars, rho, dt, offsets
        self.state_lo, self.state_hi = state_lo, state_hi
        self.rho_lo, self.rho_hi = rho_bounds
        # keep-outs hold on the segments from steps first_planned .. N-1 (None: at the samples only)
        self.segment_margin, self.first_planned = segment_margin, first_planned
        self.memo: dict = {}

    def big_m(self, terms: tuple[tuple[int, float], ...], bound: float) -> float:
        """The largest value ``|a.x + rho - bound|`` can take on the state box (``a`` given as ``terms``)."""
        a = np.zeros(len(self.state_lo))
        for i, c in terms:
            a[i] = c
        ax_lo = np.sum(np.minimum(a * self.state_lo, a * self.state_hi))
        ax_hi = np.sum(np.maximum(a * self.state_lo, a * self.state_hi))
        return max(ax_hi + self.rho_hi - bound, bound - ax_lo - self.rho_lo, 0.0) * 1.01 + 1e-6

    def steps(self, seconds: float) -> int:
        return stl.whole_steps(seconds, self.dt)

    def predicate(self, terms: tuple[tuple[int, float], ...], bound: float, k: int, label: str) -> int:
        key = ("pred", terms, bound, k)
        if key in self.memo:
            return self.memo[key]
        big_m = self.big_m(terms, bound)
        z = self.m.var(0, 1, f"z[{label}@{k}]", integer=True)
        row = {int(self.x[k, i]): c for i, c in terms}
        # a.x + rho - M (1 - z) <= b  and  a.x + rho + M z >= b: one ranged row b <= a.x + rho + M z <= b + M
        self.m.row({**row, self.rho: 1.0, z: big_m}, bound, bound + big_m, f"pred {label} @ step {k}")
        self.memo[key] = z
        return z

    def segment_predicate(self, terms: tuple[tuple[int, float], ...], bounds: tuple[float, float], k: int,
                          label: str) -> int:
        """A binary ``z`` with ``z = 1`` forcing ``a.x_k + rho <= bounds[0]`` and ``a.x_{k+1} + rho <= bounds[1]``."""
        key = ("segment", terms, bounds, k)
        if key in self.memo:
            return self.memo[key]
        z = self.m.var(0, 1, f"z[{label}@{k}..{k + 1}]", integer=True)
        for step, bound in zip((k, k + 1), bounds):
            big_m = self.big_m(terms, bound)
            row = {int(self.x[step, i]): c for i, c in terms}
            self.m.row({**row, self.rho: 1.0, z: big_m}, -np.inf, bound + big_m, f"pred {label} @ steps {k}..{k + 1}")
        self.memo[key] = z
        return z

    def keep_out(self, name: str, box, k: int) -> int:
        """``!name`` at step ``k``: beyond one face at the sample or, between samples, the segment beyond
        one separating line (a face, or the diagonal through a corner) of the box."""
        on_segment = self.segment_margin is not None and self.first_planned <= k < len(self.x) - 1
        here = box.shifted(self.offsets[name][k]) if name in self.offsets else box
        if not on_segment:
            faces = [self.predicate(tuple((i, -c) for i, c in sorted(row.items())), -b, k,
                                    f"!{name} face {_face(row, b, outside=True)}") for row, b in here.halfspaces()]
            return self.combine("or", faces, f"!{name}@{k}")
        after = box.shifted(self.offsets[name][k + 1]) if name in self.offsets else here
        lines = []
        for (normal, b), (_, b_next), text in zip(_separators(here), _separators(after), _separator_names(here)):
            margin = sum(abs(c) * float(self.segment_margin[i]) for i, c in normal)
            reach = sum(max(c * self.state_lo[i], c * self.state_hi[i]) for i, c in normal)
            if reach < min(b, b_next) + margin:  # beyond this line lies no state of the map: no binary for it
                continue
            lines.append(self.segment_predicate(tuple((i, -c) for i, c in normal), (-b - margin, -b_next - margin), k,
                                                f"!{name} beyond {text}"))
        if not lines:  # the region leaves no room on the map: the literal is false
            return self.m.var(0, 0, f"!{name}@{k}..{k + 1} (no room)")
        return self.combine("or", lines, f"!{name}@{k}..{k + 1}")

    def combine(self, kind: str, literals: list[int], label: str) -> int:
        literals = list(dict.fromkeys(literals))  # the same literal twice adds nothing
        if len(literals) == 1:
            return literals[0]
        key = (kind, tuple(sorted(literals)))
        if key in self.memo:
            return self.memo[key]
        z = self.m.var(0, 1, f"{kind}[{label}]")
        n = len(literals)
        total = {**{lit: -1.0 for lit in literals}, z: 1.0}
        if kind == "and":
            for lit in literals:
                self.m.row({z: 1.0, lit: -1.0}, -np.inf, 0.0, f"and {label}")
            self.m.row(total, -(n - 1), np.inf, f"and {label}")
        else:
            for lit in literals:
                self.m.row({z: 1.0, lit: -1.0}, 0.0, np.inf, f"or {label}")
            self.m.row(total, -np.inf, 0.0, f"or {label}")
        self.memo[key] = z
        return z

    def encode(self, node: stl.Formula, k: int) -> int:
        key = ("node", node, k)
        if key in self.memo:
            return self.memo[key]
        z = self._encode(node, k)
        self.memo[key] = z
        return z

    def _encode(self, node: stl.Formula, k: int) -> int:
        if isinstance(node, stl.Predicate):
            return self.predicate(node.terms, node.bound, k, str(node))
        if isinstance(node, stl.Not) and isinstance(node.child, stl.Predicate):
            negated = tuple((i, -c) for i, c in node.child.terms)
            return self.predicate(negated, -node.child.bound, k, f"!({node.child})")
        if isinstance(node, stl.Not) and isinstance(node.child, stl.InRegion):
            return self.keep_out(node.child.name, node.child.box, k)
        if isinstance(node, stl.InRegion):
            box = node.box.shifted(self.offsets[node.name][k]) if node.name in self.offsets else node.box
            faces = [self.predicate(tuple(sorted(row.items())), b, k, f"{node.name} face {_face(row, b)}")
                     for row, b in box.halfspaces()]
            return self.combine("and", faces, f"{node.name}@{k}")
        if isinstance(node, (stl.And, stl.Or)):
            kind = "and" if isinstance(node, stl.And) else "or"
            return self.combine(kind, [self.encode(c, k) for c in node.children], f"{kind}@{k}")
        if isinstance(node, (stl.Eventually, stl.Always)):
            a, b = self.steps(node.a), self.steps(node.b)
            kind = "or" if isinstance(node, stl.Eventually) else "and"
            return self.combine(kind, [self.encode(node.child, j) for j in range(k + a, k + b + 1)],
                                f"{'F' if kind == 'or' else 'G'}({node.child})@{k}")
        if isinstance(node, stl.Until):
            a, b = self.steps(node.a), self.steps(node.b)
            options, running = [], None
            for j in range(k, k + b + 1):
                left = self.encode(node.left, j)
                running = left if running is None else self.combine("and", [running, left], f"U-prefix@{k}..{j}")
                if j >= k + a:
                    options.append(self.combine("and", [running, self.encode(node.right, j)], f"U@{k}->{j}"))
            return self.combine("or", options, f"U@{k}")
        raise ValueError(f"the MILP encodes linear predicates, regions, and, or, F, G and U in negation "
                         f"normal form; got {node}")


def _separators(box) -> list[tuple[tuple[tuple[int, float], ...], float]]:
    """Lines ``n . p >= b`` (``|n| = 1``) with the box on their other side: its faces' outer sides and,
    for a 2-D box, the diagonals through its corners (a segment passing a corner need not stay
    beyond one face)."""
    lines = [(tuple(sorted(row.items())), b) for row, b in box.halfspaces()]
    if len(box.dims) == 2:
        (i, j), r = box.dims, 1 / math.sqrt(2)
        for sx, x in ((-1, box.lo[0]), (1, box.hi[0])):
            for sy, y in ((-1, box.lo[1]), (1, box.hi[1])):
                lines.append((((i, sx * r), (j, sy * r)), r * (sx * x + sy * y)))
    return lines


def _separator_names(box) -> list[str]:
    names = [_face(row, b, outside=True) for row, b in box.halfspaces()]
    if len(box.dims) == 2:
        names += [f"corner ({x:g}, {y:g})" for x in (box.lo[0], box.hi[0]) for y in (box.lo[1], box.hi[1])]
    return names


def _face(row: dict[int, float], b: float, outside: bool = False) -> str:
    (index, coef), = row.items()
    name = stl.state_name(index)
    if coef > 0:
        return f"{name} {'>=' if outside else '<='} {b:g}"
    return f"{name} {'<=' if outside else '>='} {-b:g}"


BRAKE_CHORDS = 4


def brake_rows(m: Model, x: np.ndarray, lo: np.ndarray, hi: np.ndarray, a_max: np.ndarray, first: int) -> None:
    """``lo_i <= p_i + v_i |v_i| / (2 a_i) <= hi_i`` for each state row of ``x`` (steps ``first``, ...),
    through the chords of the convex braking distance over ``[0, v_max]``: for the chord from ``v_j``
    to ``v_{j+1}``, ``lo_i - e_j <= p_i + s_j v_i <= hi_i + e_j`` with ``s_j = (v_j + v_{j+1}) / (2 a_i)``
    and ``e_j = v_j v_{j+1} / (2 a_i)``."""
    axes = len(a_max)
    for i in range(axes):
        v_max = max(abs(lo[axes + i]), abs(hi[axes + i]))
        breaks = np.linspace(0.0, v_max, BRAKE_CHORDS + 1)
        for k, state in enumerate(x, start=first):
            for v_a, v_b in zip(breaks[:-1], breaks[1:]):
                slope, offset = (v_a + v_b) / (2 * a_max[i]), v_a * v_b / (2 * a_max[i])
                m.row({int(state[i]): 1.0, int(state[axes + i]): slope}, lo[i] - offset, hi[i] + offset,
                      f"brake inside p{'xy'[i] if axes == 2 else i} @ step {k}")


def discrete_dynamics(sc: Scenario, dt: float, model: str) -> tuple[np.ndarray, np.ndarray]:
    if model not in MODELS:
        raise ValueError(f"unknown dynamics model {model!r}; use one of {', '.join(MODELS)}")
    if sc.dynamics == "single_integrator":
        n = sc.state_dim
        return np.eye(n), dt * np.eye(n)
    axes = sc.state_dim // 2
    return zoh_discretisation(dt, axes) if model == "zoh" else euler_discretisation(dt, axes)


def build_model(sc: Scenario, spec: stl.Formula, steps: int, executed: np.ndarray, offsets: dict, options):
    """The model of eqs. (mpc1)-(mpc3) over ``steps`` steps of ``options.dt`` (a
    :class:`~stlreach_lite.milp.PlanOptions`), and its state, input and rho variables."""
    dt, model, min_rho, input_cost = float(options.dt), options.model, options.min_rho, options.input_cost
    between_samples, brake_inside = options.between_samples, options.brake_inside
    A, B = discrete_dynamics(sc, dt, model)
    lo, hi = sc.state_bounds
    u_hi = sc.input_limit
    u_lo = -u_hi
    m = Model()
    n, nu = sc.state_dim, B.shape[1]
    x = np.array([[m.var(lo[i], hi[i], f"x[{k},{i}]") for i in range(n)] for k in range(steps + 1)])
    u = np.array([[m.var(u_lo[i], u_hi[i], f"u[{k},{i}]") for i in range(nu)] for k in range(steps)])
    K = len(executed) - 1
    for k, state in enumerate(executed):  # within the bounds: a state the plant reached may graze them
        for i in range(n):
            m.lb[x[k, i]] = m.ub[x[k, i]] = float(np.clip(state[i], lo[i], hi[i]))
    for k in range(K):  # the executed steps had their own inputs; these stay zero
        for j in range(nu):
            m.lb[u[k, j]] = m.ub[u[k, j]] = 0.0
    for k in range(K, steps):
        for i in range(n):
            row = {int(x[k + 1, i]): 1.0}
            for j in range(n):
                if A[i, j]:
                    row[int(x[k, j])] = row.get(int(x[k, j]), 0.0) - A[i, j]
            for j in range(nu):
                if B[i, j]:
                    row[int(u[k, j])] = -B[i, j]
            m.row(row, 0.0, 0.0, f"dynamics x[{k + 1},{i}]")
    # rho is bounded by the largest predicate margin the state box allows
    span = float(np.max(np.abs(np.concatenate([hi - lo, lo, hi]))))
    rho_bounds = (-2 * span - 1.0 if min_rho is None else float(min_rho), 2 * span + 1.0)
    rho = m.var(*rho_bounds, "rho")
    m.cost[rho] = 1.0
    if input_cost:
        for k in range(steps):
            for j in range(nu):
                s = m.var(0, u_hi[j], f"|u[{k},{j}]|")
                m.row({s: 1.0, int(u[k, j]): -1.0}, 0.0, np.inf, "abs")
                m.row({s: 1.0, int(u[k, j]): 1.0}, 0.0, np.inf, "abs")
                m.cost[s] = -float(input_cost)
    double = sc.dynamics == "double_integrator"
    if brake_inside and double:
        brake_rows(m, x[K + 1:], lo, hi, u_hi, K + 1)
    margin = None
    if between_samples:  # a held input bends the path at most a dt^2 / 8 from the chord
        a_max = u_hi
        margin = np.zeros(n)
        if double and model == "zoh":
            margin[: len(a_max)] = a_max * float(dt) ** 2 / 8
    encoder = Encoder(m, x, lo, hi, rho, rho_bounds, float(dt), offsets, margin, K)
    top = encoder.encode(spec.nnf(), 0)
    m.lb[top] = 1.0
    return m, x, u, rho
