r"""Global planning: STL to a mixed-integer linear program (section 3.3.1, eqs. (mpc1)-(mpc3)).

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

Back ends behind one interface (:func:`solve_model`): HiGHS through ``highspy`` (default) and Gurobi
through ``gurobipy`` (optional; its pip licence caps models at 2000 variables and 2000 constraints).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import stl
from .dynamics import euler_discretisation, plant_step, zoh_discretisation
from .scenarios import Scenario
from .scenarios import get as get_scenario

SOLVERS = ("highs", "gurobi")
#: Bumped whenever the encoding changes, so that a cached plan is never one of an older encoding.
ENCODING_REVISION = 2
MODELS = ("zoh", "euler")

#: The reference plans drawn in notebook 06 and tracked in notebook 07: scenario -> (T, dt, x0).
#: The door puzzle takes T = 21 s, not the paper's 20: at dt = 1 s no plan kept out of the walls
#: between samples can also stop inside the map by T = 20 s (the best margin is -0.047; the paper's
#: sampled plan cuts wall corners by 0.23 m and reaches the goal at 2 m/s, 0.8 m from the end wall).
REFERENCE_PLANS = {
    "either_or": (10.0, 1.0, (7.5, 5.0, 0.0, 0.0)),
    "intersection": (10.0, 1.0, (0.0, 1.0, 0.0, 0.0)),
    "door_key": (21.0, 1.0, (6.0, 5.0, 0.0, 0.0)),
}
#: A reference plan is the optimum however loaded the machine is: the door puzzle's takes HiGHS about
#: 40 s on an idle 2-core machine and more than the default 120 s limit beside a test run.
REFERENCE_TIME_LIMIT = 1800.0
#: The plans that ship with the package, read when the plan cache has none (maintainers write them with
#: ``python -m stlreach_lite ship-plans``): ``(scenario, T, dt, x0, plan options)`` each. The reference
#: plans and, from the door puzzle's reference start, its plan in the paper's sampled encoding at
#: T = 20 s (notebook 06's comparison): the two door puzzle plans take HiGHS 40-100 s and 15-20 s on
#: 2 cores, the others about a second.
SHIPPED_PLANS = tuple((name, T, dt, x0, {}) for name, (T, dt, x0) in REFERENCE_PLANS.items()) + (
    ("door_key", 20.0, *REFERENCE_PLANS["door_key"][1:], {"between_samples": False, "brake_inside": False}),)
SHIPPED_PLANS_DIR = Path(__file__).parent / "pretrained" / "plans"


class SolverUnavailable(RuntimeError):
    """The requested back end cannot solve this model here (not installed, or licence too small)."""


# --------------------------------------------------------------------------------------------
# A solver-neutral MILP


@dataclass
class Model:
    """``max c.x`` s.t. ``row_lo <= A x <= row_hi``, ``lb <= x <= ub``, some ``x`` integer."""

    lb: list[float] = field(default_factory=list)
    ub: list[float] = field(default_factory=list)
    integer: list[bool] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    cost: dict[int, float] = field(default_factory=dict)
    rows: list[dict[int, float]] = field(default_factory=list)
    row_lo: list[float] = field(default_factory=list)
    row_hi: list[float] = field(default_factory=list)
    row_names: list[str] = field(default_factory=list)

    def var(self, lb: float, ub: float, name: str, integer: bool = False) -> int:
        self.lb.append(float(lb))
        self.ub.append(float(ub))
        self.integer.append(integer)
        self.names.append(name)
        return len(self.lb) - 1

    def row(self, coefs: dict[int, float], lo: float, hi: float, name: str) -> None:
        self.rows.append(coefs)
        self.row_lo.append(float(lo))
        self.row_hi.append(float(hi))
        self.row_names.append(name)

    def size(self) -> dict[str, int]:
        return {"variables": len(self.lb), "binaries": int(sum(self.integer)), "constraints": len(self.rows),
                "nonzeros": int(sum(len(r) for r in self.rows))}

    def describe(self, rows: int | None = None) -> str:
        """The rows as ``lo <= sum coef * variable <= hi  (row name)``, then the binaries and the objective."""
        def bound(v: float) -> str:
            return "-inf" if v == -np.inf else "inf" if v == np.inf else f"{v:g}"

        lines = []
        for coefs, lo, hi, name in list(zip(self.rows, self.row_lo, self.row_hi, self.row_names))[:rows]:
            terms = " ".join(f"{'+' if c >= 0 else '-'} {abs(c):g} {self.names[i]}" for i, c in coefs.items())
            lines.append(f"{bound(lo):>6} <= {terms.removeprefix('+ ')} <= {bound(hi):<6}  ({name})")
        if rows is not None and rows < len(self.rows):
            lines.append(f"... {len(self.rows) - rows} more rows")
        binaries = [n for n, integer in zip(self.names, self.integer) if integer]
        lines.append(f"binaries ({len(binaries)}): {', '.join(binaries[:8])}{', ...' if len(binaries) > 8 else ''}")
        lines.append("maximise " + " ".join(f"{c:+g} {self.names[i]}" for i, c in self.cost.items()))
        return "\n".join(lines)

    def matrix(self):
        from scipy.sparse import csr_matrix

        data, cols, indptr = [], [], [0]
        for r in self.rows:
            cols.extend(r.keys())
            data.extend(r.values())
            indptr.append(len(cols))
        return csr_matrix((data, cols, indptr), shape=(len(self.rows), len(self.lb)))


@dataclass
class Solution:
    status: str  # optimal | infeasible | time_limit
    x: np.ndarray | None
    objective: float | None
    gap: float | None
    seconds: float
    conflicts: list[str] | None = None


def solve_model(model: Model, solver: str = "highs", time_limit: float = 60.0, explain: bool = False,
                verbose: bool = False) -> Solution:
    """Solve ``model`` with ``solver``; ``explain`` asks an infeasible model for its conflicting rows."""
    if solver == "highs":
        return _solve_highs(model, time_limit, explain, verbose)
    if solver == "gurobi":
        return _solve_gurobi(model, time_limit, explain, verbose)
    raise ValueError(f"unknown solver {solver!r}; use one of {', '.join(SOLVERS)}")


def _new_highs(highspy, verbose: bool):
    """A ``Highs`` instance; unless ``verbose``, without the banner it writes to file descriptor 1 on
    construction, before any option can be set (it would appear in every notebook cell that plans)."""
    import os
    import sys

    if verbose:
        return highspy.Highs()
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            h = highspy.Highs()
            h.setOptionValue("output_flag", False)
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return h


def _solve_highs(model: Model, time_limit: float, explain: bool, verbose: bool) -> Solution:
    import highspy

    A = model.matrix().tocsc()
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
    lp.col_lower_, lp.col_upper_ = model.lb, model.ub
    cost = np.zeros(A.shape[1])
    for i, c in model.cost.items():
        cost[i] = c
    lp.col_cost_ = cost
    lp.sense_ = highspy.ObjSense.kMaximize
    lp.row_lower_, lp.row_upper_ = model.row_lo, model.row_hi
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    lp.integrality_ = [highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous
                       for i in model.integer]
    h = _new_highs(highspy, verbose)
    h.setOptionValue("time_limit", float(time_limit))
    h.setOptionValue("mip_rel_gap", 1e-9)
    h.setOptionValue("mip_abs_gap", 1e-9)
    h.passModel(lp)
    start = time.perf_counter()
    h.run()
    seconds = time.perf_counter() - start
    status = h.getModelStatus()
    info = h.getInfo()
    has_solution = info.primal_solution_status == 2  # kSolutionStatusFeasible
    x = np.array(h.getSolution().col_value) if has_solution else None
    objective = info.objective_function_value if has_solution else None
    if status == highspy.HighsModelStatus.kOptimal:
        return Solution("optimal", x, objective, info.mip_gap, seconds)
    if status in (highspy.HighsModelStatus.kInfeasible, highspy.HighsModelStatus.kUnboundedOrInfeasible):
        conflicts = None
        if explain:
            conflicts = ["HiGHS computes irreducible infeasible subsets for LPs only, not for this MILP; "
                         "solve with solver='gurobi' (small models) for its IIS"]
        return Solution("infeasible", None, None, None, seconds, conflicts)
    if status == highspy.HighsModelStatus.kTimeLimit:
        return Solution("time_limit", x, objective, info.mip_gap if has_solution else None, seconds)
    raise RuntimeError(f"HiGHS ended with model status {h.modelStatusToString(status)}")


GUROBI_LIMIT = 2000


def _solve_gurobi(model: Model, time_limit: float, explain: bool, verbose: bool) -> Solution:
    try:
        import gurobipy as gp
    except ImportError:
        raise SolverUnavailable("gurobipy is not installed (pip install gurobipy); solver='highs' works "
                                "without it") from None
    A = model.matrix()
    env = gp.Env(empty=True)
    env.setParam("OutputFlag", int(verbose))
    env.start()
    m = gp.Model(env=env)
    vtype = np.where(model.integer, gp.GRB.INTEGER, gp.GRB.CONTINUOUS)
    x = m.addMVar(A.shape[1], lb=np.array(model.lb), ub=np.array(model.ub), vtype=vtype)
    cost = np.zeros(A.shape[1])
    for i, c in model.cost.items():
        cost[i] = c
    m.setObjective(cost @ x, gp.GRB.MAXIMIZE)
    lo, hi = np.array(model.row_lo), np.array(model.row_hi)
    equal = lo == hi
    finite_hi, finite_lo = np.isfinite(hi) & ~equal, np.isfinite(lo) & ~equal
    groups = {  # a ranged row becomes two Gurobi constraints (and counts twice against its licence)
        "=": (np.flatnonzero(equal), m.addMConstr(A[equal], x, "=", hi[equal])),
        "<": (np.flatnonzero(finite_hi), m.addMConstr(A[finite_hi], x, "<", hi[finite_hi])),
        ">": (np.flatnonzero(finite_lo), m.addMConstr(A[finite_lo], x, ">", lo[finite_lo])),
    }
    m.Params.TimeLimit = float(time_limit)
    m.Params.MIPGap = 1e-9
    m.Params.MIPGapAbs = 1e-9
    start = time.perf_counter()
    try:
        m.optimize()
    except gp.GurobiError as exc:
        if exc.errno == 10010:
            size = model.size()
            raise SolverUnavailable(
                f"Gurobi's size-limited licence cannot take this model ({size['variables']} variables, "
                f"{size['constraints']} constraints; the pip licence allows {GUROBI_LIMIT} of each): "
                "use solver='highs', which has no size limit"
            ) from None
        raise
    seconds = time.perf_counter() - start
    if m.Status == gp.GRB.OPTIMAL:
        return Solution("optimal", x.X.copy(), m.ObjVal, m.MIPGap, seconds)
    if m.Status in (gp.GRB.INFEASIBLE, gp.GRB.INF_OR_UNBD):
        conflicts = None
        if explain:
            m.computeIIS()
            in_iis = set()
            for rows, constrs in groups.values():
                if len(rows):
                    in_iis |= set(rows[np.asarray(constrs.IISConstr, bool)].tolist())
            names = [model.row_names[i] for i in sorted(in_iis)]
            conflicts = sorted({n.split(" @ ")[0].removeprefix("pred ") for n in names if n.startswith("pred ")})
        return Solution("infeasible", None, None, None, seconds, conflicts)
    if m.Status == gp.GRB.TIME_LIMIT:
        has = m.SolCount > 0
        return Solution("time_limit", x.X.copy() if has else None, m.ObjVal if has else None,
                        m.MIPGap if has else None, seconds)
    raise RuntimeError(f"Gurobi ended with status {m.Status}")


# --------------------------------------------------------------------------------------------
# STL to MILP


class _Encoder:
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
        return stl._steps(seconds, self.dt)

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
    name = stl._state_name(index)
    if coef > 0:
        return f"{name} {'>=' if outside else '<='} {b:g}"
    return f"{name} {'<=' if outside else '>='} {-b:g}"


# --------------------------------------------------------------------------------------------
# The planner


@dataclass
class Plan:
    """A MILP plan. ``states[k]`` is the state at ``k * dt``; ``inputs[k]`` acts on ``[k dt, (k+1) dt)``."""

    status: str  # optimal | infeasible | time_limit
    rho: float | None
    states: np.ndarray | None
    inputs: np.ndarray | None
    dt: float
    model: str
    solver: str
    solve_seconds: float
    build_seconds: float
    model_size: dict
    gap: float | None = None
    conflicts: list[str] | None = None
    spec: str = ""
    between_samples: bool = False  # keep-outs held on the continuous trajectory (else at the samples)
    brake_inside: bool = False  # every planned state can brake to rest inside the map
    source: str = "solved"  # solved | cache | shipped (loaded: the seconds are those of the original solve)
    question: dict = field(default_factory=dict)  # every input the plan depends on: its cache key's inputs

    @property
    def feasible(self) -> bool:
        return self.states is not None and self.status in ("optimal", "time_limit")

    @property
    def from_cache(self) -> bool:
        """Loaded (from the plan cache or the shipped plans), not solved by this call."""
        return self.source != "solved"

    @property
    def times(self) -> np.ndarray | None:
        return None if self.states is None else np.arange(len(self.states)) * self.dt

    def path(self, times) -> np.ndarray:
        """The plan's continuous trajectory at ``times``: its inputs held over each of its steps (``zoh``
        plans; linear interpolation for ``euler`` plans and the single integrator). After the plan
        ends it coasts at its final velocity, so that an MPC looking past the end does not brake early
        to a reference that stops."""
        if not self.feasible:
            raise ValueError(f"there is no plan to follow ({self.status})")
        times = np.maximum(np.asarray(times, dtype=float), 0.0)
        end = self.times[-1]
        inside = np.minimum(times, end)
        double = self.states.shape[1] == 2 * self.inputs.shape[1]
        if self.model == "zoh" and double and len(self.inputs):
            k = np.minimum((inside / self.dt + 1e-9).astype(int), len(self.inputs) - 1)
            out = np.array([plant_step(self.states[i], self.inputs[i], t) for i, t in zip(k, inside - k * self.dt)])
        else:
            out = np.column_stack([np.interp(inside, self.times, column) for column in self.states.T])
        after = times > end
        if np.any(after) and double:
            out[after] = plant_step(self.states[-1], np.zeros(self.inputs.shape[1]), times[after] - end)
        return out

    def clearance(self, sc: Scenario, substeps: int = 20) -> float:
        """The least L-infinity distance of the continuous trajectory (``substeps`` points per step) to
        the scenario's obstacles the spec names (``+inf`` if none); negative inside one."""
        named = stl.parse(self.spec, sc.regions).regions()
        names = [n for n, role in sc.roles.items() if role == "obstacle" and n in named]
        if not names:
            return math.inf
        times = np.linspace(0.0, self.times[-1], (len(self.states) - 1) * substeps + 1)
        positions = self.path(times)[:, :2]
        return float(min(np.min(sc.regions[n].value(positions)) for n in names))

    def __repr__(self) -> str:
        rho = "-" if self.rho is None else f"{self.rho:+.4f}"
        return (f"Plan({self.status}, rho={rho}, {self.solver}, model={self.model}, dt={self.dt:g}, "
                f"{self.model_size['variables']} vars / {self.model_size['binaries']} binaries / "
                f"{self.model_size['constraints']} rows, {self.solve_seconds:.2f} s)")


