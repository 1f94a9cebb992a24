"""The MPC layer: the plant and reference against the discretisation, the barrier's shape against
the box, tracking without disturbances, and the paper's runtime-assurance case."""

import numpy as np
import pytest

from stlreach_lite import barriers, clairvoyant, milp, mpc, scenarios, stl
from stlreach_lite.dynamics import zoh_discretisation
from stlreach_lite.regions import Box

CASE = mpc.RUNTIME_ASSURANCE
SC = scenarios.get(CASE.scenario)


@pytest.fixture(scope="module")
def case_plan():
    plan = milp.plan(SC, SC.spec(CASE.T), x0=CASE.x0, dt=CASE.plan_dt)
    assert plan.feasible
    return plan


def test_plant_step_is_the_exact_discretisation():
    rng = np.random.default_rng(0)
    A, B = zoh_discretisation(0.3)
    for _ in range(20):
        x, u = rng.normal(size=4), rng.normal(size=2)
        assert np.allclose(mpc.plant_step(x, u, 0.3), A @ x + B @ u, atol=1e-12)


def test_reference_passes_through_the_plan_and_coasts_after_it(case_plan):
    ref = case_plan.path(case_plan.times)
    assert np.allclose(ref, case_plan.states, atol=1e-9)
    end = case_plan.times[-1]
    after = case_plan.path([end + 1.0])[0]
    final = case_plan.states[-1]
    assert np.allclose(after, np.concatenate([final[:2] + final[2:], final[2:]]))


def test_barrier_shape_contains_the_box_within_its_margin():
    box = Box.from_extent(3, 5, 4, 6)
    margin = 0.15
    kappa = np.log(4) / margin
    p = np.random.default_rng(1).uniform(0, 9, size=(20000, 2))
    h = barriers.barrier(np.array(box.lo), np.array(box.hi), p.T, kappa)
    linf = box.value(p)
    assert np.all(h <= linf + 1e-12)  # h >= 0 implies outside the box
    assert np.all(h >= linf - margin - 1e-12)  # the shape reaches at most `margin` beyond the box


def test_moving_region_robustness_equals_shifting_the_signal():
    rng = np.random.default_rng(2)
    spec = SC.spec(10)
    signal = np.column_stack([rng.uniform(0, 15, (101, 2)), rng.uniform(-1, 1, (101, 2))])
    offsets = mpc.Motion((0.0, -0.5), 1.0, 3.0).offset(np.arange(101) * 0.1)
    moved = stl.robustness(spec.children[1], signal, 0.1, region_offsets={"O": offsets})
    shifted = signal.copy()
    shifted[:, :2] -= offsets
    assert moved == pytest.approx(stl.robustness(spec.children[1], shifted, 0.1))
    with pytest.raises(ValueError, match="does not use"):
        stl.robustness(spec, signal, 0.1, region_offsets={"nowhere": offsets})
    with pytest.raises(ValueError, match="shape"):
        stl.robustness(spec, signal, 0.1, region_offsets={"O": offsets[:10]})


def test_mpc_tracks_the_plan_and_satisfies_the_spec_without_disturbance(case_plan):
    run = mpc.simulate(SC, case_plan, dt=0.1, progress=False)
    assert run.success and not run.events
    assert np.abs(run.states[:, :2] - run.reference[:, :2]).max() < 0.3
    # the executed input respects the bounds, and the samples are the plant's exact solution
    assert np.all(np.abs(run.inputs) <= SC.input_bounds[1] + 1e-9)
    A, B = zoh_discretisation(0.1)
    assert np.allclose(run.states[1:], run.states[:-1] @ A.T + run.inputs @ B.T, atol=1e-9)


def test_runtime_assurance_case(case_plan):
    moving = {CASE.obstacle: CASE.motion}
    open_loop = mpc.simulate(SC, case_plan, moving, controller="open_loop", progress=False)
    tracking = mpc.simulate(SC, case_plan, moving, controller="mpc", progress=False)
    guarded = mpc.simulate(SC, case_plan, moving, controller="mpc_cbf", progress=False)
    assert open_loop.collided and tracking.collided
    assert guarded.success and guarded.min_clearance > 0.05
    # the collision shows in the robustness too, once O is evaluated where it actually was
    assert open_loop.rho < 0 and tracking.rho < 0


