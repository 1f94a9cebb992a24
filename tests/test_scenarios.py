"""Scenarios: geometry inside the bounds, specs for a given T, and the maps."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from stlreach_lite import plotting, scenarios, stl


@pytest.mark.parametrize("name", scenarios.NAMES)
def test_scenario_regions_bounds_and_spec(name):
    sc = scenarios.get(name)
    lo, hi = sc.state_bounds
    assert lo.shape == hi.shape == (sc.state_dim,) and np.all(lo < hi)
    assert sc.input_bounds[0].shape == (2,) and np.all(sc.input_bounds[0] < sc.input_bounds[1])
    xmin, xmax, ymin, ymax = sc.position_bounds
    for region_name, box in sc.regions.items():
        assert sc.roles[region_name] in scenarios.ROLES
        # stlpy's door puzzle lets walls overhang the map by 0.01
        assert box.lo[0] >= xmin - 0.011 and box.hi[0] <= xmax + 0.011, region_name
        assert box.lo[1] >= ymin - 0.011 and box.hi[1] <= ymax + 0.011, region_name
    for T in (sc.default_T, sc.default_T + 1):
        spec = sc.spec(T)
        assert spec.horizon() == pytest.approx(T)
        assert set(spec.regions()) <= set(sc.regions)
        assert stl.parse(str(spec), sc.regions) == spec


def test_paper_specs_have_the_paper_structure():
    s1 = scenarios.get("either_or").spec(8)
    assert str(s1) == "F[0,3] (G[0,5] T1 | G[0,5] T2) & G[0,8] !O & F[0,8] goal"
    s2 = scenarios.get("intersection").spec(10)
    untils = [c for c in s2.children if isinstance(c, stl.Until)]
    assert [(u.left, u.right.name) for u in untils] == [
        (stl.Not(stl.InRegion("t1", scenarios.get("intersection").regions["t1"])), "g1"),
        (stl.Not(stl.InRegion("t2", scenarios.get("intersection").regions["t2"])), "g2"),
    ]
    s3 = scenarios.get("door_key").spec()
    assert s3.horizon() == 20 and len(s3.regions()) == 10
    with pytest.raises(ValueError, match="T >= 5"):
        scenarios.get("either_or").spec(4)


def test_either_or_matches_stlpy_benchmark_specification():
    from stlpy.benchmarks import EitherOr

    sc = scenarios.get("either_or")
    r = sc.regions
    bench = EitherOr(r["goal"].extent, r["T1"].extent, r["T2"].extent, r["O"].extent, T=10, T_dwell=5)
    theirs = bench.GetSpecification()
    rng = np.random.default_rng(0)
    for _ in range(20):
        signal = rng.uniform(0, 10, size=(11, 4))
        y = np.vstack([signal.T, np.zeros((2, 11))])  # stlpy's signal also holds the two inputs
        assert stl.robustness(sc.spec(10), signal, 1.0) == pytest.approx(float(theirs.robustness(y, 0)[0]), abs=1e-12)


def test_unknown_scenario_lists_known_ones():
    with pytest.raises(ValueError, match="known scenarios: either_or, intersection, door_key, conflict"):
        scenarios.get("maze")


@pytest.mark.parametrize("name", scenarios.NAMES)
def test_map_draws_every_region(name):
    sc = scenarios.get(name)
    ax = plotting.draw_map(sc)
    assert len(ax.patches) == len(sc.regions)
    assert ax.get_xlim() == (sc.position_bounds[0], sc.position_bounds[1])
    matplotlib.pyplot.close("all")


def test_moved_translates_the_named_regions_only():
    sc = scenarios.get("either_or")
    moved = sc.moved({"O": (1.0, -0.5)})
    assert moved.regions["O"].extent == (4.0, 6.0, 3.5, 5.5)
    assert moved.regions["goal"] == sc.regions["goal"] and moved.name == sc.name
    assert moved.spec(10).regions()["O"] == moved.regions["O"]  # the spec reads the moved geometry
    x = np.array([[5.5, 4.0, 0.0, 0.0]])  # inside the moved O, outside the original
    signal = np.repeat(x, 21, axis=0)
    assert stl.robustness(stl.parse("G[0,10] !O", sc.regions), signal, 0.5) > 0
    assert stl.robustness(stl.parse("G[0,10] !O", moved.regions), signal, 0.5) < 0


@pytest.mark.parametrize("offsets, message", [
    ({"X": (1, 1)}, r"no region 'X'; its regions are O, T1, T2, goal"),
    ({"O": (1,)}, r"must be 2 finite numbers"),
    ({"O": (float("nan"), 0)}, r"must be 2 finite numbers"),
    ({"O": (11, 0)}, r"extent \(14.0, 16.0, 4.0, 6.0\), 1 m beyond the map"),
])
def test_moved_refuses_unknown_names_and_moves_off_the_map(offsets, message):
    with pytest.raises(ValueError, match=message):
        scenarios.get("either_or").moved(offsets)


def test_grown_regions_keep_their_centre_and_refuse_bad_margins():
    sc = scenarios.get("either_or")
    grown = sc.grown({"O": 1.0})
    assert np.allclose(grown.regions["O"].center, sc.regions["O"].center)
    assert np.allclose(grown.regions["O"].size, sc.regions["O"].size + 2.0)
    assert grown.regions["T2"] == sc.regions["T2"] and "O grown by 1 m" in grown.title
    with pytest.raises(ValueError, match="no region 'P'"):
        sc.grown({"P": 1.0})
    with pytest.raises(ValueError, match="finite number of metres >= 0"):
        sc.grown({"O": -0.5})
