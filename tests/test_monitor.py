"""The online monitor (beyond the paper): it follows a spec's obligations along an execution and reads
the stage of what remains; on hand-made executions with recorded fakes for the families, and on a map
of one's own with the engine's stage tubes."""

import numpy as np
import pytest

from stlreach_lite import milp, monitor, mpc, reach, scenarios


class Fake:
    """A family whose value is recorded per call: feasible everywhere, margin 0.1."""

    delta = 0.1

    def __init__(self, value=-1.0):
        self.calls, self.constant = [], value

    def value(self, x, t, offset):
        self.calls.append((np.array(x), np.array(t), np.array(offset)))
        return np.full(np.atleast_2d(x).shape[0], self.constant) if np.ndim(x) == 2 else self.constant


def fake_stages(sc, T, mission, after_dwell):
    """Scenario 1's two stages, as notebook 09 reads them, with fakes for the families."""
    prog = monitor.programme_of(sc, sc.spec(T))
    assert [bool(o.dwells) for o in prog.obligations] == [True, False]  # o1: the dwell, o2: the goal
    return {frozenset({0, 1}): monitor.Stage(mission), frozenset({1}): monitor.Stage(after_dwell, shift=5.0)}


def test_monitor_phases_follow_the_execution():
    sc = scenarios.get("either_or")
    t2, goal = sc.regions["T2"].center, sc.regions["goal"].center
    times = np.arange(0, 15.01, 0.5)
    states = np.zeros((len(times), 4))
    states[:, :2] = [2.0, 2.0]
    states[(times >= 4) & (times < 10), :2] = t2  # in T2 from 4 s for 6 s
    states[times >= 12, :2] = goal
    steps = monitor.follow(sc, sc.spec(15), times, states)
    assert steps[0].pending == {0, 1} and steps[int(4 / 0.5)].dwell == (0, 1, 4.0)
    assert steps[int(9 / 0.5)].pending == {1} and steps[-1].pending == set()
    mission, after_dwell = Fake(), Fake(-0.5)
    line = monitor.remaining(sc, sc.spec(15), times, states, fake_stages(sc, 15, mission, after_dwell))
    assert line.phases[0] == "to do: dwell in T1 | T2, reach goal" and line.phases[int(4 / 0.5)] == "dwelling in T2"
    assert line.phases[int(9 / 0.5)] == "to do: reach goal" and line.phases[-1] == "done"
    assert line.verdicts.count("infeasible") == 0 and line.first_infeasible is None
    held = [c for c in after_dwell.calls if len(c[0]) == 1]  # the stop-and-hold certificate: at rest in T2
    assert held and np.allclose(held[0][0], [[*t2, 0, 0]]) and float(held[0][1][0]) == pytest.approx(4.0)
    at = np.concatenate([np.atleast_1d(c[1]) for c in after_dwell.calls if len(c[0]) > 1])
    assert at.min() >= 4.0 - 1e-9  # the stage after the dwell is its T - 5 s family, read at t - 5


def test_a_dwell_begun_after_its_window_does_not_count():
    sc = scenarios.get("either_or")
    times = np.arange(0, 20.01, 0.5)  # an execution run past its 15 s horizon
    states = np.zeros((len(times), 4))
    states[:, :2] = [2.0, 2.0]
    states[times >= 11, :2] = sc.regions["T1"].center  # in T1 from 11 s: too late for F[0,10] G[0,5]
    line = monitor.remaining(sc, sc.spec(15), times, states, fake_stages(sc, 15, Fake(), Fake(-0.5)))
    assert line.phases[-1] == "too late for dwell in T1 | T2" and "dwelling in T1" not in line.phases
    assert line.first_infeasible == pytest.approx(10.5)  # the first sample after the last start, 10 s


def test_monitor_flags_an_obstacle_on_the_agent():
    sc = scenarios.get("either_or")
    times = np.arange(0, 15.01, 0.5)
    states = np.zeros((len(times), 4))
    states[:, :2] = sc.regions["goal"].center
    states[:, :2] = np.where(times[:, None] >= 10, states[:, :2], sc.regions["T2"].center)  # dwell 0-10, then goal
    offset = sc.regions["goal"].center - sc.regions["O"].center  # O sits on the goal at the end
    line = monitor.remaining(sc, sc.spec(15), times, states, fake_stages(sc, 15, Fake(), Fake()),
                             offsets=offset, moving="O")
    assert line.phases[-1] == "broken: G[0,15] !O" and line.verdicts[-1] == "certified infeasible"
    assert line.first_infeasible == pytest.approx(10.0)  # from the first sample at the goal, inside O
    with pytest.raises(ValueError, match="name the region they move"):
        monitor.remaining(sc, sc.spec(15), times, states, fake_stages(sc, 15, Fake(), Fake()), offsets=offset)


class Calibrated(Fake):
    """A fake family with margins per time: safe 0.1, unsafe 0.2 before 5 s, 0.05 after."""

    def margin_at(self, t):
        return np.full(np.shape(np.atleast_1d(t)), 0.1)

    def unsafe_margin_at(self, t):
        return np.where(np.atleast_1d(t) < 5, 0.2, 0.05)


