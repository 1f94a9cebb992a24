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
# **You will learn** what the engine solves for a whole STL mission (lesson 04's stage programme,
# each stage solved only over the times it is read), why one solve at the longest horizon holds
# every shorter one, and how far to trust a grid:
# you build a grid-refinement study that measures how fast the value approaches a closed form as the
# cell shrinks, derive why it cannot be faster, and ask a grid, before solving, what it cannot
# resolve of a map.
#
# **Builds on** lessons 02 (value functions, BRTs, the HJ equation, the 4-D double integrator
# $\dot p = v$, $\dot v = u$) and 04 (the time-coupled multiple reach-avoid, MRA, and its stage
# programme).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import convergence, exercises, meta, plotting, reach, report, scenarios
from stlreach_lite.config import fidelity
from stlreach_lite.grid import STENCIL_POINTS

NOTEBOOK = "05_hj_solving"

# %% [markdown]
# ## What is solved: the stage programme
#
# Notebook 02 built the value function $h(t, x)$, its BRT $\{h < 0\}$ and the HJ equation that
# propagates it backward on one axis; here the engine solves the same problems in 4-D, one **stage**
# at a time, in lesson 04's programme (section 3.2.1): a tube `W{...}` per set of obligations still
# to do and `keep` for the invariants ($\Box_{[0,10]} \neg O$). Scenario 1 at $T = 10$ s has two
# obligations, the dwell `T1|T2` and the goal; `W{T1|T2,goal}` is the BRT. New here is the dwell:
# $\Diamond_{[0,5]}(\Box_{[0,5]} T_1 \vee \Box_{[0,5]} T_2)$ ends in the next stage's tube
# at the end of the dwell, $s + 5$. Each stage is solved only over the times it is read: the
# printed `solve [a, b] s` of each line.

# %%
sc1 = scenarios.get("either_or")
print(reach.programme(sc1, sc1.spec(10)))

# %% [markdown]
# Read the lines from the bottom: the result `W{T1|T2,goal}` reads `W{goal}` where a dwell ends and
# `W{T1|T2}` at the same time $t$; both read `keep`. `reach.feasible_set` solves them from `keep` up.
#
# ## One solve for every horizon: scenario 1 (Fig. 1 centre)
#
# Every window of `spec(T)` starts at 0 and ends a fixed time $c$ before $T$ (the dwell must start by
# $T - 5$, the goal be reached by $T$), and neither the dynamics nor the sets change with time. At
# time $t$ of the $T$ mission a window $[0, T - c]$ leaves $T - c - t$ seconds; at time
# $t' = t + T' - T$ of a longer mission $T'$ it leaves $T' - c - t' = T - c - t$, the same. So the
# question asked at $t$ depends only on the time left,
# $$h_T(t, x) = h_{T'}(t + T' - T, x), \qquad T' \ge T:$$
# the $T = 10$ s tube read from $t = 2$ s *is* the $T = 8$ s tube. A window that ends at a fixed
# time instead ($\Diamond_{[0,4]}$ whatever $T$) breaks this (exercise 05.4 asks what it answers
# instead). The engine solves the longest horizon and reads the shorter ones from it (each line
# printed below says how it was got).


# %%
def brts(name: str, horizons):
    """The tube of each horizon, the longest solved first (the shorter ones are read from it)."""
    sc, tubes = scenarios.get(name), {}
    for T in sorted(horizons, reverse=True):
        tube = tubes[T] = reach.feasible_set(sc, sc.spec(T))
        p = tube.provenance
        how = f"read from {p.read_from}" if p.read_from else "cached" if p.from_cache else f"{len(p.solves)} HJ solves"
        print(f"{name}, T = {T:g} s: {how}, {p.solve_seconds:.1f} s")
    return sc, dict(sorted(tubes.items()))


sc1, tubes1 = brts("either_or", (8, 9, 10))
fig_brt1, ax = plt.subplots(figsize=(6, 6.6))
plotting.draw_brts(sc1, tubes1, ax=ax)
ax.set_title("Scenario 1: BRT at rest (Fig. 1 centre)")
plt.show()
fractions1 = {T: t.rest_fraction() for T, t in tubes1.items()}
print("feasible share of the map at rest:", {T: round(f, 4) for T, f in fractions1.items()})

