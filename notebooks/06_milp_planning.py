# ---
# jupyter:
#   execution:
#     timeout: 600
#   jupytext:
#     cell_metadata_filter: -all
#     formats: ipynb,py:percent
#     notebook_metadata_filter: execution,kernelspec,jupytext,-jupytext.text_representation.jupytext_version
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 · Global planning: STL to MILP, and Fig. 1 centre's Monte Carlo
#
# **Reproduces** the global planner of section 3.3.1 (eqs. (mpc1)-(mpc3)), the Monte Carlo of
# Fig. 1 centre (initial states planned by the MILP and executed by the MPC over the $T = 8$ s BRT)
# and the executed trajectories of Figs. 2 and 3 right.
#
# **You will learn**
# - how an STL spec becomes a mixed-integer linear program (section 3.3.1, eqs. (mpc1)-(mpc3)) whose
#   optimum is the plan of largest robustness $\rho$;
# - why a plan checked only at its samples can cut through a wall between them, and how the
#   encoding here keeps the continuous path out;
# - how the BRT of notebook 04 predicts which initial states the planner and the controller can
#   serve: the paper's Fig. 1 centre, checked on states chosen so that the check can fail.
#
# **Needs** highspy (HiGHS; Gurobi is optional), casadi for the MPC of notebook 07 that executes each
# plan, and the tubes of notebook 04 (from the cache, or solved again). **Takes** 2-5 minutes at
# `STLREACH_FIDELITY=fast` and about 5 minutes at `paper` on 2 cores, once the tubes are cached
# (MILP answers are cached too, keyed by every input; the reference plans, among them the door
# puzzle's 1-2 minutes of HiGHS, ship with the package: `python -m stlreach_lite ship-plans` solves
# them anew).
#
# **The encoding.** Each predicate $\pi = (a^\top x \le b)$ at step $k$ gets a binary $z$ with
# $a^\top x_k + \rho - M(1 - z) \le b$: $z = 1$ forces the margin $b - a^\top x_k \ge \rho$. And, or,
# $\Diamond$, $\Box$ and $\mathcal U$ combine the $z$ of their children with linear rows
# (`stlreach_lite.milp`'s docstring). The dynamics are the exact zero-order-hold discretisation of
# $\dot p = v$, $\dot v = u$ at $\Delta t$ (the paper's $A = [[I, I], [0, I]]$ is stlpy's Euler model at
# $\Delta t = 1$, available as `model="euler"`). The objective maximises $\rho$ subject to $\rho \ge 0$.
#
# **Two additions to the paper's encoding** (on by default; `between_samples=False, brake_inside=False`
# is the paper's). A keep-out region holds on the whole segment between two samples: both samples lie
# beyond one separating line of the box (a face, or the diagonal through a corner) by $\rho$ plus
# $a_{\max}\Delta t^2/8$, the most a held input bends the path away from the chord. And every planned
# state can still brake to rest inside the map (the MPC's terminal set), through linear chords of the
# braking distance $v^2 / 2a_{\max}$.

# %%
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import milp, montecarlo, mpc, plotting, reach, report, scenarios, stl
from stlreach_lite.config import by_fidelity

NOTEBOOK = "06_milp_planning"
PLANS = milp.REFERENCE_PLANS  # scenario: (T, dt, the initial state of the drawn reference plan)


def draw_plan(ax, plan, **style):
    """A plan's continuous path (its inputs held between samples) and its samples."""
    path = plan.path(np.linspace(0, plan.times[-1], 20 * len(plan.inputs) + 1))
    line, = ax.plot(*path[:, :2].T, lw=1.6, **style)
    ax.plot(*plan.states[:, :2].T, ".", color=line.get_color(), ms=5)
    ax.plot(*plan.states[0, :2], "o", color=line.get_color(), ms=6)
    return line


# %% [markdown]
# ## A small spec, encoded by hand
#
# Three predicates over two steps of $\Delta t = 1$ s in free space: reach $p_x \ge 2$, keep
# $v_x \le 0.8$, and reach $p_y \le 1$. `milp.encode` builds the model `milp.plan` would solve and
# prints its rows: the dynamics (one equality per state and step), one predicate row with its
# binary $z$ per step (the big-$M$ is computed from the state bounds), then $\Diamond$ as an *or* of
# its steps' $z$ and $\Box$ as an *and*, and the spec's top *and*, fixed to 1. The objective is
# $\rho$, the margin every predicate keeps.

# %%
free = scenarios.free_space({}, hi=(8.0, 5.0))
small_spec = "F[0,2] px >= 2 & G[0,2] vx <= 0.8 & F[0,2] py <= 1"
x_small = [1.0, 1.5, 0.5, 0.0]
print(milp.encode(free, small_spec, x_small, dt=1.0).describe())
small = milp.plan(free, small_spec, x_small, dt=1.0)
print(small)
print("states (px, py, vx, vy) at 0, 1, 2 s:\n", small.states.round(3))

