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
# # 04 · Multiple reach-avoid: orderings, time coupling, one stage per subset
#
# **You will learn** how multiple reach-avoid (MRA) turns a conjunction of reach obligations into a
# sequence of reach-avoid problems, one per ordering, solved backward, by composing two orderings
# and their union yourself from the stages' tubes; why the next stage must be read at the *same*
# time (the paper's step 2); how orderings share their work on the lattice of obligations still to
# do; and which parts of the engine go beyond the paper.
#
# **Builds on** lesson 02's value functions and BRTs and lesson 03's STL-to-set correspondence, its
# conflict example and the time to visit both boxes, $\tau_{AB}$, the truth on the 2-D single
# integrator $\dot p = u$, $|u_i| \le 1$.

# %%
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import closed_form, exercises, meta, mra, mra_pieces, plotting, reach, report, scenarios
from stlreach_lite.regions import Box
from stlreach_lite.scenarios import Scenario

NOTEBOOK = "04_mra_ordering"
toy = scenarios.get("conflict")


def plane(sc: Scenario, values: np.ndarray):
    """A value array on the scenario's default grid as a ``(p_x, p_y)`` slice for plotting."""
    grid = reach.default_grid(sc)
    ax_x, ax_y = grid.axes()
    return reach.TubeSlice(ax_x, ax_y, values.T, "px", "py")


# %% [markdown]
# ## Why one BRT per obligation is not enough
#
# Notebook 03 turned each STL operator into a set: $\Diamond_{[0,T]} A$ is the backward reachable
# tube (BRT) of $A$, and a conjunction is the intersection, $h_{\phi_1 \wedge \phi_2} =
# \max(h_{\phi_1}, h_{\phi_2})$. For $\Diamond_{[0,T]} A \wedge \Diamond_{[0,T]} B$ that
# intersection is only an over-approximation: it asks that $A$ be reachable within $T$ and that $B$
# be reachable within $T$, each on its own, while the specification asks for one trajectory that
# visits both. The paper's fix is MRA: fix an order of the visits, solve the *last* visit first, make
# its tube part of the previous visit's target, and take the union over the orders.
#
# ## Build it: two orderings and their union
#
# For $\Diamond_{[0,T]} A \wedge \Diamond_{[0,T]} B$ and the ordering "$A$, then $B$", the paper's
# steps (section 3.2.1) are:
#
# 1. solve the last stage: $W_B(t, x)$, the tube of reaching $B$ by $T$ (negative where, at time
#    $t$, $B$ can still be reached in the $T - t$ seconds left);
# 2. make it part of the first stage's target *at the same time*,
#    $\bar h_A(t, x) = \max(h_A, W_B)(t, x)$: arriving in $A$ at time $t$ counts only where $B$ can
#    still be reached from there in the time left; then solve the first stage, reaching
#    $\{\bar h_A(s, \cdot) < 0\}$ at some $s \in [t, T]$.
#
# The same for "$B$, then $A$" with $\max(h_B, W_A)$, and the feasible set is the union over the two
# orderings, the pointwise $\min$ of their values. Why the union is exact, not only sufficient: a
# trajectory that meets the spec visits $A$ and $B$, one of them first; say $A$, at time $t$. From
# there it still reaches $B$ by $T$, so $W_B(t, x(t)) < 0$ and $x(t)$ lies in $\{\bar h_A(t, \cdot) <
# 0\}$: the start is in ordering "$A$, then $B$"'s set. Conversely, a start in that set has a path into
# $A$ at some $t$ with $W_B(t, \cdot) < 0$ there, and by the dynamic programming principle it can go on
# to $B$ in time. Reading $W_B$ at time 0 instead would give the second leg the whole $T$ again.
#
# Below are the pieces, computed by the engine for the conflict toy on a small grid (0.4 m cells):
# the targets' values $h_A, h_B$, the tubes $W_A, W_B$ (each
# obligation alone), and `reach`, the engine's solver of one reach stage for a target given at every
# stored time. The figure shows what step 2 reads: $W_B$'s zero level at a few times, shrinking
# toward $B$ as the time left runs out.

