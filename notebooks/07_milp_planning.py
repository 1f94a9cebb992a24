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
# # 07 · Global planning: STL to MILP, and Fig. 1 centre's Monte Carlo
#
# **You will learn**
# - how an STL spec becomes a mixed-integer linear program (section 3.3.1, eqs. (mpc1)-(mpc3)) whose
#   optimum is the plan of largest robustness $\rho$: the big-$M$ rows of a predicate, of *and* and
#   *or*, and of the temporal operators, how $M$ is chosen, and what branch and bound does with them;
# - to write those rows yourself for "$p$ in box $A$ or in box $B$" and solve them with
#   `scipy.optimize.milp`, checked against the library's encoding;
# - why a plan checked only at its samples can cut through a wall between them, and how the
#   encoding here keeps the continuous path out;
# - how the BRT of notebook 05 predicts which initial states the planner can serve and its plan be
#   executed: the paper's Fig. 1 centre, checked on states chosen so that the check can fail (the
#   executor is the MPC with barriers, used here as a black box and built in notebook 08).
#
# **Builds on** notebook 01 (STL robustness) and notebook 05 (the BRTs of the three scenarios).

# %%
import matplotlib.pyplot as plt
import numpy as np
from scipy import ndimage
from scipy.optimize import Bounds, LinearConstraint
from scipy.optimize import milp as scipy_milp

from stlreach_lite import branch_and_bound, exercises, milp, montecarlo, plotting, reach, report, scenarios, stl
from stlreach_lite.config import by_fidelity

NOTEBOOK = "07_milp_planning"
PLANS = milp.REFERENCE_PLANS  # scenario: (T, dt, the initial state of the drawn reference plan)

# %% [markdown]
# ## From STL to rows: predicates, *and*, *or*, and time
#
# A plan is $N$ steps of states $x_0, \dots, x_N$ and inputs $u_0, \dots, u_{N-1}$ linked by the linear
# dynamics, and eqs. (mpc1)-(mpc3) ask that the spec's robustness $\rho$ be at least 0. The paper leaves
# the cost $J$ of (mpc1) open; the library maximises $\rho$. Maximising $\rho$ makes a linear programme
# once every part of the spec is written as linear rows; the *choice* of which target, which step, which
# side of an obstacle is what the binaries carry.
#
# **A predicate.** $\pi = (a^\top x \le b)$ at step $k$ gets one binary $z \in \{0, 1\}$ ("$\pi$ holds
# with margin $\rho$") and two rows
# $$a^\top x_k + \rho - M(1 - z) \le b, \qquad a^\top x_k + \rho + M z \ge b .$$
# With $z = 1$ the first is $b - a^\top x_k \ge \rho$, the margin; with $z = 0$ it asks nothing, as long
# as $M$ is large enough (below). The second, with $z = 0$, forces the margin to be at most $\rho$: $z$
# must be 1 whenever the margin exceeds $\rho$ (with $z = 1$ it asks nothing; the library writes both
# as one ranged row,
# $b \le a^\top x_k + \rho + Mz \le b + M$). The paper prints the first row as
# $a^\top x - M(1 - z + \rho) \le b$, with $\rho$ inside the big-$M$ term; there $z = 1$ forces only
# $b - a^\top x \ge -M\rho$, no margin at all for $\rho \ge 0$, so the rows here put $\rho$ outside it,
# which is what the paper's text says $z$ means.
#
# **How $M$ is chosen.** A row that is meant to ask nothing must never bind: for the first row ($z = 0$)
# $M$ has to be at least the largest value $a^\top x_k + \rho - b$ can take over everything the
# variables may be (the state bounds, and $\rho$'s own bounds), and for the second ($z = 1$) at least
# the largest value of $b - a^\top x_k - \rho$. The library takes the larger of the two, per predicate,
# from the state box and $\rho$'s bounds (`Encoder.big_m`), not a fixed 1000. **Too small**, and a
# predicate that is switched off still cuts states away: the planner misses plans that exist, or reports
# a smaller $\rho$ than the best. **Too large** is correct on paper but weak in practice: the LP
# relaxation (the same rows with $0 \le z \le 1$) lets a fractional $z = 1 - \epsilon$ relax a row by
# $M\epsilon$, so its bound on $\rho$ is loose and the solver explores more nodes; and a solver's
# integrality tolerance (about $10^{-6}$) times a huge $M$ becomes real slack in the rows.
#
# **A box** is a conjunction: "$p$ in $A$" is its four half-planes
# $-p_x \le -x_{\min}$, $p_x \le x_{\max}$, $-p_y \le -y_{\min}$, $p_y \le y_{\max}$ together. **And**
# over children $z_1, \dots, z_n$ gets $z \le z_i$ for every $i$ and $z \ge \sum_i z_i - (n - 1)$; **or**
# gets $z \ge z_i$ for every $i$ and $z \le \sum_i z_i$. These new $z$ can be continuous in $[0, 1]$: the
# rows force them to 0 or 1 whenever the predicates' binaries are. (A compact variant for one box:
# its four rows share one binary, $M(1 - z_A)$ in each; and "$A$ or $B$" at the top of a spec is then
# simply $z_A + z_B \ge 1$. That is what you write below.)
#
# **Time.** Every subformula is encoded once per step. $\Diamond_{[a,b]}\varphi$ at step $k$ is the *or*
# of $\varphi$'s $z$ at steps $k + a/\Delta t, \dots, k + b/\Delta t$, and $\Box_{[a,b]}\varphi$ their
# *and*; $\varphi_1 \mathcal U_{[a,b]} \varphi_2$ is the *or* over the switching step $j$ of ($\varphi_2$ at
# $j$ *and* $\varphi_1$ at every step from $k$ to $j$), the running *and* shared between switching steps.
# Negations are pushed down to the predicates first (a negated predicate is the predicate with $-a$,
# $-b$). The whole spec's $z$ at step 0 is fixed to 1, and the objective maximises $\rho$ (subject to
# $\rho \ge 0$, eq. (mpc3)): the margin every predicate the plan relies on keeps.

