# ---
# jupyter:
#   execution:
#     timeout: 900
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
# # 04 · HJ solving: the scenario BRTs
#
# **Reproduces** the BRT zero levels (the black lines) of Fig. 1 centre (scenario 1, here at
# $T = 8, 9, 10$ s), Fig. 2 centre and right (scenario 2, $T = 10, 11$ s) and Fig. 3 right
# (scenario 3, $T = 20$ s), each on the $(p_x, p_y)$ slice at zero velocity. (Table 1 is timed in
# notebook 05, beside the network.)
#
# **Needs** jax + hj-reachability. Every conjunction of reach obligations is solved by the
# time-coupled multiple reach-avoid of notebook 03; tubes are cached for notebooks 05-07.
#
# **Takes** 3-7 minutes at `STLREACH_FIDELITY=fast` on 2 cores (scenario 1 on 35 x 35 x 15 x 15
# grid points, scenario 2 on 25 x 45 x 11 x 11, scenario 3 on 35 x 25 x 13 x 13; the door puzzle's
# 20 s and 8 stages are the largest part) and most of an hour at `paper` (`reach.RESOLUTION`:
# 45 x 45 x 25 x 25, 35 x 65 x 15 x 15, 50 x 35 x 19 x 19). Re-runs load cached tubes.
#
# The dynamics are the continuous double integrator $\dot p = v$, $\dot v = u$ (the paper's
# $A = [[I, I], [0, I]]$ is stlpy's discrete model at $\Delta t = 1$; see `stlreach_lite.dynamics`).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import closed_form, hjsolve, milp, plotting, reach, report, scenarios
from stlreach_lite.config import fidelity

NOTEBOOK = "04_hj_solving"
print("fidelity:", fidelity(), "| cores:", os.cpu_count())

# %% [markdown]
# ## First, one axis: the HJ reach-avoid problem by hand
#
# One axis of the double integrator, $\dot p = v$, $\dot v = u$, $|u| \le 0.5$, $|v| \le 1$, and the
# target $|p| \le 0.5$. The value function $V(t, x)$ starts as the target's signed distance
# $h_T(x) = |p| - 0.5$ at the final time and is propagated backward by the HJ PDE
# $\partial_t V + \min\{0, H(x, \nabla V)\} = 0$ with $H(x, \lambda) = \lambda_p v - 0.5\,|\lambda_v|$
# (the best input is bang-bang). After every step the **reach-avoid projection**
# $V \leftarrow \max(\min(V, h_T), h_C)$ keeps $V \le h_T$ (once in the target, done) and
# $V \ge h_C$ (never in the avoid set, here $|v| > 1$). $V(0, x) < 0$ is the BRT: the states that
# can reach the target within the horizon. One `hj.solve` does it
# (`hjsolve.plain_reach_avoid`); the dashed lines are the closed form (`closed_form`: full
# acceleration, then cruise), which nobody had to solve a PDE for.

# %%
p_axis, v_axis = np.linspace(-4, 4, 81), np.linspace(-1.2, 1.2, 49)
P, V = np.meshgrid(p_axis, v_axis, indexing="ij")
h_target, h_bounds = np.abs(P) - 0.5, np.abs(V) - 1.0
remaining, values = hjsolve.plain_reach_avoid((p_axis, v_axis), "double_integrator", (0.5,), h_target, h_bounds,
                                              horizon=4.0, times=5)
h_wall = np.maximum(0.25 - np.abs(P - 2.0), h_bounds)  # and now a wall at 1.75 <= p <= 2.25 to avoid
_, walled = hjsolve.plain_reach_avoid((p_axis, v_axis), "double_integrator", (0.5,), h_target, h_wall,
                                      horizon=4.0, times=5)

fig, (ax, ax_w) = plt.subplots(1, 2, figsize=(12, 4.2))
for k, color in zip((1, 2, 4), ("tab:blue", "tab:orange", "tab:green")):
    ax.contour(p_axis, v_axis, values[k].T, levels=[0], colors=color)
    truth = closed_form.axis_reach_within(P, V, -0.5, 0.5, remaining[k], 0.5, 1.0) & (np.abs(V) <= 1)
    ax.contour(p_axis, v_axis, truth.T.astype(float), levels=[0.5], colors=color, linestyles="--")
    ax.plot([], [], color=color, label=f"V = 0 with {remaining[k]:g} s to go")