# %% [markdown]
# **Reading it.** The feasible set at rest is small (the shares printed above): a state must reach a
# target, stay there 5 s, and still reach the goal by $T$ at $|v| \le 1$, $|u| \le 0.5$. At
# $T = 9$ s it is a patch on $T_2$, just below the goal (dwell there, then go up). At $T = 10$ s it
# is wider around $T_2$, and a patch around the goal appears: there is time for the other ordering
# (touch the goal, then dwell in $T_2$). At $T = 8$ only states in $T_2$ qualify, and only just: the
# dwell must end at $T_2$'s top edge near full speed ($v_y \approx 1$ after a metre of run-up),
# leaving 0.5 s of slack for the 2.5 m to the goal. That set is thin, and a grid's error can be as
# wide as it: on a coarse grid it vanishes (the legend says whether it did on this run's grid). The
# second half of this lesson measures that error.
#
# ## Scenarios 2 and 3 (Fig. 2 centre and right, Fig. 3 right)
#
# Scenario 2 (our geometry: the paper gives only bounds and roads, notebook 01 lists what we chose):
# visit $g_1$, then $g_2$ (the gate $t_1$ closes the right arm until $g_1$), never below the gate
# $t_2$ before $g_2$, on the roads, around the obstacles. Every window is $[0, T]$, so one solve at
# $T = 15$ s holds both horizons of the figure. Scenario 3, two keys, two doors, one goal, has three
# reach obligations, $3! = 6$ orderings, and one stage per subset of them still to do (exercise 05.2
# counts them). Notebook 08 draws these sets again with executed trajectories over them, as the
# paper does.

# %%
sc2, tubes2 = brts("intersection", (10, 11, 15))
sc3, tubes3 = brts("door_key", (20,))
fig_brt23, axes = plt.subplots(1, 3, figsize=(15, 5.4), gridspec_kw={"width_ratios": [1, 1, 2.2]})
panels = ((2, sc2, 10, tubes2, "Fig. 2 centre"), (2, sc2, 11, tubes2, "Fig. 2 right"),
          (3, sc3, 20, tubes3, "Fig. 3 right"))
for ax, (number, sc, T, tubes, figure) in zip(axes, panels):
    plotting.draw_brts(sc, {T: tubes[T]}, ax=ax)
    ax.set_title(f"Scenario {number}, T = {T:g} s ({figure})")
fig_brt23.tight_layout()
plt.show()
fractions2 = {T: tubes2[T].rest_fraction() for T in (10, 11)}
fractions3 = {20: tubes3[20].rest_fraction()}
print("feasible share of the map at rest:", {f"scenario 2, T = {T:g}": round(f, 4) for T, f in fractions2.items()},
      {"scenario 3, T = 20": round(fractions3[20], 4)})

# %% [markdown]
# **Reading it.** In scenario 2 the feasible states at rest fill the upper arm around $g_1$ and reach
# down between $O_1$ and $O_2$ into the crossing: from there $g_1$ and then $g_2$, through the gate
# $t_1$, fit into $T$; one second more ($T = 11$) reaches further into the crossing, and the other
# arms are too far from $g_1$. In scenario 3 they are two patches, one around each key: a door stays
# closed until its key is held, so every mission fetches both keys before the corridor through $D_2$
# and $D_1$ to the goal, and only from near a key does the rest fit into 20 s.
#
# ## The $T = 8$ s set and the grid's error
#
# Is the true $T = 8$ s set as thin as the grid says? The closed form of the Build it below
# (`convergence.lattice_truth`, on $T_2$'s 10 x 10 lattice of rest states) answers for every state,
# beside the grid's $h$ there:

# %%
lattice_margin = convergence.lattice_truth()
h8 = tubes1[8].value(convergence.crop_lattice())
print(f"closed form, T = 8 s: {int(np.sum(lattice_margin > 0))} of {lattice_margin.size} rest states of T2's "
      f"lattice feasible, with margins {np.nanmin(lattice_margin):.2f} to {np.nanmax(lattice_margin):.2f} m; "
      f"the grid's h there: {h8.min():.3f} to {h8.max():.3f} (feasible < 0)")

