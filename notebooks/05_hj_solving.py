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
# # 05 · HJ solving: the scenario BRTs
#
# **You will learn** what the engine solves for a whole STL mission (the *stage programme*: one
# backward HJ problem per subset of obligations still to do, each solved only over the times it is
# read), why one solve at the longest horizon holds every shorter one, how to read the resulting
# feasible sets at rest, and how far to trust a grid: you measure how fast its value approaches a
# closed form as the cell shrinks (and why no faster), and you ask a grid, before solving, what it
# cannot resolve of a map.
#
# **Reproduces** the BRT zero levels (the black lines) of Fig. 1 centre (scenario 1, here at
# $T = 8, 9, 10$ s), Fig. 2 centre and right (scenario 2, $T = 10, 11$ s) and Fig. 3 right
# (scenario 3, $T = 20$ s), each on the $(p_x, p_y)$ slice at zero velocity. (Table 1 is timed in
# notebook 06, beside the network.)
#
# **Needs** jax + hj-reachability, and notebooks 02 (value functions, BRTs, the HJ equation) and
# 04 (the time-coupled multiple reach-avoid, MRA). **Takes** under a minute once the tubes are
# solved; the first run solves them (minutes, with progress bars). The closing section says what
# each fidelity solves.
#
# The dynamics are the continuous double integrator $\dot p = v$, $\dot v = u$ (the paper's
# $A = [[I, I], [0, I]]$ is stlpy's discrete model at $\Delta t = 1$; see `stlreach_lite.dynamics`).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
import stlpy.benchmarks

from stlreach_lite import convergence, exercises, milp, plotting, reach, report, scenarios
from stlreach_lite.config import fidelity
from stlreach_lite.grid import STENCIL_POINTS
from stlreach_lite.stlpy_scenarios import from_stlpy

NOTEBOOK = "05_hj_solving"

# %% [markdown]
# ## What is solved: the stage programme
#
# Notebook 02 built the value function $h(t, x)$, its BRT $\{h < 0\}$ and the HJ equation that
# propagates it backward on one axis; here the engine solves the same problems in 4-D, one **stage**
# at a time. Before solving, the spec is compiled to stage problems (section 3.2.1). For scenario 1
# at $T = 10$ s:
#
# - `keep`, the invariance stage: $\Box_{[0,10]} \neg O$ must still hold once both obligations are
#   done (the complement of a minimal BRT, as in notebook 02);
# - `W{T1|T2}` and `W{goal}`: each obligation alone, what remains once the other is done (a tube is
#   named by the obligations still to do, each by its target's regions);
# - `W{T1|T2,goal}`, the BRT: one stage whose target is the `min` of its two reaches (do the dwell
#   first and end in `W{goal}`, or reach the goal first while `W{T1|T2}` still holds), since both
#   orderings share its constraint.
#
# The dwell $\Diamond_{[0,5]}(\Box_{[0,5]} T_1 \vee \Box_{[0,5]} T_2)$ ends in the next stage's tube
# at the end of the dwell, $s + 5$. Each stage is solved only over the times it is read: the
# printed `solve [a, b] s` of each line.

# %%
sc1 = scenarios.get("either_or")
print(reach.programme(sc1, sc1.spec(10)))

# %% [markdown]
# Read the lines from the bottom: the result `W{T1|T2,goal}` reads `W{goal}` where a dwell ends and
# `W{T1|T2}` at the same time $t$; both read `keep`. Nothing was solved to print this
# (`reach.programme` compiles only); `reach.feasible_set` solves the stages in this order, from
# `keep` up.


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
    """Each tube's zero level at rest; a horizon whose set at rest is empty is said, not drawn."""
    ax = plotting.draw_map(sc, ax)
    for (T, tube), color in zip(tubes.items(), colors):
        at_rest = tube.slice(vx=0, vy=0)
        if np.any(at_rest.values < 0):
            plotting.draw_zero_level(ax, at_rest, label=f"BRT, T = {T:g} s", colors=color)
        else:
            print(f"{sc.name}, T = {T:g} s: no feasible state at rest on this grid, so no line is drawn")
    ax.legend(loc="lower right", fontsize=8)
    return ax


# %% [markdown]
# ## Scenario 1 (Fig. 1 centre): $T = 8, 9, 10$ s
#
# **One solve for three horizons.** Every window of `spec(T)` starts at 0 and ends a fixed time
# before $T$ (the dwell must start by $T - 5$, the goal be reached by $T$), and neither the dynamics
# nor the sets change with time. So what is asked at time $t$ depends only on the time left,
# $$h_T(t, x) = h_{T'}(t + T' - T, x), \qquad T' \ge T:$$
# the $T = 10$ s tube read from $t = 2$ s *is* the $T = 8$ s tube. The engine solves the longest
# horizon and reads the shorter ones from it, unless they are cached already. The first line
# printed below says which.

