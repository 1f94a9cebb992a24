"""The MILP planner: plans checked by the robustness function and the dynamics, HiGHS against
Gurobi, and both against stlpy's own MICP encoding."""

import numpy as np
import pytest

from stlreach_lite import milp, scenarios, stl

EITHER_OR = scenarios.get("either_or")
X_IN_T2 = [7.5, 5.0, 0.0, 0.0]  # at rest in T2: dwell there, then go up to the goal


def gurobi_usable() -> bool:
    try:
        import gurobipy as gp

        gp.Model(env=gp.Env(params={"OutputFlag": 0}))
        return True
    except Exception:
        return False


needs_gurobi = pytest.mark.skipif(not gurobi_usable(), reason="gurobipy (size-limited pip licence) not usable")


def check_plan(sc, spec, p: milp.Plan) -> None:
    """The plan satisfies its spec with the reported margin, the dynamics and every bound."""
    assert p.status == "optimal" and p.feasible
    assert stl.robustness(spec, p.states, p.dt) == pytest.approx(p.rho, abs=1e-6)
    A, B = milp.discrete_dynamics(sc, p.dt, p.model)
    residual = p.states[1:] - p.states[:-1] @ A.T - p.inputs @ B.T
    assert np.abs(residual).max() < 1e-6
    lo, hi = sc.state_bounds
    assert np.all(p.states >= lo - 1e-6) and np.all(p.states <= hi + 1e-6)
    assert np.all(np.abs(p.inputs) <= sc.input_bounds[1] + 1e-6)


def test_replanning_keeps_the_executed_states_and_plans_around_the_moved_region():
    spec = EITHER_OR.spec(15)
    first = milp.plan(EITHER_OR, spec, x0=[2, 2, 0, 0], dt=1.0)
    K = 2
    executed = first.states[: K + 1]
    # at step K, O moves 2 m right and 1 m down, onto the first plan's way to T2, and stays there
    shift = np.array([2.0, -1.0])
    offsets = np.vstack([np.zeros((K + 1, 2)), np.repeat(shift[None], len(first.states) - K - 1, axis=0)])
    again = milp.plan(EITHER_OR, spec, x0=executed[0], dt=1.0, executed=executed, region_offsets={"O": offsets})
    assert again.feasible and again.rho >= 0
    assert np.array_equal(again.states[: K + 1], executed)
    # the spec holds with O where it was and is, with the margin the MILP reports (it is exact at samples)
    assert stl.robustness(spec, again.states, 1.0, region_offsets={"O": offsets}) == pytest.approx(again.rho, abs=1e-6)
    assert stl.robustness(spec, first.states, 1.0, region_offsets={"O": offsets}) < 0  # the first plan now fails
    A, B = milp.discrete_dynamics(EITHER_OR, 1.0, "zoh")
    residual = again.states[K + 1 :] - again.states[K:-1] @ A.T - again.inputs[K:] @ B.T
    assert np.abs(residual).max() < 1e-6
    with pytest.raises(ValueError, match="starting at x0"):
        milp.plan(EITHER_OR, spec, x0=[2, 2, 0, 0], dt=1.0, executed=executed[1:])


@pytest.mark.parametrize("model", ["zoh", "euler"])
def test_scenario_1_plan_satisfies_its_spec(model):
    spec = EITHER_OR.spec(20)
    p = milp.plan(EITHER_OR, spec, x0=[2, 2, 0, 0], dt=1.0, model=model)
    check_plan(EITHER_OR, spec, p)
    assert p.rho == pytest.approx(0.5, abs=1e-6)  # the half-width of the boxes bounds the margin
    assert p.model_size["binaries"] > 0 and p.model_size["constraints"] > 0


def test_fine_time_step_and_input_cost():
    spec = EITHER_OR.spec(12)
    cheap = milp.plan(EITHER_OR, spec, x0=X_IN_T2, dt=0.5, input_cost=1e-3)
    check_plan(EITHER_OR, spec, cheap)
    free = milp.plan(EITHER_OR, spec, x0=X_IN_T2, dt=0.5)
    assert np.abs(cheap.inputs).sum() <= np.abs(free.inputs).sum() + 1e-6


@needs_gurobi
@pytest.mark.parametrize("T", [8, 10, 12, 15])
def test_highs_and_gurobi_agree_on_scenario_1(T):
    spec = EITHER_OR.spec(T)
    highs = milp.plan(EITHER_OR, spec, x0=X_IN_T2, dt=1.0, solver="highs")
    gurobi = milp.plan(EITHER_OR, spec, x0=X_IN_T2, dt=1.0, solver="gurobi")
    assert highs.status == gurobi.status
    if highs.feasible:
        assert highs.rho == pytest.approx(gurobi.rho, abs=1e-6)
        check_plan(EITHER_OR, spec, highs)
        check_plan(EITHER_OR, spec, gurobi)


@needs_gurobi
def test_highs_and_gurobi_agree_on_the_conflict_toy():
    sc = scenarios.get("conflict")
    spec = sc.spec(7)
    for x0 in ([-3.0, 0.0], [-4.0, 2.0], [0.0, 4.0]):
        highs = milp.plan(sc, spec, x0=x0, dt=0.5, min_rho=None)
        gurobi = milp.plan(sc, spec, x0=x0, dt=0.5, min_rho=None, solver="gurobi")
        assert highs.rho == pytest.approx(gurobi.rho, abs=1e-6)
        check_plan(sc, spec, highs)
    # from A's far side both targets fit in 7 s; from the top edge of the map they do not
    assert milp.plan(sc, spec, x0=[-3.0, 0.0], dt=0.5).feasible
    assert milp.plan(sc, spec, x0=[0.0, 4.0], dt=0.5).status == "infeasible"


