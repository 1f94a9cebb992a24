"""The HJ engine against closed forms (stlreach_lite.closed_form), on grids of the fast fidelity.

Agreement is required at every grid point inside the state bounds that is farther than two cells
(in every direction) from the true set's boundary; the disagreement over all points is printed.
"""

import warnings

import numpy as np
import pytest

from stlreach_lite import closed_form, grid, reach, scenarios, stl
from stlreach_lite.regions import Box
from stlreach_lite.scenarios import Scenario

A_MAX, V_MAX = 0.5, 1.0  # scenarios.free_space
POINTS = (31, 31, 15, 15)
#: every scheme a fidelity uses for the double integrator is checked against the closed forms on the
#: fast grid; the tests of the engine's logic (windows, until, walls) run with the fast fidelity's
SCHEMES = sorted(set(reach.ACCURACY["double_integrator"].values()))
FAST_SCHEME = reach.ACCURACY["double_integrator"]["fast"]


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))


def compare(tube: reach.Tube, sc: Scenario, truth_fn, label: str) -> None:
    grid = reach.default_grid(sc, POINTS)
    states = grid.states()
    inside = sc.in_bounds(states)
    truth = truth_fn(states.reshape(-1, states.shape[-1])).reshape(inside.shape)
    ours = tube.contains(states.reshape(-1, states.shape[-1])).reshape(inside.shape)
    result = reach.compare_sets(ours, truth, inside, margin_cells=2)
    print(f"\n{label}: {result.describe()}")
    assert 0 < result.true_feasible < result.points, "the truth must be a proper subset"
    assert result.far_points > 0.3 * result.points, "too few points away from the boundary to say anything"
    assert result.far_false_feasible == result.far_false_infeasible == 0


def in_domain(states, sc: Scenario, horizon: float) -> np.ndarray:
    """Each position axis can brake before the walls (the state bounds hold until the horizon)."""
    lo, hi = sc.state_bounds
    ok = np.ones(len(states), bool)
    for d in range(2):
        ok &= closed_form.axis_can_stay(states[:, d], states[:, 2 + d], lo[d], hi[d], horizon, A_MAX)
    return ok


@pytest.mark.parametrize("accuracy", SCHEMES)
def test_reach_a_box_in_free_space_matches_the_minimum_time(accuracy):
    box = Box.from_extent(4, 6, 4, 6)
    sc = scenarios.free_space({"B": box})
    T = 4.0
    tube = reach.feasible_set(sc, stl.parse("F[0,4] B", sc.regions), grid_points=POINTS, accuracy=accuracy,
                              progress=False)

    def truth(states):
        tmin = closed_form.box_first_reach_time(states, box, A_MAX, V_MAX, T, step=0.01)
        return (tmin <= T) & in_domain(states, sc, T)

    compare(tube, sc, truth, f"F[0,4] B ({accuracy})")
    # the time-0 slice at rest: reachable iff the L-inf distance to the box is covered from rest
    sl = tube.slice(vx=0, vy=0)
    assert sl.values.shape == (len(sl.y), len(sl.x))
    assert tube.contains([5, 5, 0, 0]) and not tube.contains([0.5, 0.5, 0, 0])
    assert tube.value([20, 5, 0, 0]) == np.inf  # outside the grid: outside the state bounds
    with pytest.raises(ValueError, match="states must be finite numbers; state 1 is not"):
        tube.value([[5, 5, 0, 0], [5, np.nan, 0, 0]])
    with pytest.raises(ValueError, match=r"states must have 4 components"):
        tube.contains([5, 5])


@pytest.mark.parametrize("accuracy", SCHEMES)
def test_stay_in_a_box_matches_the_stopping_distance(accuracy):
    box = Box.from_extent(3, 7, 3, 7)
    sc = scenarios.free_space({"B": box})
    T = 3.0  # longer than v_max / a_max = 2 s: the stopping condition is exact
    tube = reach.feasible_set(sc, stl.parse("G[0,3] B", sc.regions), grid_points=POINTS, accuracy=accuracy,
                              progress=False)
    compare(tube, sc, lambda s: closed_form.box_can_stay(s, box, T, A_MAX), f"G[0,3] B ({accuracy})")


