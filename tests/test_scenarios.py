"""Scenarios: geometry inside the bounds, specs for a given T, and the maps."""

import matplotlib

matplotlib.use("Agg")

import dataclasses
import pickle

import numpy as np
import pytest

from stlreach_lite import plotting, scenarios, stl
from stlreach_lite.regions import Box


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


def test_map_labels_sit_at_the_centre_or_in_the_upper_left_corner():
    sc = scenarios.get("either_or")
    for label_at in ("center", "upper left"):
        ax = plotting.draw_map(sc, label_at=label_at)
        labels = {text.get_text(): text.xy for text in ax.texts}
        assert set(labels) == set(sc.regions)
        for name, box in sc.regions.items():
            xmin, _, _, ymax = box.extent
            expected = tuple(box.center) if label_at == "center" else (xmin, ymax)  # upper left: off a path's centre
            assert np.allclose(labels[name], expected), (label_at, name)
        matplotlib.pyplot.close("all")
    with pytest.raises(ValueError):
        plotting.draw_map(sc, label_at="middle")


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


def test_moved_is_a_new_scenario_and_the_old_one_cannot_be_changed_in_place():
    sc = scenarios.get("conflict")
    before = sc.regions["B"].extent
    moved = sc.moved({"B": (-1.0, 0.0)})
    assert moved is not sc and moved.regions is not sc.regions and moved != sc
    assert sc.regions["B"].extent == before and moved.regions["B"].extent == (1.5, 2.5, -0.5, 0.5)
    assert sc == scenarios.get("conflict") and hash(sc) == hash(scenarios.get("conflict"))
    with pytest.raises(TypeError, match=r"read-only: make a new scenario with sc\.moved"):
        sc.regions["B"] = moved.regions["B"]
    for change in (lambda: sc.regions.update(B=moved.regions["B"]), lambda: sc.regions.pop("B"),
                   lambda: sc.regions.clear(), lambda: sc.roles.update(B="obstacle")):
        with pytest.raises(TypeError, match="read-only"):
            change()
    assert sc.regions["B"].extent == before and sc.roles["B"] == "target"
    copied = pickle.loads(pickle.dumps(dataclasses.replace(sc, spec_template=None)))  # what a worker gets
    assert copied.regions == sc.regions and isinstance(copied.regions, scenarios.ReadOnlyMapping)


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


CORRIDOR = dict(name="corridor", title="A corridor", regions={"A": (1, 2, 1, 2), "wall": (4, 5, 0, 6),
                                                             "goal": Box.from_extent(8, 9, 1, 2)},
                roles={"A": "target", "wall": "obstacle", "goal": "goal"},
                state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
                spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)


def test_a_scenario_of_your_own_is_built_checked_and_compared_by_content():
    sc = scenarios.Scenario(**CORRIDOR)
    assert sc.regions["A"] == Box.from_extent(1, 2, 1, 2)  # an extent becomes a box
    assert isinstance(sc.state_bounds[0], np.ndarray) and sc.state_bounds[0].dtype == float
    assert sc.spec_text(15) == "F[0,15] A & G[0,15] !wall & F[0,15] goal"
    assert sc.spec() == stl.parse("F[0,20] A & G[0,20] !wall & F[0,20] goal", sc.regions)
    assert np.array_equal(sc.input_limit, [0.5, 0.5])
    again = scenarios.Scenario(**CORRIDOR)
    assert sc == again and hash(sc) == hash(again) and len({sc, again}) == 1
    assert sc != scenarios.Scenario(**{**CORRIDOR, "default_T": 25})
    assert sc.obstacles == ["wall"]
    assert scenarios.get("either_or") == scenarios.get("either_or")


