"""Notebook 07's branch and bound: the same optimum as HiGHS's MILP on random small programmes, a root
bound above it, and every pruned node's bound at or below the incumbent that pruned it."""

import numpy as np
import pytest
from scipy.optimize import Bounds, LinearConstraint, milp

from stlreach_lite import branch_and_bound


@pytest.mark.parametrize("seed", range(8))
def test_branch_and_bound_finds_highs_optimum_and_prunes_only_by_a_true_bound(seed):
    rng = np.random.default_rng(seed)
    n = 4
    c = rng.uniform(-1, 2, n)
    A = rng.uniform(-1, 2, (5, n))
    b = rng.uniform(2, 8, 5)
    bounds = [(0, 4)] * n
    integers = [0, 1, 2]
    search = branch_and_bound.solve(c, A, b, bounds, integers)
    highs = milp(-c, constraints=LinearConstraint(A, -np.inf, b), integrality=[1, 1, 1, 0],
                 bounds=Bounds([0] * n, [4] * n))
    assert highs.status == 0 and search.value == pytest.approx(-highs.fun, abs=1e-7)
    assert np.allclose(search.x[integers], np.round(search.x[integers]))
    assert search.nodes[0].value >= search.value - 1e-9  # the relaxation bounds every integral plan
    for node in search.nodes:
        if node.status == "pruned by bound":
            assert node.incumbent is not None and node.value <= node.incumbent + 1e-9
        if node.parent is not None and node.value is not None:  # a child's relaxation is tighter
            assert node.value <= search.nodes[node.parent].value + 1e-9
    assert sum(node.status == "incumbent" for node in search.nodes) == 1


def test_a_programme_with_a_relaxed_but_no_integral_point_has_no_plan():
    # 0.3 <= x + y <= 0.7 holds for fractional x, y in [0, 1], for no binary pair: the root branches,
    # every leaf is infeasible
    search = branch_and_bound.solve([1.0, 1.0], [[1.0, 1.0], [-1.0, -1.0]], [0.7, -0.3], [(0, 1), (0, 1)], [0, 1])
    assert search.x is None and search.value is None
    assert search.nodes[0].status == "branched"
    assert {node.status for node in search.nodes[1:]} <= {"branched", "infeasible"} and len(search.nodes) > 1
