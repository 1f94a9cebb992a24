"""reach.resolution answers without solving, a map of one's own gets its grid from its geometry, and a
solve on a grid that under-resolves its map says so in one printed line."""

import numpy as np
import pytest
import stlpy.benchmarks

from stlreach_lite import grid, reach, scenarios, stlpy_scenarios
from stlreach_lite.regions import Box


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))


def narrow_passage():
    return stlpy_scenarios.from_stlpy(stlpy.benchmarks.NarrowPassage(7))


def test_the_paper_grid_under_resolves_t2_for_weno5_and_says_which_way_the_error_goes(monkeypatch):
    monkeypatch.setenv("STLREACH_FIDELITY", "paper")
    sc = scenarios.get("either_or")
    found = reach.resolution(sc, sc.spec())
    t2 = {s.axis: s for s in found.spans if s.name == "T2"}
    # 41 cells over 15 m: 0.366 m, so the 1 m box [7, 8] holds the nodes at 7.14, 7.50 and 7.87
    assert found.source == "tuned" and found.accuracy == "very_high" and t2["px"].points == 3
    assert not t2["px"].resolved and "below the truth" in t2["px"].line()
    assert any("T2 3 points in px" in line for line in [found.summary()])


def test_the_fast_grid_closes_the_narrow_passage_and_the_geometric_default_opens_it():
    sc = narrow_passage()
    coarse = reach.resolution(sc, sc.spec(), grid_points=(31, 31, 11, 11), accuracy="medium")
    closed = [p for p in coarse.passages if not p.resolved]
    assert {(p.wall, p.other) for p in closed} >= {("O1", "O2")}
    assert all(p.cells < grid.MIN_GAP_CELLS and "conservative" in p.line() for p in closed)
    own = reach.resolution(sc, sc.spec(), accuracy="medium")
    assert own.source == "geometry" and own.resolved, own
    o1_o2 = next(p for p in own.passages if (p.wall, p.other) == ("O1", "O2"))
    assert o1_o2.metres == pytest.approx(0.5) and o1_o2.cells >= grid.MIN_GAP_CELLS
    assert all(n >= b for n, b in zip(own.grid.points, grid.RESOLUTION["double_integrator"]["fast"]))


def test_a_passage_is_counted_only_between_walls_that_face_each_other():
    sc = scenarios.Scenario(
        "walls", "Two walls and a box", regions={"a": (2, 3, 0, 4), "b": (4, 5, 2, 10), "c": (8, 9, 8, 9),
                                                  "goal": (6, 7, 0.5, 1.5)},
        roles={"a": "obstacle", "b": "obstacle", "c": "obstacle", "goal": "goal"},
        state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
        spec_template="F[0,{T}] goal & G[0,{T}] !a & G[0,{T}] !b & G[0,{T}] !c", default_T=10)
    pairs = {(w, o, axis): m for w, o, axis, m in grid.passages(sc)}
    assert pairs[("a", "b", 0)] == pytest.approx(1.0)  # they overlap in p_y over [2, 4]
    assert not any(w == "a" and o == "c" for w, o, _ in pairs)  # diagonal: no passage between them
    assert ("b", "edge", 1) in pairs and pairs[("b", "edge", 1)] == pytest.approx(2.0)  # b touches the top edge
    assert sum(1 for w, o, _, _ in grid.passages(sc) if w == "b" and o == "edge") == 3  # not the top one


def test_a_geometric_grid_past_the_cap_is_cut_to_it_and_names_what_it_asked_for(monkeypatch):
    monkeypatch.setitem(grid.GRID_CAP, "fast", {"points": 400_000, "stage_seconds": 1e9})
    sc = narrow_passage()
    chosen = grid.geometric_points(sc, "medium")
    assert chosen.capped and np.prod([n + 4 for n in chosen.points]) <= 400_000
    found = reach.resolution(sc, sc.spec(), accuracy="medium")
    assert found.source == "geometry, capped" and found.wanted == chosen.wanted
    assert not found.resolved and "asked for" in "\n".join(found.lines())


def test_the_estimated_stage_time_grows_with_the_grid_and_the_horizon():
    sc = scenarios.get("either_or")
    small, large = reach.default_grid(sc, (21, 21, 9, 9)), reach.default_grid(sc, (41, 41, 21, 21))
    assert grid.estimate_stage_seconds(sc, small, "medium", 10) < grid.estimate_stage_seconds(sc, large, "medium", 10)
    assert grid.estimate_stage_seconds(sc, small, "medium", 20) > 1.9 * grid.estimate_stage_seconds(sc, small,
                                                                                                     "medium", 10)


def test_a_solve_on_an_under_resolving_grid_says_so_in_one_line_and_describe_carries_it(capsys):
    toy = scenarios.get("conflict").with_regions({"A": Box.from_extent(0.0, 0.3, 0.0, 0.3)}, "narrow_toy")
    tube = reach.feasible_set(toy, "F[0,2] A", grid_points=(21, 21))
    printed = [line for line in capsys.readouterr().out.splitlines() if "under-resolves" in line]
    assert len(printed) == 1 and "A 1 points in px" in printed[0], printed
    assert "resolution: grid 21x21 cells" in tube.describe() and "target A spans" in tube.describe()
    reach.feasible_set(toy, "F[0,2] A", grid_points=(21, 21))  # from the cache: nothing printed
    assert "under-resolves" not in capsys.readouterr().out
    shorter = reach.feasible_set(toy, "F[0,1.5] A", grid_points=(21, 21))  # read from the 2 s tube: nothing
    assert shorter.provenance.read_from and "under-resolves" not in capsys.readouterr().out
    gate = scenarios.get("intersection")
    assert any(line.startswith("gate t1 spans 1 grid points") for line in map(str.strip, str(
        reach.resolution(gate, gate.spec(), accuracy="medium")).splitlines()))


def test_a_wall_thinner_than_a_cell_is_named_and_a_geometric_grid_makes_it_a_cell_thick():
    sc = scenarios.Scenario(
        "thin_wall", "A thin wall", regions={"wall": (4.9, 5.1, 0, 10), "goal": (8, 9, 4, 5)},
        roles={"wall": "obstacle", "goal": "goal"},
        state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
        spec_template="F[0,{T}] goal & G[0,{T}] !wall", default_T=10)
    coarse = reach.resolution(sc, sc.spec(), grid_points=(31, 31, 11, 11), accuracy="medium")
    thin = [w for w in coarse.walls if not w.resolved]
    assert [(w.name, w.axis) for w in thin] == [("wall", "px")] and "leak" in thin[0].line()
    own = reach.resolution(sc, sc.spec(), accuracy="medium")
    assert own.resolved and own.grid.points[0] >= 50  # 0.2 m thick: cells of 0.2 m at most