# %% [markdown]
# The true set holds all of $T_2$ at rest, by margins of centimetres. Where the grid's $h$ is
# positive it calls a feasible state infeasible: its error is conservative. How large is it, and how
# fast does it shrink with the cell? The 4-D grid is too costly to refine; one axis is not.
#
# ## Build it: a grid-refinement study on the $p_y$ axis
#
# **One axis with a closed form.** Hold $p_x$ inside $T_2$'s and the goal's common range at
# $v_x = 0$: scenario 1's spec through $T_2$ becomes a problem in $(p_y, v_y)$ alone
# (`scenarios.either_or_vertical()`): stay in $4.5 \le p_y \le 5.5$ for 5 s, then reach
# $8 \le p_y \le 9$, within 8 s. A grid of $n$ cells on $0 \le p_y \le 15$ m has the full map's grid
# lines in $p_y$ and the cell $\Delta = 15\ \mathrm{m} / n$ (the grid is cell-centred). The closed
# form (`closed_form.dwell_then_touch_margin`) gives the robustness $r$ with which a rest state meets
# the spec: the largest $r$ for which the problem with every constraint tightened by $r$ is still
# feasible. The true value is $V = -r$ (`convergence.axis_truth`): $-0.1$ inside $T_2$, rising to 0
# at its faces.
#
# **The study.** The engine solves `spec(10)` once per grid and the 8 s question is read from it by
# the horizon identity above (at which $t$ is yours to work out). On each level $\Delta_k$, read
# the value at rest at heights $p_i$ in $T_2$
# (the lesson's: 4.55, 4.65, ..., 5.45 m, `convergence.HEIGHTS`) and take the largest error
# $$e_k = \max_i \big(V_{\Delta_k}(p_i) - V(p_i)\big).$$
# A conservative engine has $e_k \ge 0$ (its values above the truth). If $e(\Delta) \approx
# C\,\Delta^p$, then $\log e = \log C + p \log \Delta$: the levels lie on a line in log-log
# coordinates, and its slope $p$ is the scheme's **observed order**. Measured levels are not exactly
# on a line; the least-squares slope through all of them, with $x_k = \log \Delta_k$ and
# $y_k = \log e_k$, is
# $$p = \frac{\sum_k (x_k - \bar x)(y_k - \bar y)}{\sum_k (x_k - \bar x)^2}.$$
#
# **05.1 · The refinement study.** Write it: one solve per level, the errors, the slope. Your function
# is called on studies you do not see (other subsets and orders of the levels, other heights) and
# compared with the library's `convergence.axis_refinement`.

# %%
def refinement_study(levels, heights):
    """levels: (p_y cells n, v_y cells m) pairs, e.g. ((41, 21), (81, 41)); heights: rest heights in T2 (m).

    Each level is scenarios.either_or_vertical()'s spec(10) solved by reach.feasible_set on a grid of
    (n, m) points (accuracy="very_high", time_step=0.25, progress=False); tube.value(states, t) reads a tube.
    The question is the 8 s mission from rest at each height (truth: convergence.axis_truth(heights)).
    Return (worst, p): the largest value - truth per level (a 1-D array, in the order given) and the
    least-squares slope p of log(worst) against log(cell), a float."""
    raise NotImplementedError  # your few lines here


exercises.check("05.1", refinement_study)

# %% [markdown]
# **The library runs the study** (`convergence.axis_refinement`) at three levels, each halving the
# cell, with the scheme of the paper's figures (WENO5 with RK3), and the cell runs yours beside it.

# %%
study = convergence.axis_refinement()
print(study)
fig_refinement = plotting.draw_refinement(study)
plt.show()
try:
    worst, order = refinement_study(convergence.AXIS_LEVELS, convergence.HEIGHTS)
    print(f"yours: largest errors {np.round(worst, 4)}, order {order:.2f}; the library's: "
          f"{np.round(study.worst_errors, 4)}, {study.order():.2f}")
