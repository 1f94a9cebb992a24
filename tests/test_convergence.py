"""convergence: the observed order of a refinement study, the p_y axis's truth, and the benchmark's
stored full-map rows that notebook 05 quotes."""

import json

import numpy as np
import pytest

from stlreach_lite import convergence, reach, scenarios


@pytest.mark.parametrize("order", [0.5, 1.0, 2.0])
def test_observed_order_is_the_exponent_of_a_power_law_in_any_order_and_units(order):
    cells = 15.0 / np.array([41.0, 81.0, 161.0, 321.0])
    errors = 0.3 * cells**order
    assert convergence.observed_order(cells, errors) == pytest.approx(order, abs=1e-12)
    assert convergence.observed_order(cells[::-1], errors[::-1]) == pytest.approx(order, abs=1e-12)
    assert convergence.observed_order(100 * cells, 7 * errors) == pytest.approx(order, abs=1e-12)  # cm, another C


def test_observed_order_fits_every_level_not_the_last_two():
    cells = np.array([0.4, 0.2, 0.1, 0.05])
    errors = np.array([0.20, 0.20, 0.10, 0.08])  # flat at first, then 1, then 0.32
    slope = convergence.observed_order(cells, errors)
    x, y = np.log(cells), np.log(errors)
    assert slope == pytest.approx(np.polyfit(x, y, 1)[0])
    assert 0.32 < slope < 1.0


@pytest.mark.parametrize("cells, errors", [([0.1], [0.2]), ([0.1, 0.05], [0.2, 0.0]), ([0.1, 0.1], [0.2, 0.1]),
                                           ([0.1, 0.05], [0.2])])
def test_observed_order_refuses_what_has_no_slope(cells, errors):
    with pytest.raises(ValueError):
        convergence.observed_order(cells, errors)


def test_the_axis_truth_is_minus_the_closed_forms_margin():
    truth = convergence.axis_truth()
    assert np.allclose(truth, [-0.05] + [-0.1] * 8 + [-0.05], atol=1e-4)
    assert np.isnan(convergence.axis_truth(time_left=7.4)).all()  # 7.5 s is what every height needs


def test_the_lattice_truth_keeps_every_rest_state_of_t2_at_8_seconds():
    margin = convergence.lattice_truth()
    assert margin.shape == (100,) and np.all(margin > 0)
    assert np.allclose(np.sort(np.unique(np.round(margin, 3))), [0.05, 0.1])
    assert np.isnan(convergence.lattice_truth(7.4)).all()


def test_benchmark_full_map_reads_the_benchmarks_rows(tmp_path):
    row = {"quantity": "T2 at rest, T = 8 s, grid 45x45x25x25: lattice states feasible (closed form 100) / value "
                       "minus truth / shares at rest T = 10, 8 s",
           "ours": "98/100 / -0.038 to +0.065 / 0.0565, 0.0054"}
    finer = dict(row, quantity=row["quantity"].replace("45x45x25x25", "65x65x35x35"),
                 ours="90/100 / +0.019 to +0.087 / 0.0548, 0.0054")
    axis = {"quantity": "p_y axis alone, T2 at rest, T = 8 s: heights feasible / largest value minus truth",
            "ours": "41x21: 9/10, +0.088"}
    path = tmp_path / "bench_convergence.json"
    path.write_text(json.dumps({"run": "x", "rows": {"b": finer, "a": row, "c": axis}}))
    levels = convergence.benchmark_full_map(path)
    assert [(lv.grid, lv.feasible, lv.states, lv.lowest, lv.worst) for lv in levels] == [
        ("45x45x25x25", 98, 100, -0.038, 0.065), ("65x65x35x35", 90, 100, 0.019, 0.087)]
    assert convergence.benchmark_full_map(tmp_path / "missing.json") == []


def test_axis_refinement_reads_the_tube_where_the_truth_is_and_is_conservative():
    study = convergence.axis_refinement([(41, 21)])
    (level,) = study.levels
    sc = scenarios.either_or_vertical()
    tube = reach.feasible_set(sc, sc.spec(10), grid_points=(41, 21), accuracy="very_high", time_step=0.25,
                              progress=False)
    states = np.stack([convergence.HEIGHTS, 0 * convergence.HEIGHTS], axis=1)
    assert np.allclose(level.values, tube.value(states, t=2.0))
    assert np.allclose(level.errors, level.values - convergence.axis_truth())
    assert level.cell == pytest.approx(15 / 41)
    assert level.lowest > -0.005  # never below the truth: conservative
    assert 0 < level.worst < 0.2 and level.feasible == int((level.values < 0).sum())
    assert "41x21" in study.table()