# %% [markdown]
# ## What the solver does: branch and bound
#
# HiGHS (and Gurobi) solve such a programme by **branch and bound**. Drop integrality and solve the
# LP relaxation: its optimum bounds every integral plan from above. If a binary is fractional there,
# split the problem in two, $z \le 0$ and $z \ge 1$ (every integral point is in one of them, the
# fractional optimum in neither), and solve each relaxation. A node whose solution is integral is a
# plan, the best so far the **incumbent**; a node whose relaxation is no better than the incumbent is
# **pruned by bound**: nothing below it can win. The search ends when no open node's bound exceeds the
# incumbent (the solver's reported gap is the distance between the two).
#
# The smallest example: a point $x \in [0, 10]$ that must lie in $A = [1, 3]$ or in $B = [6, 7]$, with one
# binary $z$ ($z = 1$: in $A$; $z = 0$: in $B$), and the objective $x + 3z$ (a reward for $A$). Each box's
# two rows get their own $M$, the least that keeps them idle over $[0, 10]$, and, for comparison, $M = 100$
# for all. `branch_and_bound.solve` is a few dozen lines of LP relaxations with `scipy.optimize.linprog`;
# its answer is checked against `scipy.optimize.milp` (HiGHS).

# %%
def one_box_rows(tight: bool):
    """Rows a.(x, z) <= b of "x in [1, 3] if z = 1, x in [6, 7] if z = 0" on x in [0, 10]."""
    rows, upper = [], []
    for a, b, on_when_one in ((-1, -1, True), (1, 3, True), (-1, -6, False), (1, 7, False)):
        big_m = max(a * 0.0 - b, a * 10.0 - b) if tight else 100.0  # the row's largest excess over [0, 10]
        rows.append([a, big_m if on_when_one else -big_m])  # a x <= b + M (1 - z), or a x <= b + M z
        upper.append(b + big_m if on_when_one else b)
    return np.array(rows, float), np.array(upper, float)


reward, box = np.array([1.0, 3.0]), [(0.0, 10.0), (0.0, 1.0)]
searches = {}
for tight in (True, False):
    rows_bb, upper_bb = one_box_rows(tight)
    searches[tight] = branch_and_bound.solve(reward, rows_bb, upper_bb, box, integers=[1], names=["x", "z"])
    check = scipy_milp(-reward, constraints=LinearConstraint(rows_bb, -np.inf, upper_bb), integrality=[0, 1],
                       bounds=Bounds(*np.array(box).T))
    root = searches[tight].nodes[0]
    print(f"{'tight M' if tight else 'M = 100'}: root LP bound {root.value:.2f} at (x, z) = {root.x.round(2)}, "
          f"{len(searches[tight].nodes)} nodes, optimum {searches[tight].value:.2f} at {searches[tight].x.round(2)}; "
          f"scipy.optimize.milp: {-check.fun:.2f} at {check.x.round(2)}")

