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
# # 02 · Reachable sets: value functions, the HJ equation, STL as sets, and the conflict example
#
# **You will learn**
# - what a backward reachable tube (BRT) is, and how its value function turns "can the system get
#   there in time?" into a sign (the paper's section 2.2, eqs. brt and Bellman);
# - how the Hamilton-Jacobi equation computes that value function on a grid (hj-reachability), checked
#   against a closed form on one axis of the double integrator;
# - how far a grid scheme moves a set's boundary (its *dissipation*), which every later "within a
#   cell or two" refers to;
# - how each STL operator becomes a set (eq. corresp): reach for $\Diamond$, reach-avoid for
#   $\mathcal U$, and, for $\square$, the `keep` stage: the complement of the paper's minimal BRT;
# - where the correspondence breaks: $\Diamond A \wedge \Diamond B$ is not the intersection of the
#   two BRTs (the paper's "example of conflict", section 3.2.1), measured against a brute-force truth.
#
# **Reproduces** the conflict example of section 3.2.1, with the intersection's error counted.
#
# **Needs** jax + hj-reachability, numpy, matplotlib, ipywidgets.
#
# **Takes** under a minute at `STLREACH_FIDELITY=fast` (the default) and about a minute at `paper`
# (the scheme study solves on a third, finer grid, and the conflict toy is solved on 105 x 105 points
# instead of 55 x 55); tubes are cached, so a re-run is faster.

# %%
import ipywidgets as W
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import closed_form, exercises, hjsolve, plotting, reach, report, scenarios, schemes, widgets
from stlreach_lite.config import by_fidelity

NOTEBOOK = "02_reachable_sets"

# %% [markdown]
# ## The backward reachable tube and its value function
#
# Take a system $\dot x = f(x, u)$ with inputs $u(\cdot)$ in a set $\mathbb U$ of admissible signals
# (the paper also allows a disturbance $d$; there is none in this package), a **target** set
# $\mathcal T$ and a **constraint** set $\mathcal C$. The (maximal) BRT is the set of states from
# which some input reaches the target by the final time $T$ while staying in the constraint on the
# way (eq. brt):
#
# $$\mathcal R^M(t, T; \mathcal T, \mathcal C) = \{x : \exists u(\cdot) \in \mathbb U,\ \exists s \in [t, T],\
#   \xi_{x,t}^{u}(s) \in \mathcal T(s),\ \forall \tau \in [t, s]\ \xi_{x,t}^{u}(\tau) \in \mathcal C(\tau)\},$$
#
# where $\xi_{x,t}^u$ is the trajectory from $x$ at time $t$. Describe each set by a function that is
# negative inside it, $\mathcal T = \{h_{\mathcal T} < 0\}$ and $\mathcal C = \{h_{\mathcal C} < 0\}$
# (for a box: minus the distance to its nearest face inside, positive outside). Then the BRT is the
# sub-zero set of one function, the **value function** (eq. Bellman):
#
# $$h_{\mathcal R^M}(t, x) = \inf_{u(\cdot)} \min_{s \in [t, T]} \max\Big\{h_{\mathcal T}(s, \xi(s)),\
#   \max_{\tau \in [t, s]} h_{\mathcal C}(\xi(\tau))\Big\}, \qquad
#   \mathcal R^M = \{x : h_{\mathcal R^M}(t, x) < 0\}.$$
#
# Read it from the inside out: along one trajectory, the inner $\max$ is negative only if the state is
# in the target at $s$ *and* was in the constraint all the way; the $\min_s$ picks the best arrival
# time; the $\inf_u$ the best input. Its sign answers the question, and its size is a margin, just
# like the robustness $\rho$ of notebook 01 (with the opposite sign: here negative is good).
#
# **The HJ equation.** $h$ satisfies a Hamilton-Jacobi variational inequality, which a grid solver
# integrates backward from $t = T$:
#
# $$\max\Big\{\min\big\{\partial_t h + \min_{u} \nabla_x h \cdot f(x, u),\ h_{\mathcal T} - h\big\},\
#   h_{\mathcal C} - h\Big\} = 0, \qquad h(T, x) = \max(h_{\mathcal T}, h_{\mathcal C})(T, x).$$
#
# In a solver this is: one step of the PDE $\partial_t h + \min\{0, H(x, \nabla h)\} = 0$ with the
# Hamiltonian $H(x, \lambda) = \min_u \lambda \cdot f(x, u)$, then the **reach-avoid projection**
# $h \leftarrow \max(\min(h, h_{\mathcal T}), h_{\mathcal C})$: never above $h_{\mathcal T}$ (once in
# the target, done), never below $h_{\mathcal C}$ (never outside the constraint).
#
# ## One axis, by hand, against a closed form
#
# One axis of the double integrator, $\dot p = v$, $\dot v = u$, $|u| \le 0.5$, $|v| \le 1$ (the
# constraint), and the target $|p| \le 0.5$. Here $H(x, \lambda) = \lambda_p v - 0.5\,|\lambda_v|$:
# the best input is bang-bang, $u = -0.5\,\mathrm{sign}(\lambda_v)$. One `hj.solve` does it
# (`hjsolve.plain_reach_avoid`); the dashed lines are the closed form (`closed_form`: full
# acceleration, then cruise), which nobody had to solve a PDE for.

