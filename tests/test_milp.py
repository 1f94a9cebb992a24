"""The MILP planner: plans checked by the robustness function and the dynamics, HiGHS against
Gurobi, and both against stlpy's own MICP encoding."""

import numpy as np
import pytest

from stlreach_lite import milp, milp_encoding, scenarios, stl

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
    """The plan satisfies its spec with the reported margin (exactly at the samples for the paper's
    sampled encoding; a keep-out held between samples also keeps a curvature margin there), the
    dynamics and every bound."""
    assert p.status == "optimal" and p.feasible
    sampled = stl.robustness(spec, p.states, p.dt)
    if p.between_samples:
        assert sampled >= p.rho - 1e-6
    else:
        assert sampled == pytest.approx(p.rho, abs=1e-6)
    A, B = milp_encoding.discrete_dynamics(sc, p.dt, p.model)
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
    # at step K, O moves 1 m right and 1 m down, onto the first plan's way to T2, and stays there
    shift = np.array([1.0, -1.0])
    offsets = np.vstack([np.zeros((K + 1, 2)), np.repeat(shift[None], len(first.states) - K - 1, axis=0)])
    again = milp.plan(EITHER_OR, spec, x0=executed[0], dt=1.0, executed=executed, region_offsets={"O": offsets})
    assert again.feasible and again.rho >= 0
    assert np.array_equal(again.states[: K + 1], executed)
    # the spec holds with O where it was and is, with at least the margin the MILP reports
    assert stl.robustness(spec, again.states, 1.0, region_offsets={"O": offsets}) >= again.rho - 1e-6
    assert stl.robustness(spec, first.states, 1.0, region_offsets={"O": offsets}) < 0  # the first plan now fails
    A, B = milp_encoding.discrete_dynamics(EITHER_OR, 1.0, "zoh")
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
    A, B = milp_encoding.discrete_dynamics(EITHER_OR, 1.0, "euler")
    system = LinearSystem(A, B, np.eye(4), np.zeros((4, 2)))
    for x0 in (X_IN_T2, [7.5, 5.0, 0.5, -0.5], [2.0, 2.0, 0.0, 0.0]):
        solver = GurobiMICPSolver(stl.to_stlpy(spec, 1.0), system, np.array(x0), T=11, verbose=False)
        lo, hi = EITHER_OR.state_bounds
        solver.AddStateBounds(lo, hi)
        solver.AddControlBounds(EITHER_OR.input_bounds[0], EITHER_OR.input_bounds[1])
        _, _, stlpy_rho, _ = solver.Solve()
        ours = milp.plan(EITHER_OR, spec, x0=x0, dt=1.0, model="euler", between_samples=False, brake_inside=False)
        assert ours.feasible == np.isfinite(stlpy_rho), x0
        if ours.feasible:
            assert ours.rho == pytest.approx(stlpy_rho, abs=1e-6)
        assert ours.model_size["variables"] < solver.model.NumVars  # the compact encoding is smaller


def test_keep_outs_hold_between_samples():
    """A plan checked only at its 1 s samples crosses O's corner in between; held on the segments, the
    same question has no plan, and where one exists its continuous path keeps out by at least
    rho / sqrt(2) (a corner's diagonal separates in the Euclidean norm)."""
    x0 = [2.0, 3.0, 1.0, 0.0]
    across = "F[0,6] goal & G[0,6] !O"
    sampled = milp.plan(EITHER_OR, across, x0, between_samples=False, brake_inside=False)
    assert sampled.feasible and sampled.rho >= 0 and sampled.clearance() < -0.1
    assert milp.plan(EITHER_OR, across, x0).status == "infeasible"
    past = milp.plan(EITHER_OR, "F[0,6] T2 & G[0,6] !O", x0)
    assert past.feasible and past.between_samples and past.rho > 0
    assert past.clearance(substeps=200) >= past.rho / np.sqrt(2) - 1e-9


