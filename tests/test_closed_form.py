"""The closed forms the engine is held against, checked against another layer (the MILP planner)."""

import numpy as np
import pytest

from stlreach_lite import closed_form, milp, scenarios

A_MAX, V_MAX = 0.5, 1.0  # scenario 1: |u_i| <= 0.5, |v_i| <= 1


def test_dwell_then_touch_on_scenario_1_is_the_milps_shortest_horizon():
    # at rest in T2 (x inside T2's and the goal's common x range, so x never binds): dwell in T2 from
    # t = 0, then up to the goal's lower face. Every height in T2 can leave its top at v_max at t = 5 s
    # (dive, turn, accelerate over the whole 1 m), so the goal is touched at 5 + 2.5 / 1 = 7.5 s.
    sc = scenarios.get("either_or")
    t2, goal = sc.regions["T2"], sc.regions["goal"]
    heights = np.array([4.55, 5.0, 5.45])
    times = closed_form.dwell_then_touch_time(heights, t2.lo[1], t2.hi[1], 5.0, goal.lo[1], A_MAX, V_MAX)
    assert times == pytest.approx(7.5)
    for y0 in heights[[0, 2]]:  # the MILP (other code, sampled every 0.25 s) agrees within half a second
        x0 = [7.5, y0, 0.0, 0.0]
        assert milp.plan(sc, sc.spec(8.0), x0=x0, dt=0.25).feasible
        assert not milp.plan(sc, sc.spec(7.0), x0=x0, dt=0.25).feasible


def test_dwell_then_touch_short_dwells_and_bad_input():
    # a 1 s dwell from 5.0: the top is 1.41 s away from rest, so the axis just accelerates from t = 0
    # (3 m from rest: 2 s to v_max over 1 m, then 2 m at 1 m/s)
    assert closed_form.dwell_then_touch_time(5.0, 4.5, 5.5, 1.0, 8.0, A_MAX, V_MAX) == pytest.approx(4.0)
    # a 3 s dwell from 5.45 leaves no time for the whole run-up: the exit speed is below v_max, and the
    # time lies between the unconstrained bound (3 + 2.5) and a start from rest at the top (3 + 3.5)
    t = closed_form.dwell_then_touch_time(5.45, 4.5, 5.5, 3.0, 8.0, A_MAX, V_MAX)
    assert 5.5 < t < 6.5
    # monotone: a longer dwell never arrives earlier
    dwells = np.linspace(0.5, 6.0, 23)
    arrivals = [float(closed_form.dwell_then_touch_time(5.2, 4.5, 5.5, d, 8.0, A_MAX, V_MAX)) for d in dwells]
    assert np.all(np.diff(arrivals) >= -1e-9)
    with pytest.raises(ValueError, match="every p in"):
        closed_form.dwell_then_touch_time(6.0, 4.5, 5.5, 5.0, 8.0, A_MAX, V_MAX)
    assert closed_form.axis_rest_to_rest_time(np.array([0.5, 2.0, 3.0]), A_MAX, V_MAX) == pytest.approx([2, 4, 5])


def _lp_meets(y0: float, r: float, horizon: float, dt: float = 0.02) -> bool:
    """HiGHS (through scipy): one axis from rest at ``y0``, inputs held over ``dt``, in [4.5 + r, 5.5 - r]
    over [0, 5] s, |v| <= 1 - r throughout, and in the goal [8 + r, 9 - r] at ``horizon``."""
    from scipy.optimize import linprog
    from scipy.sparse import lil_matrix

    n = int(round(horizon / dt))
    y, v, u = np.arange(n + 1), np.arange(n + 1, 2 * n + 2), np.arange(2 * n + 2, 3 * n + 2)
    rows = lil_matrix((2 * n + 2, 3 * n + 2))
    rows[0, y[0]] = rows[1, v[0]] = 1.0
    for k in range(n):  # the exact step of p' = v, v' = u under a held input
        rows[2 + 2 * k, [y[k + 1], y[k], v[k], u[k]]] = [1.0, -1.0, -dt, -0.5 * dt**2]
        rows[3 + 2 * k, [v[k + 1], v[k], u[k]]] = [1.0, -1.0, -dt]
    rhs = np.zeros(2 * n + 2)
    rhs[0] = y0
    bounds = ([(4.5 + r, 5.5 - r) if k * dt <= 5.0 + 1e-9 else (None, None) for k in range(n)] + [(8 + r, 9 - r)]
              + [(-(V_MAX - r), V_MAX - r)] * (n + 1) + [(-A_MAX, A_MAX)] * n)
    return linprog(np.zeros(3 * n + 2), A_eq=rows.tocsr(), b_eq=rhs, bounds=bounds, method="highs").status == 0


@pytest.mark.parametrize(("y0", "horizon"), [(5.0, 8.0), (4.65, 8.0), (5.45, 8.0), (5.0, 7.7)])
def test_dwell_then_touch_margin_is_the_robustness_a_linear_programme_finds(y0, horizon):
    # the margin of G[0,5] T2 & F[0,T] goal on scenario 1's y axis: 0.1 inside T2 at T = 8 s (the interval,
    # the speed limit and the goal all tightened by r), at most the distance to T2's face near an edge
    margin = float(closed_form.dwell_then_touch_margin(y0, 4.5, 5.5, 5.0, 8.0, 9.0, horizon, A_MAX, V_MAX))
    assert 0 < margin <= min(y0 - 4.5, 5.5 - y0) + 1e-9
    assert _lp_meets(y0, margin - 0.005, horizon)
    assert not _lp_meets(y0, margin + 0.005, horizon)


def test_dwell_then_touch_margin_is_zero_at_the_shortest_horizon_and_nan_below():
    margins = closed_form.dwell_then_touch_margin(np.array([5.0, 5.0, 5.0]), 4.5, 5.5, 5.0, 8.0, 9.0,
                                                  np.array([7.4, 7.5, 8.0]), A_MAX, V_MAX)
    assert np.isnan(margins[0])
    assert margins[1:] == pytest.approx([0.0, 0.1], abs=1e-4)


def test_the_axis_margins_are_continuous_and_below_zero_exactly_on_their_sets():
    """axis_reach_margin and axis_stay_margin (the smooth boundaries lesson 02 draws) are <= 0 exactly
    where axis_reach_within and axis_can_stay are true, and move by at most a few cells' worth between
    neighbouring nodes (no jump: their zero contour is not a staircase)."""
    p, v = np.linspace(-6, 6, 121), np.linspace(-1.2, 1.2, 49)
    P, V = np.meshgrid(p, v, indexing="ij")
    reach_margin = closed_form.axis_reach_margin(P, V, -0.5, 0.5, 4.0, 0.5, 1.0)
    assert np.array_equal(reach_margin <= 0, closed_form.axis_reach_within(P, V, -0.5, 0.5, 4.0, 0.5, 1.0))
    stay_margin = closed_form.axis_stay_margin(P, V, -2.0, 2.0, 4.0, 0.5)
    assert np.array_equal(stay_margin <= 0, closed_form.axis_can_stay(P, V, -2.0, 2.0, 4.0, 0.5))
    for margin in (reach_margin, stay_margin):
        assert 0 < (margin <= 0).sum() < margin.size
        assert np.abs(np.diff(margin, axis=0)).max() <= 0.1 + 1e-9  # 1-Lipschitz in p (0.1 m cells)
        assert np.abs(np.diff(margin, axis=1)).max() <= 0.5  # and bounded steps in v