except NotImplementedError:
    print(f"observed order on the p_y axis: {study.order():.2f} (the library's; 05.1 is not written yet)")

# %% [markdown]
# **Reading it.** Every level's values lie above the truth (left): the engine is conservative at
# every level, and each refinement moves its values down towards the truth. On log-log axes (right)
# the largest error falls roughly along a line whose slope $p$ (printed) is closer to $1/2$ than to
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
# scheme. The sup norm is decided at the kinks: hence a measured slope of the order of the bound's
# $1/2$, not of the scheme's five.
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
# 1's $T = 8$ s spec on the paper grid (WENO5), then $T_2$ on three grids:

# %%
paper_points = reach.RESOLUTION["either_or"]["paper"]
grids = {"fast grid, ENO2": (reach.RESOLUTION["either_or"]["fast"], reach.ACCURACY["double_integrator"]["fast"]),
         "paper grid, WENO5": (paper_points, reach.ACCURACY["double_integrator"]["paper"]),
         "1.5 x the paper grid, WENO5": (tuple(int(1.5 * n) for n in paper_points),
                                         reach.ACCURACY["double_integrator"]["paper"])}
resolutions = {name: reach.resolution(sc1, sc1.spec(8), grid_points=points, accuracy=accuracy)
               for name, (points, accuracy) in grids.items()}
print(str(resolutions["paper grid, WENO5"]).splitlines()[0])  # its summary line; the T2 lines follow
for name, found in resolutions.items():
    print(f"{name} ({'x'.join(map(str, found.grid.points))} cells): "
          + "; ".join(span.line() for span in found.spans if span.name == "T2"))

# %% [markdown]
# At the paper grid $T_2$ spans 3 points in $p_x$, fewer than WENO5's 5: its values there may lie
# *below* the truth, and 'Reproduce the paper' shows from the stored 4-D solves that the paper grid's
# $T = 8$ s set keeps more of $T_2$ than a finer grid's, for that wrong reason. For a map of your
# own, ask `reach.resolution` before the first solve (a solve on an under-resolving grid says so).
#
# ## Exercises
#
# Replace `...` with your answer and run the cell; the check says whether it is right, with a hint
# if not (05.3 reads the study's stored levels; the others solve nothing).
#
# **05.2 · The doors' stage count.** Scenario 3 has three reach obligations: the untils $K_1$ and
# $K_2$, each with its door, and the goal. Hold each until's constraint in its own stage only (lesson
# 04's last section, `MRAOptions(until_scope="own")`): how many stage solves does its MRA need, the
# keep stage not counted? Derive it from lesson 04's lattice; the cell prints the engine's default
# programme (the doors held until each key) after the check.

# %%
answer = ...  # a number
exercises.check("05.2", answer)

# %%
sc3 = scenarios.get("door_key")
print(reach.programme(sc3, sc3.spec(20)))  # once you have answered 05.2: the programme it counts

# %% [markdown]
# **05.3 · What the order costs.** With the study's printed order $p$ and its largest error at 41
# cells, how many $p_y$ cells would bring the largest error under 0.01 m? (Assume the error stays on
# the line $e = C\,\Delta^p$.)

# %%
answer = ...  # a number of p_y cells
exercises.check("05.3", answer)

# %% [markdown]
# **05.4 · When one solve does not hold every horizon.** Take $\Diamond_{[0,4]} A \wedge
# \Diamond_{[0,T]} B$ on lesson 03's conflict toy, and its $T = 10$ s tube. Read at $t = 2$ s, that
# tube answers $\Diamond_{[0,a]} A \wedge \Diamond_{[0,8]} B$: for which $a$?

# %%
answer = ...  # a in seconds
exercises.check("05.4", answer)

# %% [markdown]
# **05.5 · Solved over half the horizon.** In scenario 1's programme at $T = 10$ s (printed at the
# top of the lesson), which stages are solved over $[5, 10]$ s only? And why is no value of theirs
# before 5 s ever read: (a) they are read only where a dwell ends, at $s + 5$ with $s \ge 0$, or by a
# stage solved over $[5, 10]$ itself; (b) the horizon identity reads them from the $T = 5$ s tube;
# (c) their targets are empty before 5 s?