# %% [markdown]
# **Reading it.** $\rho = 0.18$: the plan reaches $p_x = 2.18$ and keeps $v_x = 0.62 \le 0.8 - 0.18$;
# the binding predicates are those two (raising $v_x$ would reach $p_x$ sooner but break the speed
# limit's margin). Each *or* row says "at least one step's $z$ is 1", each *and* "every $z$ is 1".
# The rows named "brake inside" are the second addition above: with the 8 x 5 m map they do not bind.

# %% [markdown]
# ## Reference plans for the three scenarios
#
# These are the trajectories the MPC of notebook 07 tracks. For the door puzzle the paper's sampled
# encoding at $T = 20$ s is drawn beside ours (dashed): checked only at its 1 s samples, at up to
# 2 m/s, its path runs through the walls' corners between them.

# %%
plans = {}
for name, (T, _, _) in PLANS.items():
    sc = scenarios.get(name)
    plans[name] = milp.reference_plan(name)
    print(f"{name}, T = {T:g} s: {plans[name]}, continuous clearance {plans[name].clearance(sc):+.3f} m")
door = scenarios.get("door_key")
sampled = milp.plan(door, door.spec(20), x0=PLANS["door_key"][2], dt=1.0, between_samples=False, brake_inside=False)
print(f"door_key, T = 20 s, the paper's sampled encoding: {sampled}, continuous clearance "
      f"{sampled.clearance(door):+.3f} m")

fig, axes = plt.subplots(1, 3, figsize=(16, 5), gridspec_kw={"width_ratios": [1, 0.6, 1.4]})
for ax, (name, plan) in zip(axes, plans.items()):
    sc = scenarios.get(name)
    plotting.draw_map(sc, ax)
    draw_plan(ax, plan, color="k", label=f"plan, T = {PLANS[name][0]:g} s: rho {plan.rho:.3f}, "
              f"clearance {plan.clearance(sc):+.2f} m")
    if name == "door_key":
        draw_plan(ax, sampled, color="tab:red", ls="--",
                  label=f"sampled encoding, T = 20 s: clearance {sampled.clearance(sc):+.2f} m")
    ax.legend(loc="lower right", fontsize=7)
fig.tight_layout()
report.save_figure(fig, "06_milp_plans")
plt.show()

# %% [markdown]
# **Reading the plans.** $\rho$ is the smallest margin over every predicate the plan must meet (how
# deep it goes into the targets, how far it stays from the walls), so the planner pushes each plan
# to the middle of the regions it visits. The door puzzle needs $T = 21$ s: at $T = 20$ s and
# $\Delta t = 1$ s no plan that keeps out of the walls between samples can also stop inside the map
# (ask `milp.plan(..., min_rho=None)`: its best margin is $-0.05$); the sampled plan above reaches the
# goal at 2 m/s, 0.8 m from the end wall, and cuts two corners.
#
# Every plan is checked against the robustness function at its samples (at least its $\rho$: the
# keep-out rows add the bend margin) and against the obstacles on its continuous path:

# %%
for name, plan in plans.items():
    sc = scenarios.get(name)
    rho_check = stl.robustness(sc.spec(PLANS[name][0]), plan.states, plan.dt)
    print(f"{name}: solver rho {plan.rho:.4f}, robustness at the samples {rho_check:.4f}, "
          f"continuous clearance {plan.clearance(sc, substeps=100):+.4f} m")

# %% [markdown]
# ## Fig. 1 centre: does the BRT predict what the planner and the controller can do?
#
# The paper draws 100 random initial states over scenario 1's $T = 8$ s BRT and reports that all
# inside succeed and all outside fail. Uniform samples would land nearly all outside a set that
# covers a few per cent of the map, so the states are **stratified** (`stlreach_lite.montecarlo`):
# strictly inside (every state one grid cell around is inside too), strictly outside, and within a
# cell of the zero level, where the grid's own error decides (counted apart). Each is planned by the
# MILP and, where a plan exists, executed by the MPC with barriers of notebook 07 at
# $\Delta t = 0.1$ s. At the fast fidelity the $T = 8$ s set is empty on the coarse grid (notebook 04
# says why), so the quick run uses $T = 10$ s; the paper fidelity uses $T = 8$ s.

# %%
sc1 = scenarios.get("either_or")
T1 = by_fidelity(fast=10, paper=8)
tube1 = reach.feasible_set(sc1, sc1.spec(T1), progress=False)
counts1 = by_fidelity(fast={"inside": 8, "outside": 8, "boundary": 8},
                      paper={"inside": 30, "outside": 30, "boundary": 40})