# %%
pieces = mra_pieces.two_obligations(toy)
h_A, h_B, W_A, W_B, reach_stage = pieces.arguments()
print(f"h_A, h_B: {h_A.shape} grid points; W_A, W_B: {W_A.shape}, at {len(pieces.times)} stored times "
      f"from 0 to {pieces.times[-1]:g} s; {reach_stage}")
fig_pieces, ax = plt.subplots(figsize=(6, 5.2))
plotting.draw_map(toy, ax)
x_axis, y_axis = pieces.axes
for t_read, colour in zip((0.0, 1.0, 3.0, 5.0), ("tab:blue", "tab:green", "tab:orange", "tab:red")):
    k = int(np.argmin(np.abs(pieces.times - t_read)))
    level = ax.contour(x_axis, y_axis, W_B[k].T, levels=[0.0], colors=colour, linewidths=1.6)
    ax.clabel(level, fmt={0.0: f"t = {pieces.times[k]:g} s"}, fontsize=9)
ax.set_title("$W_B(t) = 0$: on B's side of each line, B can\nstill be reached by T = 7 s from time t")
plt.show()

# %% [markdown]
# At $t = 0$ the whole of $A$ is on $B$'s side of the line (7 s leave plenty for the leg from $A$
# to $B$); as $t$ grows the line moves toward $B$, and once it has passed $A$'s right face no state
# of $A$ counts. So the target of "$A$, then $B$" shrinks as the arrival time grows and is empty
# after some time (exercise 04.4 asks when): that is what reading $W_B$ at the same time $t$ means.
#
# **04.1 · The union over orderings.** Write the MRA value at $t = 0$ from these pieces: both
# orderings composed as in step 2 and solved with `reach`, then their union. The check runs your
# function on maps you do not see (two boxes elsewhere, other $T$) and compares it with the engine
# with every ordering solved on its own, on the same grid. To try it on the toy first:
# `union_over_orderings(*pieces.arguments())` against
# `pieces.union`.

# %%
def union_over_orderings(h_A, h_B, W_A, W_B, reach):
    """h_A, h_B: the targets' values on the grid, shape (n_x, n_y), negative inside.
    W_A, W_B: the tubes of the stage with only A (only B) left, shape (K, n_x, n_y), one row per
    stored time: W_B[k] < 0 where B can still be reached by T from time pieces.times[k].
    reach(target): the tube, shape (K, n_x, n_y), of reaching {target < 0}, for a target given at every
    stored time, shape (K, n_x, n_y) (or one that does not change, shape (n_x, n_y)).
    Return the MRA value at t = 0, shape (n_x, n_y): negative where A and B can both be visited by T."""
    raise NotImplementedError  # your few lines here


exercises.check("04.1", union_over_orderings)

# %% [markdown]
# The engine's full enumeration solves exactly these stages: the last stage of each ordering, then
# the first with its time-coupled target, then the `min`. Its default, one tube per subset of
# obligations still to do (below), solves one stage fewer and gets the same set in exact arithmetic
# (the `min` over orderings commutes with the reach); on the grid it keeps a little more (below).
# Next, the engine on the lesson's grid, against the brute-force truth.
#
# ## Orderings and their union on the conflict toy
#
# $\Diamond_{[0,7]} A \wedge \Diamond_{[0,7]} B$ on the lesson's grid: two orderings. Each is two
# stage solves (visit the second target, then the first with the second's tube as part of its
# target); the union is the MRA set, compared with the brute-force truth
# $\tau_{AB} \le T$ (`closed_form.visit_both_time`, lesson 03's exercise 03.1).
#
# A grid cannot decide a state within a cell or so of the true boundary: each stage's front is the
# grid's to about a cell (notebook 02), and here a state's fate is decided by a chain of two stages.
# So a disagreement with the truth within **2 cells** of the true boundary (`margin_cells=2`) counts
# as the grid's; one farther away would be an error of the method. Below, with three obligations, a
# chain of three stages, the margin is 3 cells for the same reason.

