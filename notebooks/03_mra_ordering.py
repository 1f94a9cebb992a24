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
# # 03 · Multiple reach-avoid: orderings, time coupling, one stage per subset
#
# **You will learn** how multiple reach-avoid turns a conjunction of reach obligations into a
# sequence of reach-avoid problems, one per ordering, solved backward; why the next stage must be
# read at the *same* time (the paper's step 2); and which parts of the engine go beyond the paper.
#
# **Reproduces** the MRA construction of section 3.2.1 ("Accommodating MRA problem"): for every
# ordering of the reach obligations, solve the last stage, make it part of the previous stage's
# target, and so on backward; the union over orderings is the feasible set. The paper's step 2
# reads the next stage's *tube* at the time of arrival (the time budget is shared); beyond the
# paper, and the default here: a dwell ends in the next tube at the end of the dwell, an until's
# constraint holds in every stage up to its own target, and orderings with the same remaining
# obligations share a tube.
#
# **Needs** jax + hj-reachability. **Takes** 1-2 minutes at `STLREACH_FIDELITY=fast` and at
# `paper` (the examples are 2D single integrators, $\dot p = u$, $|u_i| \le 1$, where the truth is a
# brute-force minimum over orders and entry points).

# %%
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import closed_form, mra, plotting, reach, report, scenarios
from stlreach_lite.regions import Box
from stlreach_lite.scenarios import Scenario

NOTEBOOK = "03_mra_ordering"
toy = scenarios.get("conflict")


def plane(sc: Scenario, values: np.ndarray):
    grid = reach.default_grid(sc)
    ax_x, ax_y = grid.axes()
    return reach.TubeSlice(ax_x, ax_y, values.T, "px", "py")


# %% [markdown]
# ## Orderings and their union on the conflict toy
#
# $\Diamond_{[0,7]} A \wedge \Diamond_{[0,7]} B$: two orderings. Each is two stage solves (visit the
# second target, then the first with the second's tube as part of its target); the union is the MRA
# set, compared with the brute-force truth.

# %%
T = toy.default_T
full = reach.feasible_set(toy, toy.spec(T), mra_options=reach.MRAOptions(share_suffixes=False), progress=False)
print(full.describe())
grid = reach.default_grid(toy)
states = grid.states()
inside = toy.in_bounds(states)
truth = (closed_form.visit_both_time(states.reshape(-1, 2), toy.regions["A"], toy.regions["B"]) <= T)
truth = truth.reshape(inside.shape)
union = full.values[0] < 0
vs_truth = reach.compare_sets(union, truth, inside, margin_cells=2)
print("MRA against the truth:", vs_truth.summary())

fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
for ax, (name, value) in zip(axes, full.parts.items()):
    plotting.draw_map(toy, ax)
    plotting.draw_zero_level(ax, plane(toy, value), fill=True, colors="tab:blue")
    ax.set_title(name.replace("order ", "ordering: "))
plotting.draw_map(toy, axes[2])
axes[2].contourf(grid.axes()[0], grid.axes()[1], truth.T.astype(float), levels=[0.5, 1.5], colors=["tab:green"],
                 alpha=0.3)
plotting.draw_zero_level(axes[2], full.slice(), label="MRA (union)")
axes[2].set_title("union of the orderings (black) vs truth (green)")
axes[2].legend(loc="lower right", fontsize=8)
fig.tight_layout()
report.save_figure(fig, "03_mra_orderings")
plt.show()

# %% [markdown]
# ## Time coupling: the next stage's tube at the arrival time
#
# The paper's step 2 writes $\bar h_{T}(t, x) = \max(h_T, h_R)(t, x)$: the previous stage's target
# at time $t$ is intersected with the next stage's tube *at the same time* $t$, so the obligations
# share the time budget. A tempting simplification reads the next stage's set at time 0 instead
# (`reach.TIME_INVARIANT_MRA`): a state may then reach $A$ after 4 s and still be counted as able to
# reach $B$ "within 7 s" from there, although only 3 s are left.

# %%
invariant = reach.feasible_set(toy, toy.spec(T), mra_options=reach.TIME_INVARIANT_MRA, progress=False)
coupled = reach.feasible_set(toy, toy.spec(T), progress=False)
invariant_set, coupled_set = invariant.values[0] < 0, coupled.values[0] < 0
only_invariant = invariant_set & ~coupled_set & inside
print(f"time-invariant: {invariant_set[inside].sum()} feasible points, time-coupled: {coupled_set[inside].sum()}; "
      f"{only_invariant.sum()} points only the time-invariant variant accepts, of which "
      f"{(only_invariant & ~truth).sum()} are truly infeasible")
fig, ax = plt.subplots(figsize=(5.5, 5))
plotting.draw_map(toy, ax)
plotting.draw_zero_level(ax, invariant.slice(), label="time-invariant", colors="tab:red", linestyles="--")
plotting.draw_zero_level(ax, coupled.slice(), label="time-coupled", colors="k")
ii, jj = np.nonzero(only_invariant)
ax.plot(grid.axes()[0][ii], grid.axes()[1][jj], "x", color="tab:red", ms=3)
ax.legend(loc="lower right", fontsize=8)
ax.set_title("states only the time-invariant variant accepts (x)")
report.save_figure(fig, "03_paper_vs_time_coupled")
plt.show()

