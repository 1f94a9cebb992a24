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
# # 02 · Reachable sets: value functions and the HJ equation
#
# **You will learn**
# - what a backward reachable tube (BRT) is, and how its value function turns "can the system get
#   there in time?" into a sign (the paper's section 2.2, eqs. brt and Bellman);
# - where the Hamilton-Jacobi equation comes from: you write one step of grid value iteration (the
#   dynamic programming principle) for one axis of the double integrator, and its limit as the time
#   step shrinks is the HJ variational inequality;
# - how hj-reachability solves that equation on a grid, checked against your value iteration and
#   against a closed form on the same axis;
# - how $\square$ (stay in a set) becomes the `keep` stage: the complement of the paper's minimal BRT;
# - how far a grid scheme moves a set's boundary (its *dissipation*), which every later "within a
#   cell or two" refers to.
#
# **Builds on** lesson 01: a specification's margin as one signed number (here the value function's,
# negative where the answer is yes). Lesson 03 builds on this one: every STL operator as a set.

# %%
import functools

import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import closed_form, exercises, hjsolve, reach, report, schemes, value_iteration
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
# ## Build it: value iteration, from dynamic programming to the HJ equation
#
# Eq. Bellman is an optimisation over whole input signals. Dynamic programming cuts it into short
# steps. Write $h$ for $h_{\mathcal R^M}$ and cut the horizon at $t + \delta$: a trajectory either
# reaches the target within $[t, t + \delta]$, or it is at $\xi(t + \delta)$ then, still in the
# constraint, and the best it can do from there is worth $h(t + \delta, \xi(t + \delta))$. This is the
# **dynamic programming principle**:
#
# $$h(t, x) = \inf_{u(\cdot)} \min\Big\{\min_{s \in [t, t+\delta]} \max\big\{h_{\mathcal T}(\xi(s)),
#   \max_{\tau \in [t, s]} h_{\mathcal C}(\xi(\tau))\big\},\
#   \max\big\{\max_{\tau \in [t, t+\delta]} h_{\mathcal C}(\xi(\tau)),\ h(t + \delta, \xi(t + \delta))\big\}\Big\}.$$
#
# **On a grid.** Take one step $\delta = \Delta t$, hold one input $u$ over it, look at the target and
# the constraint at the step's start only, and move with one Euler step,
# $\xi(t + \Delta t) \approx x + f(x, u)\,\Delta t$. With $V_k$ the value on the grid's nodes at
# $t_k = k\,\Delta t$ and $V_N = \max(h_{\mathcal T}, h_{\mathcal C})$ at $t_N = T$, the principle
# becomes the **Bellman recursion**, run backward from $k = N - 1$ to $0$:
#
# $$V_k(x) = \max\Big\{h_{\mathcal C}(x),\ \min\big\{h_{\mathcal T}(x),\
#   \min_{u} V_{k+1}\big(x + f(x, u)\,\Delta t\big)\big\}\Big\}.$$
#
# The landing point $x + f\,\Delta t$ lies between nodes in general, so $V_{k+1}$ is read there by
# linear interpolation. Without a constraint ($h_{\mathcal C} = -\infty$) it is the reach recursion
# $V_k = \min(h_{\mathcal T}, \min_u V_{k+1}(x + f\,\Delta t))$: stop in the target now, or take the
# best input for $\Delta t$ and go on optimally. This is value iteration with the target as a
# stopping cost.
#
# **One axis.** $x = (p, v)$, $f(x, u) = (v, u)$, $|u| \le a_{max}$: the state lands at
# $(p + v\,\Delta t,\ v + u\,\Delta t)$. Which inputs must the $\min_u$ try? The input moves only the
# second coordinate, by $u\,\Delta t$, so for a short step and a smooth $V_{k+1}$ the read-out is
# $V_{k+1}(p + v\,\Delta t,\ v + u\,\Delta t) \approx V_{k+1}(p + v\,\Delta t,\ v) + \partial_v V_{k+1}\,u\,\Delta t$:
# linear in $u$, so its minimum over $[-a_{max}, a_{max}]$ is at an end, and the best input is
# bang-bang, $u = -a_{max}\,\mathrm{sign}(\partial_v V_{k+1})$. Inside the speed limit $|v| \le 1$
# the two ends would do; *on* it, full acceleration leaves the constraint, and the best input is to
# cruise, $u = 0$: the "accelerate, then cruise" of the closed form below. So $u \in \{-a_{max}, 0, a_{max}\}$ suffices
# (the library's value iteration is run with two and with eleven inputs further down, to see it).

