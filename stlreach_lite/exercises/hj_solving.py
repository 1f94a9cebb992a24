"""Notebook 05's exercises: what the engine solves (the stage programme), the horizon identity, and
the Build it of a grid-refinement study (the observed order of the error). Every key compiles a
programme (:func:`stlreach_lite.reach.programme`) or fits a line, and solves nothing."""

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


# Build it: the observed order of a refinement study (the lesson's "Build it" section) ----------------

#: the p_y axis's worst errors that ``benchmarks/bench_convergence.py`` measured at the paper's scheme
#: (p_y cells 41 to 241), one fixed case of the check below: a measured study, flat at first
MEASURED_AXIS = ((41, 61, 81, 121, 161, 241), (0.0884, 0.0884, 0.0666, 0.0511, 0.0409, 0.0336))


def _order_solution(cell_sizes, errors):
    """The teacher's few lines: the slope of the least-squares line through (log cell, log error)."""
    x, y = np.log(np.asarray(cell_sizes, float)), np.log(np.asarray(errors, float))
    x, y = x - x.mean(), y - y.mean()
    return float(np.sum(x * y) / np.sum(x * x))


def _order_cases() -> list[tuple]:
    """An exact power law, the measured axis study (in either order), then random C dx^p studies with
    multiplicative noise (seeded): 3 to 7 levels, refined by factors of 1.3 to 2, p from 0.3 to 2."""
    cells = 15.0 / np.array([41.0, 81.0, 161.0])
    measured_cells = 15.0 / np.array(MEASURED_AXIS[0], float)
    measured = np.array(MEASURED_AXIS[1])
    cases = [(cells, 0.7 * cells**0.5), (measured_cells, measured), (measured_cells[::-1], measured[::-1])]
    rng = np.random.default_rng(405)
    for _ in range(8):
        levels = int(rng.integers(3, 8))
        coarsest = rng.uniform(0.1, 1.0)
        cells = coarsest / np.cumprod(np.r_[1.0, rng.uniform(1.3, 2.0, levels - 1)])
        errors = rng.uniform(0.05, 5.0) * cells ** rng.uniform(0.3, 2.0) * np.exp(rng.normal(0.0, 0.1, levels))
        cases.append((cells, errors))
    return cases


def _describe_order_case(case) -> str:
    cells, errors = case
    return f"cell sizes {np.array2string(cells, precision=4)}, errors {np.array2string(errors, precision=4)}"


def _order_against_cells(cell_sizes, errors):  # the slope against the number of cells, 1 / cell: the sign flips
    return _order_solution(1.0 / np.asarray(cell_sizes, float), errors)


def _order_log_error_only(cell_sizes, errors):  # log of the error against the cell itself
    x, y = np.asarray(cell_sizes, float), np.log(np.asarray(errors, float))
    return float(np.polyfit(x, y, 1)[0])


def _order_log_cell_only(cell_sizes, errors):  # the error itself against log cell
    x, y = np.log(np.asarray(cell_sizes, float)), np.asarray(errors, float)
    return float(np.polyfit(x, y, 1)[0])


def _order_last_two(cell_sizes, errors):  # the two finest levels only, as given
    cells, errs = np.asarray(cell_sizes, float), np.asarray(errors, float)
    return float(np.log(errs[-1] / errs[-2]) / np.log(cells[-1] / cells[-2]))


register_function(
    "05.1", "The observed order of a refinement study: the least-squares slope of log(error) against "
            "log(cell size)",
    solution=_order_solution, reference=convergence.observed_order, cases=_order_cases,
    describe=_describe_order_case, atol=1e-6, rtol=1e-6,
    hint="e = C dx^p is a straight line once both sides are logarithms: log e = log C + p log dx. Put log of "
         "the cell size (not of the number of cells) on the x axis and log of the error on the y axis, fit one "
         "least-squares line through every level (not only the finest two), and return its slope as a float.",
    explanation="p = sum((x - x.mean()) (y - y.mean())) / sum((x - x.mean())^2) with x = log dx, y = log e: "
                "the slope of e = C dx^p on log-log axes (np.polyfit(x, y, 1)[0] computes the same). Fitting "
                "every level averages out a level that is not yet in the asymptotic range (a measured study is "
                "often flat at its coarsest levels); two levels alone would take that noise at face value.",
    wrong=(_order_against_cells, _order_log_error_only, _order_log_cell_only, _order_last_two),
)
