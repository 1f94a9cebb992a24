r"""Branch and bound on a small mixed-integer linear programme, node by node: the core of what a MILP
solver (HiGHS, Gurobi) does with the programmes of :mod:`stlreach_lite.milp_encoding`, written out so
that notebook 07 can draw it.

The programme is ``max c.x`` subject to ``A_ub x <= b_ub`` and ``lo <= x <= hi``, with the variables
of ``integers`` integral. Each node solves the **LP relaxation** (integrality dropped) over its own
bounds with :func:`scipy.optimize.linprog`:

- no solution: the node is *infeasible* and dropped;
- its LP value is at most the best integral value found so far (the **incumbent**): *pruned by
  bound*, since no integral point below it can do better than its relaxation;
- its solution is integral: a new incumbent when it is better;
- otherwise it *branches* on its first fractional integer variable ``x_i = v``: one child with
  ``x_i <= floor(v)``, one with ``x_i >= ceil(v)``; every integral point lies in one of them, and the
  fractional solution in neither.

The children are explored depth first, the one nearer ``v`` first. The LP value of the root is an
upper bound on the optimum (the relaxation allows more), and the incumbent a lower bound; the search
ends when no open node's bound exceeds the incumbent. Real solvers add presolve, cutting planes,
heuristics and better branching rules; the bounds they report (``mip_gap``) are these two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class Node:
    """One LP relaxation of the search: its bounds on the integer variables, its LP solution and what
    was decided there (``branched``, ``incumbent``, ``incumbent, beaten later``, ``pruned by bound``,
    ``infeasible``)."""

    id: int
    parent: int | None
    depth: int
    bounds: dict[int, tuple[float, float]]  # integer variable -> (lo, hi) at this node
    x: np.ndarray | None
    value: float | None  # the LP relaxation's optimum here: a bound on every integral point below
    status: str = ""
    branch: str = ""  # the row that made this node, e.g. "z <= 0"
    incumbent: float | None = None  # the best integral value known when the node was solved


@dataclass
class Search:
    nodes: list[Node]
    x: np.ndarray | None  # the optimum (None: no integral point)
    value: float | None


def solve(c, A_ub, b_ub, bounds, integers, names=None, tol: float = 1e-9) -> Search:
    """``max c.x`` s.t. ``A_ub x <= b_ub``, ``bounds[i] = (lo_i, hi_i)``, ``x_i`` integral for ``i in
    integers``, by branch and bound; every node is kept (:class:`Node`) in the order it was solved."""
    from scipy.optimize import linprog

    c, A_ub, b_ub = np.asarray(c, float), np.asarray(A_ub, float), np.asarray(b_ub, float)
    names = names or [f"x{i}" for i in range(len(c))]
    nodes: list[Node] = []
    best_x, best = None, -math.inf
    stack = [(None, 0, {}, "")]
    while stack:
        parent, depth, fixed, branch = stack.pop()
        here = [fixed.get(i, bounds[i]) for i in range(len(c))]
        lp = linprog(-c, A_ub=A_ub, b_ub=b_ub, bounds=here, method="highs")
        node = Node(len(nodes), parent, depth, dict(fixed), None, None, branch=branch,
                    incumbent=None if best_x is None else best)
        nodes.append(node)
        if lp.status != 0:
            node.status = "infeasible"
            continue
        node.x, node.value = lp.x, float(-lp.fun)
        if node.value <= best + tol:
            node.status = "pruned by bound"
            continue
        fractional = [i for i in integers if abs(lp.x[i] - round(lp.x[i])) > 1e-7]
        if not fractional:
            node.status = "incumbent"
            best_x, best = lp.x.copy(), node.value
            continue
        node.status = "branched"
        i = fractional[0]
        v, (lo, hi) = lp.x[i], here[i]
        down = (node.id, depth + 1, {**fixed, i: (lo, math.floor(v))}, f"{names[i]} <= {math.floor(v):g}")
        up = (node.id, depth + 1, {**fixed, i: (math.ceil(v), hi)}, f"{names[i]} >= {math.ceil(v):g}")
        stack += [up, down] if v - math.floor(v) < 0.5 else [down, up]  # the nearer child is popped first
    for node in nodes:  # an incumbent that a later one beat
        if node.status == "incumbent" and node.value < best - tol:
            node.status = "incumbent, beaten later"
    return Search(nodes, best_x, None if best_x is None else best)


def draw_tree(ax, search: Search, names) -> None:
    """The search tree: each node with its branch row, LP value (the bound below it) and decision."""
    colours = {"branched": "0.85", "incumbent": "#b6e3b6", "incumbent, beaten later": "#f3e1a8",
               "pruned by bound": "#f3c2c2", "infeasible": "#dddddd"}
    depth = max(n.depth for n in search.nodes)
    leaves = [n for n in search.nodes if n.status != "branched"]
    place: dict[int, tuple[float, float]] = {}
    for k, leaf in enumerate(leaves):  # leaves side by side, parents above the middle of their children
        place[leaf.id] = (k, -leaf.depth)
    for node in sorted(search.nodes, key=lambda n: -n.depth):
        if node.id not in place:
            kids = [place[m.id][0] for m in search.nodes if m.parent == node.id]
            place[node.id] = (float(np.mean(kids)), -node.depth)
    for node in search.nodes:
        if node.parent is not None:
            (x0, y0), (x1, y1) = place[node.parent], place[node.id]
            ax.plot([x0, x1], [y0, y1], color="0.4", lw=1, zorder=1)
            ax.annotate(node.branch, ((x0 + x1) / 2, (y0 + y1) / 2), fontsize=8, ha="center", va="center",
                        bbox={"fc": "white", "ec": "none", "pad": 1})
    for node in search.nodes:
        x, y = place[node.id]
        values = "" if node.x is None else "\n" + ", ".join(f"{name} = {v:.3g}" for name, v in zip(names, node.x))
        bound = "no LP solution" if node.value is None else f"LP bound {node.value:.3g}"
        ax.annotate(f"node {node.id}: {bound}{values}\n{node.status}", (x, y), ha="center", va="center", fontsize=8,
                    bbox={"boxstyle": "round", "fc": colours[node.status], "ec": "0.3"}, zorder=2)
    ax.set_xlim(-0.7, len(leaves) - 0.3)
    ax.set_ylim(-depth - 0.6, 0.6)
    ax.set_axis_off()


def draw_relaxation(ax, A_ub, b_ub, bounds, points: int = 400, **style):
    """Shade the LP relaxation ``{A_ub x <= b_ub, bounds}`` of a two-variable programme (its outline when
    ``fill=False`` is in ``style``); returns the contour set."""
    A_ub, b_ub = np.asarray(A_ub, float), np.asarray(b_ub, float)
    (x_lo, x_hi), (y_lo, y_hi) = bounds
    gx, gy = np.meshgrid(np.linspace(x_lo, x_hi, points), np.linspace(y_lo, y_hi, points))
    slack = np.max(A_ub[:, 0, None, None] * gx + A_ub[:, 1, None, None] * gy - b_ub[:, None, None], axis=0)
    style = {"color": "tab:blue", "alpha": 0.25, **style}
    if style.pop("fill", True):
        return ax.contourf(gx, gy, slack, levels=[-np.inf, 1e-9], colors=[style["color"]], alpha=style["alpha"])
    return ax.contour(gx, gy, slack, levels=[1e-9], colors=[style["color"]],
                      linestyles=style.get("linestyles", "--"), linewidths=1.2)