BRAKE_CHORDS = 4


def _brake_rows(m: Model, x: np.ndarray, lo: np.ndarray, hi: np.ndarray, a_max: np.ndarray, first: int) -> None:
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


def reference_plan(name: str) -> Plan:
    """The reference plan of scenario ``name`` (:data:`REFERENCE_PLANS`): solved to optimality, cached,
    and shipped with the package (:data:`SHIPPED_PLANS`), so that it loads at once on a fresh clone."""
    T, dt, x0 = REFERENCE_PLANS[name]
    sc = get_scenario(name)
    return plan(sc, sc.spec(T), x0=x0, dt=dt, time_limit=REFERENCE_TIME_LIMIT)


def ship_plans() -> list[Plan]:
    """Solve every plan of :data:`SHIPPED_PLANS` anew, to optimality, and store it with the package
    (a maintainer's step, after an encoding change: ``python -m stlreach_lite ship-plans``), removing
    shipped plans of questions no longer asked."""
    from . import cache

    shipped = []
    for name, T, dt, x0, options in SHIPPED_PLANS:
        sc = get_scenario(name)
        p = plan(sc, sc.spec(T), x0=x0, dt=dt, time_limit=REFERENCE_TIME_LIMIT, use_cache=False, **options)
        if p.status != "optimal":
            raise RuntimeError(f"the {name} plan at T = {T:g} s ended {p.status}, not optimal: nothing shipped")
        _save_plan(p, SHIPPED_PLANS_DIR)
        shipped.append(p)
    current = {cache.entry_path("plans", p.question, SHIPPED_PLANS_DIR) for p in shipped}
    for stale in set(SHIPPED_PLANS_DIR.glob("*.npz")) - current:
        stale.unlink()
    return shipped