# %%
T = toy.default_T
ENTRY_SAMPLES = 21  # entry points per side of a box for the truth, 5 cm apart: finer ones change no point of it
full = reach.feasible_set(toy, toy.spec(T), mra_options=reach.MRAOptions(share_suffixes=False))
print(full.describe())
grid = reach.default_grid(toy)
states = grid.states()
inside = toy.in_bounds(states)
truth = closed_form.visit_both_time(states.reshape(-1, 2), toy.regions["A"], toy.regions["B"], ENTRY_SAMPLES) <= T
truth = truth.reshape(inside.shape)
union = full.values[0] < 0
vs_truth = reach.compare_sets(union, truth, inside, margin_cells=2)
print("MRA against the truth:", vs_truth.describe())

fig_orderings, axes = plt.subplots(1, 3, figsize=(15, 4.8))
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
fig_orderings.tight_layout()
plt.show()

# %% [markdown]
# Each ordering's set surrounds the target it visits first: from near $A$ only "$A$, then $B$" fits
# in 7 s, from near $B$ only the other order. Neither alone is the answer; their union (right)
# matches the brute-force truth up to the 2-cell margin at the boundary (the printed "away from it":
# no disagreement farther out), where the grid rounds the corners.
#
# ## Time coupling: the next stage's tube at the arrival time
#
# For the $i$-th visit of an ordering, with target $\mathcal T_i$ and $\mathcal R_{i+1}$ the tube of
# the visits after it, the paper's step 2 writes $\bar h_{\mathcal T_i}(t, x) = \max(h_{\mathcal T_i},
# h_{\mathcal R_{i+1}})(t, x)$: the stage's target
# at time $t$ is intersected with the next stage's tube *at the same time* $t$, so the obligations
# share the time budget. A tempting simplification reads the next stage's set at time 0 instead
# (`reach.TIME_INVARIANT_MRA`): a state may then reach $A$ after 4 s and still be counted as able to
# reach $B$ "within 7 s" from there, although only 3 s are left. The star marks the state of
# exercise 04.4.

# %%
invariant = reach.feasible_set(toy, toy.spec(T), mra_options=reach.TIME_INVARIANT_MRA)
coupled = reach.feasible_set(toy, toy.spec(T))
invariant_set, coupled_set = invariant.values[0] < 0, coupled.values[0] < 0
only_invariant = invariant_set & ~coupled_set & inside
print(f"time-invariant: {invariant_set[inside].sum()} feasible points, time-coupled: {coupled_set[inside].sum()}; "
      f"{only_invariant.sum()} points only the time-invariant variant accepts, of which "
      f"{(only_invariant & ~truth).sum()} are truly infeasible")
single = {name: reach.feasible_set(toy, f"F[0,{T:g}] {name}", progress=False).values[0] < 0 for name in "AB"}
print(f"wrongly feasible: time-invariant variant {(invariant_set & ~truth & inside).sum() / inside.sum():.1%}, "
      f"the intersection of lesson 03 {(single['A'] & single['B'] & ~truth & inside).sum() / inside.sum():.1%}")
fig_coupling, ax = plt.subplots(figsize=(5.5, 5.6))
plotting.draw_map(toy, ax)
wrongly_accepted = only_invariant & ~truth
ax.contourf(grid.axes()[0], grid.axes()[1], wrongly_accepted.T.astype(float), levels=[0.5, 1.5],
            colors=["tab:red"], alpha=0.35)
ax.plot([], [], "s", color="tab:red", alpha=0.35, ms=10,
        label=f"accepted by the variant, truly infeasible ({wrongly_accepted.sum():,} points)")