fig_bb, (ax_plane, ax_tight, ax_loose) = plt.subplots(1, 3, figsize=(15, 4.4),
                                                      gridspec_kw={"width_ratios": [1.5, 1, 1]})
branch_and_bound.draw_relaxation(ax_plane, *one_box_rows(True), box, color="tab:blue", alpha=0.3)
branch_and_bound.draw_relaxation(ax_plane, *one_box_rows(False), box, color="tab:orange", fill=False)
for tight, color in ((True, "tab:blue"), (False, "tab:orange")):
    root = searches[tight].nodes[0]
    ax_plane.plot(*root.x, "o", color=color, ms=8, mec="k")
    ax_plane.annotate(f"root LP optimum, {'tight M' if tight else 'M = 100'}: {root.value:.2f}", root.x,
                      xytext=(-10, -16 if tight else 10), textcoords="offset points", ha="right", fontsize=8)
ax_plane.plot([1, 3], [1, 1], color="k", lw=5, solid_capstyle="butt", label="integral: $z = 1$, $x$ in A")
ax_plane.plot([6, 7], [0, 0], color="tab:green", lw=5, solid_capstyle="butt", label="integral: $z = 0$, $x$ in B")
ax_plane.plot(*searches[True].x, "*", color="gold", ms=16, mec="k", label=f"optimum {searches[True].value:.0f}")
ax_plane.plot([], [], "s", color="tab:blue", alpha=0.3, ms=10, label="LP relaxation, tight M")
ax_plane.plot([], [], color="tab:orange", ls="--", label="LP relaxation, M = 100 (its edge)")
ax_plane.set_xlabel("x [m]")
ax_plane.set_ylabel("z (relaxed to [0, 1])")
ax_plane.set_xlim(-0.3, 10.4)
ax_plane.set_ylim(-0.08, 1.1)
ax_plane.legend(loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=2, fontsize=8, frameon=False)
ax_plane.set_title("max x + 3z: x in [1, 3] (z = 1) or in [6, 7] (z = 0)", fontsize=10)
for ax, tight in ((ax_tight, True), (ax_loose, False)):
    branch_and_bound.draw_tree(ax, searches[tight], ["x", "z"])
    ax.set_title(f"branch and bound, {'tight M' if tight else 'M = 100'}", fontsize=10)
fig_bb.tight_layout()
plt.show()

# %% [markdown]
# **Reading it.** The integral plans are the two thick segments; the relaxation (shaded) is every
# $(x, z)$ the rows allow with $z$ fractional, and its optimum lies between the segments. With the tight
# $M$ the root's bound is close to the true optimum and the branch toward it ($z \le 0$, the nearer
# integer) is taken first: it finds the optimum at once, and the other branch's LP cannot beat it
# (pruned by bound). With $M = 100$ the relaxation reaches far beyond (its edge dashed), the root
# bound lies far above every plan, and its fractional $z$ points to the worse branch first, whose plan
# is then beaten. Here both searches solve three LPs; in a plan with hundreds of binaries a weak bound
# prunes little and the tree grows. Both end at the optimum `scipy.optimize.milp` finds: a large $M$
# costs time (and, huge, numerical trouble), a small one costs correctness.

# %% [markdown]
# ## Build it: "p in A or p in B"
#
# One point $p = (p_x, p_y)$, free in a box `reachable` (the positions one step of the dynamics can
# reach, say), and two boxes $A$ and $B$. Find the largest margin $\rho$ with which $p$ can lie in $A$ or
# in $B$: the robustness of the best point, positive inside a box (its distance to the nearest face),
# negative when neither box can be reached (minus the distance to the nearer one). Write it as a
# MILP over $(p_x, p_y, \rho, z_A, z_B)$ with `scipy.optimize.milp`: each box's four face rows with
# its binary and a big-$M$ you choose from the bounds, the *or* row, and $\rho$ maximised. The check
# compares your $\rho$ with the library's encoding of `A | B` (`milp_encoding.Encoder`, one binary per
# face and the *and* / *or* rows above, solved by HiGHS) on cases you do not see.

# %%
def best_margin_either(box_a, box_b, reachable):
    """box_a, box_b, reachable: boxes as (xmin, xmax, ymin, ymax) in metres. Return the largest rho (a float)
    such that some p in `reachable` lies in A with margin rho or in B with margin rho: maximise rho subject to
    a.p + rho - M (1 - z_box) <= b for each face a.p <= b of each box, z_A + z_B >= 1, z binary. rho is free
    and may be negative (neither box reachable): give it bounds, since scipy.optimize.milp bounds every
    variable to [0, inf) unless told, and choose each M to cover its row at rho's bounds."""
    raise NotImplementedError  # your rows and one call of scipy.optimize.milp here


