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
# # 03 · STL as sets, and the conflict example
#
# **You will learn**
# - how each STL operator becomes a set (eq. corresp): reach for $\Diamond$, reach-avoid for
#   $\mathcal U$, and the `keep` stage for $\square$, and how `reach.programme` compiles a spec into
#   these stages;
# - where the correspondence breaks: $\Diamond A \wedge \Diamond B$ is not the intersection of the
#   two BRTs (the paper's "example of conflict", section 3.2.1), measured against the true time to
#   visit both boxes, which you build yourself.
#
# **Builds on** lesson 02: the value function $h$ of a BRT, its sign, the reach-avoid and keep stages,
# and a grid's error of about a cell at the boundary.

# %%
import functools

import ipywidgets as W
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import closed_form, exercises, plotting, reach, report, scenarios, widgets
from stlreach_lite.exercises.conflict_example import PATHS_0302, paths_0302

NOTEBOOK = "03_conflict_example"

# %% [markdown]
# ## From STL to sets
#
# Lesson 02 built the value function of a BRT (eq. Bellman), negative exactly on the set, and the
# `keep` stage for staying in a set. With $\mathcal S_\phi$ the states from which $\phi$ can be
# satisfied, the paper's correspondence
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
for text in ("F[0,7] A", "G[0,7] !B & F[0,7] A"):
    print(reach.programme(toy, text).text(brief=True), end="\n\n")

# %% [markdown]
# Each indented line is a stage: a `keep` stage that stays in the map (and, for the $\square$, out of
# $B$) to the end, and a reach of $A$ under the same constraint, whose target is `A & keep(t)`:
# arriving in $A$ counts only where the state can still keep the constraint to the end. Lesson 04
# names the stages and chains them.
#
# ## Where the correspondence breaks: the conflict example
#
# The table says $\wedge$ is $\max$, and for predicates that is exact. For two *temporal*
# obligations it is not: $\Diamond_{[0,T]} A \wedge \Diamond_{[0,T]} B$ needs one trajectory that
# visits both, but $\max(h_{\Diamond A}, h_{\Diamond B})$ accepts a state if one trajectory reaches
# $A$ in time and *another* reaches $B$. To see how much it gets wrong we need the truth: the least
# time $\tau_{AB}(x)$ in which one trajectory from $x$ visits both boxes.
#
# ## Build it: the time to visit both boxes
#
# On the toy the truth has a closed form up to one minimum. Each axis moves at up to 1 m/s on its
# own, so going from $x$ to $y$ takes the slower axis's time, the $L_\infty$ distance
# $\|x - y\|_\infty = \max_i |x_i - y_i|$, and reaching a box takes $d_\infty(y, B) = \min_{z \in B}
# \|y - z\|_\infty = \max_i \max(lo_i - y_i,\ y_i - hi_i,\ 0)$ for the box's corners $lo, hi$. A
# trajectory that visits $A$ first enters it at some $y \in A$ and then goes on to $B$; the best
# one minimises over the entry point, and the better order wins:
#
# $$\tau_{AB}(x) = \min\Big(\min_{y \in A} \|x - y\|_\infty + d_\infty(y, B),\ \ \min_{y \in B}
# \|x - y\|_\infty + d_\infty(y, A)\Big).$$
#
# Visiting both within $T$ is $\tau_{AB}(x) \le T$. The intersection of the two BRTs checks instead
# $\max(d_\infty(x, A), d_\infty(x, B)) \le T$: each box on its own, the leg between them never
# counted.
#
# **03.1 · Build it.** Write $\tau_{AB}$, taking the minimum over a grid of entry points of the first
# box (21 x 21 of its points are enough: the check allows 0.1 s). The check compares it with the
# library's brute force (`closed_form.visit_both_time`, on a finer grid of entry points) on the toy
# and on boxes you do not see.

# %%
def visit_both_time(x, A, B):
    """x: states, shape (k, 2). A, B: boxes, with corners A.lo and A.hi (each (p_x, p_y)).
    Return shape (k,): the least time in which p' = u, |u_i| <= 1, visits both boxes from each state."""
    raise NotImplementedError  # your few lines here


exercises.check("03.1", visit_both_time)

# %% [markdown]
# From a few states of the toy, the library's $\tau_{AB}$ (what your function should return) against
# the time the intersection believes is enough:

# %%
A_box, B_box = toy.regions["A"], toy.regions["B"]
print(toy.spec_text(), "| A", A_box.extent, "| B", B_box.extent)
probes = np.array([[0.0, 0.0], [-1.0, 3.0], [0.0, 4.0]])
reach_each = np.maximum(*(closed_form.linf_distance_to_box(probes, box) for box in (A_box, B_box)))
for x, alone, both in zip(probes, reach_each, closed_form.visit_both_time(probes, A_box, B_box)):
    print(f"from {x}: each box alone within {alone:g} s, both in {both:g} s")

