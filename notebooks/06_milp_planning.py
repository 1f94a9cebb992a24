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
# # 06 · Global planning: STL to MILP
#
# **Reproduces** the global planner of section 3.3.1 (eqs. (mpc1)-(mpc3)) and the Monte Carlo check
# behind Fig. 1 centre: initial states drawn at random, each planned by the MILP, marked feasible
# (green x) or infeasible (red x) over the BRT's zero level. The paper reports that every state
# inside the BRT plans and every state outside fails.
#
# **Needs** highspy (HiGHS, the default solver; Gurobi is optional) and the tubes of notebook 04
# (loaded from the cache, or solved again). **Takes** about 2 minutes at `STLREACH_FIDELITY=fast`
# (30, 30 and 10 initial states) and 20-30 minutes at `paper` (100 per scenario) on 2 cores.
#
# The MILP uses the exact zero-order-hold discretisation of $\dot p = v$, $\dot v = u$ at its
# $\Delta t$ (the paper's $A = [[I, I], [0, I]]$ is stlpy's Euler model at $\Delta t = 1$, available
# as `model="euler"`). The objective maximises the robustness $\rho$ subject to $\rho \ge 0$.

# %%
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import milp, plotting, reach, report, scenarios, stl
from stlreach_lite.config import by_fidelity

NOTEBOOK = "06_milp_planning"
PLANS = milp.REFERENCE_PLANS  # scenario: (T, dt, the initial state of the drawn reference plan)

# %% [markdown]
# ## Reference plans for the three scenarios
#
# These are the trajectories the MPC of notebook 07 tracks.

# %%
fig, axes = plt.subplots(1, 3, figsize=(16, 5), gridspec_kw={"width_ratios": [1, 0.6, 1.4]})
plans = {}
for ax, (name, (T, dt, x0)) in zip(axes, PLANS.items()):
    sc = scenarios.get(name)
    plan = milp.plan(sc, sc.spec(T), x0=x0, dt=dt)
    plans[name] = plan
    print(f"{name}: {plan}")
    plotting.draw_map(sc, ax)
    if plan.feasible:
        plotting.draw_trajectory(ax, plan.states, color="k", label=f"plan, rho = {plan.rho:.3f}")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"{sc.title}, T = {T:g} s")
fig.tight_layout()
report.save_figure(fig, "06_milp_plans")
plt.show()

# %% [markdown]
# Every plan is checked against the robustness function it was optimised for (not against the
# solver's own number only):

# %%
for name, plan in plans.items():
    sc = scenarios.get(name)
    assert plan.feasible, f"{name}: {plan}"
    rho_check = stl.robustness(sc.spec(PLANS[name][0]), plan.states, plan.dt)
    print(f"{name}: solver rho {plan.rho:.6f}, robustness of the plan {rho_check:.6f}")
    assert abs(rho_check - plan.rho) < 1e-6

# %% [markdown]
# ## The Monte Carlo check against the BRT (Fig. 1 centre)
#
# Initial states at rest, positions uniform over the map (seeded). The BRT is the time-coupled MRA
# tube of notebook 04 at the same $T$.

# %%
SAMPLES = {"either_or": by_fidelity(fast=30, paper=100), "intersection": by_fidelity(fast=30, paper=100),
           "door_key": by_fidelity(fast=10, paper=100)}
MC_T = {"either_or": 8, "intersection": 10, "door_key": 20}


def monte_carlo(name: str, seed: int = 0):
    sc = scenarios.get(name)
    T = MC_T[name]
    tube = reach.feasible_set(sc, sc.spec(T), progress=False)
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = sc.position_bounds
    starts = np.column_stack([rng.uniform(xmin, xmax, SAMPLES[name]), rng.uniform(ymin, ymax, SAMPLES[name]),
                              np.zeros(SAMPLES[name]), np.zeros(SAMPLES[name])])
    in_brt = tube.contains(starts)
    results = [milp.plan(sc, sc.spec(T), x0=x0, dt=1.0, time_limit=120) for x0 in starts]
    planned = np.array([r.feasible for r in results])
    return sc, tube, starts, in_brt, planned, results