exercises.check("07.1", best_margin_either)

# %% [markdown]
# ## Two additions to the paper's encoding
#
# Both are on by default (`between_samples=False, brake_inside=False` is the paper's encoding).
#
# **Out of a wall between samples.** With the input $u$ held over a step, one coordinate moves as
# $p(s) = p_0 + v_0 s + u s^2/2$, and its distance from the chord through $p(0)$ and $p(\Delta t)$ is
# $|u|\, s(\Delta t - s)/2$, largest at the midpoint: $a_{\max}\Delta t^2/8$. A chord whose two ends lie
# beyond one line stays beyond it (a half-plane is convex), so a keep-out box holds on the whole
# segment when both samples lie beyond one separating line (a face, or the diagonal through a corner)
# by $\rho$ plus that bend ($\sqrt 2$ times it for a diagonal: both coordinates bend). These rows keep
# only the first predicate row ($z = 1$ implies the margin; the optimum maximises $\rho$). The cell
# draws one held step at $a_{\max} = 1$ m/s² (the intersection's), $\Delta t = 1$ s; the gap does not
# depend on the speed $v_0$ at the step's start (the $v_0 s$ term lies on the chord too).

# %%
a_max, dt_plan, v0 = 1.0, 1.0, 0.5  # input bound [m/s^2], plan step [s], speed at the step's start [m/s]
s = np.linspace(0.0, dt_plan, 101)
held = v0 * s + a_max * s**2 / 2  # p(s) - p_0 with u = a_max held over the step
chord = held[-1] * s / dt_plan  # the straight line through the step's two samples
fig_bend, ax = plt.subplots(figsize=(6.5, 3))
ax.plot(s, held, label=r"path, input held at $a_{\max}$")
ax.plot(s, chord, "k--", label="chord between the two samples")
ax.annotate("", (0.5, held[50]), (0.5, chord[50]), arrowprops={"arrowstyle": "<->", "color": "tab:red"})
ax.text(0.52, (held[50] + chord[50]) / 2, r"$a_{\max}\Delta t^2/8$", color="tab:red", va="center")
ax.set(xlabel="s, time into the step [s]", ylabel="$p(s) - p_0$ [m]")
ax.legend(loc="upper left", fontsize=8)
plt.show()
print(f"largest gap {np.max(chord - held):.4f} m at s = {s[np.argmax(chord - held)]:.2f} s; "
      f"a_max dt^2 / 8 = {a_max * dt_plan**2 / 8:.4f} m")

# %% [markdown]
# **Able to stop inside the map.** Every planned state can brake to rest inside the map (the terminal
# set of notebook 08's MPC): $p + v|v|/2a_{\max}$ within the bounds. The braking distance $v^2/2a_{\max}$
# is convex, so the broken line through four of its chords lies above it, and "the largest chord plus
# $p$ within the bound" is a few linear rows per state, without binaries, and a little conservative. The
# dynamics are the exact zero-order hold (notebook 02's box on the paper's $A$).

# %% [markdown]
# ## A small spec: the library's rows
#
# Three predicates over two steps of $\Delta t = 1$ s in free space ($|v_i| \le 1$, $|u_i| \le 0.5$):
# reach $p_x \ge 2$, keep $v_x \le 0.8$, and reach $p_y \le 1$, from $(p_x, p_y, v_x, v_y) = (1, 1.5,
# 0.5, 0)$. `milp.encode` builds the model `milp.plan` would solve and prints its rows: the dynamics
# (one equality per state and step), one predicate row with its binary $z$ per step (the big-$M$ is
# computed from the state bounds), then $\Diamond$ as an *or* of its steps' $z$ and $\Box$ as an
# *and*, and the spec's top *and*, fixed to 1. The objective is $\rho$, the margin every predicate keeps.