def test_results_carry_their_scenario_and_its_content_is_in_their_keys():
    """Two maps under one name with the wall moved get different tube and plan keys; a plan and a tube
    keep the map they were made for, so a clearance or a parse needs no lookup by name."""
    from stlreach_lite import milp, reach

    sc = scenarios.Scenario(**CORRIDOR)
    moved = scenarios.Scenario(**{**CORRIDOR, "regions": {**CORRIDOR["regions"], "wall": (4, 5, 1, 6)}})
    spec = "F[0,14] goal & G[0,14] !wall"
    small = {"grid_points": (11, 11, 5, 5)}
    assert reach.tube_key(sc, spec, **small) != reach.tube_key(moved, spec, **small)
    x0 = [1.0, 3.0, 0.0, 0.0]
    plan, plan_moved = (milp.plan(s, spec, x0, dt=1.0, use_cache=False) for s in (sc, moved))
    assert plan.feasible and plan_moved.feasible
    assert plan.question != plan_moved.question
    assert plan.scenario is sc and plan_moved.scenario is moved
    assert plan.clearance() > 0
    # against another map, given explicitly: the wall grown by 0.25 m is 0.25 m closer everywhere
    assert plan.clearance(scenario=sc.grown({"wall": 0.25})) == pytest.approx(plan.clearance() - 0.25)
    tube = reach.feasible_set(sc, spec, progress=False, use_cache=False, **small)
    assert tube.scenario is sc and tube.formula == stl.parse(spec, sc.regions)


@pytest.mark.parametrize(("change", "message"), [
    ({"roles": {"A": "target", "wall": "obstacle"}}, "no role for goal"),
    ({"roles": {"A": "target", "wall": "obstacle", "goal": "goal", "B": "key"}}, "roles for unknown regions B"),
    ({"roles": {"A": "target", "wall": "wall", "goal": "goal"}}, "unknown role"),
    ({"regions": {"A": (11, 12, 1, 2), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)}}, "'A' .* lies off the map"),
    ({"regions": {"A": (1, 2, 1), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)}}, "must be a Box or an extent"),
    ({"dynamics": "unicycle"}, "unknown dynamics 'unicycle'"),
    ({"spec_template": "F[0,{T}] A & F[0,{T}] B"}, "unknown region 'B'"),
    ({"spec_template": "F[0,10] A"}, r"must say \{T\}"),
    ({"input_bounds": ([-0.2, -0.5], [0.5, 0.5])}, "input bounds must be symmetric"),
    ({"state_bounds": ([0, 0, -1, -1], [10, 0, 1, 1])}, "state bound 1 has lo 0 >= hi 0"),
    ({"state_bounds": ([0, 0, -1], [10, 10, 1])}, "state is \\(p, v\\) per axis"),
    ({"input_bounds": ([-0.5], [0.5])}, "2 axes need 2 input bounds"),
    ({"default_T": -1}, "default_T must be a positive number"),
])
def test_a_bad_scenario_gets_a_pointed_error(change, message):
    with pytest.raises(ValueError, match=message):
        scenarios.Scenario(**{**CORRIDOR, **change})


@pytest.mark.parametrize("which", ["ReachAvoid", "EitherOr", "DoorPuzzle"])
def test_stlpys_benchmarks_as_scenarios_plan_with_stlpys_own_robustness(which):
    from stlpy import benchmarks

    from stlreach_lite import milp, stlpy_scenarios

    bench, x0 = {"ReachAvoid": (benchmarks.ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), 15), (1, 1, 0, 0)),
                 "EitherOr": (benchmarks.EitherOr((7, 8, 8, 9), (1, 2, 6, 7), (7, 8, 4.5, 5.5), (3, 5, 4, 6), 20, 5),
                              (2, 2, 0, 0)),
                 "DoorPuzzle": (benchmarks.DoorPuzzle(20, 1), (6, 5, 0, 0))}[which]
    sc = stlpy_scenarios.from_stlpy(bench)
    assert sc.default_T == bench.T and set(sc.obstacles) <= set(sc.spec().regions())
    plan = milp.plan(sc, sc.spec(), x0=x0, dt=1.0)
    assert plan.feasible and plan.rho > 0
    # stlpy's formula on stlpy's signal layout [p; v; u] (the last input, after the horizon, zero)
    y = np.vstack([plan.states.T, np.hstack([plan.inputs.T, np.zeros((2, 1))])])
    stlpy_rho = float(bench.GetSpecification().robustness(y, 0)[0])
    assert stlpy_rho >= plan.rho - 1e-6  # ours also keeps out between samples and can brake in the map
    with pytest.raises(ValueError, match="written for T = "):
        sc.spec(bench.T + 1)
