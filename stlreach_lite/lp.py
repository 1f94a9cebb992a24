"""A solver-neutral linear and mixed-integer linear programme, and its back ends.

:class:`Model` is ``max c.x`` subject to ``row_lo <= A x <= row_hi`` and ``lb <= x <= ub`` with some
``x`` integer; it knows nothing of STL. :func:`solve_model` hands it to HiGHS through ``highspy``
(the default) or to Gurobi through ``gurobipy`` (optional; its pip licence caps models at 2000
variables and 2000 constraints) and returns a :class:`Solution`. HiGHS solves no mixed-integer QP, so
objectives stay linear.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

SOLVERS = ("highs", "gurobi")


class SolverUnavailable(RuntimeError):
    """The requested back end cannot solve this model here (not installed, or licence too small)."""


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
