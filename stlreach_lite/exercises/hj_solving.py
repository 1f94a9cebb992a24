"""Notebook 05's exercises: the Build it of a grid-refinement study on scenario 1's p_y axis (05.1), the
cells its observed order asks for (05.3), the door puzzle's stage count with the doors in their own stages
(05.2), the mission a longer tube answers (05.4) and which stages are solved over half of it, and why (05.5). The
keys of 05.2, 05.4 and 05.5 compile a programme or a formula and solve nothing; 05.1's cases and 05.3's key
read the lesson's three 2-D levels (seconds each when cold, cached after the first run)."""

from __future__ import annotations

import re

import numpy as np

from .. import convergence, programme, reach, scenarios, stl
from . import close_to, one_of, register, register_function


def _names(answer) -> set[str]:
    """Stage names as a set, ignoring case and spaces (``"w{k1}"`` is ``"W{K1}"``)."""
    if isinstance(answer, str) or not hasattr(answer, "__iter__"):
        raise TypeError('give the stage names as a list, e.g. ["W{K1}", "W{K2}"]')
    return {"".join(str(name).split()).lower() for name in answer}


def same_stages(answer, key) -> bool:
    return _names(answer) == _names(key)


def _door_key():
    sc = scenarios.get("door_key")
    return reach.programme(sc, sc.spec(20))


def _stage_solves_own_scope() -> int:
    """The MRA's stage solves of scenario 3 at T = 20 s with each until's constraint held in its own stage
    only (``MRAOptions(until_scope="own")``), the keep stage not counted."""
    sc = scenarios.get("door_key")
    prog = reach.programme(sc, sc.spec(20), mra_options=reach.MRAOptions(until_scope="own"))
    reach_stages = [s for s in prog.stages if s.reaches]
    if len(reach_stages) != prog.schedule.stage_solves:
        raise AssertionError(f"{len(reach_stages)} stages with a target, the schedule says "
                             f"{prog.schedule.stage_solves}")
    return prog.schedule.stage_solves


register(
    "05.2", "Scenario 3 at T = 20 s (K1 and K2 untils with a door each, then the goal), with each until's "
            "constraint held in its own stage only: how many stage solves (the keep stage not counted)?",
    key=_stage_solves_own_scope, compare=close_to(0.0),
    hint="with the doors in their own stages only, the stages of one subset no longer share a constraint "
         "(going for K1 keeps out of D1, going for the goal does not), so they cannot merge into one solve: "
         "lesson 04's second formula of exercise 04.2, not its first.",
    explanation="12 = 3 x 2^2: a stage per obligation and subset (an edge of lesson 04's lattice), since the "
                "reaches of one subset have different constraints. Held until each key (the default), every "
                "stage of a subset keeps out of the doors still pending and they merge: 7 = 2^3 - 1, the "
                "programme printed below. Enumerating the orderings would take 3! x 3 = 18.",
    wrong=(7, 18, 6),
)


def _cells_for_error(target: float = 0.01) -> float:
    """The p_y cells at which the study's error falls to ``target``, extrapolated from its coarsest level
    along its observed order: e(n) = e_1 (n_1 / n)^p, so n = n_1 (e_1 / target)^(1 / p)."""
    study = convergence.axis_refinement()
    return study.levels[0].points[0] * (study.worst_errors[0] / target) ** (1.0 / study.order())


register(
    "05.3", "With the study's observed order p and its largest error at 41 cells, how many p_y cells bring the "
            "largest error under 0.01 m?",
    key=_cells_for_error, compare=close_to(0.08, relative=True),
    hint="the error goes as C cell^p and the cell is 15 m / n, so e(n) = e(41) (41 / n)^p: solve for n with the "
         "printed p, not the theorem's 1/2 nor a first-order 1.",
    explanation="n = 41 (e_41 / 0.01)^(1/p): with e_41 near 0.088 m and p near 0.56, about 2000 cells in p_y alone, "
                "50 times the coarsest level. On the 4-D map the same cell in p_x too, and the velocity axes "
                "refined with it, is far beyond a grid: a slow order is paid in the power of the dimension.",
    wrong=(362, 140, 3204),  # a first-order error (p = 1), p for 1 / p, the theorem's p = 1/2
)