# %%
p_axis, v_axis = np.linspace(-6, 6, 121), np.linspace(-1.2, 1.2, 49)  # 0.1 m cells; room for exercise 02.1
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
    ax.plot([], [], color=color, label=f"h = 0 with {remaining[k]:g} s to go")
ax.axvspan(-0.5, 0.5, color="tab:green", alpha=0.15)
ax.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]", title="reach $|p| \\leq 0.5$ (dashed: closed form)")
ax.legend(fontsize=8, loc="lower left")
ax_w.contourf(p_axis, v_axis, walled[-1].T, levels=[-10, 0], colors=["tab:blue"], alpha=0.3)
ax_w.contour(p_axis, v_axis, values[-1].T, levels=[0], colors="k", linestyles=":")
ax_w.axvspan(1.75, 2.25, color="tab:red", alpha=0.4)
ax_w.axvspan(-0.5, 0.5, color="tab:green", alpha=0.15)
ax_w.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]", title="reach-avoid with a wall, 4 s (dotted: without)")
plt.show()

# %% [markdown]
# **Reading it.** The set grows with the time to go, and it leans: moving toward the target
# ($v < 0$ on the right) helps, moving away costs the time to turn round. The solver's lines sit just
# inside the closed form's: the grid's error is conservative here (next section). With the wall, every
# state on its right loses: on one axis there is no way around. Every later stage of the engine is
# this problem in 4-D, with targets and constraints that change over time.

# %% [markdown]
# ## Always: the `keep` stage, the complement of the minimal BRT
#
# $\square_{[0,T]} \phi$ asks the opposite of a reach: *stay* in $\mathcal S_\phi$ the whole time. The
# paper (eqs. minimal_brt and always_target) writes it with the **minimal BRT** of the complement,
# $\mathcal R^m(t, T; \mathcal T_{\neg\phi}) = \{x : \forall u(\cdot),\ \exists s,\ \xi(s) \notin \mathcal S_\phi\}$,
# the states from which *every* input leaves $\mathcal S_\phi$: the states that can keep $\phi$ are
# its complement. With no disturbance that complement is one value function, solved like a reach
# problem with no target:
#
# $$h_{\square\phi}(t, x) = \inf_{u(\cdot)} \max_{s \in [t, T]} h_\phi(\xi(s)), \qquad
#   h \leftarrow \max(h, h_\phi) \text{ after each step.}$$
#
# The engine calls this the **keep** stage (you will see it in every programme printed below).
# On one axis, "keep $|p| \le 2$ for 4 s" is feasible exactly when full braking stops the axis
# before the edge, $p + v|v|/(2 \cdot 0.5) \in [-2, 2]$ (`closed_form.axis_can_stay`):

