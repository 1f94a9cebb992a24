"""Notebook 07's exercises: (07.1, Build it) the big-M rows of a disjunction of two boxes in a small MILP of the
student's, judged against the library's encoding (:class:`stlreach_lite.milp_encoding.Encoder`) on cases the
student does not see; the sign (07.2) and the value (07.3) of a sampled plan's robustness on its continuous path;
the optimal margin of a small MILP derived by hand, started at its speed limit (07.4); and whether the MILP plans
from a state just outside scenario 1's computed BRT (07.5)."""

from __future__ import annotations

import numpy as np

from .. import milp, scenarios, stl
from . import close_to, one_of, register, register_function

#: exercise 07.4: the lesson's small spec, started at its speed limit v_x = 0.8
SMALL_X0 = (1.0, 1.5, 0.8, 0.0)
SMALL_SPEC = "F[0,2] px >= 2 & G[0,2] vx <= 0.8 & F[0,2] py <= 1"


def _small_rho() -> float:
    """The optimal rho of the small spec from :data:`SMALL_X0` (dt = 1 s); min_rho=None so that a rho at or
    below 0 is returned as it is."""
    return float(milp.plan(scenarios.free_space({}, hi=(8.0, 5.0)), SMALL_SPEC, SMALL_X0, dt=1.0, min_rho=None).rho)


register(
    "07.4", "The small spec started at its speed limit, v_x = 0.8: what is its optimal rho (within 0.01)?",
    key=_small_rho, compare=close_to(0.01),
    hint="G[0,2] vx <= 0.8 takes its minimum over steps 0, 1 and 2. Which of them can an input change?",
    explanation="0: G[0,2] includes step 0, whose margin 0.8 - v_x,0 = 0 no input can change, so rho <= 0, and "
                "rho = 0 is reached (brake, still pass p_x = 2, reach p_y <= 1). Reading the trade through u0 as "
                "before, forgetting step 0, gives 0.24 (what G[1,2] would have): a margin that is fixed at the start "
                "caps rho whatever the rest of the plan does.",
    wrong=(0.24, 0.18, 0.3),
)

DOOR_X0 = (6.0, 5.0, 0.0, 0.0)


def _sampled_rho_on_path() -> float:
    """rho of door_key's T = 20 s spec on the paper's sampled plan's continuous path, at 0.1 s."""
    door = scenarios.get("door_key")
    plan = milp.plan(door, door.spec(20), x0=DOOR_X0, dt=1.0, between_samples=False, brake_inside=False)
    path = plan.path(np.arange(201) * 0.1)
    return float(stl.robustness(door.spec(20), path, 0.1))


register(
    "07.2", "The door puzzle's sampled T = 20 s plan, evaluated on its path every 0.1 s: is rho there 'positive' or "
            "'negative'?",
    key=lambda: "positive" if _sampled_rho_on_path() > 0 else "negative", compare=one_of("positive", "negative"),
    hint="the 1 s samples are among the 0.1 s ones, and the spec's 'and' takes the least of its conjuncts. A G "
         "takes its minimum over every sample: what can the walls' G do between the steps, at up to 2 m/s?",
    explanation="negative: the keys and the goal are reached at the 1 s samples as before, but G (!O1 & ... & !O5) "
                "takes its minimum over the new samples too, and between its 1 s samples the held inputs carry the "
                "path into the walls (the plan is drawn below), so the 'and' drops below 0. How deep, 07.3 asks.",
    wrong=("positive",),
)

register(
    "07.3", "The door puzzle's rho on the sampled T = 20 s plan's path, sampled every 0.1 s (within 0.01)?",
    key=_sampled_rho_on_path, compare=close_to(0.01),
    hint="which conjunct can the fine samples change? Sample the whole 20 s, both ends included, and give the "
         "robustness function the signal's own step.",
    explanation="about -0.23: between its 1 s samples the held inputs carry the path through two wall corners, and "
                "G !wall takes its minimum over the fine samples too, so rho is minus the depth of the deepest cut "
                "(sampled_072.clearance() says the same). Its positive rho at the samples counted the 1 s samples "
                "only.",
    wrong=(0.2216, 0.0, 0.23),
)

#: near a "boundary" state of the fast run's Monte Carlo of scenario 1 at T = 10 s (at rest, right of T2),
#: where the fast BRT's value is about +0.12: outside the computed set
BOUNDARY_STATE = (8.9, 5.1, 0.0, 0.0)


def boundary_state_plan() -> milp.Plan:
    """The best plan of scenario 1's T = 10 s spec from :data:`BOUNDARY_STATE` (rho < 0 would mean no plan)."""
    sc = scenarios.get("either_or")
    return milp.plan(sc, sc.spec(10), BOUNDARY_STATE, dt=1.0, min_rho=None)


def _boundary_state_plans() -> str:
    """'feasible' if the MILP finds a plan with rho >= 0 from :data:`BOUNDARY_STATE` at T = 10 s, else 'infeasible'."""
    return "feasible" if boundary_state_plan().rho >= 0 else "infeasible"