# %% [markdown]
# **02.1 · One Bellman step.** Write one backward step of the reach recursion for one axis. Your
# function is called on grids, steps and bounds you do not see, and compared with the library's
# `value_iteration.bellman_step`.

# %%
def bellman_step(V_next, p, v, dt, a_max, target):
    """One backward step of the reach recursion, V_k = min(target, min_u V_next(x + f(x, u) dt)).

    p, v: the grid's increasing node coordinates; dt: the step [s]; a_max: the input bound, the
    inputs tried are u in {-a_max, 0, a_max}; V_next, target: arrays of shape (len(p), len(v)),
    entry [i, j] the value at (p[i], v[j]). Return V_k, the same shape. V_next between nodes is
    read by linear interpolation in p and v; a landing point off the grid is read at its edge."""
    raise NotImplementedError  # your few lines here


exercises.check("02.1", bellman_step)

# %% [markdown]
# **The limit: the HJ variational inequality.** Let $\Delta t \to 0$ in the reach recursion. For a
# differentiable value, the read-out after one step is
# $V(t + \Delta t, x + f\,\Delta t) = V(t, x) + \Delta t\,(\partial_t V + \nabla V \cdot f) + o(\Delta t)$.
# Put it in the recursion and subtract $V(t, x)$ from both entries of the $\min$:
#
# $$0 = \min\Big\{h_{\mathcal T}(x) - V(t, x),\
#   \Delta t\,\big(\partial_t V + \min_u \nabla V \cdot f(x, u)\big) + o(\Delta t)\Big\}.$$
#
# A $\min$ of two numbers is zero when both are $\ge 0$ and one is $0$; scaling the second by
# $1/\Delta t > 0$ keeps that true. So in the limit
#
# $$\min\Big\{h_{\mathcal T} - h,\ \partial_t h + \min_u \nabla_x h \cdot f(x, u)\Big\} = 0,\qquad
#   h(T, x) = h_{\mathcal T}(x),$$
#
# and with the constraint's outer $\max$ the **HJ variational inequality** of the reach-avoid value:
#
# $$\max\Big\{\min\big\{\partial_t h + \min_{u} \nabla_x h \cdot f(x, u),\ h_{\mathcal T} - h\big\},\
#   h_{\mathcal C} - h\Big\} = 0, \qquad h(T, x) = \max(h_{\mathcal T}, h_{\mathcal C})(T, x).$$
#
# Read it case by case: where stopping is not best ($h < h_{\mathcal T}$) and the constraint does
# not bind, the value is carried along the best input, the PDE $\partial_t h + H(x, \nabla h) = 0$
# with the Hamiltonian $H(x, \lambda) = \min_u \lambda \cdot f(x, u)$; where $h = h_{\mathcal T}$,
# stopping is best; and $h$ is never below $h_{\mathcal C}$. Where $h$ has kinks it has no gradient,
# and the equation holds in the viscosity sense, the one the upwind schemes below approximate. A
# solver does what the Bellman step did, in the same order: one step of the PDE on the grid, then the
# **reach-avoid projection** $h \leftarrow \max(\min(h, h_{\mathcal T}), h_{\mathcal C})$.
#
# ## The paper's system: two decoupled axes
#
# > **The 4-D double integrator.** Every scenario of the paper drives a point mass in the plane:
# > $x = (p_x, p_y, v_x, v_y)$, $u = (a_x, a_y)$, $\dot x = A x + B u$ with, in continuous time,
# > $A = \begin{bmatrix} 0 & I \\ 0 & 0 \end{bmatrix}$, $B = \begin{bmatrix} 0 \\ I \end{bmatrix}$
# > ($I$ the 2x2 identity) and bounds per axis, in scenario 1 $|u_i| \le 0.5$ and $|v_i| \le 1$.
# > No entry couples $x$ to $y$ and the bounds are boxes, so the plant is two copies of one axis,
# > $\dot p = v$, $\dot v = u$ (`dynamics.hj_dynamics`): a state can be in a box at time $t$ exactly
# > when each axis can be in its interval then, so this lesson works on one axis. The paper prints
# > $A = \begin{bmatrix} I & I \\ 0 & I \end{bmatrix}$, stlpy's discrete Euler step at $\Delta t = 1$ s;
# > lessons 07 and 08 use the exact zero-order hold (`dynamics.zoh_discretisation`).
#
# ## One axis: value iteration, hj-reachability and a closed form
#
# One axis of the double integrator, $\dot p = v$, $\dot v = u$, $|u| \le 0.5$, $|v| \le 1$ (the
# constraint), and the target $|p| \le 0.5$. Here $H(x, \lambda) = \lambda_p v - 0.5\,|\lambda_v|$.
# One `hj.solve` does it (`hjsolve.plain_reach_avoid`); the dashed lines are the closed form
# (`closed_form`: full acceleration, then cruise), which nobody had to solve a PDE for. It is drawn as
# the zero level of a continuous margin (`closed_form.axis_reach_margin`, in metres), so that its line
# is the true boundary between the grid's nodes, not a staircase of cells.