# %%
h_stay = np.maximum(np.abs(P) - 2.0, h_bounds)  # phi: |p| <= 2 and |v| <= 1
_, kept = hjsolve.plain_keep((p_axis, v_axis), "double_integrator", (0.5,), h_stay, horizon=4.0, times=2)
can_stay = closed_form.axis_can_stay(P, V, -2.0, 2.0, 4.0, 0.5) & (np.abs(V) <= 1)
fig_keep, ax = plt.subplots(figsize=(6, 4))
ax.contourf(p_axis, v_axis, kept[-1].T, levels=[-10, 0], colors=["tab:blue"], alpha=0.3)
ax.contourf(p_axis, v_axis, kept[-1].T, levels=[0, 10], colors=["tab:red"], alpha=0.12)
ax.contour(p_axis, v_axis, can_stay.T.astype(float), levels=[0.5], colors="k", linestyles="--")
ax.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]",
       title="keep $|p| \\leq 2$ for 4 s: blue can, red is the minimal BRT\n(dashed: closed form)")
plt.show()
keep_vs_truth = reach.compare_sets(kept[-1] < 0, can_stay, np.abs(V) <= 1, margin_cells=1)
print("keep stage against the closed form:", keep_vs_truth.describe())

# %% [markdown]
# The blue set is a band that narrows with speed: a state moving fast toward an edge must start
# braking early. The red region is the minimal BRT of "outside": whatever the input, the axis leaves.

# %% [markdown]
# ## The grid's error: how far a scheme moves the boundary
#
# The solver approximates $\nabla h$ from neighbouring grid values with an upwind scheme; upwinding is
# what keeps it stable, and it adds *numerical dissipation*: the value function's kinks are rounded,
# and for a reach problem the zero level moves inward. Below, the one-axis reach problem (4 s to go)
# with each of hj-reachability's accuracies (`low`: first order; `medium`: ENO2 with RK2;
# `very_high`: WENO5 with RK3) on grids of increasing size, each compared with the closed form
# (`schemes.axis_reach`). The fast fidelity's 4-D grids use `medium`, the paper fidelity's `very_high`.

# %%
GRIDS = by_fidelity(fast=(41, 81), paper=(41, 81, 161))
SCHEMES = {"low": "tab:red", "medium": "tab:orange", "very_high": "tab:blue"}
print("grids (position points):", GRIDS, "| schemes:", ", ".join(SCHEMES))
study = {(scheme, n): schemes.axis_reach(n, scheme) for scheme in SCHEMES for n in GRIDS}

fig_schemes, (ax_zoom, ax_lost, ax_err) = plt.subplots(1, 3, figsize=(15, 4.2))
for scheme, color in SCHEMES.items():
    run = study[(scheme, 81)]
    ax_zoom.contour(run.p, run.v, run.value.T, levels=[0], colors=color)
    ax_zoom.plot([], [], color=color, label=scheme)
    runs = [study[(scheme, n)] for n in GRIDS]
    cell_sizes = [r.cell for r in runs]
    ax_lost.plot(cell_sizes, [r.comparison.false_infeasible / r.comparison.true_feasible for r in runs], "o-",
                 color=color, label=scheme)
    ax_err.plot(cell_sizes, [r.comparison.worst_cells for r in runs], "o-", color=color, label=scheme)
run = study[("medium", 81)]
ax_zoom.contour(run.p, run.v, run.truth.T.astype(float), levels=[0.5], colors="k", linestyles="--")
ax_zoom.plot([], [], color="k", ls="--", label="closed form")
ax_zoom.set(xlim=(1.5, 4.0), ylim=(-1.05, 0.6), xlabel="$p$ [m]", ylabel="$v$ [m/s]",
            title="the boundary on 81 points, zoomed")
ax_zoom.legend(fontsize=8, loc="lower left")
ax_lost.set(xlabel="cell size [m]", ylabel="share of the true BRT lost", xscale="log", yscale="log",
            title="states wrongly called infeasible")
ax_err.set(xlabel="cell size [m]", ylabel="worst disagreement [cells]", xscale="log", ylim=(0, None),
           title="the farthest of them from the true boundary")
for ax in (ax_lost, ax_err):
    ax.legend(fontsize=8)