# %% [markdown]
# Between the boxes each is 2.5 s away, but visiting both takes 7.5 s: the 5 s between them count
# once the first is reached. The library's version runs on every point of the grid below, against
# the engine's BRTs of $\Diamond_{[0,T]} A$ and $\Diamond_{[0,T]} B$.

# %%
def conflict_sets(sc, T: float, in_A: np.ndarray, in_B: np.ndarray) -> dict:
    """The BRTs of F[0,T] A and F[0,T] B on sc's grid (given), the time each box alone needs (closed
    form), their intersection, the truth and the time visiting both needs."""
    grid = reach.default_grid(sc)
    states = grid.states()
    need = {f"need_{name}": closed_form.linf_distance_to_box(states, sc.regions[name]) for name in "AB"}
    return {"sc": sc, "grid": grid, "inside": sc.in_bounds(states), "T": T, "in_A": in_A, "in_B": in_B, **need,
            "intersection": in_A & in_B, "both_time": truth_time_on_grid(sc), "truth": truth_time_on_grid(sc) <= T}


@functools.cache
def truth_time_on_grid(sc) -> np.ndarray:
    """The truth on sc's grid: the time to visit both A and B from each state (21 x 21 entry points a box:
    within 0.05 s of the exact minimum, a quarter of the fast grid's 0.2 m cell at 1 m/s)."""
    states = reach.default_grid(sc).states()
    return closed_form.visit_both_time(states.reshape(-1, 2), sc.regions["A"], sc.regions["B"],
                                       samples=21).reshape(states.shape[:-1])


T0 = toy.default_T
toy_states = reach.default_grid(toy).states()
in_A, in_B = (reach.feasible_set(toy, f"F[0,{T0:g}] {name}", progress=False).contains(toy_states.reshape(-1, 2))
              .reshape(toy_states.shape[:-1]) for name in "AB")
sets = conflict_sets(toy, T0, in_A, in_B)
inside, truth, intersection = sets["inside"], sets["truth"], sets["intersection"]
comparison = reach.compare_sets(intersection, truth, inside, margin_cells=1)
print("intersection of the two BRTs:", comparison.describe())


# %% [markdown]
# The comparison counts a wrong state as "far" when it lies more than `margin_cells` from the true
# boundary: one reach solve moves a boundary by about a cell (lesson 02's scheme study), and an
# intersection of two such sets by no more.

# %%
def draw_conflict(sets: dict):
    """Three panels: each BRT (filled, at the slider's T) with the lines where its edge is for other
    horizons, and the intersection against the truth (filled) with the time visiting both needs."""
    sc, T, inside = sets["sc"], sets["T"], sets["inside"]
    ax_x, ax_y = sets["grid"].axes()
    wrong = sets["intersection"] & ~sets["truth"] & inside
    fig, axes = plt.subplots(1, 3, figsize=(16, 6.0))
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.08, top=0.8, wspace=0.2)

    def whole(mask):
        return ": all of the map" if mask[inside].all() else ""

    def filled(ax, mask, color):
        ax.contourf(ax_x, ax_y, mask.T.astype(float), levels=[0.5, 1.5], colors=[color], alpha=0.25)
        ax.contour(ax_x, ax_y, mask.T.astype(float), levels=[0.5], colors=color, linewidths=1.5)

    def time_lines(ax, field, levels, color, labelled):
        lines = ax.contour(ax_x, ax_y, field.T, levels=levels, colors=color, linewidths=0.8)
        ax.clabel(lines, levels=labelled, fmt="%g s", fontsize=9, inline_spacing=8)

    for ax, name in zip(axes[:2], ("A", "B")):
        mask = sets[f"in_{name}"]
        filled(ax, mask, "tab:blue")
        time_lines(ax, sets[f"need_{name}"], np.arange(1.0, 12.0), "0.25", np.arange(1.0, 12.0, 2.0))  # T = 1, 2, ... s
        plotting.draw_map(sc, ax, label_size=14)
        ax.set_title(f"BRT of F[0,{T:g}] {name} (blue){whole(mask)}\nlines: the time to reach {name} alone",
                     fontsize=11)
    ax = axes[2]
    filled(ax, sets["truth"], "tab:green")
    ax.contour(ax_x, ax_y, sets["intersection"].T.astype(float), levels=[0.5], colors="k", linestyles="--")
    time_lines(ax, sets["both_time"], np.arange(5.0, 16.0), "darkgreen", np.arange(5.0, 10.0))  # every level to 9 s
    ii, jj = np.nonzero(wrong)
    ax.plot(ax_x[ii], ax_y[jj], "x", color="tab:red", ms=3, alpha=0.7)
    plotting.draw_map(sc, ax, label_size=14)
    ax.set_title(f"truth (green){whole(sets['truth'])}; lines: the time to visit both, 1 s apart\n"
                 f"intersection (dashed){whole(sets['intersection'])}\n"
                 f"red x: {wrong.sum()} states wrongly feasible ({wrong.sum() / inside.sum():.1%})", fontsize=11)
    fig.suptitle(f"F[0,{T:g}] A & F[0,{T:g}] B on the toy, B centred at x = {sc.regions['B'].center[0]:g} m",
                 fontsize=13)
    return fig