def test_infeasible_barriers_are_relaxed_and_no_run_stays_inside(case_plan):
    # O moving at -20 deg, 0.7 m/s for 3 s from t = 1 s: the hard barrier problem becomes infeasible on
    # the way past it; the relaxed one keeps out (the mission itself is lost: no replan has rho >= 0)
    heading = np.radians(-20)
    motion = mpc.Motion((0.7 * np.cos(heading), 0.7 * np.sin(heading)), 1.0, 3.0)
    run = mpc.simulate(SC, case_plan, {CASE.obstacle: motion}, progress=False)
    kinds = {text.split(":")[0] for _, text in run.events}
    assert "relaxed" in kinds and not kinds & {"braking", "escape"}
    assert not run.collided, run
    obstacle_at_end = SC.regions[CASE.obstacle].shifted(run.obstacle_offsets[CASE.obstacle][-1])
    assert not obstacle_at_end.contains(run.states[-1, :2])


def test_replanning_from_where_the_agent_is(case_plan):
    # O moves at -75 deg, 0.5 m/s for the first 3 s, across the plan's way to T2: the agent falls
    # behind, and the MILP plans the rest of the mission from the states visited so far
    heading = np.radians(-75)
    motion = mpc.Motion((0.5 * np.cos(heading), 0.5 * np.sin(heading)), 0.0, 3.0)
    run = mpc.simulate(SC, case_plan, {CASE.obstacle: motion}, progress=False)
    t, new_plan = run.replans[0]
    assert new_plan.feasible and new_plan.rho >= 0
    k = int(round(t / case_plan.dt))
    assert np.array_equal(new_plan.states[: k + 1], run.states[: int(round(t / run.dt)) + 1 : 10])
    assert any(text.startswith("replanned: ") for _, text in run.events)
    assert run.success, run
    # O at -45 deg: no plan is left for the mission; the run says so and keeps going
    heading = np.radians(-45)
    motion = mpc.Motion((0.5 * np.cos(heading), 0.5 * np.sin(heading)), 0.0, 3.0)
    run = mpc.simulate(SC, case_plan, {CASE.obstacle: motion}, progress=False)
    failed = [text for _, text in run.events if text.startswith("replan failed: ")]
    assert failed and "infeasible" in failed[0] and len(run.replans) <= mpc.Settings().max_replans
    assert not run.success


def test_the_runtime_assurance_acts_on_an_alarm(case_plan):
    def alarm_from(start):
        return lambda times, states, offsets: "told to" if times[-1] >= start - 1e-9 else None

    # O at -45 deg: by 6 s no plan is left; on the alarm (at 5.5 s) the MILP is asked at the next plan
    # sample (6 s), finds none, and the run brakes to rest and holds there, clear of O
    heading = np.radians(-45)
    motion = mpc.Motion((0.5 * np.cos(heading), 0.5 * np.sin(heading)), 0.0, 3.0)
    run = mpc.simulate(SC, case_plan, {CASE.obstacle: motion}, alarm=alarm_from(5.5), progress=False)
    texts = [(t, text.split(":")[0]) for t, text in run.events if text.split(":")[0] in ("alarm", "abort", "replanned")]
    assert texts[:2] == [(pytest.approx(5.5), "alarm"), (pytest.approx(6.0), "abort")], run.events
    assert not any(text.startswith("replan") for t, text in run.events if t > 6.0)  # the abort holds
    assert np.abs(run.states[-1, 2:]).max() < 0.05 and not run.collided and not run.success
    # nothing moves: the MILP finds a plan from where the agent is, and the run goes on to succeed
    run = mpc.simulate(SC, case_plan, alarm=alarm_from(2.0), progress=False)
    assert [text.split(":")[0] for _, text in run.events][:2] == ["alarm", "replanned"] and run.success
    # the monitor's own check in the loop: a stage calibrated to call everything infeasible alarms at once
    from stlreach_lite import monitor

    class Hopeless:
        def value(self, x, t, offset):
            return np.full(len(np.atleast_2d(x)), 1.0)

        def margin_at(self, t):
            return np.full(np.shape(np.atleast_1d(t)), 0.1)

        def unsafe_margin_at(self, t):
            return np.full(np.shape(np.atleast_1d(t)), 0.5)

    prog = monitor.programme_of(SC, SC.spec(CASE.T))
    stages = {p: monitor.Stage(Hopeless()) for p in monitor.notebook_pending_sets(prog)}
    run = mpc.simulate(SC, case_plan, {CASE.obstacle: motion}, alarm=monitor.alarm(SC, SC.spec(CASE.T), stages, "O"),
                       progress=False)
    assert run.events[0][0] == 0.0 and run.events[0][1].startswith("alarm: what remains (to do: dwell")