def _window_left_at_2() -> float:
    """The end a of A's window in the mission that the T = 10 s tube of F[0,4] A & F[0,T] B answers at
    t = 2 s: the tube's member with 8 s left (:func:`stlreach_lite.programme.with_horizon`)."""
    regions = scenarios.get("conflict").regions
    read_at_2 = str(programme.with_horizon(stl.parse("F[0,4] A & F[0,10] B", regions), 8))
    found = re.search(r"F\[0,([0-9.]+)\] A", read_at_2)
    if found is None or "F[0,8] B" not in read_at_2:
        raise AssertionError(f"unexpected member of the tube: {read_at_2}")
    return float(found.group(1))


register(
    "05.4", "For F[0,4] A & F[0,T] B on the conflict toy, the T = 10 s tube is solved. Read at t = 2 s, it "
            "answers F[0,a] A & F[0,8] B for which a, in seconds?",
    key=_window_left_at_2, compare=close_to(1e-9),
    hint="at t = 2 s of the 10 s mission, how much of each window is left? B's ends a fixed time before T; "
         "A's ends at 4 s whatever T is.",
    explanation="a = 2. At t = 2 s of the 10 s mission, B has 8 s left but A only 2 s (its window ends at 4 s, a "
                "fixed time, not a fixed time before T): the tube there answers F[0,2] A & F[0,8] B, not the 8 s "
                "mission F[0,4] A & F[0,8] B. The identity h_T(t, x) = h_T'(t + T' - T, x) holds for the family "
                "whose windows all end a fixed time before T.",
    wrong=(4, 0, 6),
)


def _late_stages() -> set[str]:
    """The stages of scenario 1's T = 10 s programme that are solved over [5, 10] s only."""
    sc = scenarios.get("either_or")
    prog = reach.programme(sc, sc.spec(10))
    return {s.name for s in prog.stages if s.needed_from == 5 and s.active_until == 10}


#: the reasons offered in exercise 05.5 for why a stage's values before 5 s are never read
WHY_0505 = {
    "a": "they are read only where a dwell ends, at s + 5 with s >= 0, or by a stage solved over [5, 10] itself",
    "b": "the horizon identity reads them from the T = 5 s tube",
    "c": "their targets are empty before 5 s",
}


def _late_stages_and_why() -> tuple[set[str], str]:
    return _late_stages(), "a"


def _same_stages_and_why(answer, key) -> bool:
    if isinstance(answer, str) or not hasattr(answer, "__len__") or len(answer) != 2:
        raise ValueError('answer a pair: (a list of stage names, "a", "b" or "c")')
    stages, why = answer
    return one_of(*WHY_0505)(why, key[1]) and same_stages(stages, key[0])


register(
    "05.5", "Scenario 1 at T = 10 s: which stages are solved over [5, 10] s only, and why is no value of theirs "
            "before 5 s ever read? (a list of names, and a, b or c)",
    key=_late_stages_and_why, compare=_same_stages_and_why,
    hint="read the 'solve [a, b] s' of each line of the programme at the top of the lesson, then ask who reads "
         "that stage and at which times: a dwell that starts at s in [0, 5] ends at s + 5.",
    explanation="keep and W{goal}, (a). W{goal} is read only where W{T1|T2,goal}'s dwell ends: started at s in "
                "[0, 5], it ends at s + 5 in [5, 10]. keep is read where W{T1|T2}'s dwell ends (also in [5, 10]) "
                "and by W{goal}'s target keep(t) at the times W{goal} is solved. W{T1|T2} and W{T1|T2,goal} are "
                "read from 0 (the result at t = 0) and end at 5, the last time a dwell can start.",
    wrong=((["keep", "W{goal}"], "b"), (["keep", "W{goal}"], "c"), (["keep"], "a"), (["W{goal}"], "a"),
           (["W{T1|T2}", "W{T1|T2,goal}"], "a")),
)


# Build it: a grid-refinement study on scenario 1's p_y axis (the lesson's "Build it" section) -----------

#: the cases' levels are the lesson's own (``convergence.AXIS_LEVELS``, at its scheme and time step): the tubes
#: the lesson's study and ``tests/test_engine_convergence.py`` solve anyway, so the check adds no solve
CHECK_LEVELS = convergence.AXIS_LEVELS


def _axis_values(levels, heights, t):
    """The engine's value at rest at ``heights`` on each level's grid, read at time ``t`` of the tube of
    spec(10) (``t = 2`` s: 8 s to go), and the p_y cell of each level."""
    sc = scenarios.either_or_vertical()
    states = np.stack([np.asarray(heights, float), np.zeros(len(heights))], axis=1)
    values, cells = [], []
    for n, m in levels:
        tube = reach.feasible_set(sc, sc.spec(10), grid_points=(n, m), accuracy="very_high", time_step=0.25,
                                  progress=False)
        values.append(tube.value(states, t=t))
        cells.append(15.0 / n)
    return np.array(values), np.array(cells)