fig_schemes.tight_layout()
plt.show()
for (scheme, n), run in study.items():
    c = run.comparison
    print(f"{scheme:>9}, {n:>3} points ({run.cell:.3f} m cells): {c.false_infeasible} states wrongly infeasible, "
          f"{c.false_feasible} wrongly feasible, at most {c.worst_cells} cell(s) from the true boundary")

# %% [markdown]
# **Reading it.** Every scheme errs on the safe side here: no state is wrongly called feasible, some
# are wrongly called infeasible, so the computed BRT is a slightly smaller set (an inner
# approximation). The share lost halves with each halving of the cell for every scheme (first-order
# convergence of the set), and the higher-order schemes lose less: `very_high` (WENO5) about 20 % fewer
# states than `medium` (ENO2), the first-order `low` about twice as many. Most lost states lie within
# one cell of the true boundary; the farthest, 3-4 cells off for `medium` and `very_high` (up to 8 for
# `low`), sit where the boundary has a corner (the speed limit $|v| = 1$ meets the edge of what full
# acceleration reaches), a kink that no scheme resolves better than its stencil. This is the error
# behind "within a cell or two of the boundary" in notebooks 04-07, and why a thin set (scenario 1
# at $T = 8$ s, notebook 04) can vanish on a coarse grid.

# %% [markdown]
# ## From STL to sets
#
# With $\mathcal S_\phi$ the states from which $\phi$ can be satisfied, the paper's correspondence
# (eq. corresp) is $\rho_\phi(x) > 0 \Leftrightarrow h_{\mathcal S_\phi}(x) < 0$, and operator by
# operator:
#
# | STL | set | value function | stage |
# |---|---|---|---|
# | predicate $\pi$ | $\{\rho_\pi > 0\}$ | $h = -\rho_\pi$ | a target or a constraint |
# | $\phi_1 \wedge \phi_2$ | intersection | $\max(h_1, h_2)$ | |
# | $\phi_1 \vee \phi_2$ | union | $\min(h_1, h_2)$ | |
# | $\phi_1 \mathcal U_{[a,b]} \phi_2$ | BRT (eqs. brt, until) | eq. Bellman | reach-avoid |
# | $\Diamond_{[a,b]} \phi = \top \mathcal U_{[a,b]} \phi$ | BRT, no constraint | eq. Bellman | reach |
# | $\square_{[a,b]} \phi$ | complement of a minimal BRT | $\inf_u \max_s h_\phi$ | keep |
#
# For the until, the target is $\mathcal S_{\phi_2}$ during $[a, b]$ and the constraint
# $\mathcal S_{\phi_1}$; for the always, the minimal BRT is that of $\neg\phi$ during $[a, b]$.
# The eventually row corrects a slip of the paper, which writes $\Diamond\phi = \emptyset\,\mathcal U\,\phi$:
# the left side of the until must hold all the way, so it must be $\top$ (always true, the whole
# space as its constraint set), not the empty set, which no trajectory stays in.
#
# `reach.programme` compiles a spec into these stages without solving anything. On the 2-D toy of
# the next section (a single integrator $\dot p = u$, $|u_i| \le 1$, on $[-5, 5]^2$, boxes $A$ and $B$):

# %%
toy = scenarios.get("conflict")
for text in ("F[0,7] A", "!B U[0,7] A", "G[0,7] !B & F[0,7] A"):
    print(reach.programme(toy, text), end="\n\n")

# %% [markdown]
# Each programme ends with its `result`. Every one has a `keep` stage: once its reach is done, a
# mission must still be able to keep its $\square$ constraints (here the state bounds, and $\neg B$)
# to the end; the reach's target is intersected with it (`keep(t)`). The until's constraint $\neg B$
# holds while reaching $A$; the $\square$'s holds for all of $[0, 7]$.
#
# ## Where the correspondence breaks: the conflict example
#
# The table says $\wedge$ is $\max$, and for predicates that is exact. For two *temporal*
# obligations it is not: $\Diamond_{[0,T]} A \wedge \Diamond_{[0,T]} B$ needs one trajectory that
# visits both, but $\max(h_{\Diamond A}, h_{\Diamond B})$ accepts a state if one trajectory reaches
# $A$ in time and *another* reaches $B$. The truth on the toy is computable directly: the time to
# visit both boxes is a minimum over the two orders and over the entry point $y$ into the first box,
# $\min_{y \in A} \|x - y\|_\infty + d_\infty(y, B)$ (and $B$ first), by brute force over a fine sample
# of entry points (`closed_form.visit_both_time`).