# %%
p_axis, v_axis = np.linspace(-6, 6, 121), np.linspace(-1.2, 1.2, 49)  # 0.1 m cells; room for exercise 02.2
P, V = np.meshgrid(p_axis, v_axis, indexing="ij")
h_target, h_bounds = np.abs(P) - 0.5, np.abs(V) - 1.0
remaining, values = hjsolve.plain_reach_avoid((p_axis, v_axis), "double_integrator", (0.5,), h_target, h_bounds,
                                              horizon=4.0, times=5)
h_wall = np.maximum(0.25 - np.abs(P - 2.0), h_bounds)  # and now a wall at 1.75 <= p <= 2.25 to avoid
_, walled = hjsolve.plain_reach_avoid((p_axis, v_axis), "double_integrator", (0.5,), h_target, h_wall,
                                      horizon=4.0, times=5)

fig, (ax, ax_w) = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
for k, color in zip((1, 2, 4), ("tab:blue", "tab:orange", "tab:green")):
    ax.contour(p_axis, v_axis, values[k].T, levels=[0], colors=color)
    truth_margin = np.maximum(closed_form.axis_reach_margin(P, V, -0.5, 0.5, remaining[k], 0.5, 1.0), h_bounds)
    ax.contour(p_axis, v_axis, truth_margin.T, levels=[0], colors=color, linestyles="--")
    ax.plot([], [], color=color, label=f"h = 0 with {remaining[k]:g} s to go")
ax.plot([], [], color="k", ls="--", label="dashed: the closed form")
ax.axvspan(-0.5, 0.5, color="tab:green", alpha=0.15)
ax.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]", title="reach $|p| \\leq 0.5$ (shaded) with hj-reachability")
fig.legend(*ax.get_legend_handles_labels(), loc="outside lower left", ncol=4, fontsize=9)
ax_w.contourf(p_axis, v_axis, walled[-1].T, levels=[-10, 0], colors=["tab:blue"], alpha=0.3)
ax_w.contour(p_axis, v_axis, values[-1].T, levels=[0], colors="k", linestyles=":")
ax_w.axvspan(1.75, 2.25, color="tab:red", alpha=0.4)
ax_w.axvspan(-0.5, 0.5, color="tab:green", alpha=0.15)
ax_w.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]",
         title="reach-avoid with a wall (red), 4 s: blue\n(dotted: the set without the wall)")
plt.show()