check1 = montecarlo.brt_check(sc1, sc1.spec(T1), tube1, counts1)
print(check1.table())
print(check1.summary())

# %%
fig, (ax, zoom) = plt.subplots(1, 2, figsize=(13, 6))
montecarlo.draw(ax, check1)
montecarlo.draw(zoom, check1)
zoom.set_xlim(5.5, 9.5)
zoom.set_ylim(3.5, 9.5)
zoom.set_title("the same, around T2 and the goal")
fig.tight_layout()
report.save_figure(fig, "fig1_center_monte_carlo")
plt.show()

# %% [markdown]
# And every grid node of that set at rest, not a sample of them:

# %%
lattice1 = montecarlo.lattice_check(sc1, sc1.spec(T1), tube1)
print(f"{len(lattice1.trials)} grid nodes inside the T = {T1:g} s set at rest:")
print(lattice1.table())

# %% [markdown]
# **What this shows.** Inside the BRT every state plans and its plan is executed; outside none plans.
# On the boundary stratum both answers occur, as they must: there the grid's error (about a cell)
# is larger than the distance to the zero level. The MILP plans with inputs held for 1 s, less
# authority than the continuous-time control the BRT assumes, so a state just inside the true set
# may have no plan; the BRT is conservative (obstacles grown by half a cell, the scheme's
# dissipation), so a state just outside the computed set may have one.
#
# The same check for scenario 2 at $T = 10$ s (the door puzzle's MILP takes 20-40 s per state, so
# its check is left to a longer session: `montecarlo.brt_check(scenarios.get("door_key"), ...)`).
# Here a state inside the BRT may have no plan: the bend margin a held input needs between samples,
# $a_{\max}\Delta t^2/8 = 0.125$ m at $a_{\max} = 1$ m/s$^2$, is large against the intersection's 0.3 m
# gaps (at the paper fidelity one of 20 inside states, 0.03 inside the zero level, has a plan only
# with the paper's sampled encoding).

# %%
sc2 = scenarios.get("intersection")
tube2 = reach.feasible_set(sc2, sc2.spec(10), progress=False)
counts2 = by_fidelity(fast={"inside": 5, "outside": 5, "boundary": 5},
                      paper={"inside": 20, "outside": 20, "boundary": 20})
check2 = montecarlo.brt_check(sc2, sc2.spec(10), tube2, counts2)
print(check2.table())

# %% [markdown]
# ## Figs. 2 and 3 right: executed trajectories over the sets
#
# The paper calls Figs. 2 and 3 simulation results: trajectories drawn over the BRTs. Here each is
# the reference plan of its scenario, executed by the MPC with barriers at $\Delta t = 0.1$ s.
# Scenario 2 at both horizons; scenario 3 over its $T = 20$ s set, with the plan at $T = 21$ s (above).

# %%
def executed_over_set(ax, sc, tube, plan, title):
    run = mpc.simulate(sc, plan, dt=0.1, controller="mpc_cbf", progress=False)
    plotting.draw_map(sc, ax, labels=False)
    plotting.draw_zero_level(ax, tube.slice(vx=0, vy=0), label=f"BRT at rest, T = {tube.times[-1]:g} s", fill=True)
    plotting.draw_trajectory(ax, run.states, color="tab:blue",
                             label=f"executed: rho {run.rho:+.3f}, clearance {run.min_clearance:+.2f} m")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(title)
    return run


executed = {}
fig, axes = plt.subplots(1, 2, figsize=(8, 6))
for ax, T in zip(axes, (10, 11)):
    plan = milp.plan(sc2, sc2.spec(T), x0=PLANS["intersection"][2], dt=1.0)
    executed[f"intersection T = {T}"] = executed_over_set(ax, sc2, reach.feasible_set(sc2, sc2.spec(T), progress=False),
                                                           plan, f"Scenario 2, T = {T:g} s")
fig.tight_layout()
report.save_figure(fig, "fig2_center_right_brt")
plt.show()

fig, ax = plt.subplots(figsize=(8, 5.5))
tube3 = reach.feasible_set(door, door.spec(20), progress=False)
h_start = float(tube3.value(PLANS["door_key"][2]))
executed["door_key T = 21"] = executed_over_set(ax, door, tube3, plans["door_key"],
                                                "Scenario 3: BRT at T = 20 s, plan at T = 21 s")
fig.tight_layout()
report.save_figure(fig, "fig3_right_brt")
plt.show()
for label, run in executed.items():
    print(f"{label}: {run}")
print(f"the T = 20 s BRT at the door puzzle's start {PLANS['door_key'][2]}: h = {h_start:+.3f} (feasible < 0)")