fig_conflict = draw_conflict(sets)
plt.show()

# %% [markdown]
# Each target alone is reachable from most of the map within $T$ (its edge moves out 1 m per second
# of $T$, the toy's top speed), so the intersection accepts nearly everything between the two boxes.
# But visiting both costs at least the 5 s between them plus the way to the nearer one: only a band
# around each box is truly feasible. The red crosses are states the intersection wrongly calls
# feasible. The intersection itself can only over-approximate; it rejects none wrongly here (false
# infeasible 0 above), and on a grid any it did would lie within a cell of the boundary (lesson 02).
# Lesson 04 shows a fix that agrees with the truth.

# %% [markdown]
# ## Move B, change T
#
# One 12 s tube of $\Diamond_{[0,12]} A$, read at $t = 12 - T$, is the BRT of $\Diamond_{[0,T]} A$
# for every $T \le 12$ s (lesson 05 derives why). One such tube for $A$, and one for $B$ at each place
# the slider can put it (`widgets.HorizonTubes`), serve every slider position: the figure redraws
# when you release a slider without solving anything.

# %%
SLIDER_T = np.arange(4.0, 12.5, 1.0)  # the T slider's values [s]
SLIDER_B = np.arange(-3.0, 4.25, 0.5)  # where its other slider puts B's centre x [m]
B0 = toy.regions["B"].center[0]


def with_b_at(b_center: float):
    """The toy with B centred at x = b_center: a new scenario (toy itself never changes)."""
    return toy.moved({"B": (b_center - B0, 0.0)})


def tube_key(name: str, b_center: float):
    return "A" if name == "A" else ("B", b_center)  # A's tube is the same wherever B is


long_tubes = widgets.HorizonTubes({"A": (toy, "A")} | {("B", b): (with_b_at(b), "B") for b in SLIDER_B},
                                  longest=float(SLIDER_T.max()), time_step=1.0)  # T steps by whole seconds


def draw_for(T=T0, b_center=B0):
    sc = with_b_at(b_center)
    flat = reach.default_grid(sc).states().reshape(-1, 2)
    in_A, in_B = (long_tubes.brt(tube_key(name, b_center), T, flat).reshape(toy_states.shape[:-1]) for name in "AB")
    sets_now = conflict_sets(sc, T, in_A, in_B)
    widgets.show_png(draw_conflict(sets_now))  # one PNG: half the time of plt.show()'s two passes
    return reach.compare_sets(sets_now["intersection"], sets_now["truth"], sets_now["inside"], margin_cells=1)


conflict_view = widgets.live(
    draw_for,
    T=W.FloatSlider(value=T0, min=SLIDER_T.min(), max=SLIDER_T.max(), step=1.0, description="T [s]",
                    continuous_update=False),
    b_center=W.FloatSlider(value=B0, min=SLIDER_B.min(), max=SLIDER_B.max(), step=0.5, description="B centre x",
                           continuous_update=False),
)
conflict_view

# %% [markdown]
# ## Exercises
#
# Each exercise ends in a cell with `answer = ...`: replace the `...` with your answer and run the
# cell; the check says whether it is right, and if not, gives a hint.

# %% [markdown]
# **03.2 · An until in words, and on paths.** On the toy, write "reach $A$ within 7 s, and keep out
# of $B$ until then" in the package's syntax (notebook 01), and say which of the three paths drawn
# below satisfy it. Decide from the picture, not with `stl.robustness`.

# %%
fig_paths, ax = plt.subplots(figsize=(5.5, 4.6))
plotting.draw_map(toy, ax, label_size=12)
for (name, path), (what, *_) in zip(paths_0302().items(), PATHS_0302.values()):
    ax.plot(path[:, 0], path[:, 1], ".-", ms=5, label=f"{name}: {what}")
    ax.annotate(name, path[0], xytext=(0, 6), textcoords="offset points", ha="center", fontsize=10)
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=9)
ax.set_title("three paths, one dot every 0.5 s")
plt.show()

# %%
answer = ...  # (a spec text, a set of path names), e.g. ("F[0,7] A", {"P1"})
exercises.check("03.2", answer)