# %% [markdown]
# **Reading it.** The set grows with the time to go, and it leans: moving toward the target
# ($v < 0$ on the right) helps, moving away costs the time to turn round. The solver's lines sit just
# inside the closed form's: the grid's error is conservative here (a later section measures it). With
# the wall, every state on its right loses: on one axis there is no way around. Every later stage of
# the engine is this problem in 4-D, with targets and constraints that change over time.
#
# **Your Bellman step at scale.** `value_iteration.reach_avoid_values` runs the recursion you wrote,
# with the constraint's $\max$, over 4 s on grids of (p, v): below on the lesson's grid (0.1 m by
# 0.05 m/s cells) with steps of 0.1 s and 0.05 s, on a grid twice as fine, and with other input sets,
# each against the closed form.

# %%
def value_iteration_run(cell: float, dt: float, controls=value_iteration.CONTROLS) -> dict:
    """Value iteration for the one-axis reach-avoid problem (4 s to go) with cells of ``cell`` m by
    ``cell / 2`` m/s, and its set against the closed form."""
    p = np.linspace(-6, 6, int(round(12 / cell)) + 1)
    v = np.linspace(-1.2, 1.2, int(round(2.4 / (cell / 2))) + 1)
    Pg, Vg = np.meshgrid(p, v, indexing="ij")
    _, vals = value_iteration.reach_avoid_values(p, v, 0.5, np.abs(Pg) - 0.5, np.abs(Vg) - 1.0, horizon=4.0, dt=dt,
                                                 controls=controls)
    return {"value": vals[-1], "comparison": reach.compare_sets(vals[-1] < 0, truth(cell), np.abs(Vg) <= 1,
                                                                margin_cells=1)}


@functools.cache
def truth(cell: float) -> np.ndarray:
    """The closed form's BRT (4 s to go) on value_iteration_run's grid of cells of ``cell`` m by ``cell / 2`` m/s."""
    Pg, Vg = np.meshgrid(np.linspace(-6, 6, int(round(12 / cell)) + 1),
                         np.linspace(-1.2, 1.2, int(round(2.4 / (cell / 2))) + 1), indexing="ij")
    return closed_form.axis_reach_within(Pg, Vg, -0.5, 0.5, 4.0, 0.5, 1.0) & (np.abs(Vg) <= 1)


vi_runs = {(cell, dt): value_iteration_run(cell, dt) for cell, dt in ((0.1, 0.1), (0.1, 0.05), (0.05, 0.05))}
hj_vs_truth = reach.compare_sets(values[-1] < 0, truth(0.1), np.abs(V) <= 1, margin_cells=1)
truth_4s = np.maximum(closed_form.axis_reach_margin(P, V, -0.5, 0.5, 4.0, 0.5, 1.0), h_bounds)  # <= 0 on the BRT


def lost(c) -> float:
    return c.false_infeasible / c.true_feasible


fig_vi, (ax, ax_zoom) = plt.subplots(1, 2, figsize=(13, 4.8), layout="constrained")
for a in (ax, ax_zoom):
    a.contour(p_axis, v_axis, vi_runs[(0.1, 0.1)]["value"].T, levels=[0], colors="tab:purple", linewidths=2.5)
    a.contour(p_axis, v_axis, vi_runs[(0.1, 0.05)]["value"].T, levels=[0], colors="tab:purple", linestyles=":")
    a.contour(p_axis, v_axis, values[-1].T, levels=[0], colors="tab:blue")
    a.contour(p_axis, v_axis, truth_4s.T, levels=[0], colors="k", linestyles="--")
    a.set(xlabel="$p$ [m]", ylabel="$v$ [m/s]")
ax.axvspan(-0.5, 0.5, color="tab:green", alpha=0.15)
ax.add_patch(plt.Rectangle((2.0, -1.1), 2.8, 1.1, fill=False, ec="0.4", ls="-."))
ax.set(xlim=(-5.5, 5.5), title="the BRT of $|p| \\leq 0.5$ (shaded) with 4 s to go, 0.1 m x 0.05 m/s cells")
ax_zoom.set(xlim=(2.0, 4.8), ylim=(-1.1, 0.0), title="zoom on the dash-dotted box: where the methods differ")
for name, style in (("value iteration, dt = 0.1 s", dict(color="tab:purple", lw=2.5)),
                    ("value iteration, dt = 0.05 s", dict(color="tab:purple", ls=":")),
                    ("hj-reachability (the PDE, ENO2)", dict(color="tab:blue")),
                    ("closed form", dict(color="k", ls="--"))):
    ax.plot([], [], label=name, **style)