# %%
answer = ...  # a pair: (a list of stage names, "a", "b" or "c")
exercises.check("05.5", answer)

# %%
print(reach.programme(sc1, sc1.spec(10)))  # once you have answered 05.5: the programme it asks about

# %% [markdown]
# ## Summary
#
# - The engine solves a mission as lesson 04's stage programme, each stage only over the times it is
#   read; a dwell's stage ends in the next stage's tube at the dwell's end.
# - For an end-anchored spec (every window $[0, T - c]$), $h_T(t, x) = h_{T'}(t + T' - T, x)$: one
#   solve at the longest horizon answers every shorter one; a window ending at a fixed time breaks it.
# - Where the grid resolves the map its error is conservative: a thin set (scenario 1 at $T = 8$ s)
#   can vanish on a coarse grid while the closed form keeps all of $T_2$ at rest.
# - Your refinement study: on scenario 1's $p_y$ axis the value approaches the closed form from
#   above, with an observed order near $1/2$, the classical bound of a monotone scheme for a
#   Lipschitz value with kinks; a high-order scheme does no better at a kink, and a centimetre of
#   accuracy costs thousands of cells per axis (exercise 05.3).
# - `reach.resolution` says before solving what a grid cannot resolve: a target narrower than the
#   stencil (values may lie below the truth: the paper grid's $T_2$ in $p_x$, which is why its
#   $T = 8$ s set keeps more of $T_2$ than a finer grid's) and a passage under 2 cells (it may close).
#
# ## Further reading
#
# - Chen, Tam, Livingston, Pavone (2018), *Signal temporal logic meets reachability* (WAFR): the STL
#   to BRT correspondence and the reach-avoid stages these programmes are made of.
# - Bansal, Chen, Herbert, Tomlin (2017), *Hamilton-Jacobi reachability: a brief overview and recent
#   advances*: the HJ-VI, maximal and minimal BRTs, and why grids scale exponentially with the state.
# - Mitchell (2007), *A toolbox of level set methods*, and Osher & Fedkiw (2003), *Level set methods
#   and dynamic implicit surfaces*: the schemes (ENO, WENO) behind hj-reachability and why a coarse
#   grid smears a thin set.
# - Crandall & Lions (1984), *Two approximations of solutions of Hamilton-Jacobi equations*, Math.
#   Comp. 43, and Souganidis (1985), J. Differential Equations 59: the $\Delta^{1/2}$ bound of
#   monotone schemes for Lipschitz viscosity solutions.
# - Osher & Shu (1991), *High-order essentially nonoscillatory schemes for Hamilton-Jacobi
#   equations*, SIAM J. Numer. Anal. 28: ENO and WENO for HJ, of high order where the value is smooth.
# - Bansal & Tomlin (2021), *DeepReach*: learning the value function instead of gridding it, the
#   idea notebook 06 builds on.

# %% [markdown]
# ## Reproduce the paper
#
# **Reproduces** the BRT zero levels (the black lines) of Fig. 1 centre (scenario 1, here at
# $T = 8, 9, 10$ s), Fig. 2 centre and right (scenario 2, $T = 10, 11$ s) and Fig. 3 right
# (scenario 3, $T = 20$ s), each on the $(p_x, p_y)$ slice at zero velocity. **Needs** jax +
# hj-reachability. **Takes** under a minute once the tubes are solved; the first run solves them
# (minutes, with progress bars).
#
# **Fidelities, grids, benchmarks.** `STLREACH_FIDELITY=fast` (the default) and `paper` solve the
# scenarios on the grids and schemes printed below (cold: 3-7 minutes on 2 cores at fast, most of an
# hour at paper; tubes are stored in `.stlreach_cache/` or `$STLREACH_CACHE_DIR` and re-read). The
# $p_y$ study and 05.1's cases use the paper's scheme and time step at both. `bench_convergence.py`
# stores the 4-D solves of the full map, printed below: the paper grid's $T = 8$ s set keeps more of
# $T_2$ than the finer grid's because inside $T_2$ (3 points in $p_x$, under WENO5's 5) the scheme
# overshoots, values fall *below* the truth and partly cancel the $p_y$ axis's conservative error;
# at 1.5 times finer every value is above the truth. The paper's figures keep their grid.
# `bench_dwell_crop.py`, `bench_reach.py` and `bench_stlpy.py` (a narrow passage, whose row is printed
# below) add rows to `paper_figures/REPORT.md`; notebook 08 saves scenarios 2 and 3's BRT figures.

