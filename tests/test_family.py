"""The obstacle-conditioned family and the feasibility monitor (beyond the paper): a tiny family on the
2D conflict toy (target A moved) trains, caches, calibrates and reports against fresh HJ tubes; the
monitor's phases and certificates on hand-made executions; the shipped families of notebook 07 load
without a solve and agree with a fresh HJ tube at a held-out offset."""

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


class Fake:
    """A family whose value is recorded per call: feasible everywhere, margin 0.1."""

    delta = 0.1

    def __init__(self, value=-1.0):
        self.calls, self.constant = [], value

    def value(self, x, t, offset):
        self.calls.append((np.array(x), np.array(t), np.array(offset)))
        return np.full(np.atleast_2d(x).shape[0], self.constant) if np.ndim(x) == 2 else self.constant


def test_monitor_phases_follow_the_execution():
    sc = scenarios.get("either_or")
    t2, goal = sc.regions["T2"].center, sc.regions["goal"].center
    times = np.arange(0, 15.01, 0.5)
    states = np.zeros((len(times), 4))
    states[:, :2] = [2.0, 2.0]
    states[(times >= 4) & (times < 10), :2] = t2  # in T2 from 4 s for 6 s
    states[times >= 12, :2] = goal
    phases = [p for p, _ in monitor.progress(sc, times, states)]
    assert phases[0] == "dwell pending" and phases[int(4 / 0.5)] == "dwelling in T2"
    assert phases[int(9 / 0.5)] == "goal pending" and phases[-1] == "done"
    mission, goal_stage = Fake(), Fake(-0.5)
    line = monitor.remaining_mission(sc, 15.0, times, states, (0.0, 0.0), mission, goal_stage)
    assert line.verdicts.count("infeasible") == 0 and line.first_infeasible is None
    held = [c for c in goal_stage.calls if np.ndim(c[0]) == 1]  # the stop-and-hold certificate: at rest in T2
    assert held and np.allclose(held[0][0], [*t2, 0, 0]) and float(held[0][1]) == pytest.approx(4.0)
    at = np.concatenate([np.atleast_1d(c[1]) for c in goal_stage.calls if np.ndim(c[0]) == 2])
    assert at.min() >= 4.0 - 1e-9  # the goal stage is read at t - 5


def test_a_dwell_begun_after_its_window_does_not_count():
    sc = scenarios.get("either_or")
    times = np.arange(0, 20.01, 0.5)  # an execution run past its 15 s horizon
    states = np.zeros((len(times), 4))
    states[:, :2] = [2.0, 2.0]
    states[times >= 11, :2] = sc.regions["T1"].center  # in T1 from 11 s: too late for F[0,10] G[0,5]
    late = [p for p, _ in monitor.progress(sc, times, states, latest_start=10.0)]
    assert "goal pending" not in late and late[-1] == "dwelling in T1"
    assert [p for p, _ in monitor.progress(sc, times, states)][-1] == "goal pending"  # no window: it counts
    line = monitor.remaining_mission(sc, 15.0, times, states, (0.0, 0.0), Fake(), Fake(-0.5))
    assert line.first_infeasible is not None and line.first_infeasible <= 10.5


def test_monitor_flags_an_obstacle_on_the_agent():
    sc = scenarios.get("either_or")
    times = np.arange(0, 15.01, 0.5)
    states = np.zeros((len(times), 4))
    states[:, :2] = sc.regions["goal"].center
    states[:, :2] = np.where(times[:, None] >= 10, states[:, :2], sc.regions["T2"].center)  # dwell 0-10, then goal
    offset = sc.regions["goal"].center - sc.regions["O"].center  # O sits on the goal at the end
    line = monitor.remaining_mission(sc, 15.0, times, states, offset, Fake(), Fake())
    assert line.phases[-1] == "done" and line.verdicts[-1] == "infeasible"
    assert line.first_infeasible == pytest.approx(10.0)  # from the first sample at the goal


def test_shipped_families_load_and_agree_with_a_fresh_tube():
    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    mission, goal_stage = monitor.families(sc, case.T, case.obstacle, progress=False)
    assert mission.source == goal_stage.source == "shipped"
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
