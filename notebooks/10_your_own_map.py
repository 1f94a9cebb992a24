# ---
# jupyter:
#   execution:
#     timeout: 300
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
# # 10 · Your own map: every layer on a mission of your own
#
# **You will learn**
# - how to write a map and a mission of your own as a `Scenario`, and what the grid resolves of it before
#   anything is solved (`reach.resolution`);
# - how the four layers of the course take it in turn: verify (the BRT), plan (the MILP), execute (the MPC
#   with barriers) and monitor (one engine tube per set of pending obligations);
# - what a coarse grid costs you on it, in metres and in seconds of mission.
#
# **Builds on** every lesson before it: the BRT and its grid (02, 05), the stages (04), the MILP (07), the
# MPC (08) and the monitor (09).

# %%
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import exercises, milp, monitor, mpc, plotting, reach, report, scenarios
from stlreach_lite.exercises.own_map import ACCURACY_101, COARSE_GRID, OVER_THE_WALL

NOTEBOOK = "10_your_own_map"

# %% [markdown]
# ## Your map, your mission
#
# Every layer takes any map of boxes. A `Scenario` is the regions (boxes, or their extents
# `(x_min, x_max, y_min, y_max)`), a role for each (`obstacle` regions are what the barriers keep out of;
# `target` and `goal` only set the colour, the spec says what to do with them), the state and input
# bounds, and the spec with `{T}` for the mission time; it raises an error that names any bad region, role or bound.
# Here: visit $A$ and the goal, in any order, never touching the wall, verified (the BRT, on a coarse
# grid for speed), planned (the MILP) and executed (the MPC with barriers). Change a box and run it again.

# %%
own = scenarios.Scenario(
    "over_the_wall", "Over the wall", regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
    roles={"A": "target", "wall": "obstacle", "goal": "goal"},
    state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
    spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)
own_start = np.array([1.0, 1.0, 0.0, 0.0])
print(reach.resolution(own, own.spec(), grid_points=COARSE_GRID).summary())  # before solving: what it resolves
own_tube = reach.feasible_set(own, own.spec(), grid_points=COARSE_GRID)  # verify (a progress bar if it solves)
own_plan = milp.plan(own, own.spec(), x0=own_start)                   # plan
own_run = mpc.simulate(own, own_plan, progress=False)                 # execute
fig_own, ax = plt.subplots(figsize=(5, 5))
plotting.draw_verified_mission(ax, own, own_tube.slice(vx=0, vy=0), own_plan, own_run, own_start, own.default_T)
plt.show()
print(f"BRT value at the start {own_tube.value(own_start):+.3f}; plan rho {own_plan.rho:+.3f}; "
      f"run rho {own_run.rho:+.3f}, least clearance to the wall {own_run.min_clearance:+.2f} m")

# %% [markdown]
# **Reading it.** The filled region is the set of rest states from which the spec can be met in 20 s on
# the coarse grid; the start (the star) is inside. The plan (dashed) meets the spec with the printed
# margin $\rho$, the MPC's run (orange) with a little less, since it only tracks the plan. The grid
# certifies much less than the plan's margin: it gives away about a cell (10 m / 21 = 0.48 m) here, and
# the first printed line, `reach.resolution`'s answer before anything is solved, says why: $A$ and the
# goal span 2 grid points per axis, fewer than the fast scheme's stencil of 3
# (`reach.resolution(own, own.spec())` names the grid this map asks for, the default when none is named).
#
# **Monitor it.** The monitor follows any conjunction of $F$, $G$ and $U$ terms (it refuses a
# disjunction with time in it). With the map fixed the engine solves one tube per set of pending
# obligations (`monitor.engine_stages`): {A, goal}, {A}, {goal}, and none (the keep stage $G\, \lnot wall$
# of lesson 05), on the same grid. No network, so $\delta = 0$: feasible and certified coincide. An HJ
# tube raises no alarm: its sets lie inside the true ones, so its "infeasible" is not conservative.

# %%
own_stages = monitor.engine_stages(own, own.spec(), grid_points=COARSE_GRID)  # a progress bar if it solves
own_line = monitor.remaining(own, own.spec(), own_run.times, own_run.states, own_stages)
print(own_line)
fig_own_monitor, ax = plt.subplots(figsize=(10, 3))
plotting.draw_timeline(ax, own_line, "the monitor on the MPC's run over the wall")
plt.show()