# %%
free = scenarios.free_space({}, hi=(8.0, 5.0))
small_spec = "F[0,2] px >= 2 & G[0,2] vx <= 0.8 & F[0,2] py <= 1"
x_small = [1.0, 1.5, 0.5, 0.0]
print(milp.encode(free, small_spec, x_small, dt=1.0).describe())
small = milp.plan(free, small_spec, x_small, dt=1.0)
print(small)
print("states (px, py, vx, vy) at 0, 1, 2 s:\n", small.states.round(3))
for label, conjunct in zip(small_spec.split(" & "), stl.parse(small_spec, free.regions).children):
    margin = stl.robustness(conjunct, small.states, 1.0)  # this conjunct's robustness on the plan
    print(f"{label:>18}: margin {margin:.3f}" + ("  (= rho)" if abs(margin - small.rho) < 1e-4 else ""))

# %% [markdown]
# **Reading it.** Two predicates **bind** (loosening either one would raise $\rho$): the plan reaches
# $p_x = 2 + \rho$ and keeps $v_x = 0.8 - \rho$. They pull against each other through the first input
# $u_0$: $v_{x,1} = 0.5 + u_0$ and $p_{x,2} = 2 + 1.5u_0 + 0.5u_1$ (a $u_1 > 0$ adds $u_1/2$ to
# $p_{x,2}$ but $u_1$ to $v_{x,2}$: it never pays), so a faster start reaches further but eats the speed limit's margin:
# $\rho \le 0.3 - u_0$ and $\rho \le 1.5u_0$ meet at $u_0 = 0.12$, $\rho = 0.18$. The third, $p_y \le 1$,
# has slack (its printed margin exceeds $\rho$). A margin equal to $\rho$ marks a candidate, not a
# proof: at a degenerate optimum a slack predicate can sit at $\rho$ by chance. The
# rows named "brake inside" (the second addition above) do not bind on the 8 x 5 m map.

# %% [markdown]
# **Exercises 07.2 and 07.3 · Sampled or continuous** (before you see the plans below). The paper's
# sampled encoding plans the door puzzle at $T = 20$ s with $\rho > 0$ at its 1 s samples (printed).
# Evaluate the same spec on the same plan's path sampled every 0.1 s, the inputs held between the 1 s
# samples as the plant holds them. **07.2:** predict the sign of $\rho$ there, "positive" or
# "negative", from which conjunct the new samples can change. **07.3:** compute it (within 0.01):
# `plan.path(times)` gives the states at any times, and notebook 01's robustness function takes a
# sampled signal and its step.

# %%
door = scenarios.get("door_key")
sampled_072 = milp.plan(door, door.spec(20), x0=(6.0, 5.0, 0.0, 0.0), dt=1.0, between_samples=False,
                        brake_inside=False)  # shipped with the package: loads at once
print(sampled_072)
answer = ...  # "positive" or "negative": the sign of rho on the path sampled every 0.1 s
exercises.check("07.2", answer)

# %%
answer = ...  # rho of door.spec(20) on sampled_072's path sampled every 0.1 s over 20 s
exercises.check("07.3", answer)

# %% [markdown]
# ## Reference plans for the three scenarios
#
# These are the trajectories the MPC of notebook 08 tracks. For the door puzzle the paper's sampled
# encoding at $T = 20$ s (07.2 and 07.3's plan) is drawn beside ours (dashed). Every plan is checked against
# the robustness function at its samples (at least its $\rho$: the keep-out rows add the bend margin)
# and against the obstacles on its continuous path.

# %%
plans, sampled = {name: milp.reference_plan(name) for name in PLANS}, sampled_072
for name, plan in plans.items():
    rho_check = stl.robustness(scenarios.get(name).spec(PLANS[name][0]), plan.states, plan.dt)
    print(f"{name}, T = {PLANS[name][0]:g} s: {plan}; robustness at the samples {rho_check:.4f}, "
          f"continuous clearance {plan.clearance(substeps=100):+.4f} m")
print(f"door_key, T = 20 s, the paper's sampled encoding: continuous clearance {sampled.clearance():+.3f} m")
fig_plans, axes = plt.subplots(1, 3, figsize=(16, 5), gridspec_kw={"width_ratios": [1, 0.6, 1.4]})
for ax, (name, plan) in zip(axes, plans.items()):
    plotting.draw_map(scenarios.get(name), ax)
    plotting.draw_plan(ax, plan, color="k", label=f"plan, T = {PLANS[name][0]:g} s: rho {plan.rho:.3f}, "
                       f"clearance {plan.clearance():+.2f} m")
    if name == "door_key":
        plotting.draw_plan(ax, sampled, color="tab:red", ls="--",
                           label=f"sampled encoding, T = 20 s: clearance {sampled.clearance():+.2f} m")
    ax.legend(loc="lower right", fontsize=7)
fig_plans.tight_layout()
plt.show()