plotting.draw_zero_level(ax, coupled.slice(), label="time-coupled", colors="k")
EXERCISE_STATE = (-1.0, 3.0)  # exercise 04.4's state
ax.plot(*EXERCISE_STATE, "*", color="k", ms=12, label="exercise 04.4's state")
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=1, fontsize=8)
ax.set_title(f"time-coupled: {coupled_set[inside].sum()} feasible grid points (black line);\n"
             f"time-invariant: {invariant_set[inside].sum()} of {inside.sum()}, the whole map")
plt.show()

# %% [markdown]
# The time-invariant variant accepts every grid point of the map, so it has no boundary to draw:
# only the time-coupled set's (black) is, and the title gives both counts. Of the states it adds
# (everything outside the black line), most are truly infeasible (red), because the second leg is checked
# against the full 7 s again. It does worse than lesson 03's intersection (the last printed line):
# every point of $A$ reaches $B$ within 7 s, so
# "$A$, then $B$" keeps all of $A$ as its target and is the BRT of $A$ alone, and the union of the
# orderings is the *union* of the two single BRTs, not even their intersection. Time coupling, as the
# paper writes it, is not a detail.
#
# ## One tube per subset of obligations still to do
#
# Three obligations have six orderings. Solving each ordering on its own repeats work: the orderings
# $(A, B, C)$ and $(B, A, C)$ end with the same stage, "only $C$ still to do". Name each tube by what
# is still to do, $W_S$ for the subset $S$ of pending obligations, with $W_\emptyset$ the `keep`
# stage (the G constraints to the end). Write $\mathrm{RA}(g, c)$ for the reach-avoid value (the
# tube) with target $\{g < 0\}$ and constraint $\{c < 0\}$, and $C_S$ for the constraint of the
# stages of $S$. Then
#
# $$W_S = \min_{i \in S} \mathrm{RA}\big(\max(h_i, W_{S \setminus i}),\ C_S\big):$$
#
# reach some $i \in S$ first, arriving in the tube of what then remains. This is a dynamic programme
# over subsets, like Held and Karp's for the travelling salesman. When the stages of $S$ share their
# constraint $C_S$ (here the state bounds), their union is a single reach-avoid problem: since
# $\max(\min_i a_i, c) = \min_i \max(a_i, c)$ and minima commute in the Bellman equation,
# $W_S = \mathrm{RA}\big(\min_{i \in S} \max(h_i, W_{S \setminus i}),\ C_S\big)$.
#
# The lattice below is these tubes for $n = 3$, read from `mra.schedule(3, one_per_subset=True)`: a node
# per subset, rows by how much is still to do, an edge $S \to S \setminus \{i\}$ per obligation $i$
# that can come next.

# %%
fig_lattice, ax = plt.subplots(figsize=(11, 5.5))
plotting.draw_mra_lattice(3, ax, names=["A", "B", "C"])
plt.show()
print("stage solves for 3 obligations (one per subset, one per obligation and subset, full enumeration):",
      mra.solves_with_sharing(3, one_per_subset=True), mra.solves_with_sharing(3), mra.solves_full_enumeration(3))

# %% [markdown]
# The three schemes are three ways to walk this picture. One stage per subset solves each node once
# (7). One stage per obligation and subset solves each edge once (12): needed when the stages of a
# subset have different constraints, as with an until held in its own stage only (below). Full enumeration solves every
# top-to-bottom path on its own, 6 paths of 3 edges (18); exercise 04.2 asks how each grows with $n$.
# In exact arithmetic all three give the same set; on a grid each stage adds the scheme's
# dissipation at the boundary, so we check two of them against the brute-force truth
# (`closed_form.visit_all_time`: $\tau_{AB}$ of lesson 03 for three boxes, by dynamic programming
# over entry points, best order).
#
# `reach.programme` shows the stage problems before anything is solved: one line per stage, with
# the obligations it can reach first (the `min` of their targets), the tubes they end in, and the
# time span it is solved over. An obligation is named by its target's region, and a tube by the
# obligations still to do: `W{B,C}` is "B and C still to do", and `keep` is $W_\emptyset$. Lesson 05
# reads the scenarios' programmes in this vocabulary.