@pytest.mark.parametrize("accuracy", [FAST_SCHEME])
def test_window_starting_after_zero(accuracy):
    box = Box.from_extent(4, 6, 4, 6)
    sc = scenarios.free_space({"B": box})
    tube = reach.feasible_set(sc, stl.parse("F[2,3.5] B", sc.regions), grid_points=POINTS, accuracy=accuracy,
                              progress=False)

    def truth(states):
        times = np.arange(2.0, 3.5 + 1e-9, 0.01)
        reachable = closed_form.box_reachable_times(states, box, times, A_MAX, V_MAX).any(axis=1)
        return reachable & in_domain(states, sc, 3.5)

    compare(tube, sc, truth, f"F[2,3.5] B ({accuracy})")
    # at rest inside the box the answer is yes (stay), far away no
    assert tube.contains([5, 5, 0, 0]) and not tube.contains([0.5, 9.5, 0, 0])


@pytest.mark.parametrize("accuracy", [FAST_SCHEME])
def test_until_in_a_corridor(accuracy):
    # a corridor 0 <= y <= 3 below the wall O (3 <= y <= 4); the goal spans the corridor's height
    regions = {"O": Box.from_extent(0, 10, 3, 4), "goal": Box.from_extent(7, 8, 0, 3)}
    sc = scenarios.free_space(regions, hi=(10.0, 4.0))
    T = 4.0
    tube = reach.feasible_set(sc, stl.parse("!O U[0,4] goal", sc.regions), grid_points=POINTS, accuracy=accuracy,
                              progress=False)

    def truth(states):
        # the x axis reaches [7, 8] first at t_x; the y axis must stay below the wall until then
        t_x = closed_form.box_first_reach_time(
            np.column_stack([states[:, 0], np.full(len(states), 1.5), states[:, 2], np.zeros(len(states))]),
            regions["goal"], A_MAX, V_MAX, T, step=0.01)
        arrival = np.where(np.isfinite(t_x), t_x, 0.0)
        stays = closed_form.axis_can_stay(states[:, 1], states[:, 3], 0.0, 3.0, arrival, A_MAX)
        return np.isfinite(t_x) & stays & (states[:, 1] < 3) & in_domain(states, sc, T)

    compare(tube, sc, truth, f"!O U[0,4] goal ({accuracy})")


@pytest.mark.parametrize("accuracy", [FAST_SCHEME])
def test_walls_along_the_map_edge_are_no_way_around_a_closed_door(accuracy):
    # door puzzle with door D2 closed for good: the goal lies behind it, the walls O1, O2 beside it
    # end 0.01 beyond the map and overlap the door by 0.01. Nothing left of the door can reach the
    # goal; before the walls were extended past the map's edge (reach.box_beyond_bounds), paths
    # through the grid's padding did (fast grid), and before the floor inside walls
    # (reach.KEEP_OUT_FLOOR) paths along the seams did (paper grid: 57,297 states).
    sc = scenarios.get("door_key")
    spec = "F[0,20] goal & G[0,20] (!O1 & !O2 & !O3 & !O4 & !O5 & !D2)"
    tube = reach.feasible_set(sc, spec, accuracy=accuracy, progress=False)
    states = reach.default_grid(sc).states().reshape(-1, 4)
    feasible = tube.contains(states) & sc.in_bounds(states)
    door = sc.regions["D2"]
    assert feasible.any(), "the states right of the door reach the goal"
    assert not np.any(feasible & (states[:, 0] < door.lo[0]))


def test_faces_beyond_the_map_move_out_and_signs_inside_stay():
    sc = scenarios.get("door_key")
    wall = sc.regions["O1"]  # x in [8, 15.01], y in [-0.01, 4] on the 15 x 10 map
    moved = reach.box_beyond_bounds(wall, sc)
    assert moved.lo == (8.0, -reach.BIG) and moved.hi == (reach.BIG, 4.0)
    assert reach.box_beyond_bounds(sc.regions["D2"], sc) == sc.regions["D2"]
    points = np.random.default_rng(0).uniform([0, 0], [15, 10], (10_000, 2))
    assert np.array_equal(wall.value(points) <= 0, moved.value(points) <= 0)
    # near the edge the wall is deep: 3 m to its inner face at (14.9, 1), not 0.11 m to the map edge
    assert moved.value(np.array([[14.9, 1.0]]))[0] == pytest.approx(-3.0)


