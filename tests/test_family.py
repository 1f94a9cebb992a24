"""The obstacle-conditioned family (beyond the paper): a tiny family on the 2D conflict toy (target A
moved) trains, caches, calibrates and reports against fresh HJ tubes; the shipped families of
notebook 07 load without a solve and agree with a fresh HJ tube at a held-out offset."""

import numpy as np
import pytest

from stlreach_lite import families, monitor, mpc, neural, scenarios, set_metrics, widgets

TINY = families.FamilySettings(span=1.0, per_axis=2, calibration_offsets=1, test_offsets=2, samples_per_offset=2000,
                             training=neural.TrainingSettings(steps=300, batch_size=512, focus=0.5))


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture
def toy(private_cache):
    sc = scenarios.get("conflict")
    return sc, families.fit(sc, 3.0, moving="A", spec="F[0,3] A", family=TINY, progress=False)


def test_family_trains_caches_and_answers_per_offset(toy):
    sc, net = toy
    assert net.source == "computed" and len(net.offsets) == 4
    again = families.fit(sc, 3.0, moving="A", spec="F[0,3] A", family=TINY, progress=False)
    assert again.source == "cache" and again.delta == net.delta
    x = np.array([[-3.0, 0.0], [3.0, 0.0], [-3.0, 0.0]])
    one = net.value(x, 0.0, (0.5, 0.0))
    per_state = net.value(x, np.zeros(3), np.array([[0.5, 0.0], [0.5, 0.0], [-0.5, 0.0]]))
    assert np.allclose(one[:2], per_state[:2]) and one[2] != per_state[2]
    assert one[0] < 0 < one[1]  # on A (feasible at once), far beyond reach of A
    assert np.all(np.isinf(net.value(x, 0.0, (1.5, 0.0))))  # outside the trained box of offsets
    assert not np.any(net.certified_contains(x, 0.0, (0.5, 0.0)) & ~net.contains(x, 0.0, (0.5, 0.0)))


def test_margin_leaves_at_most_the_allowed_false_safe_calibration_samples(toy):
    sc, net = toy
    (c,) = TINY.held_out("calibration")
    tube = families.family_tube(sc, net.spec, "A", c)
    t, x, truth = set_metrics.uniform_samples(tube, TINY.samples_per_offset, seed=TINY.seed + 10)
    violations = np.sum(net.certified_contains(x, t, c) & (truth >= 0))
    allowed = set_metrics.allowed_violations(TINY.samples_per_offset, TINY.false_safe, TINY.beta)
    assert violations == net.calibration["violations"] <= max(allowed, 0)
    assert net.calibration["N"] == TINY.samples_per_offset


def test_allowed_violations_follow_the_binomial_tail():
    from scipy.stats import binom

    k = set_metrics.allowed_violations(80000, 1e-3, 1e-6)
    assert binom.cdf(k, 80000, 1e-3) <= 1e-6 < binom.cdf(k + 1, 80000, 1e-3) and 20 < k < 60
    assert set_metrics.allowed_violations(2000, 1e-3, 1e-6) == -1  # too few samples: none may be false-safe


def test_another_margin_target_recalibrates_the_cached_weights(toy):
    import dataclasses

    sc, net = toy
    strict = dataclasses.replace(TINY, false_safe=1e-6)
    again = families.fit(sc, 3.0, moving="A", spec="F[0,3] A", family=strict, progress=False)
    assert again.source == "cache" and again.key == net.key and again.calibration["false_safe"] == 1e-6
    assert again.delta >= net.delta


def test_report_measures_held_out_offsets_against_fresh_tubes(toy):
    sc, net = toy
    rep = net.report(progress=False)
    assert [(r["dx"], r["dy"]) for r in rep.rows] == [tuple(c) for c in TINY.held_out("test")]
    for row, c in zip(rep.rows, TINY.held_out("test")):
        tube = families.family_tube(sc, net.spec, "A", c)
        t, x, truth = set_metrics.uniform_samples(tube, TINY.samples_per_offset, seed=TINY.seed + 5)
        assert row["IoU"] == pytest.approx(set_metrics.classification(truth, net.value(x, t, c))["IoU"])
        assert row["certified IoU"] <= row["IoU"] + 1e-12 or row["certified false-safe"] <= row["false-safe"]
    assert 0.5 < rep.summary["IoU mean"] <= 1.0
    assert "IoU (uniform off-grid samples)" in str(rep)


def test_bad_family_requests_are_named(private_cache):
    sc = scenarios.get("conflict")
    with pytest.raises(ValueError, match="no region 'Z'"):
        families.fit(sc, 3.0, moving="Z", spec="F[0,3] A", family=TINY)
    with pytest.raises(ValueError, match="within"):
        families.fit(sc, 3.0, moving="A", spec="F[0,3] A", offsets=[(3.0, 0.0)], family=TINY)


def test_view_redraws_from_the_network(toy):
    sc, net = toy
    view = widgets.MovingRegionView(sc, net, points=41, pixels=2)
    first, moved = view.frame(0.0, 0.0), view.frame(0.8, -0.5)
    assert first[:4] == b"\x89PNG" and first != moved and len(view.seconds) == 2
    assert view.widget() is not None


def test_shipped_families_load_and_agree_with_a_fresh_tube():
    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    stages = monitor.notebook_families(sc, case.T, case.obstacle, progress=False)
    mission, goal_stage = (stages[frozenset({0, 1})].values, stages[frozenset({1})].values)
    assert mission.source == goal_stage.source == "shipped"
    assert goal_stage.spec == "G[0,10] !O & F[0,10] goal" and stages[frozenset({1})].shift == 5.0
    assert mission.report().summary["IoU min"] >= 0.9  # as measured when they were made
    c = goal_stage.family.held_out("test")[0]  # a fresh HJ solve at a held-out offset (about 10 s)
    tube = families.family_tube(sc, goal_stage.spec, case.obstacle, c)
    t, x, truth = set_metrics.uniform_samples(tube, 20000, seed=123)
    assert set_metrics.classification(truth, goal_stage.value(x, t, c))["IoU"] >= 0.9
    # under the margin, no more false-safe samples than a rate of 1e-3 makes plausible (one-sided, p > 1e-4)
    from scipy.stats import binom

    infeasible = truth >= 0
    violations = int(np.sum(goal_stage.certified_contains(x, t, c) & infeasible))
    assert binom.sf(violations - 1, int(infeasible.sum()), goal_stage.family.false_safe) > 1e-4, violations