def plan(sc: Scenario, spec: stl.Formula | str, x0, dt: float = 1.0, *, horizon: float | None = None,
         solver: str = "highs", model: str = "zoh", min_rho: float | None = 0.0, input_cost: float = 0.0,
         time_limit: float = 120.0, explain: bool = False, verbose: bool = False, executed=None,
         region_offsets: dict | None = None, between_samples: bool = True, brake_inside: bool = True,
         use_cache: bool = True) -> Plan:
    """Plan a trajectory from ``x0`` that maximises the robustness of ``spec`` (eqs. (mpc1)-(mpc3)).

    ``horizon`` (seconds, default the spec's) sets the number of steps ``N = horizon / dt``.
    ``min_rho`` is the lower bound on ``rho`` (0: the paper's ``rho >= 0``; ``None``: free, so an
    unsatisfiable spec returns its best negative robustness). ``input_cost`` weighs
    ``sum_k |u_k|_1`` against ``rho``. ``explain=True`` asks an infeasible model why (Gurobi's IIS).
    A result always comes back for an answerable question: ``status`` is ``optimal``,
    ``infeasible`` (no plan), or ``time_limit`` (the best plan found and its gap, if any).
    """
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; use one of {', '.join(SOLVERS)}")
    spec, x0, steps, executed, offsets = _question(sc, spec, x0, dt, horizon, executed, region_offsets)
    inputs = _cache_inputs(sc, spec, x0, dt, steps, solver, model, min_rho, input_cost, explain, executed, offsets,
                           between_samples, brake_inside)
    if use_cache:
        hit = _load_plan(inputs)
        if hit is not None:
            return hit
    start = time.perf_counter()
    m, x, u, rho = _build(sc, spec, float(dt), steps, model, executed, offsets, min_rho, input_cost, between_samples,
                          brake_inside)
    plan_ = _solve_plan(sc, spec, m, x, u, rho, float(dt), model, solver, time.perf_counter() - start, time_limit,
                        explain, verbose, between_samples, brake_inside)
    plan_.question = inputs
    if use_cache and plan_.status in ("optimal", "infeasible"):
        _save_plan(plan_)
    return plan_