# %% [markdown]
# **Reading the plans.** $\rho$ is the smallest margin over every predicate the plan must meet (how
# deep it goes into the targets, how far it stays from the walls), so the planner pushes each plan
# to the middle of the regions it visits. The door puzzle's reference plan takes $T = 21$ s, a step
# more than the paper's 20 s: with the two additions the planner found no plan at 20 s (see "Reproduce
# the paper"). The sampled plan (red, dashed),
# checked only at its 1 s samples, at up to 2 m/s, cuts two wall corners between them.

# %% [markdown]
# ## Fig. 1 centre: does the BRT predict what the planner and the controller can do?
#
# The paper draws 100 random initial states over scenario 1's $T = 8$ s BRT and reports that all
# inside succeed and all outside fail. Uniform samples would land nearly all outside a set that
# covers a few per cent of the map, so the states are **stratified** (`stlreach_lite.montecarlo`):
# strictly inside (every state one grid cell around is inside too), strictly outside, and within a
# cell of the zero level, where the grid's own error decides (counted apart). Each is planned by the
# MILP and, where a plan exists, executed at $\Delta t = 0.1$ s by the MPC with barriers (notebook 08
# builds it; here it only has to follow the plan). The cell prints the horizon it checks (a coarse
# grid's $T = 8$ s set at rest is empty, notebook 05 says why, and then the check runs at $T = 10$ s).

# %%
sc1 = scenarios.get("either_or")
T1 = by_fidelity(fast=10, paper=8)
if T1 != 8:
    print(f"T = {T1:g} s instead of the paper's 8 s: this grid's T = 8 s set at rest is empty (notebook 05)")
tube1 = reach.feasible_set(sc1, sc1.spec(T1))
counts1 = by_fidelity(fast={"inside": 8, "outside": 8, "boundary": 8},
                      paper={"inside": 30, "outside": 30, "boundary": 40})
check1 = montecarlo.brt_check(sc1, sc1.spec(T1), tube1, counts1)
print(check1.describe())
fig_mc, (ax, zoom) = plt.subplots(1, 2, figsize=(12, 6), layout="constrained", width_ratios=[1, 0.7])
montecarlo.draw(ax, check1)
montecarlo.draw(zoom, check1, legend=False)
zoom.set(xlim=(5.5, 9.5), ylim=(3.5, 9.5), title="the same, around T2 and the goal")
plt.show()
pieces, n_pieces = ndimage.label(tube1.slice(vx=0, vy=0).values < 0)
print(f"the T = {T1:g} s set at rest: {n_pieces} connected piece(s) on the grid, "
      f"{np.bincount(pieces.ravel())[1:].tolist()} grid points each")

# %% [markdown]
# The set at rest (black contours) has the printed number of pieces: at $T = 8$ s one, a small patch
# on $T_2$; at $T = 10$ s a second one around the goal. Circles (inside) are green, crosses (outside)
# red, and the pluses (boundary) take either colour; the white executed paths run from each green
# marker through $T_2$ (the 5 s dwell) up to the goal. And every grid node of that set at rest, not a sample
# of them:

# %%
lattice1 = montecarlo.lattice_check(sc1, sc1.spec(T1), tube1)
print(f"{len(lattice1.trials)} grid nodes inside the T = {T1:g} s set at rest:")
print(lattice1.describe())

# %% [markdown]
# **What this shows.** Inside the BRT every state plans and its plan is executed; outside none plans.
# On the boundary stratum both answers can occur: there the grid's error (about a cell) is larger
# than the distance to the zero level. The MILP plans with inputs held for 1 s, less authority than
# the continuous-time control the BRT assumes, so a state just inside the true set may have no plan;
# the computed BRT has its own error near the zero level (notebook 05), about a cell on this grid,
# and which way it goes is exercise 07.5's question.
#
# The same check for scenario 2 at $T = 10$ s. Here a state inside the BRT may have no plan: the bend
# margin a held input needs between samples, $a_{\max}\Delta t^2/8$ (the figure of "Two additions";
# more at a corner), is large against the intersection's 0.3 m gaps. The table counts how often.

# %%
sc2 = scenarios.get("intersection")
tube2 = reach.feasible_set(sc2, sc2.spec(10))
counts2 = by_fidelity(fast={"inside": 5, "outside": 5, "boundary": 5},
                      paper={"inside": 20, "outside": 20, "boundary": 20})
check2 = montecarlo.brt_check(sc2, sc2.spec(10), tube2, counts2)
print(check2.describe())