ax.axvspan(-0.5, 0.5, color="tab:green", alpha=0.15)
ax.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]", title="reach $|p| \\leq 0.5$ (dashed: closed form)")
ax.legend(fontsize=8, loc="upper left")
ax_w.contourf(p_axis, v_axis, walled[-1].T, levels=[-10, 0], colors=["tab:blue"], alpha=0.3)
ax_w.contour(p_axis, v_axis, values[-1].T, levels=[0], colors="k", linestyles=":")
ax_w.axvspan(1.75, 2.25, color="tab:red", alpha=0.4)
ax_w.axvspan(-0.5, 0.5, color="tab:green", alpha=0.15)
ax_w.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]", title="reach-avoid with a wall, 4 s (dotted: without)")
plt.show()

# %% [markdown]
# **Reading it.** The set grows with the time to go, and it leans: moving toward the target
# ($v < 0$ on the right) helps, moving away costs the time to turn round. With the wall, every
# state on its right loses: on one axis there is no way around. The engine's stages are this
# problem in 4-D, with the target and constraint changing over time and read from other stages.

# %% [markdown]
# ## What is solved: the stage programme
#
# Before solving, the spec is compiled to stage problems (section 3.2.1): for scenario 1 at
# $T = 10$ s, the invariance stage `keep` ($G_{[0,10]} \neg O$ must still hold once both obligations
# are done), then each obligation alone (`W{1}`, `W{2}`: what remains after the other), then
# `W{1,2}`, the BRT: one stage whose target is the `min` of its two reaches (the dwell, ending in
# `W{2}`, or the goal while `W{1}` holds), since both orderings share its constraint. The dwell
# $\Diamond_{[0,5]}(\Box_{[0,5]} T_1 \vee \Box_{[0,5]} T_2)$ ends in the next stage's tube at the
# end of the dwell, $s + 5$; each stage is solved only over the times it is read (`keep` and
# `W{2}` from 5 s on: only a dwell that ends there reads them).

# %%
sc1 = scenarios.get("either_or")
print(reach.programme(sc1, sc1.spec(10)))


# %%
def brts(name: str, horizons):
    """The tube of each horizon, the longest solved first: the shorter ones are read from it."""
    sc = scenarios.get(name)
    tubes = {}
    for T in sorted(horizons, reverse=True):
        tube = tubes[T] = reach.feasible_set(sc, sc.spec(T))
        p = tube.provenance
        how = f"read from {p.read_from}" if p.read_from else "cached" if p.from_cache else f"{len(p.solves)} HJ solves"
        print(f"{name}, T = {T:g} s: {how}, {p.solve_seconds:.1f} s")
    return sc, dict(sorted(tubes.items()))


def draw_brts(sc, tubes, colors=("k", "tab:purple", "tab:orange"), ax=None):
    ax = plotting.draw_map(sc, ax)
    for (T, tube), color in zip(tubes.items(), colors):
        plotting.draw_zero_level(ax, tube.slice(vx=0, vy=0), label=f"BRT, T = {T:g} s", colors=color)
    ax.legend(loc="lower right", fontsize=8)
    return ax


# %% [markdown]
# ## Scenario 1 (Fig. 1 centre): $T = 8, 9, 10$ s
#
# The feasible set at rest is small: a state must reach a target, stay there 5 s, and still reach
# the goal by $T$ at $|v| \le 1$, $|u| \le 0.5$. With $T = 8$ only states in $T_2$ (just below
# the goal) qualify, and only just: the dwell must end at $T_2$'s top edge near full speed
# ($v_y \approx 1$ after accelerating over the box's 1 m height), leaving 0.5 s of slack for the 2.5 m
# to the goal. That set is thin in $v_y$ and pressed against the bound $|v_y| \le 1$, and our grids'
# conservative error (`benchmarks/bench_reach.py`: about two cells with the fast fidelity's ENO2
# scheme, one with the paper fidelity's WENO5 on the figures' plane) can be wider than it: on the fast
# grid the $T = 8$ set at rest comes out **empty**, where the paper draws a small set; the paper
# fidelity resolves it (0.5 % of the map at rest). The planning layer below shows that the true set
# is not empty. Each extra second widens the set.
#
# **One solve for three horizons.** Every window of `spec(T)` starts at 0 and ends a fixed time
# before $T$ (the dwell must start by $T - 5$, the goal be reached by $T$), and neither the dynamics
# nor the sets change with time. So what is asked at time $t$ depends only on the time left,
# $h_T(t, x) = h_{T'}(t + T' - T, x)$: the $T = 10$ s tube read from $t = 2$ s *is* the $T = 8$ s tube.
# The engine solves the longest horizon and reads the shorter ones from it, unless they are cached
# already (a test checks that a read tube and a solved one agree to $10^{-5}$; they differ by float
# rounding, about $10^{-6}$). The first line printed below says which.