# %%
print(toy.spec_text(), "| A", toy.regions["A"].extent, "| B", toy.regions["B"].extent)


def conflict_sets(T: float, b_center: float, progress: bool = True):
    """BRTs of F A, F B, their intersection and the truth on the grid, for B centred at x = b_center."""
    sc = toy.moved({"B": (b_center - toy.regions["B"].center[0], 0.0)})  # a new scenario; toy is unchanged
    tube_a = reach.feasible_set(sc, f"F[0,{T:g}] A", progress=progress)
    tube_b = reach.feasible_set(sc, f"F[0,{T:g}] B", progress=progress)
    grid = reach.default_grid(sc)
    states = grid.states()
    inside = sc.in_bounds(states)
    flat = states.reshape(-1, 2)
    in_a = tube_a.contains(flat).reshape(inside.shape)
    in_b = tube_b.contains(flat).reshape(inside.shape)
    intersection = in_a & in_b
    truth = (closed_form.visit_both_time(flat, sc.regions["A"], sc.regions["B"], samples=41) <= T).reshape(inside.shape)
    return sc, grid, inside, in_a, in_b, intersection, truth


T0, B0 = toy.default_T, 3.0
sc, grid, inside, in_a, in_b, intersection, truth = conflict_sets(T0, B0)
comparison = reach.compare_sets(intersection, truth, inside, margin_cells=1)
print("intersection of the two BRTs:", comparison.describe())

# what the engine answers for the conjunction itself: multiple reach-avoid (notebook 03)
mra_tube = reach.feasible_set(toy, toy.spec(T0))
mra_set = mra_tube.contains(grid.states().reshape(-1, 2)).reshape(inside.shape)
mra_comparison = reach.compare_sets(mra_set, truth, inside, margin_cells=2)
print("the engine's answer, multiple reach-avoid (notebook 03):", mra_comparison.describe())

# %%
def draw_conflict(sc, grid, inside, in_a, in_b, intersection, truth, title=""):
    ax_x, ax_y = grid.axes()
    wrong = intersection & ~truth & inside
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    for ax, mask, name in ((axes[0], in_a, "BRT of F A"), (axes[1], in_b, "BRT of F B")):
        plotting.draw_map(sc, ax)
        ax.contourf(ax_x, ax_y, mask.T.astype(float), levels=[0.5, 1.5], colors=["tab:blue"], alpha=0.2)
        ax.contour(ax_x, ax_y, mask.T.astype(float), levels=[0.5], colors="k")
        ax.set_title(name)
    ax = axes[2]
    plotting.draw_map(sc, ax)
    ax.contour(ax_x, ax_y, intersection.T.astype(float), levels=[0.5], colors="k", linestyles="--")
    ax.contourf(ax_x, ax_y, truth.T.astype(float), levels=[0.5, 1.5], colors=["tab:green"], alpha=0.3)
    ii, jj = np.nonzero(wrong)
    ax.plot(ax_x[ii], ax_y[jj], "x", color="tab:red", ms=3, alpha=0.6)
    ax.set_title(f"intersection (dashed) vs truth (green){title}\n{wrong.sum()} states wrongly feasible "
                 f"({wrong.sum() / inside.sum():.1%} of the map)")
    fig.tight_layout()
    return fig


fig_conflict = draw_conflict(sc, grid, inside, in_a, in_b, intersection, truth, f", T = {T0:g} s")
plt.show()