fig_vi.legend(loc="outside lower center", ncol=4, fontsize=9)
plt.show()
print(f"hj-reachability (ENO2, the same grid): {lost(hj_vs_truth):.1%} of the true BRT lost, "
      f"{hj_vs_truth.false_feasible} states wrongly feasible")
for (cell, dt), run in vi_runs.items():
    print(f"value iteration, cells {cell:g} m, dt = {dt:g} s: {lost(run['comparison']):.1%} lost, "
          f"{run['comparison'].false_feasible} wrongly feasible")

# %% [markdown]
# **Reading it.** All the sets agree away from the boundary, and every grid method errs on the safe
# side: no state wrongly feasible, some lost near the edge. Value iteration errs twice: its input is
# held over each step (a held input can do less), and each step reads $V_{k+1}$ between nodes by
# linear interpolation, which averages neighbours (numerical dissipation, once per step). At
# $\Delta t = 0.1$ s every input moves $v$ by 0 or one cell, so the landing points are nodes in $v$:
# the averaging is mild, and value iteration loses fewer states than hj-reachability's ENO2 here.
#
# **Step and cell.** Halve the step at the same cell and it loses about twice as many (landing points
# between nodes in $v$ too, twice as many interpolations). Halve cell and step together and the loss
# about halves: two comparisons, not a rate. The error bound follows from the count: $T / \Delta t$
# steps, each interpolating once with an error up to order $\Delta x$, $T\,\Delta x / \Delta t$ in all.
# It converges only when the cell shrinks faster than the step, $\Delta x / \Delta t \to 0$: the second
# run loses more, as it predicts; the third does better than it promises.
#
# **The inputs.** Without $u = 0$ the axis cannot cruise at the speed limit, and loses more; eleven
# inputs do no better than three, as the bang-bang argument said:

# %%
inputs_study = {"{-a, a}": lost(value_iteration_run(0.1, 0.1, (-1.0, 1.0))["comparison"]),
                "{-a, 0, a}": lost(vi_runs[(0.1, 0.1)]["comparison"]),
                "eleven in [-a, a]": lost(value_iteration_run(0.1, 0.1, tuple(np.linspace(-1, 1, 11)))["comparison"])}
print("value iteration, cells 0.1 m, dt = 0.1 s, inputs",
      "; ".join(f"{k}: {share:.1%} lost" for k, share in inputs_study.items()))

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
# The engine calls this the **keep** stage (every programme lesson 03 prints has one).
# On one axis, "keep $|p| \le 2$ for 4 s" is feasible exactly when full braking stops the axis
# before the edge, $p + v|v|/(2 \cdot 0.5) \in [-2, 2]$ (`closed_form.axis_can_stay`):

# %%
h_stay = np.maximum(np.abs(P) - 2.0, h_bounds)  # phi: |p| <= 2 and |v| <= 1
_, kept = hjsolve.plain_keep((p_axis, v_axis), "double_integrator", (0.5,), h_stay, horizon=4.0, times=2)
can_stay = closed_form.axis_can_stay(P, V, -2.0, 2.0, 4.0, 0.5) & (np.abs(V) <= 1)
stay_margin = np.maximum(closed_form.axis_stay_margin(P, V, -2.0, 2.0, 4.0, 0.5), h_bounds)  # <= 0 on can_stay
fig_keep, ax = plt.subplots(figsize=(6, 4))
ax.contourf(p_axis, v_axis, kept[-1].T, levels=[-10, 0], colors=["tab:blue"], alpha=0.3)
ax.contourf(p_axis, v_axis, kept[-1].T, levels=[0, 10], colors=["tab:red"], alpha=0.12)
ax.contour(p_axis, v_axis, stay_margin.T, levels=[0], colors="k", linestyles="--")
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
# (`schemes.axis_reach`).