# %%
sc1, tubes1 = brts("either_or", (8, 9, 10))
fig, ax = plt.subplots(figsize=(6, 6))
draw_brts(sc1, tubes1, ax=ax)
ax.set_title("Scenario 1: BRT at rest (Fig. 1 centre)")
report.save_figure(fig, "fig1_center_brt")
fractions1 = {T: t.rest_fraction() for T, t in tubes1.items()}
print("feasible share of the map at rest:", fractions1)

# %% [markdown]
# **Is the $T = 8$ set really empty?** The MILP of notebook 06 is another method, exact at its
# samples: from rest at a 3 x 3 lattice of points in $T_2$, with $\Delta t = 0.5$ s, it plans.

# %%
T2 = sc1.regions["T2"]
starts8 = np.array([(x, y, 0.0, 0.0) for x in np.linspace(T2.lo[0], T2.hi[0], 3)
                    for y in np.linspace(T2.lo[1], T2.hi[1], 3)])
plans8 = [milp.plan(sc1, sc1.spec(8), x0, dt=0.5) for x0 in starts8]
planned8 = [p for p in plans8 if p.feasible]
assert planned8, "the MILP found no T = 8 plan from T2"  # the claim above: the true set is not empty
h8 = tubes1[8].value(starts8)
print(f"MILP plans from {len(planned8)} of {len(starts8)} rest states in T2 "
      f"(rho {min(p.rho for p in planned8):.3f} to {max(p.rho for p in planned8):.3f}); the HJ tube's h there: "
      f"{h8.min():.3f} to {h8.max():.3f} (feasible < 0)")

# %% [markdown]
# ## Scenario 2 (Fig. 2 centre and right): $T = 10, 11$ s
#
# (Notebook 06 draws these sets again with executed trajectories over them, as the paper does: those
# are the files in `paper_figures/`.) Every window here is $[0, T]$: one solve at $T = 15$ s (Table 1's
# case, timed in notebook 05) holds both horizons of the figure, which are read from it.
#
# Our geometry (the paper gives only bounds and roads, see the scenario's docstring): visit $g_1$,
# then $g_2$ (the gate $t_1$ closes the right arm until $g_1$), never below the gate $t_2$ before
# $g_2$, on the roads, around the obstacles.

# %%
sc2, tubes2 = brts("intersection", (10, 11, 15))
fig, axes = plt.subplots(1, 2, figsize=(8, 6))
for ax, T in zip(axes, (10, 11)):
    tube = tubes2[T]
    draw_brts(sc2, {T: tube}, ax=ax)
    ax.set_title(f"Scenario 2, T = {T:g} s")
fig.tight_layout()
fractions2 = {T: tubes2[T].rest_fraction() for T in (10, 11)}
print("feasible share of the map at rest:", fractions2)

# %% [markdown]
# ## Scenario 3 (Fig. 3 right): $T = 20$ s
#
# Two keys, two doors, one goal: three reach obligations, so $3! = 6$ orderings; with one stage per
# subset of obligations still to do the programme needs $2^3 - 1 = 7$ stage solves (and the keep
# stage) instead of $3! \cdot 3 = 18$. The until constraints hold until their own key is reached,
# in every stage (notebook 03).

# %%
sc3, tubes3 = brts("door_key", (20,))
fig, ax = plt.subplots(figsize=(8, 5.5))
draw_brts(sc3, tubes3, ax=ax)
ax.set_title("Scenario 3: BRT at rest, T = 20 s (Fig. 3 right)")
print(tubes3[20].describe())
fractions3 = {20: tubes3[20].rest_fraction()}