mc = {name: monte_carlo(name) for name in SAMPLES}

# %%
def confusion(in_brt, planned):
    return {"BRT in, MILP plans": int(np.sum(in_brt & planned)),
            "BRT in, MILP fails": int(np.sum(in_brt & ~planned)),
            "BRT out, MILP plans": int(np.sum(~in_brt & planned)),
            "BRT out, MILP fails": int(np.sum(~in_brt & ~planned))}


fig, axes = plt.subplots(1, 3, figsize=(16, 5), gridspec_kw={"width_ratios": [1, 0.6, 1.4]})
agreement = {}
for ax, (name, (sc, tube, starts, in_brt, planned, _)) in zip(axes, mc.items()):
    plotting.draw_map(sc, ax, labels=False)
    plotting.draw_zero_level(ax, tube.slice(vx=0, vy=0), colors="k")
    ax.plot(*starts[planned, :2].T, "x", color="tab:green", ms=7, mew=2, label="MILP plans")
    ax.plot(*starts[~planned, :2].T, "x", color="tab:red", ms=7, mew=2, label="MILP infeasible")
    agreement[name] = float(np.mean(in_brt == planned))
    ax.set_title(f"{sc.title}, T = {MC_T[name]} s: agreement {agreement[name]:.0%}")
    print(name, confusion(in_brt, planned))
axes[0].legend(loc="lower right", fontsize=8)
fig.tight_layout()
report.save_figure(fig, "fig1_center_monte_carlo")
solve_times = {name: np.array([r.solve_seconds for r in mc[name][5]]) for name in mc}
for name, t in solve_times.items():
    print(f"{name}: MILP solve seconds median {np.median(t):.2f}, min {t.min():.2f}, max {t.max():.2f}")

# %% [markdown]
# **Where they disagree, and why.** The BRT is a continuous-time answer on a grid; the MILP plans
# in sampled time ($\Delta t = 1$ s) with inputs held constant over each step. The paper claims
# both directions (every state inside plans, every state outside fails); we check each:
#
# - *BRT in, MILP fails* would contradict the BRT. Piecewise-constant inputs at 1 s have less
#   authority than the continuous-time controller HJ assumes, so a few such states near the
#   boundary would be no surprise; we find none.
# - *BRT out, MILP plans*: the MILP checks predicates only at the samples, so a plan may step over
#   a region between two samples: at 0.3 m/s a 1 s step crosses the intersection's 0.1 m gates, and
#   at 2 m/s the door puzzle's 1.2 m doors. Those plans satisfy the sampled spec, not the continuous
#   one the BRT answers. The BRT is also conservative by construction (obstacles inflated by half a
#   grid cell, the scheme's dissipation), which shows on the coarse `fast` grids near the boundary.

# %%
for name, rate in agreement.items():
    in_brt, planned = mc[name][3], mc[name][4]
    report.add_row(NOTEBOOK, "Fig. 1 centre" if name == "either_or" else f"Monte Carlo, {name}",
                   f"BRT vs MILP agreement, {len(in_brt)} states, T = {MC_T[name]} s", "100%",
                   f"{rate:.0%} ({confusion(in_brt, planned)})",
                   "every BRT state plans; the MILP (dt = 1 s, ZOH) also plans some outside: it steps over thin "
                   "gates/doors between samples, and the fast grid's BRT is conservative")
    report.add_row(NOTEBOOK, "MILP", f"HiGHS solve seconds over the Monte Carlo, {name}", "-",
                   f"median {np.median(solve_times[name]):.2f}, max {solve_times[name].max():.2f}",
                   f"model {mc[name][5][0].model_size}")
print("agreement:", agreement)
# the paper's claim that matters for safety: every state the BRT accepts can be planned
assert all(np.all(mc[name][4][mc[name][3]]) for name in mc), {n: confusion(mc[n][3], mc[n][4]) for n in mc}
assert agreement["either_or"] >= 0.9  # Fig. 1 centre: both directions of the paper's claim, up to the boundary
assert all(plan.feasible for plan in plans.values())
