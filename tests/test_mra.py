"""Multiple reach-avoid against brute-force truths, and its properties (single integrator, 2D)."""

import numpy as np
import pytest

from stlreach_lite import closed_form, mra, reach, scenarios, stl
from stlreach_lite.regions import Box
from stlreach_lite.scenarios import Scenario

#: these solve what notebook 04 solves (same inputs, same cache keys): they solve anew and store in the
#: session's cache, and 04, on the same worker after them (``tests/conftest.py``), reads their tubes
SOLVED_FOR_NOTEBOOK_04 = {"test_conflict_toy_mra_equals_the_brute_force_truth",
                          "test_one_stage_per_subset_and_full_enumeration_against_the_three_target_truth"}


@pytest.fixture(autouse=True)
def private_cache(request, tmp_path, monkeypatch):
    if request.node.originalname not in SOLVED_FOR_NOTEBOOK_04:
        monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))


def toy(regions: dict[str, Box]) -> Scenario:
    return scenarios.get("conflict").with_regions(regions, "toy")


def on_grid(sc: Scenario, tube: reach.Tube):
    grid = reach.default_grid(sc)
    states = grid.states()
    inside = sc.in_bounds(states)
    return grid, states.reshape(-1, 2), inside, tube.contains(states.reshape(-1, 2)).reshape(inside.shape)


# Disagreements are allowed where the true boundary is within 1.5 cells: where the composed value
# function has a kink (two legs of the tour equally long) hj's Lax-Friedrichs dissipation rounds it by
# up to about 1.45 cells, on every grid we tried (51^2 to 101^2); elsewhere the error is below a cell.
TOLERANCE_CELLS = 1.5


def assert_matches_visit_time(sc, tube, visit_time, T, label):
    """Ours equals ``visit_time <= T`` except where the true boundary is within ``TOLERANCE_CELLS``."""
    grid, flat, inside, ours = on_grid(sc, tube)
    truth_time = visit_time(flat).reshape(inside.shape)
    truth = truth_time <= T
    wrong = (ours != truth) & inside
    cell = grid.spacing.max()
    result = reach.compare_sets(ours, truth, inside, margin_cells=1)
    print(f"\n{label}: {result.describe()}; largest |t_true - T| at a disagreement: "
          f"{np.abs(truth_time[wrong] - T).max() if wrong.any() else 0:.3f} s (one cell = {cell:.3f} s)")
    assert 0 < result.true_feasible < result.points
    assert np.all(np.abs(truth_time[wrong] - T) <= TOLERANCE_CELLS * cell), "a disagreement far from the boundary"


def test_conflict_toy_mra_equals_the_brute_force_truth():
    sc = scenarios.get("conflict")
    T = sc.default_T
    tube = reach.feasible_set(sc, sc.spec(T), progress=False, use_cache="refresh")
    a, b = sc.regions["A"], sc.regions["B"]
    assert_matches_visit_time(sc, tube, lambda x: closed_form.visit_both_time(x, a, b, samples=201), T, "F A & F B")
    log = tube.provenance.mra[0]
    assert log.orderings == 2 and log.stage_solves == 3  # W{A}, W{B}, W{A,B} (and the keep stage)


def test_dwell_obligation_ends_in_the_next_tube():
    # F[0,5] G[0,2] A & F[0,7] B: visit both, staying 2 s in A. A first: reach A, dwell (A is small
    # enough to cross during the dwell, so it can be left anywhere), go to B. B first: the tour, then
    # the dwell; it must start by 5 s, which the total of 7 s already implies.
    a, b = Box.from_extent(-3.5, -2.5, -0.5, 0.5), Box.from_extent(1.5, 2.5, -0.5, 0.5)
    sc = toy({"A": a, "B": b})
    T = 7.0
    spec = stl.parse("F[0,5] G[0,2] A & F[0,7] B", sc.regions)
    tube = reach.feasible_set(sc, spec, progress=False)

    def tour_time(x):
        a_first = closed_form.linf_distance_to_box(x, a) + 2.0 + a.gap(b)
        b_first = closed_form.visit_in_order(x, b, a, samples=201) + 2.0
        return np.minimum(a_first, b_first)

    assert_matches_visit_time(sc, tube, tour_time, T, "F G[0,2] A & F B")
    # the time-invariant variant (next set at time 0, no dwell coupling) accepts more
    paper = reach.feasible_set(sc, spec, progress=False, mra_options=reach.TIME_INVARIANT_MRA)
    _, _, inside, ours = on_grid(sc, tube)
    _, _, _, theirs = on_grid(sc, paper)
    assert np.all(theirs[ours & inside]) and np.sum(theirs & ~ours & inside) > 0


def random_instance(rng):
    boxes = {}
    for name in ("A", "B"):
        lo = rng.uniform(-4.5, 3.0, size=2)
        boxes[name] = Box(tuple(lo), tuple(lo + rng.uniform(0.6, 1.5, size=2)))
    lo = rng.uniform(-2, 1, size=2)
    boxes["O"] = Box(tuple(lo), tuple(lo + rng.uniform(0.5, 2.0, size=2)))
    return boxes, float(rng.integers(4, 9))