register(
    "07.5", "(8.9, 5.1) at rest lies just outside the coarse T = 10 s BRT (printed, in metres and grid cells). Is the "
            "MILP from it at T = 10 s 'feasible' (a plan with rho >= 0) or 'infeasible'?",
    key=_boundary_state_plans, compare=one_of("feasible", "infeasible"),
    hint="compare the printed value in grid cells with the computed BRT's error near its zero level, which the "
         "lesson puts at about a cell, and ask which way that error goes: is the computed set too small or too big?",
    explanation="feasible: the plan has rho about +0.07 although the coarse BRT says +0.12 (a quarter of a cell) "
                "outside. The computed BRT is conservative (obstacles grown by half a cell, the scheme's "
                "dissipation), by about a cell on the coarse grid, so within a cell of the zero level it cannot "
                "tell, which is why these states are counted apart.",
    wrong=("infeasible",),
)


# 07.1 · Build it: the big-M rows of "p in A or p in B" -------------------------------------------

def best_margin_either(box_a, box_b, reachable):
    """The teacher's MILP: the largest margin rho with which a point p of ``reachable`` lies in box A or
    in box B (boxes as (xmin, xmax, ymin, ymax)), with scipy.optimize.milp. Variables (px, py, rho, zA, zB);
    each box's four faces a.p <= b hold with margin rho when its binary is 1 (big-M rows), and
    zA + zB >= 1 is the disjunction."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    lo, hi = np.array(reachable[0::2], float), np.array(reachable[1::2], float)
    corners = np.array([box_a, box_b, reachable], float)
    span = float(max(corners[:, 1].max() - corners[:, 0].min(), corners[:, 3].max() - corners[:, 2].min()))
    rho_max = span  # |rho| <= the width of the picture: no margin can be larger
    rows, upper = [], []
    for k, (xmin, xmax, ymin, ymax) in enumerate((box_a, box_b)):
        for a, b in (((-1, 0), -xmin), ((1, 0), xmax), ((0, -1), -ymin), ((0, 1), ymax)):
            # M bounds a.p + rho - b over p in reachable and rho <= rho_max: the row is idle when z = 0
            big_m = max(0.0, max(a[0] * x + a[1] * y for x in (lo[0], hi[0]) for y in (lo[1], hi[1])) + rho_max - b)
            z = [0.0, 0.0]
            z[k] = big_m
            rows.append([a[0], a[1], 1.0, *z])  # a.p + rho + M z <= b + M, i.e. a.p + rho - M (1 - z) <= b
            upper.append(b + big_m)
    constraints = [LinearConstraint(rows, -np.inf, upper), LinearConstraint([[0, 0, 0, 1, 1]], 1, np.inf)]
    result = milp(c=[0, 0, -1, 0, 0], constraints=constraints, integrality=[0, 0, 0, 1, 1],
                  bounds=Bounds([*lo, -rho_max, 0, 0], [*hi, rho_max, 1, 1]))
    return float(result.x[2])


def _library_margin(box_a, box_b, reachable) -> float:
    """The library's encoding of ``A | B`` (:class:`stlreach_lite.milp_encoding.Encoder`: a binary per face,
    an *and* per box, an *or* over the two) at one point free in ``reachable``, solved by HiGHS."""
    from ..lp import Model, solve_model
    from ..milp_encoding import Encoder
    from ..regions import Box

    lo, hi = np.array(reachable[0::2], float), np.array(reachable[1::2], float)
    model = Model()
    x = np.array([[model.var(lo[i], hi[i], f"p{'xy'[i]}") for i in range(2)]])
    span = float(np.max(np.abs(np.concatenate([hi - lo, lo, hi])))) + max(np.ptp(box_a), np.ptp(box_b))
    rho_bounds = (-2 * span - 1, 2 * span + 1)
    rho = model.var(*rho_bounds, "rho")
    model.cost[rho] = 1.0
    regions = {"A": Box.from_extent(*box_a), "B": Box.from_extent(*box_b)}
    top = Encoder(model, x, lo, hi, rho, rho_bounds, 1.0, {}).encode(stl.parse("A | B", regions).nnf(), 0)
    model.lb[top] = 1.0
    solution = solve_model(model)
    if solution.x is None:
        raise RuntimeError(f"the library's MILP ended {solution.status}")
    return float(solution.x[rho])


def _either_cases() -> list[tuple]:
    """Fixed cases (p can reach A only, both, neither; A and B far apart on a 10 m map) and random
    ones: boxes and a reachable square on [-5, 5]^2, drawn with a fixed seed."""
    cases = [((-3.5, -2.5, -0.5, 0.5), (2.5, 3.5, -0.5, 0.5), (-4.0, -2.0, -1.0, 1.0)),  # A only
             ((-3.5, -2.5, -0.5, 0.5), (2.5, 3.5, -0.5, 0.5), (-1.0, 1.0, -1.0, 1.0)),  # neither: rho < 0
             ((-4.0, 0.0, -1.0, 3.0), (1.0, 2.0, -4.0, -3.0), (-1.0, 1.5, -4.5, 0.0)),  # both, A deeper
             ((-5.0, -4.0, 4.0, 5.0), (4.0, 5.0, -5.0, -4.0), (3.0, 5.0, -5.0, -3.0))]  # B only, far corners
    rng = np.random.default_rng(64)
    for _ in range(6):
        boxes = []
        for _ in range(3):
            centre, half = rng.uniform(-4, 4, 2), rng.uniform(0.3, 1.2, 2)
            x0, x1 = np.clip([centre[0] - half[0], centre[0] + half[0]], -5, 5)
            y0, y1 = np.clip([centre[1] - half[1], centre[1] + half[1]], -5, 5)
            boxes.append(tuple(round(float(v), 3) for v in (x0, x1, y0, y1)))
        cases.append(tuple(boxes))
    return cases


def _describe_either(case) -> str:
    a, b, reachable = case
    return f"A = {a}, B = {b}, p in {reachable}"


def _rows_with(box_a, box_b, reachable, big_m=None, flip=False, need=1.0, disjunction=True):
    """The teacher's rows with one thing changed (for the wrong answers below)."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    lo, hi = np.array(reachable[0::2], float), np.array(reachable[1::2], float)
    rho_max = 20.0
    rows, upper = [], []
    for k, (xmin, xmax, ymin, ymax) in enumerate((box_a, box_b)):
        for a, b in (((-1, 0), -xmin), ((1, 0), xmax), ((0, -1), -ymin), ((0, 1), ymax)):
            m = big_m if big_m is not None else 2 * rho_max
            z = [0.0, 0.0]
            z[k] = -m if flip else m  # flipped: a.p + rho - M z <= b, the row idle when z = 1
            rows.append([a[0], a[1], 1.0, *z])
            upper.append(b if flip else b + m)
    constraints = [LinearConstraint(rows, -np.inf, upper)]
    if disjunction:
        constraints.append(LinearConstraint([[0, 0, 0, 1, 1]], need, np.inf))
    result = milp(c=[0, 0, -1, 0, 0], constraints=constraints, integrality=[0, 0, 0, 1, 1],
                  bounds=Bounds([*lo, -rho_max, 0, 0], [*hi, rho_max, 1, 1]))
    return float(result.x[2])