# %% [markdown]
# ## Exercises
#
# Replace `...` with your answer and run the cell (07.1 to 07.3 come earlier).
#
# **07.4 · Starting at the limit.** Start the small spec at $v_x = 0.8$, its speed limit. Redo the
# reading by hand: which predicates bind now, and can any input buy margin on them? Answer the new
# optimal $\rho$ (within 0.01), then plan it (`min_rho=None`) to check.

# %%
x_074 = [1.0, 1.5, 0.8, 0.0]
answer = ...  # the optimal rho of small_spec from x_074 (dt = 1 s), derived by hand
exercises.check("07.4", answer)

# %% [markdown]
# **07.5 · Just outside the set.** The state $(8.9, 5.1)$ at rest, right of $T_2$, lies just outside
# scenario 1's computed $T = 10$ s BRT (the cell prints the value, in metres and in grid cells): one of
# the "boundary" states above. From the printed value and the grid's error near the zero level ("What
# this shows"), predict the MILP at $T = 10$ s from there: `"feasible"` (a plan with $\rho \ge 0$) or
# `"infeasible"`? The cell after the check plans it and prints each conjunct's margin.

# %%
x_075, tube_10 = np.array([8.9, 5.1, 0.0, 0.0]), reach.feasible_set(sc1, sc1.spec(10))
value_075 = tube_10.value(x_075)
print(f"scenario 1's T = 10 s BRT at x_075: {value_075:+.3f} (feasible < 0), "
      f"{value_075 / tube_10.provenance.grid.spacing[0]:+.2f} grid cells")
answer = ...  # "feasible" or "infeasible": the MILP from x_075 at T = 10 s (dt = 1 s)
exercises.check("07.5", answer)

# %%
plan_075 = milp.plan(sc1, sc1.spec(10), x_075, dt=1.0, min_rho=None)
print(plan_075)
for conjunct in sc1.spec(10).children:
    print(f"{str(conjunct):>32}: margin {stl.robustness(conjunct, plan_075.states, 1.0):+.3f}")

# %% [markdown]
# Read it as the small spec was read: the dwell in $T_2$ and the goal's deadline both sit at $\rho$
# (candidates that bind): a deeper stay costs time the climb to the goal needs, as the speed limit and
# the target traded through $u_0$.

# %% [markdown]
# ## Summary
#
# - A predicate $a^\top x \le b$ at a step becomes a ranged row with a binary $z$ and a big-$M$; $\wedge$
#   ($z \le z_i$, $z \ge \sum z_i - (n - 1)$), $\vee$ ($z \ge z_i$, $z \le \sum z_i$), and $\Diamond$, $\Box$
#   as *or*, *and* over their windows' steps; maximising $\rho$ gives the plan of largest margin, and the
#   predicates that bind are those that trade margin against each other.
# - $M$ must bound the predicate over the state bounds (and $\rho$'s): too small cuts plans that exist,
#   too large weakens the LP relaxation that branch and bound prunes with, never the optimum itself.
# - Branch and bound solves LP relaxations, branches on a fractional binary ($z \le 0$ or $z \ge 1$),
#   keeps the best integral plan (the incumbent) and prunes every node whose relaxation cannot beat it.
# - A plan checked only at its samples can cut through a wall between them: the keep-out rows here hold
#   on the segments (the bend margin $a_{\max}\Delta t^2/8$), and every planned state can brake inside
#   the map; with both, the door puzzle's reference plan takes $T = 21$ s here.
# - The BRT predicts the planner: inside it every sampled state plans and executes, outside none
#   plans; within a grid cell of its zero level the grid's error decides (counted apart), and the
#   MILP's inputs held for 1 s have less authority than the BRT's continuous control.
#
# ## Further reading
#
# - Raman, Donzé, Maasoumy, Murray, Sangiovanni-Vincentelli, Seshia (2014), *Model predictive control
#   with signal temporal logic specifications*: the big-$M$ encoding of STL used here.
# - Kurtz & Lin (2022), *Mixed-integer programming for signal temporal logic with fewer binary
#   variables*: stlpy, where scenario 1 comes from, and tighter encodings.
# - Belta & Sadraddini (2019), *Formal methods for control synthesis: an optimization perspective*:
#   the survey of temporal-logic planning as optimisation.
# - Karaman & Frazzoli (2011), *Linear temporal logic vehicle routing with applications to multi-UAV
#   mission planning*: MILP for temporal logic missions.
# - Wolff, Topcu, Murray (2014), *Optimization-based trajectory generation with linear temporal
#   logic specifications*: a compact mixed-integer encoding of LTL over trajectories.