def test_the_alarm_is_raised_from_a_stage_value_above_its_unsafe_margin_only():
    sc = scenarios.get("either_or")
    times = np.arange(0, 15.01, 0.5)
    states = np.zeros((len(times), 4))
    states[:, :2] = [2.0, 2.0]
    states[(times >= 8) & (times < 15), :2] = sc.regions["T2"].center  # dwelling from 8 s
    stages = fake_stages(sc, 15, Calibrated(0.1), Calibrated(0.1))
    line = monitor.remaining(sc, sc.spec(15), times, states, stages)
    before = times < 5
    waiting = (times >= 5) & (times < 8)
    assert np.all(line.unsafe_margins[before] == 0.2) and np.all(line.unsafe_margins[waiting] == 0.05)
    assert set(np.array(line.verdicts)[before]) == {"infeasible"}  # 0.1 is above 0 but within 0.2
    assert set(np.array(line.verdicts)[waiting]) == {"certified infeasible"}
    assert line.first_alarm == pytest.approx(5.0)
    dwelling = [k for k, p in enumerate(line.phases) if p == "dwelling in T2"]
    assert dwelling and all(not line.certified_infeasible[k] for k in dwelling)  # a dwell under way: no alarm
    # read from a stage with more to do (no source of its own): an upper bound, no alarm from it
    only_mission = {frozenset({0, 1}): stages[frozenset({0, 1})]}
    after = monitor.remaining(sc, sc.spec(15), times, states, only_mission)
    assert after.phases[-1] == "to do: reach goal" and not after.certified_infeasible[-1]
    # a source that knows nothing there (a family asked beyond its offsets answers +inf): no alarm
    unknown = monitor.remaining(sc, sc.spec(15), times, states, fake_stages(sc, 15, Calibrated(np.inf),
                                                                            Calibrated(np.inf)))
    assert not unknown.certified_infeasible.any() and not unknown.feasible.any()
    check = monitor.alarm(sc, sc.spec(15), stages)
    assert check(times[:3], states[:3], {}) is None
    reason = check(times[:12], states[:12], {})
    assert reason.startswith("what remains (to do: dwell in T1 | T2, reach goal) is certified infeasible")


def test_the_verdict_rule_is_strict_at_both_margins_and_the_timeline_uses_it(monkeypatch):
    assert monitor.verdict(-0.2, 0.1, 0.3) == "certified" and monitor.verdict(-0.1, 0.1, 0.3) == "feasible"
    assert monitor.verdict(0.0, 0.1, 0.3) == "infeasible" and monitor.verdict(0.3, 0.1, 0.3) == "infeasible"
    assert monitor.verdict(0.31, 0.1, 0.3) == "certified infeasible"
    assert monitor.verdict(5.0, 0.1, np.inf) == "infeasible"  # no alarm may be raised
    line = monitor.Timeline(np.arange(3.0), ["p"] * 3, np.array([-1.0, 0.5, 2.0]), np.full(3, 0.1), np.full(3, 1.0))
    assert line.verdicts == ["certified", "infeasible", "certified infeasible"]
    calls = []
    monkeypatch.setattr(monitor, "verdict", lambda v, m, u: calls.append((v, m, u)) or "stub")
    assert line.verdicts == ["stub"] * 3 and calls == [(-1.0, 0.1, 1.0), (0.5, 0.1, 1.0), (2.0, 0.1, 1.0)]


def test_an_until_broken_before_its_key_is_infeasible_for_good():
    """The door puzzle's !D1 U K1: passing door 1 before key 1 breaks the spec, whatever comes after."""
    sc = scenarios.get("door_key")
    times = np.arange(0, 3.01, 1.0)
    states = np.zeros((len(times), 4))
    states[:, :2] = [sc.regions["D1"].center, sc.regions["K1"].center, sc.regions["K1"].center,
                     sc.regions["K1"].center]
    line = monitor.remaining(sc, sc.spec(21), times, states, {})
    assert line.phases[0].startswith("broken: !D1") and np.all(np.isinf(line.values))
    with pytest.raises(ValueError, match="disjunction with time"):
        monitor.programme_of(sc, "F[0,5] K1 | G[0,5] !D1")


