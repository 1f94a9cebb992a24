"""The obstacle-conditioned family (beyond the paper): a tiny family on the 2D conflict toy (target A
moved) trains, caches, calibrates and reports against fresh HJ tubes; the shipped families of
notebook 08 load without a solve and agree with a fresh HJ tube at a held-out offset."""

import numpy as np
import pytest

from stlreach_lite import families, monitor, mpc, neural, scenarios, set_metrics, widgets

TINY = families.FamilySettings(span=1.0, per_axis=2, calibration_offsets=1, test_offsets=2, samples_per_offset=2000,
                             time_bins=2, per_bin=20000,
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


def test_margins_per_time_bin_leave_at_most_the_allowed_violations_on_both_sides(toy):
    sc, net = toy
    (c,) = TINY.held_out("calibration")
    tube = families.family_tube(sc, net.spec, "A", c)
    bins = net.margins.bins
    assert bins == ((0.0, 0.0), (0.0, 1.5), (1.5, 3.0))
    share = TINY.beta / (2 * len(bins))
    for b, (times, row) in enumerate(zip(bins, net.calibration["bins"])):
        seed = TINY.seed + 10 + 2 * b
        t, x, truth = set_metrics.class_samples(tube, TINY.per_bin, seed, feasible=False, times=times)
        assert len(t) == TINY.per_bin and np.all(truth >= 0) and times[0] <= t.min() <= t.max() <= times[1]
        false_safe = int(np.sum(net.certified_contains(x, t, c)))
        safe = net.margins.safe[b]
        assert np.sum(net.value(x, t, c) < -(safe * (1 - 1e-6) - 1e-9)) > false_safe or safe == 0
        t, x, truth = set_metrics.class_samples(tube, TINY.per_bin, seed + 1, feasible=True, times=times)
        assert len(t) == TINY.per_bin and np.all(truth < 0)
        false_infeasible = int(np.sum(net.certified_infeasible(x, t, c)))
        allowed = set_metrics.allowed_violations(TINY.per_bin, TINY.false_safe, share)
        assert allowed >= 0  # enough samples for the bound to discard some
        assert false_safe == row["safe violations"] <= allowed
        assert false_infeasible == row["unsafe violations"] <= allowed
        # the smallest margins that do: a little less lets more through
        value = net.value(x, t, c)
        shrunk = net.margins.unsafe[b] * (1 - 1e-6) - 1e-9
        assert np.sum(value > shrunk) > false_infeasible or net.margins.unsafe[b] == 0
    assert net.delta == max(net.margins.safe) and net.margin_at(0.0)[0] == net.margins.safe[0]
    assert net.margin_at(3.0)[0] == net.margin_at(10.0)[0] == net.margins.safe[2]


def test_class_samples_are_uniform_over_their_class():
    """Against plain rejection from uniform states: the same share of each quadrant of the plane."""
    sc = scenarios.get("conflict")
    tube = families.family_tube(sc, "F[0,3] A", "A", (0.0, 0.0))
    t, x, truth = set_metrics.class_samples(tube, 40000, 1, feasible=True, times=(0.5, 2.0))
    lo, hi = (np.asarray(b) for b in tube.state_bounds)
    rng = np.random.default_rng(2)
    xu = rng.uniform(lo, hi, size=(400000, 2))
    tu = rng.uniform(0.5, 2.0, size=400000)
    keep = tube.value(xu, tu) < 0
    assert np.all(truth < 0) and 0.01 < keep.mean() < 0.5
    for axis in (0, 1):
        assert np.mean(x[:, axis]) == pytest.approx(np.mean(xu[keep, axis]), abs=0.05)
        assert np.std(x[:, axis]) == pytest.approx(np.std(xu[keep, axis]), rel=0.03)
    assert np.mean(t) == pytest.approx(np.mean(tu[keep]), abs=0.02)


def test_time_margins_read_the_bin_of_each_time():
    m = set_metrics.TimeMargins(set_metrics.time_bins(10.0, 2), (0.3, 0.1, 0.2), (0.5, 0.4, 0.6))
    assert m.bins == ((0.0, 0.0), (0.0, 5.0), (5.0, 10.0))
    assert m.safe_at([0.0, 1e-3, 5.0, 5.1, 12.0]).tolist() == [0.3, 0.1, 0.1, 0.2, 0.2]
    assert m.unsafe_at(0.0).tolist() == [0.5]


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
    # the button's figure: a solve the first time (then cached), its legend beside the map, not over it
    assert not view.truth_cached(0.3, -0.2)
    fig = view.truth_figure(0.3, -0.2)
    assert view.truth_cached(0.3, -0.2)
    fig.canvas.draw()
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    assert ax.get_legend().get_window_extent(renderer).x0 > ax.get_window_extent(renderer).x1
    assert [t.get_text() for t in ax.get_legend().get_texts()][-1].startswith("HJ truth")


def test_shipped_families_load_and_agree_with_a_fresh_tube(private_cache):
    case = mpc.MONITORED
    sc = scenarios.get(case.scenario)
    stages = monitor.notebook_families(sc, case.mission_T, case.obstacle, progress=False)
    mission, goal_stage = (stages[frozenset({0, 1})].values, stages[frozenset({1})].values)
    assert mission.source == goal_stage.source == "shipped"
    assert goal_stage.spec == "G[0,15] !O & F[0,15] goal" and stages[frozenset({1})].shift == 5.0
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