@needs_gurobi
def test_same_optimum_as_stlpy_gurobi_micp():
    from stlpy.solvers import GurobiMICPSolver
    from stlpy.systems import LinearSystem

    spec = EITHER_OR.spec(10)
    A, B = milp.discrete_dynamics(EITHER_OR, 1.0, "euler")
    system = LinearSystem(A, B, np.eye(4), np.zeros((4, 2)))
    for x0 in (X_IN_T2, [7.5, 5.0, 0.5, -0.5], [2.0, 2.0, 0.0, 0.0]):
        solver = GurobiMICPSolver(stl.to_stlpy(spec, 1.0), system, np.array(x0), T=11, verbose=False)
        lo, hi = EITHER_OR.state_bounds
        solver.AddStateBounds(lo, hi)
        solver.AddControlBounds(EITHER_OR.input_bounds[0], EITHER_OR.input_bounds[1])
        _, _, stlpy_rho, _ = solver.Solve()
        ours = milp.plan(EITHER_OR, spec, x0=x0, dt=1.0, model="euler")
        assert ours.feasible == np.isfinite(stlpy_rho), x0
        if ours.feasible:
            assert ours.rho == pytest.approx(stlpy_rho, abs=1e-6)
        assert ours.model_size["variables"] < solver.model.NumVars  # the compact encoding is smaller


def test_infeasible_spec_returns_infeasible_and_free_rho_returns_the_best_violation():
    spec = EITHER_OR.spec(8)
    p = milp.plan(EITHER_OR, spec, x0=[0.5, 0.5, 0, 0], dt=1.0, explain=True)
    assert p.status == "infeasible" and not p.feasible and p.states is None and p.rho is None
    assert "HiGHS" in p.conflicts[0]
    best = milp.plan(EITHER_OR, spec, x0=[0.5, 0.5, 0, 0], dt=1.0, min_rho=None)
    assert best.status == "optimal" and best.rho < 0
    assert stl.robustness(spec, best.states, 1.0) == pytest.approx(best.rho, abs=1e-6)


@needs_gurobi
def test_gurobi_iis_names_the_conflicting_predicates():
    p = milp.plan(EITHER_OR, EITHER_OR.spec(8), x0=[0.5, 0.5, 0, 0], dt=1.0, solver="gurobi", explain=True)
    assert p.status == "infeasible" and p.conflicts
    assert all(any(name in c for name in ("goal", "T1", "T2", "O")) for c in p.conflicts)


@needs_gurobi
def test_gurobi_licence_too_small_says_use_highs():
    sc = scenarios.get("door_key")
    with pytest.raises(milp.SolverUnavailable, match=r"size-limited licence.*solver='highs'"):
        milp.plan(sc, sc.spec(20), x0=[6, 5, 0, 0], dt=1.0, solver="gurobi")


def test_time_limit_returns_time_limit():
    sc = scenarios.get("door_key")
    p = milp.plan(sc, sc.spec(20), x0=[6, 5, 0, 0], dt=1.0, time_limit=0.05)
    assert p.status in ("time_limit", "optimal")  # a fast machine may finish within the limit
    if p.status == "time_limit" and p.feasible:
        assert p.gap is not None


def test_bad_input_is_refused_before_building():
    with pytest.raises(ValueError, match=r"outside the state bounds.*vx = 3 not in \[-1, 1\]"):
        milp.plan(EITHER_OR, EITHER_OR.spec(10), x0=[2, 2, 3, 0])
    with pytest.raises(ValueError, match=r"x0 must have 4 components"):
        milp.plan(EITHER_OR, EITHER_OR.spec(10), x0=[2, 2])
    with pytest.raises(ValueError, match=r"horizon 5 s \(5 steps\) is shorter than the spec's horizon 10 s"):
        milp.plan(EITHER_OR, EITHER_OR.spec(10), x0=[2, 2, 0, 0], horizon=5)
    with pytest.raises(stl.STLSyntaxError, match="non-linear term"):
        milp.plan(EITHER_OR, "F[0,5] px*py <= 1", x0=[2, 2, 0, 0])
    with pytest.raises(ValueError, match="unknown solver 'cplex'"):
        milp.plan(EITHER_OR, EITHER_OR.spec(10), x0=[2, 2, 0, 0], solver="cplex")
    with pytest.raises(ValueError, match="unknown dynamics model 'rk4'"):
        milp.plan(EITHER_OR, EITHER_OR.spec(10), x0=[2, 2, 0, 0], model="rk4")
    with pytest.raises(ValueError, match="release"):
        milp.plan(EITHER_OR, stl.Not(stl.parse("O U[0,2] goal", EITHER_OR.regions)), x0=[2, 2, 0, 0])


def test_door_puzzle_plans_in_seconds_with_highs():
    sc = scenarios.get("door_key")
    spec = sc.spec(20)
    p = milp.plan(sc, spec, x0=[6, 5, 0, 0], dt=1.0)
    check_plan(sc, spec, p)
    print(f"\ndoor and key, T = 20 s, dt = 1 s: {p}")
