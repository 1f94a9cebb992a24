"""Notebook 05's exercises: what the engine solves (the stage programme), the horizon identity, and
the Build it of a grid-refinement study on scenario 1's p_y axis. The keys of 05.2-05.5 compile a
programme (:func:`stlreach_lite.reach.programme`) and solve nothing; 05.1's cases solve a few coarse 2-D
grids (about a second each, cached after the first run)."""

from __future__ import annotations

import numpy as np

from .. import convergence, programme, reach, scenarios
from . import close_to, register, register_function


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


def _stage_solves() -> int:
    """The MRA's stage solves of scenario 3 at T = 20 s, the keep stage not counted."""
    prog = _door_key()
    reach_stages = [s for s in prog.stages if s.reaches]
    if len(reach_stages) != prog.schedule.stage_solves:
        raise AssertionError(f"{len(reach_stages)} stages with a target, the schedule says "
                             f"{prog.schedule.stage_solves}")
    return prog.schedule.stage_solves


register(
    "05.2", "Scenario 3 at T = 20 s: how many stage solves does the MRA need (the keep stage not counted)?",
    key=_stage_solves, compare=close_to(0.0),
    hint="print(reach.programme(sc3, sc3.spec(20))) and count the lines named W{...}: one per what? "
         "(its second line says how the plan is made)",
    explanation="7 = 2^3 - 1: one stage per non-empty subset of the three obligations still to do, since every "
                "ordering that has the same obligations left shares the same stage. Enumerating the 3! = 6 "
                "orderings with a stage per obligation would take 3! x 3 = 18.",
    wrong=(18, 12, 6),
)


def _reads_keep() -> set[str]:
    """The stages of scenario 3's programme that read the keep stage's tube."""
    return {s.name for s in _door_key().stages if any(r.node == "keep" for r in s.reads)}


register(
    "05.3", "Scenario 3 at T = 20 s: which stages read the keep stage's tube? (a list of names)",
    key=_reads_keep, compare=same_stages,
    hint="look for keep(t) in the target column of the printed programme; which stages end the mission?",
    explanation="W{K1}, W{K2} and W{goal}: a stage with one obligation left ends the mission, so its target is that "
                "obligation's set intersected with keep(t) (the invariants can still hold until T from there). "
                "A stage with more to do targets the next W stage instead, which carries keep already.",
    wrong=(["W{K1,K2,goal}"], ["W{K1}", "W{K2}", "W{goal}", "W{K1,K2,goal}"], ["W{goal}"]),
)


def _read_time() -> float:
    """At which time of scenario 2's T = 15 s tube the T = 11 s problem starts (the horizon identity)."""
    sc = scenarios.get("intersection")
    longer, shorter = sc.spec(15), sc.spec(11)
    if programme.end_anchored_horizon(longer) is None or programme.with_horizon(longer, 11) != shorter:
        raise AssertionError("spec(11) is not the T = 11 member of spec(15)'s family")
    return longer.horizon() - shorter.horizon()


register(
    "05.4", "Scenario 2's T = 15 s tube is solved. At which time t do you read it to get the T = 11 s BRT "
            "(the T = 11 s mission's set at its start)?",
    key=_read_time, compare=close_to(1e-6),
    hint="what is asked at time t depends only on the time left, T - t.",
    explanation="t = 15 - 11 = 4 s: every window of spec(T) is [0, T] here, so h_11(0, x) = h_15(0 + 15 - 11, x). "
                "The engine reads the shorter horizon from the longer tube this way instead of solving it.",
    wrong=(11, 0, 15),
)


def _late_stages() -> set[str]:
    """The stages of scenario 1's T = 10 s programme that are solved over [5, 10] s only."""
    sc = scenarios.get("either_or")
    prog = reach.programme(sc, sc.spec(10))
    return {s.name for s in prog.stages if s.needed_from == 5 and s.active_until == 10}


register(
    "05.5", "Scenario 1 at T = 10 s: which stages are solved over [5, 10] s only? (a list of names)",
    key=_late_stages, compare=same_stages,
    hint="read the 'solve [a, b] s' of each line of the programme, then ask who reads that stage and at "
         "which times: a dwell that starts at s in [0, 5] ends at s + 5.",
    explanation="keep and W{goal}. W{goal} is read only where W{T1|T2,goal}'s dwell ends: started at s in [0, 5], "
                "it ends at s + 5 in [5, 10]. keep is read where W{T1|T2}'s dwell ends (also in [5, 10]) and by "
                "W{goal}'s target keep(t) at the times W{goal} is solved. So no value of theirs before 5 s is ever "
                "read. W{T1|T2} and W{T1|T2,goal} are read from 0 (the result at t = 0) and end at 5, the last "
                "time a dwell can start.",
    wrong=(["keep"], ["W{goal}"], ["W{T1|T2}", "W{T1|T2,goal}"]),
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