# %% [markdown]
# Each target alone is reachable from most of the map within $T$, so the intersection accepts
# nearly everything between the two boxes. But visiting both costs at least the 5 s between them
# plus the way to the nearer one: only a band around each box is truly feasible. The red crosses
# are states the intersection wrongly calls feasible; states it wrongly rejects would be the sign of
# a bug (an intersection can only over-approximate) and only appear within a cell of the boundary.
# The engine's own answer for the conjunction, multiple reach-avoid, agrees with the truth up to the
# grid (notebook 03 shows how).

# %% [markdown]
# ## Move B, change T
#
# Each change solves two small reach problems the first time (about 2 s on 2 cores, more on a busy
# machine), then reads them from the cache, so the figure redraws when you release a slider.

# %%
def draw_for(T=T0, b_center=B0):
    sets = conflict_sets(T, b_center, progress=False)
    draw_conflict(*sets, f", T = {T:g} s")
    plt.show()
    sc_, grid_, inside_, _, _, inter_, truth_ = sets
    return reach.compare_sets(inter_, truth_, inside_, margin_cells=1)


conflict_view = widgets.live(
    draw_for,
    T=W.FloatSlider(value=T0, min=4.0, max=12.0, step=1.0, description="T [s]", continuous_update=False),
    b_center=W.FloatSlider(value=B0, min=-3.0, max=4.0, step=0.5, description="B centre x",
                           continuous_update=False),
)
conflict_view

# %% [markdown]
# ## Exercises
#
# Each exercise ends in a cell with `answer = ...`: replace the `...` with your answer and run the
# cell; the check says whether it is right, and if not, gives a hint.
#
# **02.1 · Stronger brakes.** In the one-axis example, allow $|u| \le 1$ instead of 0.5. With 4 s to go,
# from rest, how far (in metres) from the target's edge can the axis start and still reach it?
# (Accelerate until $|v| = 1$, then cruise; `closed_form.axis_position_range(p, v, t, a_max, v_max)`
# gives the reachable interval, and you can re-run the solve with `(1.0,)` to see it: the axis
# spans $\pm 6$ m, room for the answer.)

# %%
answer = ...  # metres from the target's edge, at rest, 4 s to go, |u| <= 1
exercises.check("02.1", answer)

# %% [markdown]
# **02.2 · A wall you can cross fast.** Make the wall forbidden only for $|v| < 0.5$. Write the avoid
# set as a function `forbidden(p, v)`, positive exactly where the state is forbidden (inside the
# wall $1.75 \le p \le 2.25$ *and* slow). The wall alone is `0.25 - np.abs(p - 2.0)`, "slow" is
# `0.5 - np.abs(v)`: how do you combine two sets that must *both* hold? Then try it in the solve
# (`np.maximum(forbidden(P, V), h_bounds)` as the avoid argument): which states right of the wall
# become feasible again?

# %%
def forbidden(p, v):
    return ...  # positive inside the wall and slow


exercises.check("02.2", forbidden)

# %% [markdown]
# **02.3 · An until in words.** On the toy, write "reach $A$ within 7 s, and keep out of $B$ until
# then" in the package's syntax (notebook 01; `reach.programme(toy, text)` shows what it compiles to).

# %%
answer = ...  # a spec text, e.g. "F[0,7] A"
exercises.check("02.3", answer)

# %% [markdown]
# **02.4 · Long enough for anything?** From which horizon $T$ on (to 0.1 s) can *every* state of the
# toy's map visit both $A$ and $B$, so that the intersection's error vanishes? Work it out from the
# geometry first (the single integrator moves at up to 1 m/s in each axis at once, so a time is an
# $L_\infty$ distance; find the worst state), then check it with `closed_form.visit_both_time` on
# points of the map (the largest time over them). The T slider steps by 1 s, so it only brackets
# the answer: red crosses at the whole second below it, none at the one above.

# %%
answer = ...  # seconds
exercises.check("02.4", answer)

# %% [markdown]
# **02.5 · Overlapping targets.** Move $B$ onto $A$ ("B centre x" at $-3$). How many states does the
# intersection then wrongly call feasible at $T = 7$ s, and why?

# %%
answer = ...  # a number of grid states
exercises.check("02.5", answer)

