"""What notebooks 07 and 08 add to the library: the greedy one-step barrier demo of notebook 08, the braking
barrier, the condition the MPC constrains, and the receding horizon on one axis."""

import numpy as np
import pytest

from stlreach_lite import barriers, mpc, scenarios

SC = scenarios.get("either_or")


@pytest.mark.parametrize("gamma", [0.1, 0.3, 0.6])
def test_the_greedy_agent_keeps_the_one_step_bound_until_it_is_stuck(gamma):
    run = barriers.greedy_approach(SC, gamma)
    box = SC.regions["O"]
    kappa = barriers.barrier_sharpness(SC, mpc.Settings().margin)
    h0 = barriers.barrier(box.lo, box.hi, np.array([box.lo[0] - 1.0, box.center[1]]), kappa)
    assert run.distances[0] == pytest.approx(h0)
    free = len(run.distances) if not run.stuck.size else int(run.stuck[0])
    k = np.arange(free)
    # h_k >= (1 - gamma)^k h_0 for as long as the condition could be met
    assert np.all(run.distances[:free] >= (1 - gamma) ** k * h0 - 1e-12)


def test_a_smaller_gamma_approaches_more_slowly():
    slow, fast = barriers.greedy_approach(SC, 0.1), barriers.greedy_approach(SC, 0.6)
    assert np.allclose(slow.distances[:10], fast.distances[:10])  # the input bound limits both at first
    assert slow.distances[20] > fast.distances[20]
    assert slow.min_distance > fast.min_distance


@pytest.mark.parametrize("gamma", [0.2, 0.3, 0.6])
def test_exercise_08_4s_bound_says_where_the_greedy_agent_is_first_left_without_an_admissible_input(gamma):
    """Exercise 08.4's bound h < (v dt - a_max dt^2 / 2) / gamma: the greedy agent's first step with no
    admissible input lies below the bound for its speed, and every step before it above the bound for its own."""
    from stlreach_lite.exercises import mpc_runtime_assurance as lesson

    run = barriers.greedy_approach(SC, gamma, obstacle="O", gap=1.0, dt=0.1)
    first = int(run.stuck[0])
    bound = lesson.condition_fails_below(run.speeds, gamma=gamma)
    assert run.distances[first] < bound[first]
    assert np.all(run.distances[:first] >= bound[:first])
    assert lesson._threshold_at_top_speed() == pytest.approx(lesson.condition_fails_below(0.8), abs=1e-3)


def test_exercise_08_4s_distance_separates_the_gamma_that_stays_out_from_those_that_enter():
    """Beyond 2 a_max dt^2 / gamma^2 the condition's closing speed gamma h / dt exceeds the speed sqrt(2 a_max h)
    that can still stop within h; the greedy agent starts 0.85 m out, inside that distance for gamma = 0.1
    (which stays out) and beyond it for 0.3 and 0.6 (which enter O)."""
    from stlreach_lite.exercises import mpc_runtime_assurance as lesson

    for gamma in (0.1, 0.3, 0.6):
        beyond = lesson.admits_unstoppable_beyond(gamma)
        for h, faster in ((0.9 * beyond, False), (1.1 * beyond, True)):
            assert (gamma * h / 0.1 > np.sqrt(2 * 0.5 * h)) == faster
        run = barriers.greedy_approach(SC, gamma, obstacle="O", gap=1.0, dt=0.1)
        assert (run.distances[0] < beyond) == (run.min_distance > 0), gamma
    assert lesson.admits_unstoppable_beyond(0.3) == pytest.approx(0.111, abs=1e-3)


@pytest.mark.parametrize("gamma", [0.1, 0.3, 0.6, 1.0])
def test_the_braking_barrier_can_always_be_met_and_keeps_the_agent_out(gamma):
    """The distance where full braking stops has relative degree 1: the greedy agent under its condition
    never lacks an admissible input and never enters O, even arriving at 0.8 m/s, where the plain distance
    fails for gamma >= 0.3."""
    for speed in (0.0, 0.8):
        run = barriers.greedy_approach(SC, gamma, speed=speed, kind="braking")
        assert run.stuck.size == 0 and run.min_distance >= 0.0
    if gamma >= 0.3:
        assert barriers.greedy_approach(SC, gamma, speed=0.8).min_distance < 0


def test_the_full_input_away_from_the_face_never_lowers_the_braking_barrier():
    """Left of O and level with it, closing on it or moving away: u_x = -a_max (braking, or speeding away)."""
    box = SC.regions["O"]
    kappa, a_max = barriers.barrier_sharpness(SC), SC.input_limit
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = np.array([rng.uniform(0, box.lo[0]), box.center[1], rng.uniform(-1, 1), 0.0])
        u = np.array([-a_max[0], 0.0])
        x_next = np.concatenate([x[:2] + 0.1 * x[2:] + 0.005 * u, x[2:] + 0.1 * u])
        h_now = barriers.braking_barrier(box.lo, box.hi, x, kappa, a_max)
        assert barriers.braking_barrier(box.lo, box.hi, x_next, kappa, a_max) >= h_now - 1e-12