# %% [markdown]
# The time-invariant variant here accepts almost everything from which each target can be reached
# on its own: the second leg is checked against the full 7 s again. Time coupling, as the paper
# writes it, is not a detail.
#
# ## An until holds until its own target
#
# $(\neg D\ \mathcal{U}_{[0,12]}\ K) \wedge \Diamond_{[0,12]} B$ with a wall $D$ between the start
# (left) and both $K$ and $B$ (right): $K$ must come before any crossing of $D$, so nothing left of
# the wall is feasible. Pairing the until's constraint with its own stage only (as the paper's
# algorithm does) lets the ordering $B, K$ cross $D$ on the way to $B$. The door puzzle (scenario
# 3, notebook 04) has the same structure: going for $K_1$ must keep out of both doors.

# %%
walled = toy.with_regions({"D": Box.from_extent(-1, 0, -5, 5), "K": Box.from_extent(3, 4, 2, 3),
                          "B": Box.from_extent(3, 4, -3, -2)})
until_spec = "(!D U[0,12] K) & F[0,12] B"
pending = reach.feasible_set(walled, until_spec, progress=False)
own = reach.feasible_set(walled, until_spec, mra_options=reach.MRAOptions(until_scope="own"), progress=False)
left_of_wall = (states[..., 0] < -1) & inside
wrong_left = (own.values[0] < 0) & left_of_wall
print(f"left of the wall: {(pending.values[0] < 0)[left_of_wall].sum()} feasible with the until held until K, "
      f"{wrong_left.sum()} with it held in its own stage only")
fig, ax = plt.subplots(figsize=(5.5, 5))
plotting.draw_map(walled, ax)
plotting.draw_zero_level(ax, own.slice(), label="until in its own stage only", colors="tab:red", linestyles="--")
plotting.draw_zero_level(ax, pending.slice(), label="until held until K", colors="k")
ax.legend(loc="lower left", fontsize=8)
report.save_figure(fig, "03_until_scope")
plt.show()

# %% [markdown]
# ## Solve counts: full enumeration, suffix sharing, one stage per subset
#
# Three obligations, six orderings. Solving each ordering on its own takes $3! \cdot 3 = 18$ stage
# solves. Orderings with the same obligations still to do share one tube $W_S$ (suffix sharing):
# one stage per obligation and subset, $3 \cdot 2^2 = 12$. And when the stages of a subset $S$ share
# their constraint $C_S$ (here the state bounds), their union is a single reach-avoid problem:
# since $\max(\min_i a_i, c) = \min_i \max(a_i, c)$ and minima commute in the Bellman equation,
#
# $$W_S = \min_{i \in S} \mathrm{RA}\big(\max(h_i, W_{S \setminus i}),\ C_S\big)
#       = \mathrm{RA}\big(\min_{i \in S} \max(h_i, W_{S \setminus i}),\ C_S\big),$$
#
# one stage per non-empty subset, $2^3 - 1 = 7$ (the engine's default). In exact arithmetic all three
# give the same set; on a grid each stage adds the scheme's dissipation at the boundary, so we check
# both against the brute-force truth (`closed_form.visit_all_time`: dynamic programming over entry
# points of the boxes, best order).
#
# `reach.programme` shows the stage problems before anything is solved: one line per stage, with
# the obligations it can reach first (the `min` of their targets), the tubes they end in (`W{2,3}` is
# "B and C still to do"), and the time span it is solved over. `W{1,2,3}` is the result.

# %%
three = toy.with_regions({"A": Box.from_extent(-4, -3, 2, 3), "B": Box.from_extent(2.5, 3.5, 2, 3),
                         "C": Box.from_extent(-0.5, 0.5, -4, -3)})
spec3 = "F[0,12] A & F[0,12] B & F[0,12] C"
print(reach.programme(three, spec3))
shared = reach.feasible_set(three, spec3, progress=False)
enumerated = reach.feasible_set(three, spec3, mra_options=reach.MRAOptions(share_suffixes=False), progress=False)
counts = {n: (mra.solves_with_sharing(n, one_per_subset=True), mra.solves_with_sharing(n),
             mra.solves_full_enumeration(n)) for n in range(1, 6)}
print("stage solves (one per subset, one per obligation and subset, full enumeration):", counts)
print("measured:", shared.provenance.mra[0].stage_solves, "vs", enumerated.provenance.mra[0].stage_solves)
truth3 = closed_form.visit_all_time(states.reshape(-1, 2), list(three.regions.values())).reshape(inside.shape) <= 12
vs_truth3 = {label: reach.compare_sets(tube.values[0] < 0, truth3, inside, margin_cells=1)
             for label, tube in (("one stage per subset", shared), ("full enumeration", enumerated))}