# %% [markdown]
# ## Exercises
#
# 1. **Stronger brakes.** In the one-axis example, set $|u| \le 1$ (the `(0.5,)` argument and the
#    closed form's `a_max`). Before running: with 4 s to go, from rest, how far from the target's
#    edge can the axis start? (Accelerate until $|v| = 1$, then cruise.) Check with
#    `closed_form.axis_position_range(0.0, 0.0, 4.0, 1.0, 1.0)` and with the plot.
# 2. **A wall you can cross fast.** Make the wall forbidden only for $|v| < 0.5$: the avoid set is
#    then the intersection of two sets, and the intersection of sets is the *minimum* of their values
#    (positive inside both): `np.maximum(np.minimum(0.25 - np.abs(P - 2.0), 0.5 - np.abs(V)), h_bounds)`.
#    Which states right of the wall are feasible now, and why? (And what goes wrong with
#    `np.maximum` in place of the `np.minimum`?)
# 3. **The programme.** `print(reach.programme(sc3, sc3.spec(20)))`: count the stage solves and
#    compare with $3! \cdot 3$ (notebook 03). Which stages does the keep stage feed?
#
# <details><summary>Checks</summary>
#
# 1. At rest, $p_{\max}(4) = 0.5 \cdot 1 \cdot 1^2 + 1 \cdot 3 = 3.5$ m with $|u| \le 1$ (1 s to reach
#    1 m/s), against $1 + 2 = 3$ m with $|u| \le 0.5$: the set at $v = 0$ reaches $|p| = 4$ instead of 3.5.
# 2. Almost all of them again (341 of the 373 grid states on the right, against none with the wall):
#    a state can cross at $|v| \ge 0.5$ if it has room to speed up first, $v^2 / 2a = 0.25$ m from
#    rest. Only states just right of the wall that are slow or moving right are lost (at
#    $p = 2.3$: only $v \le -0.45$). With `np.maximum` the avoid set is the *union*: every slow state
#    anywhere is forbidden, and nothing on the right survives.
# 3. 7 stage solves (one per subset) and the keep stage, instead of 18; the keep stage is read by
#    every reach that ends the mission (`keep(t)` in its line: `W{1}`, `W{2}` and `W{3}`).
#
# </details>

# %% [markdown]
# ## Reproduction check
#
# Table 1's baseline row (hj-reachability for scenario 1 at $T = 10$ s and scenario 2 at
# $T = 15$ s) is reported by notebook 05, beside the network that answers the same queries.

# %%
for fractions, item in ((fractions1, "Fig. 1 centre"), (fractions2, "Fig. 2"), (fractions3, "Fig. 3 right")):
    for T, share in fractions.items():
        report.add_row(NOTEBOOK, item, f"BRT at rest, T = {T:g} s: share of the map", "drawn (no number)",
                       f"{share:.3f}",
                       "time-coupled MRA, the paper's step 2 (the time-invariant variant is larger: notebook 03)")
if fractions1[8] == 0:
    report.add_row(NOTEBOOK, "Fig. 1 centre", "BRT at rest, T = 8 s", "non-empty (drawn)", "empty",
                   f"grid {tubes1[8].provenance.grid.describe()}: the true set is thin (the dwell ends near "
                   f"|v| = 1 at T2's edge) and the grid's conservative error "
                   f"({tubes1[8].provenance.accuracy} scheme) is wider; "
                   f"the MILP (dt = 0.5 s) plans "
                   f"from {len(planned8)} of {len(starts8)} rest states in T2 (rho up to "
                   f"{max(p.rho for p in planned8):.2f}), so the true set is not empty")
all_fractions = [fractions1[9], fractions1[10], *fractions2.values(), *fractions3.values()]
assert all(0 < f < 1 for f in all_fractions), all_fractions  # non-empty and smaller than the map
assert fractions1[8] < 1
# grows with T (for horizons read from one tube: the value can only fall as the time left grows)
assert fractions1[8] <= fractions1[9] <= fractions1[10] and fractions2[10] <= fractions2[11]
for tubes in (tubes1, tubes2):
    Ts = sorted(tubes)
    for small, large in zip(Ts, Ts[1:]):
        inside_small = tubes[small].values[0] < 0
        inside_large = tubes[large].values[0] < 0
        assert np.mean(inside_small & ~inside_large) < 0.001  # a longer mission keeps every feasible state