def _study_solution(levels, heights):
    """The teacher's few lines: solve each level, read it with 8 s to go, the largest error against the
    closed form, then the least-squares slope of log(error) against log(cell)."""
    values, cells = _axis_values(levels, heights, t=2.0)
    worst = (values - convergence.axis_truth(heights)).max(axis=1)
    x, y = np.log(cells) - np.log(cells).mean(), np.log(worst) - np.log(worst).mean()
    return worst, float(np.sum(x * y) / np.sum(x * x))


def _study_reference(levels, heights):
    """The library's study (:func:`stlreach_lite.convergence.axis_refinement`)."""
    study = convergence.axis_refinement(levels, heights=heights)
    return study.worst_errors, study.order()


def _study_cases() -> list[tuple]:
    """Two fixed studies (the lesson's, coarse to fine on T2's ten heights; two levels fine to coarse),
    then random ones (seeded): two or three of the levels in a random order, at a random subset of the
    heights."""
    coarse, middle, fine = CHECK_LEVELS
    heights = convergence.HEIGHTS
    cases = [((coarse, middle, fine), heights), ((fine, coarse), heights)]
    rng = np.random.default_rng(501)
    for _ in range(3):
        picked = rng.permutation(len(CHECK_LEVELS))[: int(rng.integers(2, 4))]
        subset = np.sort(rng.choice(heights, size=int(rng.integers(3, 8)), replace=False))
        cases.append((tuple(CHECK_LEVELS[k] for k in picked), subset))
    return cases


def _describe_study_case(case) -> str:
    levels, heights = case
    return f"levels {', '.join(f'{n}x{m}' for n, m in levels)}, heights {np.array2string(heights, precision=2)}"


def _order(cells, worst):
    with np.errstate(invalid="ignore", divide="ignore"):  # a wrong error can be negative: no logarithm
        return float(np.polyfit(np.log(cells), np.log(worst), 1)[0]) if np.all(worst > 0) else float("nan")


def _study_wrong_sign(levels, heights):  # value minus the margin r, not minus the true value -r
    values, cells = _axis_values(levels, heights, t=2.0)
    worst = (values + convergence.axis_truth(heights)).max(axis=1)
    return worst, _order(cells, worst)


def _study_mean(levels, heights):  # the mean error over the heights, not the largest
    values, cells = _axis_values(levels, heights, t=2.0)
    worst = (values - convergence.axis_truth(heights)).mean(axis=1)
    return worst, _order(cells, worst)


def _study_at_start(levels, heights):  # read at t = 0 (10 s to go), not with 8 s to go
    values, cells = _axis_values(levels, heights, t=0.0)
    worst = (values - convergence.axis_truth(heights)).max(axis=1)
    return worst, _order(cells, worst)


def _study_against_cell_count(levels, heights):  # the slope against n, not against the cell 15 / n
    values, cells = _axis_values(levels, heights, t=2.0)
    worst = (values - convergence.axis_truth(heights)).max(axis=1)
    return worst, _order(15.0 / cells, worst)


register_function(
    "05.1", "A grid-refinement study on scenario 1's p_y axis: at each level the largest value - truth at rest "
            "with 8 s to go, then the observed order",
    solution=_study_solution, reference=_study_reference, cases=_study_cases, describe=_describe_study_case,
    atol=1e-6, rtol=1e-6,
    hint="read each tube at t = 2.0 (a 10 s tube with 8 s to go), take the error as value - "
         "convergence.axis_truth(heights) (the truth is the value -r, not the margin r) and its largest over the "
         "heights (not the mean). The order is the least-squares slope of log(error) against log(cell), the "
         "cell 15 / n metres (not n).",
    explanation="Each level is one HJ solve on a (p_y, v_y) grid; its value with 8 s to go minus the closed "
                "form's -r is positive where the grid is conservative, and the largest over the heights is the "
                "sup-norm error that a bound like C cell^(1/2) speaks of. Fitting log e = log C + p log(cell) "
                "through every level, not only the finest two, gives the order p and averages out a level not "
                "yet in the asymptotic range.",
    wrong=(_study_wrong_sign, _study_mean, _study_at_start, _study_against_cell_count),
)
