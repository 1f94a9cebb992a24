"""The engine converges under grid refinement, on scenario 1's p_y axis (the T2 dwell, then the goal):
its values at T2's rest states approach the closed form's robustness from above, at the paper's scheme
and time step. ``benchmarks/bench_convergence.py`` measures the full map beside it."""

import numpy as np

from stlreach_lite import closed_form, reach, scenarios

HEIGHTS = np.arange(4.55, 5.5, 0.1)  # the rest states of T2's lattice, 0.05 m from its faces at the ends
LEVELS = [(41, 21), (81, 41), (161, 81)]  # position x velocity cells; 41 x 21 is the paper grid's


def _values(T: float, time_left: float, points: tuple[int, int], use_cache: bool = False) -> np.ndarray:
    """At the lattice's heights, the tube of ``spec(T)`` read where ``time_left`` seconds remain (the
    engine's reading of a shorter horizon from a longer one)."""
    sc = scenarios.either_or_vertical()
    tube = reach.feasible_set(sc, sc.spec(T), grid_points=points, accuracy="very_high", time_step=0.25,
                              use_cache=use_cache, progress=False)
    return tube.value(np.stack([HEIGHTS, 0 * HEIGHTS], axis=1), t=T - time_left)


def test_refining_the_grid_moves_the_values_towards_the_closed_form_from_above():
    truth = -closed_form.dwell_then_touch_margin(HEIGHTS, 4.5, 5.5, 5.0, 8.0, 9.0, 8.0, 0.5, 1.0)
    assert np.allclose(truth, [-0.05] + [-0.1] * 8 + [-0.05], atol=1e-4)
    worst = []
    for points in LEVELS:
        # cached: notebook 05's refinement study (convergence.axis_refinement) solves these three tubes too
        error = _values(10.0, 8.0, points, use_cache=True) - truth
        assert error.min() > -0.005, f"{points}: a value below the truth (more feasible than it is)"
        worst.append(float(error.max()))
    assert worst[0] > worst[1] > worst[2], f"largest error by level {worst}: it must fall as the grid refines"
    assert worst[-1] < 0.05  # below every height's margin: all of them feasible at the finest level


def test_no_height_is_feasible_short_of_the_closed_forms_time():
    # 7.4 s left, 0.1 s short of the 7.5 s every height needs: infeasible at every level
    assert np.isnan(closed_form.dwell_then_touch_margin(HEIGHTS, 4.5, 5.5, 5.0, 8.0, 9.0, 7.4, 0.5, 1.0)).all()
    for points in LEVELS:
        assert np.all(_values(9.4, 7.4, points) > 0), points