# %% [markdown]
# ## Summary
#
# - A BRT is the set of states from which some input reaches a target in time while keeping a
#   constraint; its value function $h$ is negative exactly there, and its size is a margin.
# - hj-reachability computes $h$ backward in time: one step of the HJ PDE, then the reach-avoid
#   projection $h \leftarrow \max(\min(h, h_{\mathcal T}), h_{\mathcal C})$.
# - Grid schemes are dissipative: the computed BRT lies inside the true one (on the safe side), most
#   of its error within a cell of the boundary, a few cells at the boundary's corners; the lost share
#   halves with the cell size, and WENO5 loses less than ENO2.
# - STL maps to sets: predicates to signed distances, $\wedge$/$\vee$ to $\max$/$\min$, until and
#   eventually to reach-avoid BRTs, always to the `keep` stage (the complement of a minimal BRT).
# - For two temporal obligations $\wedge$ is not $\max$: the intersection over-approximates, because
#   the two reaches compete for the same time. Multiple reach-avoid (notebook 03) fixes it.
#
# ## Further reading
#
# - M. Chen, Q. Tam, S. Livingston, M. Pavone, "Signal temporal logic meets reachability: connections
#   and applications", WAFR 2018 (the STL-to-BRT correspondence used here, and the conflict).
# - S. Bansal, M. Chen, S. Herbert, C. Tomlin, "Hamilton-Jacobi reachability: a brief overview and
#   recent advances", CDC 2017 (BRTs, value functions, the HJ-VI).
# - J. Fisac, M. Chen, C. Tomlin, S. Sastry, "Reach-avoid problems with time-varying dynamics,
#   targets and constraints", HSCC 2015 (the reach-avoid variational inequality).
# - I. Mitchell, "A toolbox of level set methods", 2007, and S. Osher, R. Fedkiw, *Level Set Methods
#   and Dynamic Implicit Surfaces*, 2003 (the upwind ENO/WENO schemes and their dissipation).
# - hj-reachability (StanfordASL), the JAX solver used here: its quickstart notebook.
#
# ## Reproduce the paper
#
# The conflict example's figure and its numbers go to `paper_figures/`, and the checks that the
# notebook's claims hold.

# %%
report.save_figure(fig_conflict, "02_conflict_example")
wrong_share = comparison.false_feasible / comparison.points
report.add_row(NOTEBOOK, "Sec. 3.2.1 conflict example", "states wrongly feasible under max(h_FA, h_FB)",
               "some (illustration only)", f"{comparison.false_feasible} of {comparison.points} ({wrong_share:.1%})",
               f"single integrator toy, T = {T0:g} s; truth by brute force over orders and entry points")
report.save_figure(fig_schemes, "02_scheme_dissipation")
worst = {scheme: max(study[(scheme, n)].comparison.worst_cells for n in GRIDS) for scheme in SCHEMES}
finest = {scheme: study[(scheme, GRIDS[-1])].comparison for scheme in SCHEMES}
report.add_row(NOTEBOOK, "Sec. 2.2 (schemes)", "one-axis BRT vs closed form: worst cells over "
               f"{', '.join(map(str, GRIDS))} points / share of the BRT lost at {GRIDS[-1]}", "-",
               ", ".join(f"{s} {worst[s]} / {c.false_infeasible / c.true_feasible:.1%}" for s, c in finest.items()),
               "no state wrongly feasible: dissipation shrinks the set (an inner approximation)")
assert mra_comparison.far_false_feasible == 0 and mra_comparison.far_false_infeasible == 0  # MRA fixes it
assert comparison.far_false_feasible > 0.05 * comparison.points  # the intersection over-approximates
assert comparison.far_false_infeasible == 0  # and never under-approximates (beyond one cell)
assert keep_vs_truth.far_false_feasible == 0 and keep_vs_truth.far_false_infeasible == 0  # keep = closed form
assert all(run.comparison.far_false_feasible == 0 for run in study.values())  # schemes err on the safe side
assert worst["very_high"] <= worst["medium"] <= worst["low"]
assert conflict_view.first_result.far_false_infeasible == 0  # the slider's function, called directly by live