def test_braking_path_is_the_plant_under_full_braking_and_rests_at_the_stopping_point():
    from stlreach_lite.dynamics import braking_path, stopping_point

    x, a = np.array([1.0, 2.0, 0.8, -0.4]), np.array([0.5, 0.5])
    tau = np.linspace(0, 5, 51)
    path = braking_path(x, tau, a)
    early = tau <= 0.8 - 1e-9  # both axes still braking
    assert np.allclose(path[early], mpc.plant_step(x, -np.sign(x[2:]) * a, tau[early]))
    assert np.allclose(path[-1], [*stopping_point(x[:2], x[2:], a), 0, 0])
    between = (tau > 0.8 + 1e-9) & (tau < 1.6 - 1e-9)  # y at rest, x still braking
    assert np.allclose(path[between, 1], stopping_point(x[1], x[3], a[1])) and np.all(path[between, 3] == 0)
    assert np.allclose(path[between, 2], x[2] - a[0] * tau[between])


def test_a_mission_longer_than_the_plan_is_replanned_to_its_deadline():
    """mpc.MONITORED: a 17 s plan for a 20 s mission; O at -45 deg for 4 s pushes the agent off it, and
    the replan plans for the mission's deadline; after the plan the agent brakes to rest."""
    case = mpc.MONITORED
    mission = str(SC.spec(case.mission_T))
    heading = np.radians(-45)
    motion = mpc.Motion((0.5 * np.cos(heading), 0.5 * np.sin(heading)), 0.0, 4.0)
    plan = case.plan()
    run = mpc.simulate(case.controlled(), plan, {case.obstacle: motion}, progress=False, mission=mission)
    assert run.times[-1] == pytest.approx(case.mission_T) and run.spec == mission
    replanned = [p for _, p in run.replans if p.feasible]
    assert replanned and replanned[0].times[-1] == pytest.approx(case.mission_T) and run.success, run
    assert np.abs(run.states[:, 2:]).max() <= case.speed_limit + 1e-6
    alone = mpc.simulate(case.controlled(), plan, progress=False, mission=mission)
    assert alone.success and np.abs(alone.states[-1, 2:]).max() < 1e-2  # settled onto the braking path by the deadline


def test_a_case_is_planned_on_the_map_as_it_is_at_the_start_and_checked_from_a_run():
    """mpc.ALARMED's O starts 2 m above its place in the map: the plan is made around it there. From
    the run's start, plan_from asks the MILP the question the plan answered; once O has covered T1 it
    finds no plan for this agent (at 0.8 m/s) from 5 s on, nor for the map's 1 m/s from 6 s on."""
    case = mpc.ALARMED
    plan = case.plan()
    assert plan.feasible and plan.question["regions"]["O"] == [3.0, 5.0, 6.0, 8.0]
    mission = SC.spec(case.mission_T)
    run = mpc.simulate(case.controlled(), plan, {case.obstacle: case.motion}, mission=str(mission), progress=False)
    assert mpc.plan_from(case.controlled(), mission, run, 0.0).feasible
    late = [mpc.plan_from(bounds, mission, run, t) for bounds, t in ((case.controlled(), 5.0), (SC, 6.0))]
    assert not any(p.feasible for p in late), late
    seen = stl.violation_time(mission, run.states, run.dt, {case.obstacle: run.obstacle_offsets[case.obstacle]})
    assert not run.success and seen is not None and seen <= case.mission_T
    with pytest.raises(ValueError, match="multiple of plan_dt"):
        mpc.plan_from(SC, mission, run, 0.5)