def test_the_condition_is_the_mpcs_constraint_and_holds_where_its_margin_is_non_negative():
    h = lambda x: 1.0 - np.asarray(x)[..., 0]  # noqa: E731 (a wall at p = 1)
    x_k, x_next = np.array([[0.0, 0.5], [0.5, 1.0]]), np.array([[0.05, 0.5], [0.7, 1.0]])
    assert barriers.condition_holds(h, x_k, x_next, 0.3).tolist() == [True, False]  # 0.95 >= 0.7; 0.3 < 0.35
    assert barriers.condition_margin(1.0, 0.7, 0.3) == pytest.approx(0.0)


def test_the_one_axis_receding_horizon_brings_the_agent_to_rest_at_its_target_within_the_input_bound():
    predictions = []
    states = mpc.receding_horizon_1d((0.0, 0.0), 1.0, 40, predictions=predictions)
    assert states.shape == (41, 2) and len(predictions) == 40 and predictions[0].shape == (11, 2)
    assert np.abs(states[-1] - (1.0, 0.0)).max() < 0.02
    inputs = np.diff(states[:, 1]) / 0.1
    assert np.all(np.abs(inputs) <= 0.5 + 1e-6) and np.isclose(np.abs(inputs).max(), 0.5, atol=1e-3)  # saturates


def test_the_monte_carlo_record_splits_contacts_by_avoidability_and_picks_the_hardest_run():
    from collections import Counter
    from types import SimpleNamespace

    from stlreach_lite import clairvoyant

    def run(success, collided, rho, events=(), clearance=0.5):
        unsolved = [e for e in events if e[1].startswith("relaxed")]
        return SimpleNamespace(success=success, collided=collided, rho=rho, events=list(events),
                               min_clearance=clearance, unsolved_steps=unsolved)

    runs = [{"mpc_cbf": run(True, False, 0.2, clearance=0.3)},
            {"mpc_cbf": run(False, True, -0.1, clearance=-0.05)},
            {"mpc_cbf": run(False, False, -0.3, [(4.0, "relaxed: slack 0.1"), (5.0, "replan failed: ...")])}]
    trials = clairvoyant.MotionTrials([None] * 3, runs, np.array([True, False, True]), [],
                                      {"mpc_cbf": Counter({"relaxed": 1, "replan failed": 1})}, 0)
    assert trials.contact_split("mpc_cbf") == {"avoidable": (0, 2), "the rest": (1, 1)}
    assert trials.success("mpc_cbf") == pytest.approx(1 / 3)
    assert trials.hardest("mpc_cbf") == 2  # the most steps without a solution, before a failed run
    text = trials.describe({"mpc_cbf": "MPC with barriers"})
    assert "MPC with barriers" in text and "contact on 0 of 2 avoidable, 1 of 1 the rest motions" in text


def test_a_slow_slider_says_it_is_computing_before_it_redraws_and_runs_its_plot_once_per_change():
    """Notebook 08's obstacle slider (widgets.live_with_status): the status line reads "computing..."
    while the plot runs, then how long it took; the cell's own first call is the only initial one."""
    import ipywidgets

    from stlreach_lite import widgets

    calls, seen = [], []
    slider = ipywidgets.FloatSlider(value=1.0)
    box = widgets.live_with_status(lambda x: calls.append(x) or x, x=slider)
    status = box.children[-2]
    status.observe(lambda change: seen.append(change["new"]), "value")
    slider.value = 2.0
    assert calls == [1.0, 2.0] and box.first_result == 1.0
    assert seen[0] == "computing..." and seen[-1].startswith("redrawn in")


def test_a_students_braking_barrier_on_os_zero_level_runs_the_greedy_agent_as_the_librarys_does():
    """Notebook 08 runs the greedy agent on the student's one-axis braking barrier (08.2), the wall where the
    smoothed distance to O is zero on the agent's line: the same run as barriers.braking_barrier's."""
    from stlreach_lite import exercises

    mine, box = exercises.solution("08.2"), SC.regions["O"]
    wall = box.lo[0] - np.log(4) / barriers.barrier_sharpness(SC)
    for gamma in (0.1, 0.6):
        run = barriers.greedy_approach(SC, gamma, kind=lambda s: mine(s[..., 0], s[..., 2], wall, 0.5))
        library = barriers.greedy_approach(SC, gamma, kind="braking")
        assert run.stuck.size == 0 and run.min_distance >= 0
        assert np.abs(run.distances - library.distances).max() < 1e-3
    with pytest.raises(ValueError):
        barriers.greedy_approach(SC, 0.3, kind="braking_barrier")