# %%
GRIDS = by_fidelity(fast=(41, 81), paper=(41, 81, 161))
SCHEMES = {"low": "tab:red", "medium": "tab:orange", "very_high": "tab:blue"}
print("grids (position points):", GRIDS, "| schemes:", ", ".join(SCHEMES))
study = {(scheme, n): schemes.axis_reach(n, scheme) for scheme in SCHEMES for n in GRIDS}

fig_schemes, (ax_zoom, ax_lost, ax_err) = plt.subplots(1, 3, figsize=(15, 4.6), layout="constrained")
for scheme, color in SCHEMES.items():
    run = study[(scheme, 81)]
    ax_zoom.contour(run.p, run.v, run.value.T, levels=[0], colors=color)
    ax_zoom.plot([], [], color=color, label=scheme)
    runs = [study[(scheme, n)] for n in GRIDS]
    cell_sizes = [r.cell for r in runs]
    ax_lost.plot(cell_sizes, [r.comparison.false_infeasible / r.comparison.true_feasible for r in runs], "o-",
                 color=color, label=scheme)
    ax_err.plot(cell_sizes, [r.comparison.worst_cells * r.cell for r in runs], "o-", color=color, label=scheme)
run = study[("medium", 81)]
P81, V81 = np.meshgrid(run.p, run.v, indexing="ij")
ax_zoom.contour(run.p, run.v, np.maximum(closed_form.axis_reach_margin(P81, V81, -0.5, 0.5, 4.0, 0.5, 1.0),
                                         np.abs(V81) - 1.0).T, levels=[0], colors="k", linestyles="--")
ax_zoom.plot([], [], color="k", ls="--", label="closed form")
ax_zoom.set(xlim=(1.5, 4.0), ylim=(-1.05, 0.6), xlabel="$p$ [m]", ylabel="$v$ [m/s]",
            title="the boundary on 81 points, zoomed")
ax_lost.set(xlabel="cell size [m]", ylabel="share of the true BRT lost", xscale="log", yscale="log",
            title="states wrongly called infeasible")
ax_err.set(xlabel="cell size [m]", ylabel="worst disagreement [m]", xscale="log", ylim=(0, None),
           title="the farthest of them from the true boundary")
fig_schemes.legend(*ax_zoom.get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=9)
plt.show()
for (scheme, n), run in study.items():
    c = run.comparison
    print(f"{scheme:>9}, {n:>3} points ({run.cell:.3f} m cells): {c.false_infeasible} states wrongly infeasible "
          f"({c.false_infeasible / c.true_feasible:.1%} of the true BRT), {c.false_feasible} wrongly feasible, "
          f"at most {c.worst_cells} cell(s), {c.worst_cells * run.cell:.2f} m, from the true boundary")
for n in GRIDS:
    lost_states = {scheme: study[(scheme, n)].comparison.false_infeasible for scheme in SCHEMES}
    print(f"{n:>3} points: very_high loses {1 - lost_states['very_high'] / lost_states['medium']:.0%} fewer states "
          f"than medium, low {lost_states['low'] / lost_states['medium']:.1f} times as many")

# %% [markdown]
# **Reading it.** Every scheme errs on the safe side here: no state is wrongly called feasible, some
# are wrongly called infeasible: the computed BRT is an inner approximation. The share lost halves
# with each halving of the cell for every scheme (first-order convergence of the set), and the
# higher-order schemes lose less (the last lines). Most lost states lie within one cell of the true
# boundary; the farthest (the "at most" above, the third panel in metres) sit where the boundary has
# a corner (the speed limit meets the edge of what full acceleration reaches). There the error
# shrinks with the cell for the higher-order schemes, and `low`'s does not shrink at all: its worst
# cell count doubles from 41 to 81 points, the same distance in metres. Away from the corner, this
# is the error behind "within a cell or two of the boundary" in notebooks 03 and 05-08,
# and why a thin set (scenario 1 at $T = 8$ s, notebook 05) can vanish on a coarse grid.