# %%
sc1, tubes1 = brts("either_or", (8, 9, 10))
fig_brt1, ax = plt.subplots(figsize=(6, 6))
draw_brts(sc1, tubes1, ax=ax)
ax.set_title("Scenario 1: BRT at rest (Fig. 1 centre)")
plt.show()
fractions1 = {T: t.rest_fraction() for T, t in tubes1.items()}
print("feasible share of the map at rest:", {T: round(f, 4) for T, f in fractions1.items()})

# %% [markdown]
# **Reading it.** The feasible set at rest is small (the shares printed above): a state must reach a
# target, stay there 5 s, and still reach the goal by $T$ at $|v| \le 1$, $|u| \le 0.5$. At
# $T = 9$ s it is a patch on $T_2$, just below the goal (dwell there, then go up); on a fine enough
# grid a thin sliver inside the goal joins it (touch the goal first, then dwell in $T_2$). At
# $T = 10$ s the set is wider around $T_2$, and the patch around the goal is there: there is time
# for that other ordering of the two obligations. With $T = 8$ only states in $T_2$ qualify, and
# only just: the dwell must end at $T_2$'s top edge near full speed ($v_y \approx 1$ after
# accelerating over the box's 1 m height), leaving 0.5 s of slack for the 2.5 m to the goal. That
# set is thin, and a grid's error can be as wide as it: on a coarse grid the $T = 8$ set at rest
# can vanish (the line printed above the figure says whether it did on this run's grid). The second
# half of this lesson measures that error.

# %% [markdown]
# ## Scenario 2 (Fig. 2 centre and right): $T = 10, 11$ s
#
# (Notebook 07 draws these sets again with executed trajectories over them, as the paper does.) Every
# window here is $[0, T]$: one solve at $T = 15$ s (Table 1's case, timed in notebook 06) holds both
# horizons of the figure, which are read from it.
#
# Our geometry (the paper gives only bounds and roads; notebook 01 lists what we chose): visit $g_1$,
# then $g_2$ (the gate $t_1$ closes the right arm until $g_1$), never below the gate $t_2$ before
# $g_2$, on the roads, around the obstacles.

# %%
sc2, tubes2 = brts("intersection", (10, 11, 15))
fig_brt2, axes = plt.subplots(1, 2, figsize=(8, 6))
for ax, T in zip(axes, (10, 11)):
    draw_brts(sc2, {T: tubes2[T]}, ax=ax)
    ax.set_title(f"Scenario 2, T = {T:g} s")
fig_brt2.tight_layout()
plt.show()
fractions2 = {T: tubes2[T].rest_fraction() for T in (10, 11)}
print("feasible share of the map at rest:", {T: round(f, 4) for T, f in fractions2.items()})

# %% [markdown]
# **Reading it.** The feasible states at rest fill the upper arm around $g_1$ and reach down between
# $O_1$ and $O_2$ into the crossing: from there $g_1$ can be visited and then $g_2$, through the gate
# $t_1$ (open once $g_1$ is visited), within $T$. One second more ($T = 11$, right) reaches further
# down into the crossing. States on the other arms are too far from $g_1$ to do both in time.

# %% [markdown]
# ## Scenario 3 (Fig. 3 right): $T = 20$ s
#
# Two keys, two doors, one goal: three reach obligations, so $3! = 6$ orderings; with one stage per
# subset of obligations still to do (notebook 04), the programme needs far fewer stage solves (and
# the keep stage) than the $3! \cdot 3 = 18$ of enumerating them (exercise 05.2 counts them). The
# until constraints hold until their own key is reached,
# in every stage (notebook 04). Exercises 05.2 and 05.3 read its programme.

# %%
sc3, tubes3 = brts("door_key", (20,))
fig_brt3, ax = plt.subplots(figsize=(8, 5.5))
draw_brts(sc3, tubes3, ax=ax)
ax.set_title("Scenario 3: BRT at rest, T = 20 s (Fig. 3 right)")
plt.show()
print(tubes3[20].describe())
fractions3 = {20: tubes3[20].rest_fraction()}

# %% [markdown]
# **Reading it.** The feasible rest states are two patches, one around each key, at the far left of
# the map. A door stays closed until its key is held, so every mission fetches both keys before the
# corridor through $D_2$ and $D_1$ to the goal; only from near a key do the other key (around $O_4$),
# the corridor and the goal fit into 20 s.