def _question(sc: Scenario, spec, x0, dt, horizon, executed, region_offsets):
    """The planning question checked: ``(spec, x0, steps, executed, offsets)``, or a ``ValueError``
    that names what is wrong."""
    if isinstance(spec, str):
        spec = stl.parse(spec, sc.regions)
    if not (isinstance(dt, (int, float)) and dt > 0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    lo, hi = sc.state_bounds
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (sc.state_dim,):
        raise ValueError(f"x0 must have {sc.state_dim} components for scenario {sc.name}, got shape {x0.shape}")
    outside = np.flatnonzero((x0 < lo - 1e-9) | (x0 > hi + 1e-9))
    if outside.size:
        names = stl.STATE_NAMES
        detail = ", ".join(f"{names[i]} = {x0[i]:g} not in [{lo[i]:g}, {hi[i]:g}]" for i in outside)
        raise ValueError(f"x0 is outside the state bounds of scenario {sc.name}: {detail}")
    spec_steps = stl.required_steps(spec, dt) - 1
    steps = spec_steps if horizon is None else stl._steps(horizon, dt)
    if steps < spec_steps:
        raise ValueError(f"horizon {horizon:g} s ({steps} steps) is shorter than the spec's horizon "
                         f"{spec.horizon():g} s ({spec_steps} steps at dt = {dt:g} s)")
    if spec.state_dim() > sc.state_dim:
        raise ValueError(f"the spec uses state index {spec.state_dim() - 1}, but scenario {sc.name} has "
                         f"{sc.state_dim} states")
    executed = x0[None] if executed is None else np.asarray(executed, dtype=float)
    if executed.ndim != 2 or executed.shape[1] != sc.state_dim or not np.array_equal(executed[0], x0):
        raise ValueError(f"executed must be the states at 0, dt, .. (shape (K + 1, {sc.state_dim})) starting at x0")
    if len(executed) > steps + 1 or not np.all(np.isfinite(executed)):
        raise ValueError(f"executed must be finite and at most {steps + 1} states long, got {len(executed)}")
    offsets = stl._check_offsets(spec, np.zeros((steps + 1, sc.state_dim)), region_offsets)
    return spec, x0, steps, executed, offsets


def encode(sc: Scenario, spec: stl.Formula | str, x0, dt: float = 1.0, *, horizon: float | None = None,
           model: str = "zoh", min_rho: float | None = 0.0, input_cost: float = 0.0, executed=None,
           region_offsets: dict | None = None, between_samples: bool = True, brake_inside: bool = True) -> Model:
    """The MILP :func:`plan` would solve, without solving it: ``print(encode(...).describe())`` lists
    its rows."""
    spec, x0, steps, executed, offsets = _question(sc, spec, x0, dt, horizon, executed, region_offsets)
    return _build(sc, spec, float(dt), steps, model, executed, offsets, min_rho, input_cost, between_samples,
                  brake_inside)[0]


def _build(sc: Scenario, spec: stl.Formula, dt: float, steps: int, model: str, executed: np.ndarray, offsets: dict,
           min_rho, input_cost: float, between_samples: bool, brake_inside: bool):
    """The model of eqs. (mpc1)-(mpc3) and its state, input and rho variables."""
    A, B = discrete_dynamics(sc, dt, model)
    lo, hi = sc.state_bounds
    u_lo, u_hi = sc.input_bounds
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
                s = m.var(0, max(abs(u_lo[j]), abs(u_hi[j])), f"|u[{k},{j}]|")
                m.row({s: 1.0, int(u[k, j]): -1.0}, 0.0, np.inf, "abs")
                m.row({s: 1.0, int(u[k, j]): 1.0}, 0.0, np.inf, "abs")
                m.cost[s] = -float(input_cost)
    double = sc.dynamics == "double_integrator"
    if brake_inside and double:
        _brake_rows(m, x[K + 1:], lo, hi, u_hi, K + 1)
    margin = None
    if between_samples:  # a held input bends the path at most a dt^2 / 8 from the chord
        a_max = np.maximum(np.abs(u_lo), np.abs(u_hi))
        margin = np.zeros(n)
        if double and model == "zoh":
            margin[: len(a_max)] = a_max * float(dt) ** 2 / 8
    encoder = _Encoder(m, x, lo, hi, rho, rho_bounds, float(dt), offsets, margin, K)
    top = encoder.encode(spec.nnf(), 0)
    m.lb[top] = 1.0
    return m, x, u, rho


def _solve_plan(sc: Scenario, spec: stl.Formula, m: Model, x: np.ndarray, u: np.ndarray, rho: int, dt: float,
                model: str, solver: str, build_seconds: float, time_limit: float, explain: bool, verbose: bool,
                between_samples: bool, brake_inside: bool) -> Plan:
    sol = solve_model(m, solver, time_limit, explain, verbose)
    states = inputs = rho_value = None
    if sol.x is not None:
        states = sol.x[x]
        inputs = sol.x[u] if len(u) else np.zeros((0, len(sc.input_bounds[0])))
        rho_value = float(sol.x[rho])
    double = sc.dynamics == "double_integrator"
    return Plan(sol.status, rho_value, states, inputs, dt, model, solver, sol.seconds, build_seconds,
                m.size(), sol.gap, sol.conflicts, str(spec), bool(between_samples), bool(brake_inside and double))


# --------------------------------------------------------------------------------------------
# The plan cache


def _cache_inputs(sc, spec, x0, dt, steps, solver, model, min_rho, input_cost, explain, executed, offsets,
                  between_samples, brake_inside) -> dict:
    return {"what": "milp plan", "encoding": ENCODING_REVISION, "spec": str(spec),
            "regions": {name: list(box.extent) for name, box in sorted(spec.regions().items())},
            "state_bounds": [b.tolist() for b in sc.state_bounds],
            "input_bounds": [b.tolist() for b in sc.input_bounds],
            "dynamics": sc.dynamics, "x0": np.asarray(x0, float).tolist(), "dt": float(dt), "steps": int(steps),
            "solver": solver, "model": model, "min_rho": min_rho, "input_cost": float(input_cost),
            "explain": bool(explain), "executed": np.asarray(executed, float).tolist(),
            "offsets": {name: np.asarray(v, float).tolist() for name, v in sorted(offsets.items())},
            "between_samples": bool(between_samples), "brake_inside": bool(brake_inside)}


def _save_plan(p: Plan, folder: Path | None = None) -> None:
    """Into the plan cache, or into ``folder`` (:data:`SHIPPED_PLANS_DIR`) under the same key."""
    import json

    from . import cache

    meta = {k: getattr(p, k) for k in ("status", "rho", "dt", "model", "solver", "solve_seconds", "build_seconds",
                                       "model_size", "gap", "conflicts", "spec", "between_samples", "brake_inside")}
    arrays = {"meta": np.array(json.dumps(meta))}
    if p.states is not None:
        arrays.update(states=p.states, inputs=p.inputs)
    cache.save("plans", p.question, arrays, folder)


def _load_plan(inputs: dict) -> Plan | None:
    """From the plan cache, else from the plans that ship with the package."""
    import json

    from . import cache

    for source, folder in (("cache", None), ("shipped", SHIPPED_PLANS_DIR)):
        hit = cache.load("plans", inputs, folder)
        if hit is not None:
            meta = json.loads(str(hit["meta"]))
            return Plan(states=hit.get("states"), inputs=hit.get("inputs"), source=source, question=inputs, **meta)
    return None