# %%
three = toy.with_regions({"A": Box.from_extent(-4, -3, 2, 3), "B": Box.from_extent(2.5, 3.5, 2, 3),
                         "C": Box.from_extent(-0.5, 0.5, -4, -3)})
spec3 = "F[0,12] A & F[0,12] B & F[0,12] C"
print(reach.programme(three, spec3))
shared = reach.feasible_set(three, spec3)
enumerated = reach.feasible_set(three, spec3, mra_options=reach.MRAOptions(share_suffixes=False))
print("measured stage solves, one per subset vs full enumeration:", shared.provenance.mra[0].stage_solves, "vs",
      enumerated.provenance.mra[0].stage_solves)
truth3 = closed_form.visit_all_time(states.reshape(-1, 2), list(three.regions.values()), ENTRY_SAMPLES)
truth3 = truth3.reshape(inside.shape) <= 12
vs_truth3 = {label: reach.compare_sets(tube.values[0] < 0, truth3, inside, margin_cells=3)  # a chain of 3 stages
             for label, tube in (("one stage per subset", shared), ("full enumeration", enumerated))}
for label, result in vs_truth3.items():
    print(f"{label}: {result.describe()}")
shared_set, enumerated_set = (shared.values[0] < 0) & inside, (enumerated.values[0] < 0) & inside
print(f"feasible by one stage per subset only: {(shared_set & ~enumerated_set).sum()} points; "
      f"by full enumeration only: {(enumerated_set & ~shared_set).sum()}")

# %% [markdown]
# The engine solved the counts the lattice predicts. Against the truth, both schemes err in one
# direction only: no state is wrongly called feasible, and some feasible states are lost, none
# farther than the margin from the true boundary (the printed "at most ... cell(s)" and "away from
# it"): the grid's dissipation of notebook 02, at each stage's front. Full enumeration loses more:
# the last printed line counts the states that only one of the two schemes keeps. Its chains are not
# longer: from any state both schemes solve three reach stages in a row, one per
# obligation. They differ in where the union over orderings is taken. One stage per subset takes it
# *before* solving: $W_S$ is one solve whose target is the `min` of its reaches' targets, one front
# for the union. Full enumeration takes it *after*: each of the six orderings is a chain solved
# apart, its front dissipated on its own, and the result is the `min` of six separately shrunk
# tubes (exercise 04.1 is this composition for two obligations). The two agree in exact arithmetic
# because the `min` over orderings commutes with the reach (the Bellman equation's minima, above):
# the reach of a union of targets is the union of their reaches. On the grid, a state near the
# union's boundary that the one solve of the union keeps can be lost by each ordering's own solve.
#
# ## Beyond the paper: until scope
#
# $(\neg D\ \mathcal{U}_{[0,12]}\ K) \wedge \Diamond_{[0,12]} B$ with a wall $D$ between the start
# (left) and both $K$ and $B$ (right): $K$ must come before any crossing of $D$, so nothing left of
# the wall is feasible. Pairing the until's constraint with its own stage only (as the paper's
# algorithm does) lets the ordering $B, K$ cross $D$ on the way to $B$. The door puzzle (scenario
# 3, notebook 05) has the same structure: going for $K_1$ must keep out of both doors.

# %%
walled = toy.with_regions({"D": Box.from_extent(-1, 0, -5, 5), "K": Box.from_extent(3, 4, 2, 3),
                          "B": Box.from_extent(3, 4, -3, -2)})