@pytest.mark.parametrize("seed", range(5))
def test_mra_is_within_the_naive_intersection_and_time_coupling_within_the_paper_variant(seed):
    rng = np.random.default_rng(seed)
    boxes, T = random_instance(rng)
    sc = toy(boxes)
    t = f"{T:g}"
    spec = f"F[0,{t}] A & F[0,{t}] B & G[0,{t}] !O"
    coupled = on_grid(sc, reach.feasible_set(sc, spec, progress=False))[3]
    paper = on_grid(sc, reach.feasible_set(sc, spec, progress=False, mra_options=reach.TIME_INVARIANT_MRA))[3]
    only_a = on_grid(sc, reach.feasible_set(sc, f"F[0,{t}] A & G[0,{t}] !O", progress=False))[3]
    only_b = on_grid(sc, reach.feasible_set(sc, f"F[0,{t}] B & G[0,{t}] !O", progress=False))[3]
    naive = only_a & only_b
    assert not np.any(coupled & ~naive), f"MRA larger than the naive intersection at {np.sum(coupled & ~naive)} points"
    assert not np.any(coupled & ~paper), f"time-coupled larger than time-invariant at {np.sum(coupled & ~paper)}"


def test_one_stage_per_subset_and_full_enumeration_against_the_three_target_truth():
    boxes = {"A": Box.from_extent(-4, -3, 2, 3), "B": Box.from_extent(2.5, 3.5, 2, 3),
             "C": Box.from_extent(-0.5, 0.5, -4, -3)}
    sc = toy(boxes)
    T, spec = 12.0, "F[0,12] A & F[0,12] B & F[0,12] C"
    merged = reach.feasible_set(sc, spec, progress=False, use_cache="refresh")
    full = reach.feasible_set(sc, spec, progress=False, use_cache="refresh",
                              mra_options=reach.MRAOptions(share_suffixes=False))
    assert merged.provenance.mra[0].stage_solves == mra.solves_with_sharing(3, one_per_subset=True) == 7
    assert full.provenance.mra[0].stage_solves == mra.solves_full_enumeration(3) == 18
    assert len(full.parts) == 6  # one time-0 value per ordering
    grid, flat, inside, _ = on_grid(sc, merged)
    truth_time = closed_form.visit_all_time(flat, list(boxes.values())).reshape(inside.shape)
    truth, cell = truth_time <= T, grid.spacing.max()
    for label, tube in (("one stage per subset", merged), ("full enumeration", full)):
        ours = on_grid(sc, tube)[3]
        result = reach.compare_sets(ours, truth, inside, margin_cells=1)
        false_feasible, false_infeasible = ours & ~truth & inside, ~ours & truth & inside
        print(f"\n{label}: {result.describe()}")
        assert 0 < result.true_feasible < result.points
        # never feasible where the truth is not (beyond a cell); three chained stages of
        # Lax-Friedrichs dissipation lose boundary states, within 3.5 cells of the true boundary
        assert np.all(truth_time[false_feasible] - T <= cell)
        assert np.all(T - truth_time[false_infeasible] <= 3.5 * cell)


def test_until_constraint_holds_in_every_stage_until_its_own_target():
    # a wall D between the start (left) and both targets (right); the key K must come before any
    # crossing of D, so nothing left of D is feasible. The paper's pairing (the until's constraint
    # only in its own stage) lets the ordering B, K cross D on the way to B.
    boxes = {"D": Box.from_extent(-1, 0, -5, 5), "K": Box.from_extent(3, 4, 2, 3), "B": Box.from_extent(3, 4, -3, -2)}
    sc = toy(boxes)
    spec = "(!D U[0,12] K) & F[0,12] B"
    pending = reach.feasible_set(sc, spec, progress=False)
    own = reach.feasible_set(sc, spec, progress=False, mra_options=reach.MRAOptions(until_scope="own"))
    grid, flat, inside, p = on_grid(sc, pending)
    o = on_grid(sc, own)[3]
    left = (flat[:, 0] < -1).reshape(inside.shape)
    assert not np.any(p & left & inside)
    assert np.sum(o & left & inside) > 0.2 * np.sum(left & inside)
    assert not np.any(p & ~o & inside)


def test_mra_counts():
    assert [mra.solves_with_sharing(n) for n in (1, 2, 3, 4)] == [1, 4, 12, 32]
    assert [mra.solves_with_sharing(n, one_per_subset=True) for n in (1, 2, 3, 4)] == [1, 3, 7, 15]
    assert [mra.solves_full_enumeration(n) for n in (1, 2, 3, 4)] == [1, 4, 18, 96]
    with pytest.raises(ValueError, match="until_scope"):
        reach.MRAOptions(until_scope="some")