# %% [markdown]
# ## Reproduce the paper
#
# **Reproduces** the global planner of section 3.3.1 (eqs. (mpc1)-(mpc3)) and the Monte Carlo of Fig. 1
# centre (initial states planned by the MILP and executed by the MPC over the $T = 8$ s BRT). The
# executed trajectories of Figs. 2 and 3 right are drawn by notebook 08, after the MPC that executes
# them. **Needs** highspy (HiGHS; Gurobi is optional) and scipy, casadi for the executing MPC, and the
# tubes of notebook 05. **Takes** about a minute at the fast fidelity once the tubes are there.
#
# The cell below writes the rows of the reproduction report (`paper_figures/REPORT.md`, at the fidelity
# of this run) and the figures of `paper_figures/`, and asserts the claims checked.
#
# **Fidelities and caches.** The Monte Carlo runs at $T = 8$ s on the paper grid
# (`STLREACH_FIDELITY=paper`, about 5 minutes once the tubes are cached) and at $T = 10$ s on the
# coarse grid of a quick run (its $T = 8$ s set at rest is empty, notebook 05), with fewer states per
# stratum. The door puzzle's Monte Carlo is left out: its MILP takes 20-40 s per state
# (`montecarlo.brt_check(scenarios.get("door_key"), ...)` runs it). MILP answers are cached, keyed by
# every input of the question; the reference plans, among them the door puzzle's 1-2 minutes of HiGHS,
# ship with the package (`python -m stlreach_lite ship-plans` solves them anew). The door puzzle's is at
# $T = 21$ s: at 20 s, with both additions, the planner found no plan (`milp.plan(door, door.spec(20),
# x0, dt=1.0, min_rho=None)`, a minute or two of HiGHS, not run here). The closing asserts
# allow a tenth of scenario 2's inside states without a plan.

# %%
report.save_figure(fig_plans, "07_milp_plans")
report.save_figure(fig_bend, "07_held_input_bend")
report.save_figure(fig_mc, "fig1_center_monte_carlo")
report.add_row(NOTEBOOK, "Fig. 1 centre", f"initial states: inside the BRT succeed, outside fail (T = {T1:g} s)",
               "all inside succeed, all outside fail", check1.describe(brief=True),
               f"stratified, {len(check1.trials)} states; MILP dt = 1 s, then the MPC with barriers"
               + ("; T = 10 s at the fast fidelity (its grid's T = 8 s set is empty)" if T1 != 8 else ""))
report.add_row(NOTEBOOK, "Fig. 1 centre", f"every grid node of the T = {T1:g} s set at rest: planned and executed",
               "non-empty set (drawn)", f"{lattice1.count('inside', True, True)} of {len(lattice1.trials)}",
               f"grid {tube1.provenance.grid.describe()}, {tube1.provenance.accuracy} scheme")
report.add_row(NOTEBOOK, "Monte Carlo, intersection", "BRT vs MILP and MPC, T = 10 s", "-", check2.describe(brief=True),
               f"stratified, {len(check2.trials)} states (beyond the paper)")
solve_seconds = np.array([t.plan.solve_seconds for c in (check1, check2) for t in c.trials])
report.add_row(NOTEBOOK, "MILP", "HiGHS solve seconds over the Monte Carlo (scenarios 1 and 2)", "-",
               f"median {np.median(solve_seconds):.2f}, max {solve_seconds.max():.2f}",
               f"models {plans['either_or'].model_size['binaries']} / {plans['intersection'].model_size['binaries']}"
               " binaries")
assert lattice1.count("inside", True, True) == len(lattice1.trials) > 0, lattice1.describe()
# the paper's claim, on the strata where the grid can answer
assert check1.count("inside", planned=True, executed=True) == check1.count("inside") > 0, check1.describe()
for check in (check1, check2):
    assert check.count("outside", planned=False) == check.count("outside") > 0, check.describe()
assert check2.count("inside", planned=True, executed=True) >= 0.9 * check2.count("inside") > 0, check2.describe()
for name, plan in plans.items():
    assert plan.feasible and plan.clearance(substeps=100) > 0, (name, plan)
assert sampled.clearance() < 0  # the sampled encoding's plan does cut a corner
assert abs(np.max(chord - held) - a_max * dt_plan**2 / 8) < 1e-4  # the bend margin