# %% [markdown]
# ## The $T = 8$ s set and the grid's error
#
# **Another method.** The MILP (mixed-integer linear programme) is a planner, built in notebook 07;
# here it is a black box that answers whether a plan exists. It is exact at its samples: the input
# is held constant
# over each step of $\Delta t$ (a zero-order hold, under which the discretised double integrator is
# exact), and the specification is checked at the samples $0, \Delta t, 2\Delta t, \dots$ only
# (notebook 07 adds the obstacle between them). From rest at a 3 x 3 lattice of interior points of
# $T_2$, 0.25 m or more inside its faces (on a face the true value is 0, a knife edge that proves
# nothing either way), with $\Delta t = 0.5$ s, it plans.

# %%
T2 = sc1.regions["T2"]
INSET = 0.25  # m inside T2's faces, off the knife edge where the true value is 0
starts8 = np.array([(x, y, 0.0, 0.0) for x in np.linspace(T2.lo[0] + INSET, T2.hi[0] - INSET, 3)
                    for y in np.linspace(T2.lo[1] + INSET, T2.hi[1] - INSET, 3)])
plans8 = [milp.plan(sc1, sc1.spec(8), x0, dt=0.5) for x0 in starts8]
planned8 = [p for p in plans8 if p.feasible]
h8 = tubes1[8].value(starts8)
print(f"MILP plans from {len(planned8)} of {len(starts8)} interior rest states of T2 "
      f"(rho {min((p.rho for p in planned8), default=np.nan):.3f} to "
      f"{max((p.rho for p in planned8), default=np.nan):.3f}); the HJ tube's h there: "
      f"{h8.min():.3f} to {h8.max():.3f} (feasible < 0)")

# %% [markdown]
# The MILP finds plans from these states (the count printed): the true set is not empty. Wherever
# the tube's $h$ printed beside is positive, the grid calls a feasible state infeasible: there its
# error is conservative (it loses feasible states). How large is that error, and how fast does it
# shrink when the cell does? The 4-D grid is too costly to refine in a lesson; one of its axes is not.
#
# ## Build it: a grid-refinement study on the $p_y$ axis
#
# **One axis with a closed form.** Hold $p_x$ inside $T_2$'s and the goal's common range at
# $v_x = 0$: scenario 1's spec through $T_2$ becomes a problem in $(p_y, v_y)$ alone
# (`scenarios.either_or_vertical()`): stay in $4.5 \le p_y \le 5.5$ for 5 s, then reach
# $8 \le p_y \le 9$, within $T = 8$ s. A grid of $n$ cells on it has the full map's grid lines in
# $p_y$. The closed form gives the robustness $r$ with which a rest state meets it
# (`closed_form.dwell_then_touch_margin`: the largest $r$ for which the problem with every
# constraint tightened by $r$ is still feasible), and the true value is $V = -r$: $-0.1$ inside
# $T_2$, rising to 0 at its faces.
#
# **The study.** Solve on grids of $n$ cells for growing $n$, read the value at rest at ten heights
# of $T_2$, $p_i = 4.55, 4.65, \dots, 5.45$ m, and take the largest error
# $$e(\Delta) = \max_i \big(V_\Delta(p_i) - V(p_i)\big), \qquad \Delta = 15\ \mathrm{m} / n.$$
# A conservative engine has $e \ge 0$ (its values above the truth). If $e(\Delta) \approx
# C\,\Delta^p$, then $\log e = \log C + p \log \Delta$: the levels lie on a line in log-log
# coordinates, and its slope $p$ is the scheme's **observed order**. Measured levels are not exactly
# on a line; the least-squares slope through all of them, with $x_k = \log \Delta_k$ and
# $y_k = \log e_k$, is
# $$p = \frac{\sum_k (x_k - \bar x)(y_k - \bar y)}{\sum_k (x_k - \bar x)^2}.$$

# %% [markdown]
# **05.1 · The observed order.** Write it. Your function is called on studies you do not see (exact
# and noisy power laws, a measured study) and compared with the library's
# `convergence.observed_order`.

# %%
def observed_order(cell_sizes, errors):
    """The observed order p of errors = C * cell_sizes**p: the least-squares slope of log(errors)
    against log(cell_sizes).

    cell_sizes, errors: 1-D arrays of the same length, one entry per level (in any order), all > 0.
    Return p as a float."""
    raise NotImplementedError  # your few lines here


exercises.check("05.1", observed_order)

# %% [markdown]
# **The library runs the study.** `convergence.axis_refinement` solves the axis at three levels,
# each halving the cell (41 x 21 cells in $(p_y, v_y)$ has the paper grid's lines in $p_y$), with the
# scheme of the paper's figures (WENO5 with RK3, `accuracy="very_high"`), and reads each level beside
# the truth.

# %%
study = convergence.axis_refinement()
print(study)