until_spec = "(!D U[0,12] K) & F[0,12] B"
pending = reach.feasible_set(walled, until_spec)
own = reach.feasible_set(walled, until_spec, mra_options=reach.MRAOptions(until_scope="own"))
left_of_wall = (states[..., 0] < -1) & inside
wrong_left = (own.values[0] < 0) & left_of_wall
print(f"left of the wall: {(pending.values[0] < 0)[left_of_wall].sum()} feasible with the until held until K, "
      f"{wrong_left.sum()} with it held in its own stage only")
fig_until, ax = plt.subplots(figsize=(5.5, 5.6))
plotting.draw_map(walled, ax)
plotting.draw_zero_level(ax, own.slice(), label="until in its own stage only", colors="tab:red", linestyles="--")
plotting.draw_zero_level(ax, pending.slice(), label="until held until K", colors="k")
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8)
ax.set_title(f"{until_spec}: the feasible sets")
plt.show()

# %% [markdown]
# With the until held only in its own stage (red dashes), the set reaches across the wall to the
# left: those states go to $B$ first, through $D$, and only then to $K$. Held until $K$ (black),
# nothing left of the wall is feasible, as the specification says.
#
# ## Exercises
#
# Each exercise ends in a cell: replace `...` with your answer and run the cell; the check says
# whether it is right, with a hint if not.
#
# **04.2 · Count the stages.** Write, as formulas in $n$, the stage solves a conjunction of $n$
# reach obligations needs with one stage per subset, with one per obligation and subset, and by full
# enumeration. Count on the lattice (nodes, edges, top-to-bottom paths); the check compares your
# formulas with the engine's counts for $n = 1, \dots, 8$.

# %%
def stage_solves(n):
    """Return (one stage per subset, one per obligation and subset, full enumeration) for n obligations."""
    raise NotImplementedError  # your three formulas here


exercises.check("04.2", stage_solves)

# %% [markdown]
# **04.3 · Which stages read a tube.** Add a fourth target $D$ to the three-target spec:
# $\Diamond A \wedge \Diamond B \wedge \Diamond C \wedge \Diamond D$, each within 12 s, one stage per
# subset. How many stages of its programme have a target that reads the tube `W{A,C}(t)`? Derive
# it from $W_S$'s equation.

# %%
answer = ...  # your answer: a number of stages
exercises.check("04.3", answer)

# %% [markdown]
# **04.4 · Time coupling by hand.** The state $x = (-1, 3)$ (the star in the time-coupling figure)
# is accepted by the time-invariant variant and rejected by the time-coupled MRA. For the ordering
# "$A$, then $B$", work out by hand (times are $L_\infty$ distances) the earliest time at which a
# trajectory from $x$ can arrive in $A$, and the latest arrival time in $A$ from which $B$ can still
# be reached by $T = 7$ s.

# %%
answer = ...  # your answer: (earliest arrival in A, latest useful arrival in A), in seconds
exercises.check("04.4", answer)