def test_single_integrator_reach_is_the_linf_distance():
    sc = scenarios.get("conflict")
    tube = reach.feasible_set(sc, "F[0,2] A", progress=False)
    grid = reach.default_grid(sc)
    states = grid.states().reshape(-1, 2)
    inside = sc.in_bounds(states)
    truth = closed_form.linf_distance_to_box(states, sc.regions["A"]) <= 2.0
    ours = tube.contains(states)
    gap = np.abs(closed_form.linf_distance_to_box(states, sc.regions["A"]) - 2.0)
    far = inside & (gap > 2 * grid.spacing.max())
    assert not np.any((ours != truth) & far)
    print(f"\nsingle integrator F[0,2] A: disagree on {np.mean((ours != truth)[inside]):.2%} of points")


def test_intersection_of_single_brts_over_approximates_the_conjunction():
    sc = scenarios.get("conflict")
    grid = reach.default_grid(sc)
    states = grid.states()
    inside = sc.in_bounds(states)
    flat = states.reshape(-1, 2)
    naive = (reach.feasible_set(sc, "F[0,7] A", progress=False).contains(flat)
             & reach.feasible_set(sc, "F[0,7] B", progress=False).contains(flat)).reshape(inside.shape)
    truth = (closed_form.visit_both_time(flat, sc.regions["A"], sc.regions["B"]) <= 7.0).reshape(inside.shape)
    result = reach.compare_sets(naive, truth, inside)
    assert result.far_false_feasible > 0.05 * result.points  # wrongly feasible: the conflict
    assert result.far_false_infeasible == 0  # and never under-approximates


def test_temporal_disjunction_beside_other_conjuncts_warns():
    sc = scenarios.get("conflict")
    with pytest.warns(reach.NaiveConjunctionWarning, match=r"F\[0,3\] A \| F\[0,3\] B is solved on its own"):
        reach.feasible_set(sc, "(F[0,3] A | F[0,3] B) & F[0,3] A", progress=False)


def test_cache_returns_the_same_tube_and_changes_with_any_input():
    sc = scenarios.get("conflict")
    first = reach.feasible_set(sc, "F[0,2] A", progress=False)
    again = reach.feasible_set(sc, "F[0,2] A", progress=False)
    assert again.provenance.from_cache and not first.provenance.from_cache
    np.testing.assert_array_equal(first.values, again.values)
    other_T = reach.feasible_set(sc, "F[0,3] A", progress=False)
    assert not other_T.provenance.from_cache
    moved = sc.moved({"A": (0.5, 0.0)})  # A at x in [-3, -2]
    shifted = reach.feasible_set(moved, "F[0,2] A", progress=False)
    assert not shifted.provenance.from_cache and not np.array_equal(shifted.values, first.values)
    finer = reach.feasible_set(sc, "F[0,2] A", grid_points=(41, 41), progress=False)
    assert not finer.provenance.from_cache


def test_timed_solves_skip_the_cache_but_store_their_tube():
    sc = scenarios.get("conflict")
    seconds, tube = reach.time_feasible_set(sc, "F[0,1] A", runs=2)
    assert len(seconds) == 2 and all(s > 0 for s in seconds) and not tube.provenance.from_cache
    loaded = reach.feasible_set(sc, "F[0,1] A", progress=False)
    assert loaded.provenance.from_cache
    np.testing.assert_array_equal(loaded.values, tube.values)
    with pytest.raises(ValueError, match="use_cache"):
        reach.feasible_set(sc, "F[0,1] A", use_cache="sometimes")


def test_memory_estimate_refuses_a_grid_that_cannot_fit(monkeypatch):
    monkeypatch.setattr(grid, "free_bytes", lambda: 2 * 2**30)
    sc = scenarios.get("either_or")
    with pytest.raises(reach.GridTooLargeError, match=r"needs about .* GiB, but 2.0 GiB is free; grid points"):
        reach.feasible_set(sc, "F[0,2] goal", grid_points=(101, 101, 51, 51), progress=False, use_cache=False)