def test_escape_leaves_a_box_by_its_nearest_face():
    box = Box.from_extent(3, 5, 4, 6)
    u = mpc._escape_input(box, np.array([3.2, 5.5, 0.3, -0.2]), 0.1, np.array([-0.5, -0.5]), np.array([0.5, 0.5]))
    assert u[0] == -0.5 and u[1] == pytest.approx(0.5)  # out by the left face (0.2 m); the other axis brakes


def test_a_failing_solver_falls_back_and_records_it(case_plan):
    run = mpc.simulate(SC, case_plan, dt=0.1, settings=mpc.Settings(max_iter=1, replan_error=None), progress=False)
    assert len(run.events) == len(run.times) - 1  # ipopt cannot converge in one iteration
    assert "braking" in run.events[0][1] and "shifted" not in run.events[0][1]
    assert np.all(np.abs(run.inputs) <= SC.input_bounds[1] + 1e-9)


def test_bad_inputs_are_refused_with_reasons(case_plan):
    with pytest.raises(ValueError, match="not an obstacle"):
        mpc.simulate(SC, case_plan, {"T1": CASE.motion}, progress=False)
    with pytest.raises(ValueError, match="unknown controller"):
        mpc.simulate(SC, case_plan, controller="pid", progress=False)
    infeasible = milp.plan(SC, SC.spec(8), x0=[0, 0, 0, 0], dt=1.0)
    with pytest.raises(ValueError, match="no plan"):
        mpc.simulate(SC, infeasible, progress=False)


def test_clairvoyant_certificate_keeps_out_on_the_plant(case_plan):
    moving = {CASE.obstacle: CASE.motion}
    answer = clairvoyant.avoidable(SC, case_plan, moving, dt=0.1, duration=CASE.T)
    assert answer.avoidable and answer.min_clearance > 0
    # replay the certificate's inputs on the exact plant, between samples too, with our own loop
    x, worst = np.asarray(case_plan.states[0], float), np.inf
    tau = np.linspace(0, 0.1, 11)
    for k, u in enumerate(answer.inputs):
        fine = mpc.plant_step(x, u, tau)
        box = SC.regions[CASE.obstacle]
        shifted = fine[:, :2] - CASE.motion.offset(k * 0.1 + tau)
        worst = min(worst, float(np.min(box.value(shifted))))
        x = fine[-1]
    assert worst == pytest.approx(answer.min_clearance) and worst > 0


def test_clairvoyant_says_no_when_the_obstacle_is_too_fast_to_escape(case_plan):
    # at rest 0.1 m below O's bottom face when O comes down at 1 m/s: |u| <= 0.5 cannot get away
    box = SC.regions[CASE.obstacle]
    x0 = np.array([box.center[0], box.lo[1] - 0.1, 0.0, 0.0])
    fast = {CASE.obstacle: mpc.Motion((0.0, -1.0), 1.0, 3.0)}
    answer = clairvoyant.avoidable(SC, case_plan, fast, dt=0.1, duration=6.0, start=(1.0, x0))
    assert not answer.avoidable and answer.min_clearance < 0
    # the same start with O still: nothing to avoid
    still = clairvoyant.avoidable(SC, case_plan, {CASE.obstacle: mpc.Motion((0.0, 0.0))}, dt=0.1, duration=6.0,
                                  start=(1.0, x0))
    assert still.avoidable and len(still.states) == 51