def _m_too_small(box_a, box_b, reachable):
    """Wrong: M = 1 m ("surely big enough"): a box far from p still constrains it when its binary is 0."""
    return _rows_with(box_a, box_b, reachable, big_m=1.0)


def _binary_flipped(box_a, box_b, reachable):
    """Wrong: M z instead of M (1 - z): the binary that says "in this box" relaxes its rows instead."""
    return _rows_with(box_a, box_b, reachable, flip=True)


def _and_for_or(box_a, box_b, reachable):
    """Wrong: zA + zB >= 2, both boxes at once: the rows of A & B, not A | B."""
    return _rows_with(box_a, box_b, reachable, need=2.0)


def _no_sum_row(box_a, box_b, reachable):
    """Wrong: the disjunction's row zA + zB >= 1 forgotten: both binaries 0 relax everything."""
    return _rows_with(box_a, box_b, reachable, disjunction=False)


register_function(
    "07.1", "Write the big-M MILP of 'p in A or p in B' for one point p free in a box, maximising the margin rho: "
            "best_margin_either(box_a, box_b, reachable) -> rho.",
    solution=best_margin_either, reference=_library_margin, cases=_either_cases, describe=_describe_either,
    atol=1e-6,
    hint="variables (px, py, rho, zA, zB), px and py bounded by `reachable`, zA and zB binary, rho free: give it "
         "bounds below 0 too (scipy's milp bounds every variable to [0, inf) by default), e.g. minus and plus "
         "the width of the picture. Each face a.p <= b of A gives a.p + rho - M (1 - zA) <= b (the same for B "
         "with zB), and zA + zB >= 1 is the 'or'. M must bound a.p + rho - b over everything p and rho can be "
         "(the corners of `reachable`, and rho's bounds), or a box with its binary at 0 still cuts the plan; "
         "maximise rho (scipy's milp minimises: c = -1 on rho).",
    explanation="the library writes the same thing in pieces: one binary per face (a ranged row that also says "
                "'margin <= rho' when it is 0), an 'and' over the four faces (z <= z_i, z >= sum z_i - 3) for each "
                "box, and an 'or' over the two boxes (z >= z_A, z >= z_B, z <= z_A + z_B), with its M from the "
                "state bounds and rho's bounds, as yours. Both answer the largest margin, the robustness of the "
                "best point: inside a box, the distance to its nearest face; outside both, minus the distance to "
                "the nearer one.",
    wrong=(_m_too_small, _binary_flipped, _and_for_or, _no_sum_row),
)