# %% [markdown]
# **Reading the timeline.** The monitor reads the whole spec's tube at the start (the first dot is the
# BRT value printed above), then, once $A$ is reached, `to do: reach goal`. Orange dots on a run that
# gets there are small positive values, a fraction of a cell: the coarse grid's error again. "Infeasible"
# near zero means *not shown feasible at this resolution*. After the goal the keep stage (`done`)
# certifies the rest.

# %% [markdown]
# ## Exercises
#
# **10.1 · The shortest mission the grid certifies.** On the map as given (`OVER_THE_WALL`, whatever you
# changed above) the MILP's shortest mission from (1, 1) at rest is 14 s (the cell prints 13 s and
# 14 s). By lesson 05's horizon identity the set with $T'$ s to go is the $T = 20$ s tube read at
# $t = 20 - T'$. What is the shortest mission time $T'$ (in s) whose coarse-grid
# BRT still holds the start? Compare it with the MILP's 14 s: what does the grid's error cost in time?

# %%
given_tube = reach.feasible_set(OVER_THE_WALL, OVER_THE_WALL.spec(), grid_points=COARSE_GRID,
                                accuracy=ACCURACY_101)  # T = 20 s, at the accuracy the key uses
given_start = np.array([1.0, 1.0, 0.0, 0.0])
for T_milp in (13, 14):
    given_plan = milp.plan(OVER_THE_WALL, OVER_THE_WALL.spec(T_milp), x0=given_start)
    rho_text = f", rho = {max(given_plan.rho, 0.0):.3f}" if given_plan.feasible else ""
    just = f" (rho = 0: {T_milp} s is just feasible)" if given_plan.feasible and given_plan.rho < 1e-6 else ""
    print(f"the MILP from (1, 1), T = {T_milp} s: {given_plan.status}{rho_text}{just}")
answer = ...  # T' in s, a number
exercises.check("10.1", answer)

# %% [markdown]
# **Going further** (no check). Move $A$ to the other side of the wall, or make the wall taller so that
# the way round it closes: what do the BRT, the MILP and the monitor each say? Then ask
# `reach.resolution(own, own.spec())` for the grid your map needs and solve on it: how much of the
# gap that 10.1 measured does it win back?

# %% [markdown]
# ## Summary
#
# - A `Scenario` is boxes with roles, bounds and a spec template; it checks what it is given.
# - Every layer (verify, plan, execute, monitor) takes any map of boxes and any conjunction of $F$, $G$
#   and $U$, in the same calls as on the paper's scenarios.
# - `reach.resolution` says before solving what a grid cannot resolve; on a coarse grid the shortest
#   certified mission is seconds longer than the MILP's (10.1): the grid's sets lie inside the true ones.
#
# ## Reproduce the paper
#
# Beyond the paper: this lesson reproduces nothing of the paper; it runs the paper's architecture on a
# map of your own. **Needs** jax + hj-reachability, highspy and casadi. **Takes** about 20 s at either
# fidelity once its coarse tubes are cached (the map's grid is named, `COARSE_GRID`, so both fidelities
# solve the same tubes; about a minute the first time). The figure goes to `paper_figures/`
# (`paper_figures/fast/` at `fast`) and one row to its `REPORT.md`; the asserts check the lesson's claims.

# %%
report.save_figure(fig_own, "10_own_map")
report.add_row(NOTEBOOK, "Beyond the paper", "your own map (over the wall, T = 20 s): BRT value at the start / plan "
               "rho / run rho / monitor samples certified", "-",
               f"{own_tube.value(own_start):+.3f} / {own_plan.rho:+.3f} / {own_run.rho:+.3f} / "
               f"{int(own_line.certified.sum())} of {len(own_line.times)}",
               f"coarse grid {'x'.join(map(str, COARSE_GRID))}; exercise 10.1's shortest certified mission "
               f"{exercises.get('10.1').key():.1f} s against the MILP's 14 s")
assert own_tube.value(own_start) < 0 and own_run.success  # your map as given: verified, planned, executed
assert own_line.certified[-1]  # after the goal, the keep stage certifies the rest