# %% [markdown]
# The start $(6, 5)$ at rest lies outside the $T = 20$ s BRT too: the HJ solve, in continuous time and
# with no sampling at all, agrees with the MILP that keeping out of the walls the whole way takes
# more than 20 s from there. The paper's $T = 20$ s result relies on a plan checked at its samples.

# %% [markdown]
# ## Exercises
#
# 1. **The margin's price.** In the small spec, raise the speed limit to $v_x \le 1$. Predict which
#    predicate binds then, and check `milp.plan(free, ..., x_small).rho`.
# 2. **Sampled or continuous.** Plan the door puzzle at $T = 21$ s with the paper's encoding
#    (`between_samples=False, brake_inside=False`) and compare `plan.clearance(door)` with ours.
#    Why can the sampled plan report a larger $\rho$ and still touch a wall?
# 3. **Boundary states.** Take one state of `check1` whose stratum is "boundary" and has no plan;
#    move it 0.2 m toward $T_2$ and plan again. Does it plan, and what is the BRT's value there
#    (`tube1.value(x)`)?
#
# <details><summary>Checks</summary>
#
# 1. With $v_x \le 1$ the speed limit leaves more room; the binding predicates are then reaching
#    $p_x \ge 2$ and $p_y \le 1$ within 2 s, and $\rho$ grows from 0.18 to 0.30.
# 2. Its $\rho$ counts the margins at the samples only; between two 1 s samples at 2 m/s the
#    path bends across the wall's corner (negative clearance), which no predicate row sees.
# 3. Usually yes: a boundary state is within one grid cell of the zero level, where the BRT's value
#    is within the grid's error of 0; 0.2 m further in, it is a few hundredths negative.
#
# </details>

# %% [markdown]
# ## Reproduction check

# %%
report.add_row(NOTEBOOK, "Fig. 1 centre", f"initial states: inside the BRT succeed, outside fail (T = {T1:g} s)",
               "all inside succeed, all outside fail", check1.summary(),
               f"stratified, {len(check1.trials)} states; MILP dt = 1 s, then the MPC with barriers"
               + ("; T = 10 s at the fast fidelity (its grid's T = 8 s set is empty)" if T1 != 8 else ""))
report.add_row(NOTEBOOK, "Fig. 1 centre", f"every grid node of the T = {T1:g} s set at rest: planned and executed",
               "non-empty set (drawn)", f"{lattice1.count('inside', True, True)} of {len(lattice1.trials)}",
               f"grid {tube1.provenance.grid.describe()}, {tube1.provenance.accuracy} scheme")
report.add_row(NOTEBOOK, "Monte Carlo, intersection", "BRT vs MILP and MPC, T = 10 s", "-", check2.summary(),
               f"stratified, {len(check2.trials)} states (beyond the paper)")
report.add_row(NOTEBOOK, "Fig. 3 right", "door puzzle executed, plan T = 21 s", "trajectory drawn (T = 20 s)",
               f"MPC with barriers: rho {executed['door_key T = 21'].rho:+.3f}, continuous clearance "
               f"{executed['door_key T = 21'].min_clearance:+.2f} m",
               "at T = 20 s no plan kept out of the walls between samples can stop inside the map (dt = 1 s), "
               f"and the T = 20 s BRT excludes the start (h = {h_start:+.2f}); the sampled encoding's T = 20 s plan "
               f"has clearance {sampled.clearance(door):+.2f} m")
solve_seconds = np.array([t.plan.solve_seconds for c in (check1, check2) for t in c.trials])
report.add_row(NOTEBOOK, "MILP", "HiGHS solve seconds over the Monte Carlo (scenarios 1 and 2)", "-",
               f"median {np.median(solve_seconds):.2f}, max {solve_seconds.max():.2f}",
               f"models {plans['either_or'].model_size['binaries']} / {plans['intersection'].model_size['binaries']}"
               " binaries")
assert lattice1.count("inside", True, True) == len(lattice1.trials) > 0, lattice1.table()
# the paper's claim, on the strata where the grid can answer
assert check1.count("inside", planned=True, executed=True) == check1.count("inside") > 0, check1.table()
for check in (check1, check2):
    assert check.count("outside", planned=False) == check.count("outside") > 0, check.table()
assert check2.count("inside", planned=True, executed=True) >= 0.9 * check2.count("inside") > 0, check2.table()
for name, plan in plans.items():
    assert plan.feasible and plan.clearance(scenarios.get(name), substeps=100) > 0, (name, plan)
assert sampled.clearance(door) < 0  # the sampled encoding's plan does cut a corner
assert h_start > 0  # and the T = 20 s BRT excludes the door puzzle's start (the text above)
assert all(run.success for run in executed.values()), executed
