"""What notebooks 06 and 07 add to the library: the greedy one-step barrier demo of notebook 07."""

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


def test_the_largest_safe_gamma_of_exercise_07_1_is_0_1():
    least = {g: barriers.greedy_approach(SC, g, obstacle="O", gap=1.0).min_distance for g in (0.1, 0.15)}
    assert least[0.1] > 0 > least[0.15]  # one step ahead only: a little more gamma and it cannot brake in time
