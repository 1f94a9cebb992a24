"""The engine's error bound (beyond the paper): what the monitor's alarm allows for the grid's value lying
above the truth, its parts measured against closed forms and the MILP; and the crop's promise that no
rest state the closed form calls infeasible is feasible at either fidelity's grid."""

import json

import numpy as np
import pytest

from stlreach_lite import closed_form, convergence, engine_error, families, monitor, scenarios


def test_the_bound_is_half_a_position_cell_plus_the_axis_schemes_excess_and_shrinks_with_the_cell():
    sc = scenarios.get("either_or")
    options = families.family_tube_options(sc)
    coarse = engine_error.closed_form_bound(sc, **options)
    assert coarse.keep_out == pytest.approx(0.5 * 15.0 / options["grid_points"][0])
    axis = convergence.axis_refinement(levels=((31, 11),), accuracy=options["accuracy"],
                                       time_step=options["time_step"])  # the family grid's cells on the p_y axis
    assert coarse.scheme == pytest.approx(axis.levels[0].worst) and coarse.scheme > 0
    assert coarse.bound == pytest.approx(coarse.keep_out + coarse.scheme)
    fine = engine_error.closed_form_bound(sc, (61, 61, 21, 21), options["accuracy"], options["time_step"])
    assert fine.keep_out < coarse.keep_out and fine.scheme < coarse.scheme  # both parts fall with the cell
    with pytest.raises(ValueError, match="double integrator"):
        engine_error.closed_form_bound(scenarios.get("conflict"), (21, 21), "medium", 0.5)  # a single integrator


def test_milp_witnesses_count_only_the_grid_they_were_measured_on(tmp_path):
    sc = scenarios.get("either_or")
    grid = engine_error.grid_key(sc, (31, 31, 11, 11), "medium", 0.5)
    path = tmp_path / "witnesses.json"
    rows = [{"error_at_least": 0.31}, {"error_at_least": None}, {"error_at_least": 0.72}]
    path.write_text(json.dumps({"grid": grid, "rows": rows}))
    assert engine_error.milp_witnesses(grid, path) == (0.72, 2)
    other = engine_error.grid_key(sc, (41, 41, 21, 21), "medium", 0.5)
    assert engine_error.milp_witnesses(other, path) == (None, 0)
    assert engine_error.milp_witnesses(grid, tmp_path / "missing.json") == (None, 0)
    parts = engine_error.EngineError(grid, 0.25, 0.2, witnessed=0.72, witnesses=2)
    assert parts.bound == pytest.approx(0.72) and "0.720" in parts.describe()
    assert engine_error.EngineError(grid, 0.25, 0.2, witnessed=0.1).bound == pytest.approx(0.45)


class Source:
    """A family's shape: a value, margins per time, and an engine-error bound of its grid."""

    def __init__(self, value, bound):
        self.constant, self.engine_error = value, engine_error.EngineError({}, bound, 0.0)

    def value(self, x, t, offset):
        return np.full(np.atleast_2d(x).shape[0], self.constant)

    def margin_at(self, t):
        return np.full(np.shape(np.atleast_1d(t)), 0.1)

    def unsafe_margin_at(self, t):
        return np.full(np.shape(np.atleast_1d(t)), 0.05)


def test_the_alarm_threshold_is_the_unsafe_margin_plus_the_grids_error():
    sc = scenarios.get("either_or")
    times = np.arange(0, 4.01, 0.5)
    states = np.tile([2.0, 2.0, 0.0, 0.0], (len(times), 1))
    prog = monitor.programme_of(sc, sc.spec(15))
    everything = frozenset(range(len(prog.obligations)))

    def line(value, bound, **options):
        stages = {everything: monitor.Stage(Source(value, bound)),
                  frozenset({1}): monitor.Stage(Source(value, bound), shift=5.0)}
        return monitor.remaining(sc, sc.spec(15), times, states, stages, **options)

    covered = line(0.3, 0.4)  # above the unsafe margin, within what the grid's error explains
    assert np.allclose(covered.unsafe_margins, 0.45) and not covered.certified_infeasible.any()
    assert set(covered.verdicts) == {"infeasible"}
    plain = line(0.3, 0.4, cover_engine_error=False)  # the alarm as it was: infeasible on the grid
    assert np.allclose(plain.unsafe_margins, 0.05) and plain.certified_infeasible.all()
    beyond = line(0.5, 0.4)
    assert beyond.certified_infeasible.all() and beyond.first_alarm == 0.0
    check = monitor.alarm(sc, sc.spec(15), {everything: monitor.Stage(Source(0.3, 0.4)),
                                            frozenset({1}): monitor.Stage(Source(0.3, 0.4), shift=5.0)})
    assert check(times, states, {}) is None
    assert "alarm threshold 0.450" in monitor.alarm(sc, sc.spec(15), {
        everything: monitor.Stage(Source(0.5, 0.4)), frozenset({1}): monitor.Stage(Source(0.5, 0.4), shift=5.0)})(
        times, states, {})


def test_a_shipped_family_carries_its_grids_error_and_the_monitor_adds_it():
    sc = scenarios.get("either_or")
    stages = monitor.notebook_families(sc, 20.0, "O")
    stage = next(iter(stages.values()))
    known = stage.values.engine_error
    assert known.grid == engine_error.grid_key(sc, **families.family_tube_options(sc))
    assert stage.engine_error == pytest.approx(known.bound) and known.bound >= known.keep_out + known.scheme
    t = np.array([0.5, 3.0])
    assert np.allclose(stage.margins(t)[1] - stage.margins(t, cover_engine_error=False)[1], known.bound)


def test_no_rest_state_the_closed_form_calls_infeasible_is_feasible_at_either_fidelitys_grid():
    """Scenario 1's crop around T2 with 7.4 s to the goal: every rest state of T2's lattice needs 7.5 s (the
    closed form), so none may be feasible, at the fast grid (ENO2) nor at the paper's (WENO5, which lies
    below the truth inside T2 where the truth is feasible)."""
    sc = scenarios.get("either_or")
    t2, goal = sc.regions["T2"], sc.regions["goal"]
    heights = convergence.crop_lattice()[:, 1]
    needs = closed_form.dwell_then_touch_time(heights, t2.lo[1], t2.hi[1], 5.0, goal.lo[1], 0.5, 1.0)
    assert np.all(needs > 7.4)
    for (n, m), accuracy in (((31, 11), "medium"), ((41, 21), "very_high")):
        values = convergence.crop_values(n, m, 7.4, accuracy=accuracy)
        assert np.all(values > 0), (n, m, accuracy, values.min())