# %%
def draw_refinement(study):
    """Left: the value at rest at each level beside the truth. Right: the largest error against the
    cell on log-log axes, with lines of slope 1/2 and 1 through the coarsest level."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4))
    heights = np.union1d(study.levels[0].heights, [4.5, 4.6, 5.4, 5.5])  # the truth's kinks among them
    left.axvspan(4.5, 5.5, color="tab:green", alpha=0.08)
    left.axhline(0, color="0.6", lw=0.8)
    left.text(5.0, 0.006, "above 0: infeasible", ha="center", va="bottom", fontsize=9, color="0.35")
    left.plot(heights, convergence.axis_truth(heights), "k--", lw=1.5, label="truth (closed form)")
    colors = plt.cm.viridis(np.linspace(0.15, 0.8, len(study.levels)))
    for level, color in zip(study.levels, colors):
        n, m = level.points
        left.plot(level.heights, level.values, "o-", color=color, ms=4, label=f"{n} x {m} cells")
    left.set(xlabel="$p_y$ at rest (m); $T_2$ is 4.5 to 5.5 m", ylabel="value with 8 s to go (m)",
             title="The value at rest, approaching from above")
    left.legend(loc="upper left", bbox_to_anchor=(0.0, -0.2), ncol=2, fontsize=9, frameon=False)
    cells, worst = study.cell_sizes, study.worst_errors
    right.loglog(cells, worst, "o-", color="tab:blue", lw=2, label="largest value - truth over the 10 heights")
    guide = np.array([cells.min() * 0.9, cells.max() * 1.05])
    for order, style in ((0.5, ":"), (1.0, "-.")):
        line = worst[0] * (guide / cells[0]) ** order
        right.loglog(guide, line, style, color="0.35", lw=1.2)
        right.annotate(f"slope {order:g}", (guide[0], line[0]), textcoords="offset points", xytext=(-6, 0),
                       ha="right", va="center", fontsize=9, color="0.25")
    right.set_xlim(guide[0] / 1.7, guide[1] * 1.1)
    right.set_xticks(cells, [f"{c:.2f}\n({lv.points[0]} cells)" for c, lv in zip(cells, study.levels)])
    right.set_yticks([0.02, 0.04, 0.06, 0.1], ["0.02", "0.04", "0.06", "0.1"])
    right.minorticks_off()
    right.set(xlabel="$p_y$ cell $\\Delta$ (m)", ylabel="value - truth (m)", title="The error against the cell")
    right.legend(loc="upper left", bbox_to_anchor=(0.0, -0.2), fontsize=9, frameon=False)
    fig.tight_layout()
    return fig


fig_refinement = draw_refinement(study)
plt.show()
try:
    yours = observed_order(study.cell_sizes, study.worst_errors)
    print(f"observed order on the p_y axis: {yours:.2f} by your observed_order, {study.order():.2f} by the library's")
except NotImplementedError:
    print(f"observed order on the p_y axis: {study.order():.2f} by the library's convergence.observed_order "
          "(05.1 is not written yet)")

# %% [markdown]
# **Reading it.** Every level's values lie above the truth (left): the engine is conservative at
# every level, and each refinement moves its values down towards the truth. On log-log axes (right)
# the largest error falls roughly along a line, whose slope $p$ (printed) is closer to $1/2$ than to
# 1: halving the cell multiplies the error by $2^{-p}$, about 0.7 for $p = 1/2$, where a first-order
# error would halve, and this with WENO5, a fifth-order scheme.
#
# ## Why the square root of the cell
#
# The reason is in the value itself. The truth on the left is flat inside $T_2$, with a kink 0.1 m
# inside each face, where the robustness stops being the slack in time and becomes the distance to
# the face. There are more kinks in $v_y$ (where the speed limit binds: the fastest dwell ends at the
# top face at $v_y = 1$, after the whole metre of run-up) and wherever the projection of the HJ
# variational inequality, $\max(\min(h, h_{\mathcal T}), h_{\mathcal C})$, switches between the
# propagated value, the target and the constraint. So the value is **Lipschitz** (it changes at most
# in proportion to the distance between two states) but not differentiable: a viscosity solution
# with kinks, as in notebook 02.
#
# For such values the classical result is Crandall and Lions (1984): a monotone, consistent scheme
# on a grid of cell $\Delta$ (with its time step in proportion) has
# $$\| V_\Delta - V \|_\infty \le C\,\Delta^{1/2},$$
# and for Lipschitz values no better rate holds in general. A scheme is monotone if a node's new
# value never falls when a neighbour's value rises; first-order upwinding with Lax-Friedrichs
# dissipation (`accuracy="low"`) is one. Why the square root: a monotone scheme's dissipation acts
# like a diffusion of strength proportional to the cell, and over a time $t$ a diffusion rounds a
# kink over a width of about $\sqrt{\Delta\, t}$; a value whose slope jumps at the kink is then off
# by about that width times the jump, of order $\Delta^{1/2}$. ENO and WENO are of high order where
# the value is smooth, but they are not monotone (the theorem does not cover them), no stencil is
# accurate across a kink, and hj-reachability adds the same Lax-Friedrichs dissipation to every
# scheme. The sup norm is decided at the kinks, which is why the measured slope above is of the
# order of the bound's $1/2$, not of the scheme's five.
#
# ## What a grid resolves: `reach.resolution`
#
# A scheme's stencil needs room, and a grid can fail a map in two ways, with errors of opposite
# signs:
#
# - a **target or dwell set** that spans fewer grid points than the scheme's stencil
#   (`grid.STENCIL_POINTS`: 3 for ENO2, 5 for WENO5): the reconstruction inside it reads values
#   from outside on both sides and can overshoot, so values inside may lie *below* the truth (not
#   conservative);
# - a **passage** between keep-out regions narrower than `grid.MIN_GAP_CELLS` cells: each wall is
#   inflated by half a cell, so the grid may close it, and values lie *above* the truth (conservative).
#
# `reach.resolution(sc, spec, grid_points=..., accuracy=...)` counts both, without solving. Scenario
# 1's $T = 8$ s spec on the paper grid (WENO5):

# %%
paper_points = reach.RESOLUTION["either_or"]["paper"]
grids = {"fast grid, ENO2": (reach.RESOLUTION["either_or"]["fast"], reach.ACCURACY["double_integrator"]["fast"]),
         "paper grid, WENO5": (paper_points, reach.ACCURACY["double_integrator"]["paper"]),
         "1.5 x the paper grid, WENO5": (tuple(int(1.5 * n) for n in paper_points),
                                         reach.ACCURACY["double_integrator"]["paper"])}
resolutions = {name: reach.resolution(sc1, sc1.spec(8), grid_points=points, accuracy=accuracy)
               for name, (points, accuracy) in grids.items()}
print(resolutions["paper grid, WENO5"])
print("\nT2 on each grid:")
for name, found in resolutions.items():
    print(f"{name} ({'x'.join(map(str, found.grid.points))} cells):")
    for span in found.spans:
        if span.name == "T2":
            print("    " + span.line())

# %% [markdown]
# **Why the paper grid's $T = 8$ s set holds more of $T_2$ than a finer grid's.** Inside $T_2$ two
# errors add up, and they have opposite signs.
#
# - Along $p_y$: the conservative error of the study above. At the paper grid's lines in $p_y$ (the
#   study's coarsest level) the values lie above the truth by more than the 0.05 margin of some of
#   $T_2$'s outermost rest states (not every height is feasible there), so alone this error would
#   lose them.
# - Along $p_x$: $T_2$ is 1 m wide and spans 3 of the paper grid's points (printed above), fewer
#   than WENO5's 5. A state at rest in $T_2$ stays put in $p_x$, so its value along $p_x$ is the
#   plateau of the left figure again, between T2's faces, and the stencil at each of the three points
#   reaches across a face into the steep rise outside: the scheme overshoots, and the values inside
#   $T_2$ come out *below* the truth.
#
# At the paper grid the second error partly cancels the first, so the set at rest keeps more of
# $T_2$'s rest states than the conservative error alone would leave: for the wrong reason. On a grid
# 1.5 times finer, $T_2$ spans 5 points in $p_x$ (printed above), the undershoot is gone, and what is
# left is the conservative error along $p_y$, still larger than the 0.05 margin on the lattice's
# outer rows: fewer states, every one of them truly feasible. The truth keeps all of them (the
# closed form, on $T_2$'s 10 x 10 lattice of rest states):

# %%
lattice_margin = convergence.lattice_truth()
print(f"closed form, T = 8 s: {int(np.sum(lattice_margin > 0))} of {lattice_margin.size} rest states of T2's "
      f"lattice feasible, with margins {np.nanmin(lattice_margin):.2f} to {np.nanmax(lattice_margin):.2f} m")
full_map = convergence.benchmark_full_map()  # stored 4-D solves (closing section), coarse to fine
for level, name in zip(full_map, ("the paper grid", "1.5 x the paper grid")):
    print(f"4-D solve on {name} ({level.grid} points): {level.feasible} of {level.states} rest states of "
          f"T2's lattice feasible at T = 8 s, value - truth {level.lowest:+.3f} to {level.worst:+.3f}")
if not full_map:
    print("no stored 4-D solves of the full map (the closing section says which benchmark makes them)")

# %% [markdown]
# The last two lines are the 4-D solves at both grids (most of an hour, so they are read from the
# stored run the closing section names): the paper grid keeps more of the lattice than the finer
# grid, with values on both sides of the truth; the finer grid's are all above it. The paper's
# figures keep their grid: the paper names no grid, and the 1.5 x grid has about four times the
# points and more time steps. The under-resolution warning names a risk, not a certainty: $T_2$
# spans only 3 and 4 points in $p_y$ on these grids too. In $p_y$ the dwell moves through $T_2$, and
# the axis study finds no undershoot; in $p_x$ the state stays put, and there the under-resolved
# stencil undershoots.
#
# **A narrow passage** errs the other way. stlpy's NarrowPassage benchmark (no tuned grid) on the
# double integrator's fast grid, the least a map gets, and on its default, the grid its geometry
# asks for (`grid.geometric_points`: every passage 2 cells wide, every target the stencil's points):

# %%
passage = from_stlpy(stlpy.benchmarks.NarrowPassage(7))
passage_resolutions = {"the double integrator's fast grid": reach.resolution(
    passage, grid_points=reach.RESOLUTION["double_integrator"]["fast"]), "its own": reach.resolution(passage)}
for name, found in passage_resolutions.items():
    print(f"{name}: {'x'.join(map(str, found.grid.points))} cells ({found.source}), "
          f"{len(found.unresolved)} of {len(found.spans) + len(found.passages)} spans and passages under-resolved")
    for item in found.unresolved:
        print("    " + item.line())

# %% [markdown]
# On the coarser grid several passages are under 2 cells: the inflated walls may close them, and the
# set loses the states that need them. On its own grid everything is resolved. For a map of your
# own, ask `reach.resolution` before the first solve (a solve on an under-resolving grid says so).

# %% [markdown]
# ## Exercises
#
# Each check recompiles the programme (nothing is solved): replace `...` with your answer and run
# the cell.
#
# **05.2 · The door puzzle's stage count.** Print scenario 3's programme (the cell does). How many stage
# solves does its MRA need, the keep stage not counted? Compare with the $3! \cdot 3$ of
# enumerating every ordering (notebook 04).

# %%
sc3 = scenarios.get("door_key")
print(reach.programme(sc3, sc3.spec(20)))
answer = ...  # a number
exercises.check("05.2", answer)

# %% [markdown]
# **05.3 · Who reads the keep stage?** In the same programme, which stages read `keep`'s tube? Answer a
# list of stage names, e.g. `["W{K1}", "W{K1,goal}"]`.

# %%
answer = ...  # a list of stage names of reach.programme(sc3, sc3.spec(20))
exercises.check("05.3", answer)

# %% [markdown]
# **05.4 · The horizon identity.** Scenario 2's $T = 15$ s tube is solved. At which time $t$ of it do you
# read the $T = 11$ s BRT, the set from which the $T = 11$ s mission can start? (Every window of
# scenario 2's spec is $[0, T]$.)

# %%
sc2 = scenarios.get("intersection")
print("T = 15:", sc2.spec(15), "\nT = 11:", sc2.spec(11))
answer = ...  # a time in seconds
exercises.check("05.4", answer)

# %% [markdown]
# **05.5 · Solved over half the horizon.** In scenario 1's programme at $T = 10$ s, which stages are solved
# over $[5, 10]$ s only? Then say to yourself why no value of theirs before 5 s is ever read.

# %%
sc1 = scenarios.get("either_or")
print(reach.programme(sc1, sc1.spec(10)))
answer = ...  # a list of stage names
exercises.check("05.5", answer)

# %% [markdown]
# ## Summary
#
# - A spec with several reach obligations compiles to a **stage programme**: one backward HJ problem
#   per subset of obligations still to do ($2^n - 1$ stages, not $n! \cdot n$), plus the keep stage
#   of the invariants, which the last reaches end in.
# - Each stage is solved only over the times it is read: a dwell's next stage from the dwell's
#   earliest end, the result from 0.
# - For an end-anchored spec (every window $[0, T - c]$), $h_T(t, x) = h_{T'}(t + T' - T, x)$: one
#   solve at the longest horizon answers every shorter one.
# - Where the grid resolves the map its error is conservative: a thin set (scenario 1 at $T = 8$ s)
#   can vanish on a coarse grid, while a sampled planner (the MILP) still finds plans there.
# - Refined on scenario 1's $p_y$ axis, the value approaches the closed form from above at every
#   level, with an observed order (the least-squares slope of $\log e$ against $\log \Delta$) near
#   $1/2$: the value is Lipschitz with kinks, and $C\,\Delta^{1/2}$ is the classical bound of a
#   monotone scheme for such values (Crandall and Lions); a high-order scheme does no better at a kink.
# - `reach.resolution` says before solving what a grid cannot resolve: a target narrower than the
#   scheme's stencil (values may lie below the truth: the paper grid's $T_2$ in $p_x$, which is why
#   its $T = 8$ s set keeps more of $T_2$ than a finer, conservative grid's) and a passage narrower
#   than 2 cells (it may close: conservative).
#
# ## Further reading
#
# - Chen, Tam, Livingston, Pavone (2018), *Signal temporal logic meets reachability* (WAFR): the STL
#   to BRT correspondence and the reach-avoid stages these programmes are made of.
# - Bansal, Chen, Herbert, Tomlin (2017), *Hamilton-Jacobi reachability: a brief overview and recent
#   advances*: the HJ-VI, maximal and minimal BRTs, and why grids scale exponentially with the state.
# - Mitchell (2007), *A toolbox of level set methods*: the numerical schemes (ENO, WENO) behind
#   hj-reachability's solves and their dissipation.
# - Osher & Fedkiw (2003), *Level set methods and dynamic implicit surfaces*: the textbook on the
#   schemes and on why a coarse grid smears a thin set.
# - Bansal & Tomlin (2021), *DeepReach*: learning the value function instead of gridding it, the
#   idea notebook 06 builds on.
# - Crandall & Lions (1984), *Two approximations of solutions of Hamilton-Jacobi equations*, Math.
#   Comp. 43: the $\Delta^{1/2}$ error bound of monotone schemes for Lipschitz viscosity solutions.
# - Souganidis (1985), *Approximation schemes for viscosity solutions of Hamilton-Jacobi equations*,
#   J. Differential Equations 59: the same bound for a general class of monotone schemes.
# - Osher & Shu (1991), *High-order essentially nonoscillatory schemes for Hamilton-Jacobi
#   equations*, SIAM J. Numer. Anal. 28: ENO and WENO for HJ, of high order where the value is smooth.

# %% [markdown]
# ## Reproduce the paper
#
# **Fidelities and grids.** `STLREACH_FIDELITY=fast` (the default) and `paper` solve the scenarios on
# the grids and schemes printed below (`reach.RESOLUTION`, `reach.ACCURACY`). Cold, the fast
# fidelity's solves take 3-7 minutes on 2 cores (the door puzzle's 20 s and 8 stages are the largest
# part), the paper's most of an hour. The $p_y$-axis study uses the paper's scheme and time step
# (0.25 s between stored times) at both fidelities; its three levels are 2-D solves of seconds each.
#
# **Cache.** Tubes are stored on disk (`.stlreach_cache/`, or `$STLREACH_CACHE_DIR`) under a key of
# everything that made them, so a re-run reads them, the study's too; the later notebooks read this
# notebook's.
#
# **Benchmarks behind the lesson's claims.** `benchmarks/bench_reach.py` finds the farthest wrong
# state of a free-space reach about two cells from the true boundary with the fast fidelity's ENO2
# scheme and one with WENO5, 3-4 cells where the boundary has a corner.
# `benchmarks/bench_convergence.py` refines the full map (its stored rows, at the paper fidelity,
# are the 4-D counts printed beside the closed form's) and the $p_y$ axis further;
# `benchmarks/bench_dwell_crop.py` solves a crop of the map on the same grid lines and finds that with
# 7.4 s to go, 0.1 s short of the 7.5 s every rest state in $T_2$ needs, the paper grid calls none of
# them feasible: the undershoot does not turn an infeasible state feasible there.
# `benchmarks/bench_stlpy.py` counts NarrowPassage's clear rest states where the BRT and the MILP
# agree. Their rows are in `paper_figures/REPORT.md`.
#
# **Figures and rows.** The figure of scenario 1 and the refinement study's are saved, and the share
# of the map at rest of each drawn set is reported (the paper draws them without a number), with the
# study's errors by level and why the $T = 8$ s set holds what it does. The BRT figures of scenarios
# 2 and 3 (`fig2_center_right_brt`, `fig3_right_brt`) are saved by notebook 07, which draws these
# same sets with executed trajectories over them, as the paper does; this notebook's `fig_brt2` and
# `fig_brt3` are shown only. Table 1's baseline row (hj-reachability for scenario 1 at $T = 10$ s
# and scenario 2 at $T = 15$ s) is reported by notebook 06, beside the network that answers the
# same queries.

# %%
print("fidelity:", fidelity(), "| cores:", os.cpu_count())
for name in ("either_or", "intersection", "door_key"):
    sc = scenarios.get(name)
    print(f"{name}: " + "; ".join(
        f"{fid} {reach.default_grid(sc, reach.RESOLUTION[name][fid]).describe()} grid points, "
        f"accuracy {reach.ACCURACY[sc.dynamics][fid]}" for fid in ("fast", "paper")))
if not full_map:
    print("full map: no stored rows of benchmarks/bench_convergence.py (run it at the paper fidelity)")

# %%
report.save_figure(fig_brt1, "fig1_center_brt")
report.save_figure(fig_refinement, "05_axis_refinement")
report.add_row(NOTEBOOK, "Fig. 1 centre, convergence",
               "p_y axis, T2 at rest, T = 8 s: largest value minus truth by level / observed order", "-",
               ", ".join(f"{lv.points[0]}x{lv.points[1]} {lv.worst:+.3f}" for lv in study.levels)
               + f" / {study.order():.2f}",
               f"accuracy {study.accuracy}; smallest value minus truth over the levels "
               f"{min(lv.lowest for lv in study.levels):+.3f} (conservative); the value is Lipschitz with kinks, "
               "and the classical bound of a monotone scheme is of order 1/2 (Crandall and Lions 1984)")
paper_span = {s.axis: s.points for s in resolutions["paper grid, WENO5"].spans if s.name == "T2"}
finer_span = {s.axis: s.points for s in resolutions["1.5 x the paper grid, WENO5"].spans if s.name == "T2"}
truth_kept = int(np.sum(lattice_margin > 0))
if len(full_map) >= 2:
    coarse, fine = full_map[0], full_map[1]
    report.add_row(NOTEBOOK, "Fig. 1 centre", "T2's lattice at rest, T = 8 s: states kept at the paper grid / "
                   "at 1.5x / by the closed form", "-",
                   f"{coarse.feasible} / {fine.feasible} / {truth_kept} of {coarse.states}",
                   f"T2 spans {paper_span['px']} points in p_x at the paper grid ({coarse.grid}), under WENO5's "
                   f"{STENCIL_POINTS['very_high']}: values inside T2 lie up to "
                   f"{-coarse.lowest:.3f} below the truth, which offsets the p_y axis's conservative error; at "
                   f"{fine.grid} T2 spans {finer_span['px']} points, every value is conservative ({fine.lowest:+.3f} "
                   f"to {fine.worst:+.3f}), and states of the outer rows (margin 0.05) are lost; the paper fidelity "
                   "keeps its grid (bench_convergence)")
for fractions, item in ((fractions1, "Fig. 1 centre"), (fractions2, "Fig. 2"), (fractions3, "Fig. 3 right")):
    for T, share in fractions.items():
        report.add_row(NOTEBOOK, item, f"BRT at rest, T = {T:g} s: share of the map", "drawn (no number)",
                       f"{share:.3f}",
                       "time-coupled MRA, the paper's step 2 (the time-invariant variant is larger: notebook 04)")
assert planned8, "the MILP found no T = 8 plan from T2"  # the claim above: the true set is not empty
if fractions1[8] == 0:
    report.add_row(NOTEBOOK, "Fig. 1 centre", "BRT at rest, T = 8 s", "non-empty (drawn)", "empty",
                   f"grid {tubes1[8].provenance.grid.describe()}: the true set is thin (the dwell ends near "
                   f"|v| = 1 at T2's edge) and the grid's conservative error "
                   f"({tubes1[8].provenance.accuracy} scheme) is wider; "
                   f"the MILP (dt = 0.5 s) plans "
                   f"from {len(planned8)} of {len(starts8)} interior rest states of T2 (rho up to "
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
# the refinement study: conservative at every level, the error falls with every refinement, at a rate
# of the order of the bound's 1/2
assert all(level.lowest > -0.005 for level in study.levels), [level.lowest for level in study.levels]
assert np.all(np.diff(study.worst_errors) < 0), study.worst_errors
assert 0.3 < study.order() < 0.75, study.order()  # closer to 1/2 than to 1
# reach.resolution: T2 under WENO5's stencil in p_x at the paper grid, resolved at 1.5x; NarrowPassage's
# passages closed at 31 cells, open at its own grid
assert paper_span["px"] < STENCIL_POINTS["very_high"] <= finer_span["px"], (paper_span, finer_span)
assert any(not p.resolved for p in passage_resolutions["the double integrator's fast grid"].passages)
assert passage_resolutions["its own"].resolved
assert truth_kept == lattice_margin.size  # the closed form keeps every rest state of T2's lattice
if len(full_map) >= 2:  # the benchmark's counts, as the lesson explains them
    assert full_map[0].lowest < 0 < full_map[1].lowest and full_map[1].feasible <= full_map[0].feasible
print("reproduction checks passed")