def test_spec_errors_are_clear():
    sc = scenarios.get("conflict")
    with pytest.raises(stl.STLSyntaxError, match="unknown region 'goal'"):
        reach.feasible_set(sc, "F[0,2] goal", progress=False)
    with pytest.raises(ValueError, match="state index 3, but scenario conflict has 2 states"):
        reach.feasible_set(sc, "F[0,2] vy <= 0", progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # one reach obligation: no conflict warning
        tube = reach.feasible_set(sc, "F[0,1] A", progress=False)
    with pytest.raises(ValueError, match="fix all but two"):
        tube.slice(px=0.0)
    with pytest.raises(ValueError, match=r"unknown state names \['vz'\]"):
        tube.slice(vz=0.0)
    with pytest.raises(ValueError, match="outside the tube's times"):
        tube.value([0.0, 0.0], t=5.0)


def test_a_cold_solve_records_its_seconds_in_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path))
    sc = scenarios.free_space({"A": Box.from_extent(1, 2, 1, 2), "C": Box.from_extent(7, 8, 7, 8),
                               "B": Box.from_extent(4, 6, 4, 6)})
    small = {"grid_points": (11, 11, 5, 5), "progress": False}
    fresh = reach.feasible_set(sc, "F[0,2] A & G[0,2] !B", **small)
    assert fresh.provenance.cold_seconds is not None and fresh.provenance.cold_seconds > 0
    again = reach.feasible_set(sc, "F[0,2] A & G[0,2] !B", **small)
    assert again.provenance.from_cache and again.provenance.cold_seconds == fresh.provenance.cold_seconds
    # this one's keep stage (G[0,2] !B) comes from the cache: its solve was not cold, so no record
    shared_keep = reach.feasible_set(sc, "F[0,2] C & G[0,2] !B", **small)
    assert shared_keep.provenance.cold_seconds is None
    assert any(s.cached for s in shared_keep.provenance.solves) and not shared_keep.provenance.from_cache


@pytest.mark.parametrize("spec", ["(!B U[0,{T}] A) & F[0,{T}] B & G[0,{T}] !O", "F[0,{d}] G[0,1] A & F[0,{T}] B"])
def test_a_shorter_end_anchored_horizon_is_read_from_the_longer_tube(spec):
    """Every window of the spec starts at 0 and ends a fixed time before the horizon, so
    ``V_4(t) = V_5(t + 1)``: the T = 4 s tube read from the T = 5 s solve agrees with a T = 4 s solve of
    its own (MRA over an until, a target and an obstacle; a dwell that must start by T - 2 s)."""
    regions = {"A": Box.from_extent(1, 2, 1, 2), "B": Box.from_extent(3, 4, 1, 2), "O": Box.from_extent(1, 4, 3, 3.5)}
    sc = scenarios.free_space(regions, hi=(6.0, 6.0))

    def solve(T, **options):
        formula = stl.parse(spec.format(T=T, d=T - 2), sc.regions)
        return reach.feasible_set(sc, formula, grid_points=(21, 21, 9, 9), progress=False, **options)

    solve(5)
    read, direct = solve(4), solve(4, use_cache=False)
    assert [s.cached for s in read.provenance.solves] == [True]
    assert read.provenance.read_from == "the T = 5 s tube from t = 1 s"
    assert [m.spec for m in read.provenance.mra] == [m.spec for m in direct.provenance.mra]
    assert not any(s.cached for s in direct.provenance.solves)
    np.testing.assert_array_equal(read.times, direct.times)
    difference = np.abs(read.values - direct.values).max()
    print(f"\n{spec}: T = 4 s read from T = 5 s against solved: max |difference| {difference:.2e}")
    assert difference <= 1e-5
    assert 0.01 < direct.rest_fraction() < 0.9
    if "!O" not in spec:
        return
    # a window that starts after 0 ties the spec to absolute time: solved, not read
    late = reach.feasible_set(sc, stl.parse("F[1,4] A & F[0,4] B", sc.regions), grid_points=(21, 21, 9, 9),
                              progress=False)
    assert not any(s.cached for s in late.provenance.solves)