# %% [markdown]
# ## Summary
#
# - A conjunction of reach obligations is not the intersection of their BRTs: MRA solves one ordering
#   backward, last visit first, each stage's target meeting the next stage's tube, and takes the union
#   over orderings (exercise 04.1 builds it from the stages' tubes).
# - The next stage's tube must be read at the arrival time (the paper's step 2): reading its set at
#   time 0 gives every leg the whole time budget and accepts infeasible states.
# - Orderings share their tails: one tube $W_S$ per subset of obligations still to do, exponentially
#   fewer stage solves than enumeration (exercise 04.2), the same set in exact arithmetic. On a grid the shared scheme
#   loses fewer states, because it takes the union of the orderings before solving, not after.
#
# What is the paper's and what goes beyond it:
#
# - *The paper's*: the time-coupled composition of step 2, every stage's target meeting the next
#   stage's tube at the same time $t$ (the engine's default; `reach.TIME_INVARIANT_MRA` is a
#   simplification, not the paper's).
# - *Beyond it, an until held up to its own target* in every stage (`until_scope="pending"`, the
#   wall above), and a dwell $\Diamond_{[0,a]}\Box_{[0,b]}$ ending in the next stage's tube at its end
#   $s + b$ (lesson 05 shows it on scenario 1).
# - *Beyond it, one stage per subset*: one tube per set of obligations still to do, one reach-avoid
#   problem where its stages share their constraint (7 stage solves instead of 18 above).
#
# ## Further reading
#
# - Chen, Tam, Livingston & Pavone, 2018, *Signal temporal logic meets reachability:
#   connections and applications* (WAFR): the STL-to-reachability correspondence this notebook builds on,
#   and why conjunctions of eventualities need more than intersections.
# - Chen, Li & Yin, 2025, *Control synthesis for multiple reach-avoid tasks via Hamilton-Jacobi
#   reachability analysis* (arXiv:2509.10896): the cascade of time-varying reach-avoid problems over
#   an ordering that the paper's step 2 follows, with the proof that it gives exactly the feasible set.
# - Bellman, 1957, *Dynamic Programming*: the principle behind solving the last stage first and
#   behind the Bellman equation in which the minima commute.
# - Held & Karp, 1962, *A dynamic programming approach to sequencing problems*: dynamic programming
#   over subsets for the travelling salesman, the same $2^n$ lattice as the tubes $W_S$.
# - Bansal, Chen, Herbert & Tomlin, 2017, *Hamilton-Jacobi reachability: a brief overview and recent
#   advances*: reach-avoid problems and the value functions each stage solves.
#
# ## Reproduce the paper
#
# This lesson reproduces the MRA construction of section 3.2.1 ("Accommodating MRA problem"): for
# every ordering of the reach obligations, solve the last stage, make it part of the previous
# stage's target, and so on backward; the union over orderings is the feasible set, with the next
# stage's tube read at the arrival time (step 2). It needs jax + hj-reachability and takes about 1-2
# minutes at either fidelity when the tubes are not cached yet (well under a minute when they are);
# each solve shows a progress bar.
#
# The cell below saves the figures, adds the report's rows, and asserts what the lesson showed. The
# extensions beyond the paper are measured on the paper's three scenarios by
# `benchmarks/bench_extensions.py`; the cell prints its rows in `paper_figures/REPORT.md` where it
# has been run (each says its fidelity). On scenarios 2 and 3 the two until scopes give the same
# set, or nearly: the orderings that would cross a closed door there run out of time anyway.

# %%
for row in report.rows(meta.project_root() / "paper_figures"):
    if row["notebook"] == "bench_extensions":
        print(f"{row['quantity']}: {row['ours']} ({row['fidelity']})")
report.save_figure(fig_orderings, "04_mra_orderings")
report.save_figure(fig_coupling, "04_paper_vs_time_coupled")
report.save_figure(fig_until, "04_until_scope")
report.add_row(NOTEBOOK, "Sec. 3.2.1 MRA", "conflict toy: MRA vs brute-force truth",
               "MRA is exact (claim)", vs_truth.describe().split(";")[0] + f"; worst {vs_truth.worst_cells} cells",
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
assert all(result.false_feasible == 0 for result in vs_truth3.values())  # errs on the safe side only
assert vs_truth3["one stage per subset"].false_infeasible <= vs_truth3["full enumeration"].false_infeasible
assert (enumerated_set & ~shared_set).sum() < (shared_set & ~enumerated_set).sum()  # the union before solving
assert invariant_set[inside].all()  # the time-invariant variant accepts every grid point (no boundary drawn)
assert np.array_equal(invariant_set & inside, (single["A"] | single["B"]) & inside)  # the union of the two BRTs
# exercise 04.4's state: accepted only by the time-invariant variant (at its nearest grid point),
# truly infeasible
nearest = np.unravel_index(np.argmin(np.linalg.norm(states - np.array(EXERCISE_STATE), axis=-1)), inside.shape)
assert only_invariant[nearest] and not truth[nearest], nearest
