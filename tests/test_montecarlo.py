"""Fig. 1 centre's Monte Carlo on a problem with a closed form: reach a box in free space."""

import dataclasses

import numpy as np
import pytest

from stlreach_lite import montecarlo, reach, scenarios
from stlreach_lite.regions import Box

SC = scenarios.free_space({"B": Box.from_extent(4, 6, 4, 6)})
SPEC = "F[0,4] B"


@pytest.fixture(scope="module")
def tube():
    return reach.feasible_set(SC, SPEC, progress=False)


def test_strata_follow_the_tube_and_its_neighbourhood(tube):
    states, strata, shortfall = montecarlo.stratified_states(tube, {"inside": 20, "outside": 20, "boundary": 20})
    assert not shortfall and len(states) == 60 and np.all(states[:, 2:] == 0)
    values = tube.value(states)
    labels = np.array(strata)
    assert np.all(values[labels == "inside"] < 0) and np.all(values[labels == "outside"] > 0)
    # a boundary state has both signs within one grid cell
    step = tube.axes[0][1] - tube.axes[0][0]
    for x in states[labels == "boundary"]:
        ring = [x + np.array([i * step, j * step, 0, 0]) for i in (-1, 0, 1) for j in (-1, 0, 1)]
        near = tube.value(np.array(ring))
        assert near.min() < 0 < near.max()
    empty = dataclasses.replace(tube, values=np.abs(tube.values) + 1.0)
    _, strata, shortfall = montecarlo.stratified_states(empty, {"inside": 5, "outside": 5}, max_batches=2)
    assert shortfall == {"inside": 5} and strata == ["outside"] * 5


def test_inside_states_plan_and_execute_and_the_table_counts_every_trial(tube):
    check = montecarlo.brt_check(SC, SPEC, tube, {"inside": 4, "outside": 4, "boundary": 3}, progress=False)
    assert check.T == 4 and len(check.trials) == 11
    assert check.count("inside", planned=True, executed=True) == 4  # the paper's claim, on its own stratum
    # far outside (more than a grid cell beyond the zero level) the MILP finds no plan either
    assert check.count("outside", planned=False) == 4
    assert sum(check.confusion().values()) == 11
    assert "inside |      4 |" in check.describe()
    with pytest.raises(ValueError, match="unknown strata"):
        montecarlo.stratified_states(tube, {"middle": 3})


def test_the_lattice_check_takes_every_feasible_node_at_rest(tube):
    deepest = float(np.min(tube.values[0]))
    small = dataclasses.replace(tube, values=tube.values - deepest - 0.02)  # only the deepest nodes stay inside
    check = montecarlo.lattice_check(SC, SPEC, small, progress=False)
    assert 0 < len(check.trials) < 30
    assert all(t.value < 0 and np.all(t.state[2:] == 0) for t in check.trials)
    assert check.count("inside", planned=True, executed=True) == len(check.trials)


def test_the_monte_carlo_takes_a_map_of_your_own():
    # the README's map: a target, a wall to get over and a goal; the BRT on a coarse grid
    sc = scenarios.Scenario("corridor", "Over the wall",
                            regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
                            roles={"A": "target", "wall": "obstacle", "goal": "goal"},
                            state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
                            spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)
    own = reach.feasible_set(sc, sc.spec(), grid_points=(21, 21, 9, 9), progress=False)
    check = montecarlo.brt_check(sc, sc.spec(), own, {"inside": 2, "outside": 1}, progress=False)
    assert check.count("inside") == 2 and check.count("inside", True, True) == 2  # planned, executed, satisfied
    assert "inside |      2 |" in check.describe()