def test_windows_later_constraints_and_state_conjuncts_are_read_as_the_spec_says():
    sc = scenarios.get("either_or")
    times = np.arange(0, 15.01, 0.5)
    states = np.zeros((len(times), 4))
    states[:, :2] = [2.0, 2.0]
    states[(times >= 4) & (times <= 9), :2] = sc.regions["T1"].center  # in T1 from 4 s, before the window opens
    followed = monitor.follow(sc, "F[5,10] G[0,3] T1 & G[0,15] !O", times, states)
    assert followed[int(6 / 0.5)].dwell == (0, 0, 5.0)  # counted from the window's start, not the entry
    assert followed[int(8 / 0.5)].pending == set()  # held from 5 to 8 s: met
    # nothing pending, but G[5,15] !O is still to come: holding inside O cannot be certified before 5 s
    states = np.zeros((4, 4))
    states[0, :2], states[1:, :2] = sc.regions["goal"].center, sc.regions["O"].center
    line = monitor.remaining(sc, "F[0,15] goal & G[5,15] !O", [0.0, 1.0, 2.0, 3.0], states, {})
    assert line.phases == ["done"] * 4 and line.verdicts[0] == "certified" and line.verdicts[1:] == ["infeasible"] * 3
    # a conjunct without time holds at t = 0 only
    line = monitor.remaining(sc, "goal & F[0,15] T2", [0.0, 1.0], np.zeros((2, 4)),
                             {frozenset({0}): monitor.Stage(Fake())})
    assert line.phases[0].startswith("broken at t = 0") and line.verdicts == ["certified infeasible"] * 2
    with pytest.raises(ValueError, match="no stage source holds the pending obligations"):
        monitor.remaining(sc, sc.spec(15), times, np.zeros((len(times), 4)), {})
    with pytest.raises(ValueError, match="is no region of either_or"):
        monitor.remaining(sc, sc.spec(15), times, np.zeros((len(times), 4)), {}, offsets=(1.0, 0.0), moving="Q")


OWN = scenarios.Scenario(
    "over_the_wall", "Over the wall", regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
    roles={"A": "target", "wall": "obstacle", "goal": "goal"},
    state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
    spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)
COARSE = {"grid_points": (21, 21, 9, 9), "progress": False}


def test_the_engine_stages_are_the_programmes_own_and_the_monitor_reads_them():
    """Notebook 09's own map: each stage spec's tube is the stage the MRA programme of the whole spec
    solves (captured from the executor); the monitor reads the whole spec at the start and the stage
    'keep off the wall, reach the goal' once A is reached."""
    from stlreach_lite import executor

    prog = monitor.programme_of(OWN, OWN.spec())
    captured = {}
    solve_stage = executor._solve_stage

    def capture(ctx, stage, times, tubes):
        out = solve_stage(ctx, stage, times, tubes)
        captured[stage.pending] = (times, out)
        return out

    mp = pytest.MonkeyPatch()
    mp.setattr(executor, "_solve_stage", capture)
    try:
        reach.feasible_set(OWN, OWN.spec(), use_cache=False, **COARSE)
    finally:
        mp.undo()
    stages = monitor.engine_stages(OWN, OWN.spec(), **COARSE)
    assert set(stages) == set(monitor.pending_sets(prog))
    assert str(stages[frozenset({1})].values.spec) == "G[0,20] !wall & F[0,20] goal"
    for pending in (frozenset({0, 1}), frozenset({0}), frozenset({1})):
        times, inside = captured[pending]
        tube = stages[pending].values.tube
        solved = np.isfinite(inside).all(axis=tuple(range(1, inside.ndim)))  # the span the programme solved
        assert np.allclose(tube.times, times)
        assert np.max(np.abs(tube.values[solved] - inside[solved])) < 1e-4, pending

    plan = milp.plan(OWN, OWN.spec(), x0=[1.0, 1.0, 0.0, 0.0])
    run = mpc.simulate(OWN, plan, progress=False)
    line = monitor.remaining(OWN, OWN.spec(), run.times, run.states, stages)
    whole = reach.feasible_set(OWN, OWN.spec(), **COARSE)
    assert line.values[0] == pytest.approx(float(whole.value(run.states[0], 0.0)), abs=1e-6)
    steps = monitor.follow(OWN, OWN.spec(), run.times, run.states)
    at_a = next(k for k, s in enumerate(steps) if s.pending == {1})
    goal_stage = reach.feasible_set(OWN, "G[0,20] !wall & F[0,20] goal", **COARSE)
    assert line.values[at_a] == pytest.approx(float(goal_stage.value(run.states[at_a], run.times[at_a])), abs=1e-6)
    assert line.phases[-1] == "done" and line.verdicts[-1] == "certified"
    with pytest.raises(ValueError, match=r"at offset \(0.0, 0.0\) only"):
        monitor.remaining(OWN, OWN.spec(), run.times, run.states, stages, offsets=(1.0, 0.0), moving="wall")


def test_watch_reads_a_run_with_the_offsets_it_recorded():
    from types import SimpleNamespace

    sc = scenarios.get("either_or")
    times = np.arange(0, 3.01, 0.5)
    states = np.tile([2.0, 2.0, 0.0, 0.0], (len(times), 1))
    offsets = np.outer(times, [0.0, -0.5])  # O sliding down as the run recorded it
    run = SimpleNamespace(times=times, states=states, obstacle_offsets={"O": offsets})
    mission = Fake(0.2)
    stages = fake_stages(sc, 15, mission, Fake(0.2))
    line = monitor.watch(sc, sc.spec(15), run, stages, "O")
    direct = monitor.remaining(sc, sc.spec(15), times, states, stages, moving="O", offsets=offsets)
    assert np.array_equal(line.values, direct.values) and line.phases == direct.phases
    assert np.allclose(mission.calls[-1][2], offsets)  # the family was asked at the recorded offsets