# %% [markdown]
# ## Exercises
#
# Each exercise ends in a cell with `answer = ...`: replace the `...` with your answer and run the
# cell; the check says whether it is right, and if not, gives a hint.
#
# **02.2 · Stronger brakes.** In the one-axis example, allow $|u| \le 1$ instead of 0.5. With 4 s to go,
# from rest, how far (in metres) from the target's edge can the axis start and still reach it? Work
# it out from the bang-bang argument of the Build it, keeping the speed limit $|v| \le 1$; you can
# re-run the solve with `(1.0,)` to see it (the axis spans $\pm 6$ m, room for the answer).

# %%
answer = ...  # metres from the target's edge, at rest, 4 s to go, |u| <= 1
exercises.check("02.2", answer)

# %% [markdown]
# **02.3 · A wall you can cross fast.** Make the wall forbidden only for $|v| < 0.5$. Write the avoid
# set as a function `forbidden(p, v)`, positive exactly where the state is forbidden (inside the
# wall $1.75 \le p \le 2.25$ *and* slow). That is the same sign as the constraint $h_{\mathcal C}$ of the
# solve, which is positive outside the allowed set. The wall alone is `0.25 - np.abs(p - 2.0)`, "slow"
# is `0.5 - np.abs(v)`, each positive inside its set: how do two conditions that must *both* hold
# combine, with this sign? Then try it in the solve (`np.maximum(forbidden(P, V), h_bounds)` as the
# constraint argument) and compare with the walled figure above.

# %%
def forbidden(p, v):
    return ...  # positive inside the wall and slow


exercises.check("02.3", forbidden)

# %% [markdown]
# **02.4 · A Hamiltonian by hand.** A vehicle that brakes harder than it accelerates: on one axis,
# $\dot p = v$, $\dot v = u$ with $-0.8 \le u \le 0.3$. At the state $(p, v) = (1, 0.8)$ the value's
# gradient is $\nabla h = (\lambda_p, \lambda_v) = (2, 3)$. What is the Hamiltonian
# $H(x, \lambda) = \min_u \lambda \cdot f(x, u)$ there? (Which end of the input interval attains it,
# and why an end?)

# %%
answer = ...  # a number: H(x, lambda) at x = (1, 0.8), lambda = (2, 3), -0.8 <= u <= 0.3
exercises.check("02.4", answer)

# %% [markdown]
# **02.5 · How fast toward the edge?** At $p = 1.5$ m, what is the largest speed toward the edge
# ($v > 0$) from which the axis ($|u| \le 0.5$) can still keep $|p| \le 2$ for 4 s? Derive it from
# the braking argument of the keep stage, then find it on the blue band of its figure.

# %%
answer = ...  # m/s: the largest v > 0 at p = 1.5 m that can keep |p| <= 2 for 4 s
exercises.check("02.5", answer)