# %% [markdown]
# **03.3 · Long enough for anything?** From which horizon $T$ on (to 0.1 s) can *every* state of the
# toy's map visit both $A$ and $B$? Work it out from the geometry first (find the worst state), then
# check it with your `visit_both_time` of 03.1 on points of the map. The T slider steps by 1 s, so
# it only brackets the answer: red crosses at the whole second below it, none at the one above.

# %%
answer = ...  # seconds
exercises.check("03.3", answer)

# %% [markdown]
# **03.4 · When the error vanishes.** Put $B$ at $x = 0$ ("B centre x" at 0). From which horizon $T$
# on (to 0.1 s) does the intersection wrongly accept no state? It is not the horizon at which the
# whole map becomes feasible: find the states that can reach each box in time but not both. The T
# slider brackets your answer between two whole seconds.

# %%
answer = ...  # seconds
exercises.check("03.4", answer)

# %% [markdown]
# ## Summary
#
# - STL maps to sets: predicates to signed distances, $\wedge$/$\vee$ to $\max$/$\min$, until and
#   eventually to reach-avoid BRTs, always to the `keep` stage (the complement of a minimal BRT).
# - For two temporal obligations $\wedge$ is not $\max$: the intersection checks each box on its own,
#   $\max(d_\infty(x, A), d_\infty(x, B)) \le T$, while one trajectory needs $\tau_{AB}(x) \le T$,
#   the leg between the boxes included (you built $\tau_{AB}$ in 03.1). Multiple reach-avoid
#   (lesson 04) fixes it.
#
# ## Further reading
#
# - M. Chen, Q. Tam, S. Livingston, M. Pavone, "Signal temporal logic meets reachability: connections
#   and applications", WAFR 2018 (the STL-to-BRT correspondence used here, and the conflict).
# - J. Fisac, M. Chen, C. Tomlin, S. Sastry, "Reach-avoid problems with time-varying dynamics,
#   targets and constraints", HSCC 2015 (the reach-avoid value behind until).
#
# ## Reproduce the paper
#
# This lesson reproduces the conflict example of section 3.2.1, with the intersection's error
# counted. It needs jax + hj-reachability, numpy, matplotlib and ipywidgets, and takes under half
# a minute at the fast fidelity once its tubes are stored (measured with nbmake); the first run
# solves the slider section's tubes once, with a progress bar.
#
# The conflict example's figure and its numbers go to `paper_figures/<fidelity>/` and to a row of
# `paper_figures/REPORT.md`; the cell below also checks that the lesson's claims hold on this run,
# among them that multiple reach-avoid (lesson 04) matches the truth where the intersection does not.
#
# **Fidelity.** `STLREACH_FIDELITY=fast` (the default) and `paper` differ here in one place: the
# conflict toy is solved on 105 x 105 points instead of 55 x 55.
#
# **Cache.** Tubes are stored on disk (`.stlreach_cache/`, or `$STLREACH_CACHE_DIR`) under a key of
# everything that made them, so a re-run reads them. The slider section's 16 tubes of 12 s (one
# snapshot stored a second, as the T slider steps) are solved the first time the lesson runs (its
# progress bar) and not kept in memory; after that, every slider position is a read of two of them
# from the disk, the last few kept in memory (the engine itself reads a shorter horizon from a longer
# tube it has solved before).

# %%
report.save_figure(fig_conflict, "03_conflict_example")
wrong_share = comparison.false_feasible / comparison.points
report.add_row(NOTEBOOK, "Sec. 3.2.1 conflict example", "states wrongly feasible under max(h_FA, h_FB)",
               "some (illustration only)", f"{comparison.false_feasible} of {comparison.points} ({wrong_share:.1%})",
               f"single integrator toy, T = {T0:g} s; truth by brute force over orders and entry points")
mra_set = reach.feasible_set(toy, toy.spec(T0), progress=False).contains(sets["grid"].states().reshape(-1, 2))
mra_comparison = reach.compare_sets(mra_set.reshape(inside.shape), truth, inside, margin_cells=2)  # two chained stages
assert mra_comparison.far_false_feasible == 0 and mra_comparison.far_false_infeasible == 0  # MRA fixes it
assert comparison.far_false_feasible > 0.05 * comparison.points  # the intersection over-approximates
assert comparison.far_false_infeasible == 0  # and never under-approximates (beyond one cell)
assert conflict_view.first_result.far_false_infeasible == 0  # the slider's function, called directly by live
# the slider's BRTs, read from the 12 s tubes at t = 12 - T, are the engine's answer for F[0,T]
for name, engine_brt in (("A", in_A), ("B", in_B)):
    slider_brt = long_tubes.brt(tube_key(name, B0), T0, toy_states.reshape(-1, 2)).reshape(inside.shape)
    assert np.array_equal(slider_brt, engine_brt), name
