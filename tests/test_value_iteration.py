"""Grid value iteration for one axis (notebook 02's Build it): the Bellman step against exact cases,
and the recursion against the closed form."""

import numpy as np
import pytest

from stlreach_lite import closed_form, value_iteration


def test_a_bellman_step_reads_a_bilinear_value_exactly_where_each_input_lands():
    p, v = np.linspace(-2, 2, 21), np.linspace(-1, 1, 11)
    P, V = np.meshgrid(p, v, indexing="ij")
    V_next = 1.0 + 2.0 * P - 3.0 * V + 0.5 * P * V  # bilinear: read exactly between nodes
    dt, a_max = 0.13, 0.7
    got = value_iteration.bellman_step(V_next, p, v, dt, a_max, np.full_like(P, np.inf))
    landings = [(np.clip(P + V * dt, -2, 2), np.clip(V + u * dt, -1, 1)) for u in (-a_max, 0.0, a_max)]
    expected = np.min([1.0 + 2.0 * q - 3.0 * w + 0.5 * q * w for q, w in landings], axis=0)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    target = np.where(np.abs(P) <= 0.5, -10.0, np.inf)  # the target's value wins where it is lower
    assert np.all(value_iteration.bellman_step(V_next, p, v, dt, a_max, target)[np.abs(P) <= 0.5] == -10.0)


def test_value_iteration_is_an_inner_approximation_of_the_closed_form_that_converges_with_cell_and_step():
    lost = {}
    for cell, dt in ((0.2, 0.2), (0.1, 0.1)):
        p, v = np.linspace(-6, 6, int(round(12 / cell)) + 1), np.linspace(-1.2, 1.2, int(round(4.8 / cell)) + 1)
        P, V = np.meshgrid(p, v, indexing="ij")
        remaining, values = value_iteration.reach_avoid_values(p, v, 0.5, np.abs(P) - 0.5, np.abs(V) - 1.0,
                                                               horizon=4.0, dt=dt, times=3)
        assert np.allclose(remaining, [0.0, 2.0, 4.0]) and values.shape == (3, len(p), len(v))
        truth = closed_form.axis_reach_within(P, V, -0.5, 0.5, 4.0, 0.5, 1.0) & (np.abs(V) <= 1)
        ours = values[-1] < 0
        assert not np.any(ours & ~truth)  # never wrongly feasible
        lost[cell] = np.sum(truth & ~ours) / truth.sum()
        assert np.all(np.diff(values, axis=0) <= 1e-12)  # more time to go never hurts
    assert 0 < lost[0.1] < 0.7 * lost[0.2] and lost[0.1] < 0.06


def test_value_iteration_refuses_a_horizon_that_is_not_a_whole_number_of_steps():
    p, v = np.linspace(-1, 1, 5), np.linspace(-1, 1, 5)
    zeros = np.zeros((5, 5))
    with pytest.raises(ValueError, match="whole number of steps of 0.3 s"):
        value_iteration.reach_avoid_values(p, v, 0.5, zeros, None, horizon=1.0, dt=0.3)
    with pytest.raises(ValueError, match="do not fall on whole steps"):
        value_iteration.reach_avoid_values(p, v, 0.5, zeros, None, horizon=1.0, dt=0.1, times=4)