def test_planned_states_can_brake_inside_the_map():
    sc = scenarios.get("door_key")
    x0 = [11.0, 5.0, 2.0, 0.0]  # towards the right edge at full speed, 4 m from it
    # in the goal (from x = 14.1) within 2 s needs more than 0.95 m/s there: too fast to stop before 15
    assert milp.plan(sc, "F[0,2] goal", x0, brake_inside=False).feasible
    assert milp.plan(sc, "F[0,2] goal", x0).status == "infeasible"
    held = milp.plan(sc, "F[0,4] goal", x0)
    assert held.feasible and held.brake_inside
    lo, hi = sc.state_bounds
    a = sc.input_bounds[1]
    stop = held.states[1:, :2] + held.states[1:, 2:] * np.abs(held.states[1:, 2:]) / (2 * a)
    assert np.all(stop >= lo[:2] - 1e-9) and np.all(stop <= hi[:2] + 1e-9)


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
    # proving this model infeasible takes HiGHS about 20 s: 0.05 s is always cut short (and never cached)
    p = milp.plan(sc, sc.spec(20), x0=[6, 5, 0, 0], dt=1.0, time_limit=0.05)
    assert p.status == "time_limit" and not p.from_cache
    if p.feasible:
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


def test_shipped_plans_are_current_and_satisfy_their_specs(tmp_path, monkeypatch):
    # with an empty cache each shipped question loads from stlreach_lite/pretrained/plans/; a changed
    # encoding or reference changes its key: then `python -m stlreach_lite ship-plans` (the 0.05 s
    # limit makes a missing plan fail here at once instead of solving it)
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path))
    for name, T, dt, x0, options in milp.SHIPPED_PLANS:
        sc = scenarios.get(name)
        p = milp.plan(sc, sc.spec(T), x0=x0, dt=dt, time_limit=0.05, **options)
        assert p.source == "shipped", f"{name} at T = {T:g} s {options}: not shipped, run ship-plans"
        check_plan(sc, sc.spec(T), p)
        assert p.question["x0"] == list(x0) and p.between_samples == options.get("between_samples", True)
    assert not list(tmp_path.glob("plans/*.npz")), "a shipped plan is read where it lies, not copied"


def test_door_puzzle_plan_keeps_out_of_the_walls_between_samples():
    sc = scenarios.get("door_key")
    T, dt, x0 = milp.REFERENCE_PLANS["door_key"]
    p = milp.reference_plan("door_key")  # solved to optimality (shipped: ship-plans solves it anew)
    check_plan(sc, sc.spec(T), p)
    assert p.clearance(substeps=50) > 0
    print(f"\ndoor and key, T = {T:g} s, dt = {dt:g} s: {p}, continuous clearance {p.clearance():+.3f} m")
    # the paper's sampled encoding at T = 20 s plans, but its path runs through a wall between samples
    sampled = milp.plan(sc, sc.spec(20), x0=x0, dt=dt, between_samples=False, brake_inside=False)
    assert sampled.feasible and sampled.clearance() < 0


def test_plans_are_cached_by_every_input(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(milp, "SHIPPED_PLANS_DIR", tmp_path / "nothing shipped")  # X_IN_T2's plan ships
    spec = EITHER_OR.spec(10)
    first = milp.plan(EITHER_OR, spec, x0=X_IN_T2)
    again = milp.plan(EITHER_OR, spec, x0=X_IN_T2)
    assert first.source == "computed" and again.source == "cache"
    assert np.array_equal(first.states, again.states) and again.rho == first.rho
    assert again.solve_seconds == first.solve_seconds  # the original solve's, not a new one
    assert not milp.plan(EITHER_OR, spec, x0=[7.5, 5.0, 0.1, 0.0]).from_cache  # another start, another key
    assert not milp.plan(EITHER_OR, spec, x0=X_IN_T2, between_samples=False).from_cache
    assert not milp.plan(EITHER_OR, spec, x0=X_IN_T2, use_cache=False).from_cache
    milp.plan(EITHER_OR, EITHER_OR.spec(8), x0=[0.5, 0.5, 0, 0])
    cached_no_plan = milp.plan(EITHER_OR, EITHER_OR.spec(8), x0=[0.5, 0.5, 0, 0])
    assert cached_no_plan.from_cache and cached_no_plan.status == "infeasible" and cached_no_plan.states is None