# %% [markdown]
# ## Summary
#
# - A BRT is the set of states from which some input reaches a target in time while keeping a
#   constraint; its value function $h$ is negative exactly there, and its size is a margin.
# - The dynamic programming principle cuts eq. Bellman into steps: on a grid, the Bellman recursion
#   $V_k = \max\{h_{\mathcal C}, \min\{h_{\mathcal T}, \min_u V_{k+1}(x + f\,\Delta t)\}\}$ (value
#   iteration, which you wrote for one axis), and as $\Delta t \to 0$ the HJ variational inequality.
#   A bang-bang problem needs only the ends of the input set (the Hamiltonian is linear in $u$,
#   exercise 02.4), and $u = 0$ where a state constraint binds.
# - The paper's 4-D double integrator is two decoupled copies of this axis; its printed $A$ is a
#   discrete Euler step, the planners use the exact zero-order hold.
# - hj-reachability computes $h$ backward in time the same way: one step of the HJ PDE, then the
#   reach-avoid projection $h \leftarrow \max(\min(h, h_{\mathcal T}), h_{\mathcal C})$. Value
#   iteration smears once per step, so a shorter step alone loses more.
# - Grid schemes are dissipative: the computed BRT lies inside the true one (on the safe side), most
#   of its error within a cell of the boundary, a few cells at the boundary's corners; the lost share
#   halves with the cell size, and WENO5 loses less than ENO2.
# - $\square$ (stay in a set) is the `keep` stage: the complement of a minimal BRT, one value function
#   solved like a reach with no target. Lesson 03 turns every STL operator into such a stage, and
#   finds where the correspondence breaks.
#
# ## Further reading
#
# - S. Bansal, M. Chen, S. Herbert, C. Tomlin, "Hamilton-Jacobi reachability: a brief overview and
#   recent advances", CDC 2017 (BRTs, value functions, the HJ-VI).
# - J. Fisac, M. Chen, C. Tomlin, S. Sastry, "Reach-avoid problems with time-varying dynamics,
#   targets and constraints", HSCC 2015 (the reach-avoid variational inequality).
# - I. Mitchell, "A toolbox of level set methods", 2007, and S. Osher, R. Fedkiw, *Level Set Methods
#   and Dynamic Implicit Surfaces*, 2003 (the upwind ENO/WENO schemes and their dissipation).
# - hj-reachability (StanfordASL), the JAX solver used here: its quickstart notebook.
# - R. Tedrake, *Underactuated Robotics*, the dynamic programming chapter (value iteration on a grid
#   for this double integrator), and M. Falcone, R. Ferretti, *Semi-Lagrangian Approximation Schemes
#   for Linear and Hamilton-Jacobi Equations*, SIAM 2013 (the Bellman recursion with interpolation as
#   a scheme for the HJ equation, and its convergence: the bound with its term of order $\Delta x / \Delta t$).
#
# ## Reproduce the paper
#
# This lesson reproduces the one-axis BRTs of section 2.2 against a closed form, with each scheme's
# error counted. It needs jax + hj-reachability, numpy, scipy and matplotlib, and takes well under a
# minute on 2 cores at the fast fidelity. The scheme study's figure and its numbers go to
# `paper_figures/<fidelity>/` and to a row of `paper_figures/REPORT.md`; the cell below also checks
# that the lesson's claims hold on this run.
#
# **Fidelity.** `STLREACH_FIDELITY=fast` (the default) and `paper` differ here in one place: the
# scheme study adds a third, finer grid (161 points). The one-axis solves, the keep stage and the
# value iteration are the same at both.

# %%
report.save_figure(fig_schemes, "02_scheme_dissipation")
worst = {scheme: max(study[(scheme, n)].comparison.worst_cells for n in GRIDS) for scheme in SCHEMES}
finest = {scheme: study[(scheme, GRIDS[-1])].comparison for scheme in SCHEMES}
report.add_row(NOTEBOOK, "Sec. 2.2 (schemes)", "one-axis BRT vs closed form: worst cells over "
               f"{', '.join(map(str, GRIDS))} points / share of the BRT lost at {GRIDS[-1]}", "-",
               ", ".join(f"{s} {worst[s]} / {c.false_infeasible / c.true_feasible:.1%}" for s, c in finest.items()),
               "no state wrongly feasible: dissipation shrinks the set (an inner approximation)")
assert keep_vs_truth.far_false_feasible == 0 and keep_vs_truth.far_false_infeasible == 0  # keep = closed form
assert all(run.comparison.far_false_feasible == 0 for run in study.values())  # schemes err on the safe side
assert worst["very_high"] <= worst["medium"] <= worst["low"]
# Build it: every grid method errs on the safe side; value iteration at dt = 0.1 s loses fewer states than
# hj-reachability, at 0.05 s more; halving cell and step together about halves its loss, halving the step
# alone about doubles it; u = 0 matters at the speed limit, more inputs do not
assert hj_vs_truth.false_feasible == 0 and all(run["comparison"].false_feasible == 0 for run in vi_runs.values())
vi_lost = {key: lost(run["comparison"]) for key, run in vi_runs.items()}
assert vi_lost[(0.1, 0.1)] < lost(hj_vs_truth) < vi_lost[(0.1, 0.05)]
assert vi_lost[(0.1, 0.05)] > 1.5 * vi_lost[(0.1, 0.1)] and vi_lost[(0.05, 0.05)] < 0.7 * vi_lost[(0.1, 0.1)]
assert inputs_study["{-a, a}"] > inputs_study["{-a, 0, a}"] == inputs_study["eleven in [-a, a]"]