for label, result in vs_truth3.items():
    print(f"{label}: {result.summary()}")

# %% [markdown]
# ## What is the paper's, and what goes beyond it
#
# **The paper's algorithm** is the time-coupled composition of step 2,
# $\bar h_T(t, x) = \max(h_T, h_R)(t, x)$: every stage's target meets the next stage's tube at the
# same time $t$. That is the engine's default. The variant that reads the next stage's set at time 0
# (`reach.TIME_INVARIANT_MRA`, above) is a simplification, not the paper's.
#
# **Beyond the paper**, each measured on the three scenarios by `benchmarks/bench_extensions.py`
# (its rows are in `paper_figures/REPORT.md`, with the fidelity they were made at):
#
# - *An until's constraint held in every stage up to its own target* (`until_scope="pending"`): a
#   later stage cannot cross a door that is still closed (the wall toy above: the paper's scope
#   accepts states left of the wall). Effect on scenario 2 at $T = 10$ s and scenario 3 at
#   $T = 20$ s: none; the orderings that would cross a closed door there run out of time anyway.
# - *A dwell $\Diamond_{[0,a]}\Box_{[0,b]}$ ends in the next stage's tube at its end* $s + b$: the next
#   obligation's time budget starts when the dwell ends. Scenario 1 only; it is part of the time
#   coupling (there is no switch to measure it apart).
# - *Suffix sharing* (`share_suffixes`) and *one stage per subset*: one tube per set of remaining
#   obligations, solved as one reach-avoid problem when its stages share their constraint. The same
#   sets in exact arithmetic; 7 stage solves instead of 18 for scenario 3 (12 with a stage per
#   obligation, which `until_scope="own"` needs, since there the stages' constraints differ).

# %% [markdown]
# ## Exercises
#
# 1. **Count the stages.** How many stage solves does a conjunction of 4 reach obligations need with
#    one stage per subset, with one per obligation and subset, and by full enumeration? Check with
#    `mra.solves_with_sharing(4, one_per_subset=True)`, `mra.solves_with_sharing(4)` and
#    `mra.solves_full_enumeration(4)`.
# 2. **Read a programme.** `print(reach.programme(toy, "F[0,7] A & F[0,7] B"))`: which stage's tube is
#    the result, and which tubes does the stage `W{1,2}` end in? Print it again with
#    `reach.MRAOptions(until_scope="own")`: why does it have one more stage?
# 3. **Time coupling by hand.** From the conflict toy's set, pick a state that only the
#    time-invariant variant accepts (`only_invariant`). Compute the time to visit $A$ then $B$ with
#    `closed_form.visit_in_order` and compare it with $T$.
#
# <details><summary>Checks</summary>
#
# 1. $2^4 - 1 = 15$ with one stage per subset, $4 \cdot 2^3 = 32$ with one per obligation and subset,
#    $4! \cdot 4 = 96$ by full enumeration.
# 2. The result is `W{1,2}`: reach $A$ and end in `W{2}` (the tube of "$B$ still to do"), or reach $B$
#    and end in `W{1}`. With `until_scope="own"` each stage's constraint holds only the until of its own
#    obligation, so the two stages of `{1, 2}` differ: `o1|W{1,2}` and `o2|W{1,2}` and their union
#    (here, without untils, they happen to agree: the option decides the structure).
# 3. Longer than $T$ in both orders: the variant checks each leg against the full $T$, so the second
#    leg gets time the first one already used.
#
# </details>

# %% [markdown]
# ## Reproduction check

# %%
report.add_row(NOTEBOOK, "Sec. 3.2.1 MRA", "conflict toy: MRA vs brute-force truth",
               "MRA is exact (claim)", vs_truth.summary().split(";")[0] + f"; worst {vs_truth.worst_cells} cells",
               "disagreements only at the boundary, where hj's dissipation rounds kinks")
report.add_row(NOTEBOOK, "Sec. 3.2.1 MRA", "time-invariant variant vs time-coupled (feasible points)",
               "-", f"{invariant_set[inside].sum()} vs {coupled_set[inside].sum()}",
               "the paper's step 2 is time-coupled; the variant reading the next set at time 0 over-approximates")
report.add_row(NOTEBOOK, "Sec. 3.2.1 MRA", "stage solves for 3 obligations, sharing vs enumeration", "-",
               f"{shared.provenance.mra[0].stage_solves} vs {enumerated.provenance.mra[0].stage_solves}", "")
assert vs_truth.far_false_feasible == 0 and vs_truth.far_false_infeasible == 0
assert only_invariant.sum() > 0 and not np.any(coupled_set & ~invariant_set & inside)
assert (pending.values[0] < 0)[left_of_wall].sum() == 0 and wrong_left.sum() > 0
assert shared.provenance.mra[0].stage_solves == 7 and enumerated.provenance.mra[0].stage_solves == 18
assert all(result.far_false_feasible == 0 for result in vs_truth3.values())