# %%
full_map = convergence.benchmark_full_map()  # stored 4-D solves, coarse to fine
for level, name in zip(full_map, ("the paper grid", "1.5 x the paper grid")):
    print(f"4-D solve on {name} ({level.grid} points): {level.feasible} of {level.states} feasible, "
          f"value - truth {level.lowest:+.3f} to {level.worst:+.3f}")
if not full_map:
    print("no stored 4-D solves of the full map (run benchmarks/bench_convergence.py at the paper fidelity)")
for row in report.rows(meta.project_root() / "paper_figures"):
    if row["notebook"] == "bench_stlpy" and "NarrowPassage" in row["quantity"]:
        print(f"bench_stlpy: {row['quantity']}: {row['ours']} ({row['fidelity']}; {row['note'].split(';')[0]})")
print("fidelity:", fidelity(), "| cores:", os.cpu_count())
for name in ("either_or", "intersection", "door_key"):
    sc = scenarios.get(name)
    print(f"{name}: " + "; ".join(
        f"{fid} {reach.default_grid(sc, reach.RESOLUTION[name][fid]).describe()} grid points, "
        f"accuracy {reach.ACCURACY[sc.dynamics][fid]}" for fid in ("fast", "paper")))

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
if fractions1[8] == 0:
    report.add_row(NOTEBOOK, "Fig. 1 centre", "BRT at rest, T = 8 s", "non-empty (drawn)", "empty",
                   f"grid {tubes1[8].provenance.grid.describe()}: the true set is thin (the dwell ends near "
                   f"|v| = 1 at T2's edge) and the grid's conservative error ({tubes1[8].provenance.accuracy} "
                   f"scheme) is wider; the closed form keeps {int(np.sum(lattice_margin > 0))} of "
                   f"{lattice_margin.size} rest states of T2's lattice, so the true set is not empty")
all_fractions = [fractions1[9], fractions1[10], *fractions2.values(), *fractions3.values()]
assert all(0 < f < 1 for f in all_fractions), all_fractions  # non-empty and smaller than the map
assert fractions1[8] < 1
# grows with T (for horizons read from one tube: the value can only fall as the time left grows)
assert fractions1[8] <= fractions1[9] <= fractions1[10] and fractions2[10] <= fractions2[11]
for tubes in (tubes1, tubes2):  # a longer mission keeps every feasible state
    for small, large in zip(sorted(tubes), sorted(tubes)[1:]):
        assert np.mean((tubes[small].values[0] < 0) & ~(tubes[large].values[0] < 0)) < 0.001
# the refinement study: conservative at every level, the error falls with every refinement, at a rate
# of the order of the bound's 1/2
assert all(level.lowest > -0.005 for level in study.levels), [level.lowest for level in study.levels]
assert np.all(np.diff(study.worst_errors) < 0), study.worst_errors
assert 0.3 < study.order() < 0.75, study.order()  # closer to 1/2 than to 1
# reach.resolution: T2 under WENO5's stencil in p_x at the paper grid, resolved at 1.5x
assert paper_span["px"] < STENCIL_POINTS["very_high"] <= finer_span["px"], (paper_span, finer_span)
assert truth_kept == lattice_margin.size  # the closed form keeps every rest state of T2's lattice
if len(full_map) >= 2:  # the benchmark's counts, as the lesson explains them
    assert full_map[0].lowest < 0 < full_map[1].lowest and full_map[1].feasible <= full_map[0].feasible
print("reproduction checks passed")
