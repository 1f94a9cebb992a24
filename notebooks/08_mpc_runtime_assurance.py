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
# # 08 · MPC with barrier constraints
#
# **You will learn**
# - the receding horizon: solve over $N$ steps, apply the first input, repeat (you write it on one axis);
# - forward invariance and the discrete-time barrier condition $h(x_{k+1}) \ge (1-\gamma)\,h(x_k)$, why
#   a plain distance is not a barrier for a double integrator, and the braking barrier that is (you write it);
# - how an MPC that tracks the MILP plan with one such condition per obstacle stays safe when the
#   obstacle moves (Fig. 1 right), and the executed trajectories of Figs. 2 and 3 right over their BRTs;
# - what the paper's "recursive feasibility and provable safety" assumes, and how to tell a
#   controller's failure from a motion nobody could have avoided (a clairvoyant check).
#
# **Builds on** notebook 07 (the MILP plans it tracks) and notebook 05 (the BRTs it draws them over).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
from tqdm.auto import tqdm

from stlreach_lite import barriers, clairvoyant, exercises, milp, mpc, plotting, reach, report, scenarios, widgets
from stlreach_lite.config import by_fidelity

NOTEBOOK = "08_mpc_runtime_assurance"
DT = 0.1
LABELS = {c: style[0] for c, style in plotting.RUN_STYLES.items()}

# %% [markdown]
# ## Build it: the receding horizon
#
# A model predictive controller solves, at every sample $k$, an optimal control problem over the
# next $N$ steps from the measured state $x_k$, applies only the first input $u_{0|k}$, lets the
# plant move one step, and solves again from $x_{k+1}$ over a horizon shifted by one step. The rest
# of each solution is thrown away: that is what makes it feedback. On one axis of the double
# integrator, $x = (p, v)$, with the exact zero-order-hold model
# $x_{l+1|k} = A_d x_{l|k} + B_d u_{l|k}$, $A_d = \begin{bmatrix}1 & \Delta t\\ 0 & 1\end{bmatrix}$,
# $B_d = \begin{bmatrix}\Delta t^2/2\\ \Delta t\end{bmatrix}$, eq. (mpc_single) without obstacles reads
#
# $$\min_{u_{0|k},\dots,u_{N-1|k}}\; \|x_{N|k}-\bar x\|_P^2 + \sum_{l=0}^{N-1} \|x_{l|k}-\bar x\|_Q^2
#   + (u_{l|k}-u_{l-1|k})^2 \quad \text{s.t.}\quad x_{0|k} = x_k,\;\; |u_{l|k}| \le a_{max},$$
#
# with the target at rest $\bar x = (p^\star, 0)$, $Q = \mathrm{diag}(10, 1)$, $P = 10\,Q$,
# $a_{max} = 0.5$ m/s², $N = 10$, $\Delta t = 0.1$ s, and $u_{-1|k}$ the input applied at the previous
# sample (0 at the start): the last term asks for smooth inputs, and hands one solve's input to the next.
#
# **08.1 · Write it.** `receding_horizon(x0, p_target, steps)` returns the `steps + 1` closed-loop
# states. One `casadi.Opti()` per sample: `X = opti.variable(2, N + 1)`, `U = opti.variable(N)`,
# `opti.subject_to(...)` (`opti.bounded(-a_max, U, a_max)` for the box), `opti.minimize(cost)`,
# `opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})` (quiet) and
# `opti.solve().value(U[0])`. The check compares your states, from starts you do not see, with the
# library's controller on one axis (`mpc.receding_horizon_1d`).

# %%
def receding_horizon(x0, p_target, steps, N=10, dt=0.1, a_max=0.5):
    """The one-axis MPC above in closed loop from x0 = (p, v): the states, shape (steps + 1, 2). At each
    sample solve the problem above from x_k (u_{-1}: the input applied at k - 1, 0 at the start), apply
    u_0 and step the plant with the same A_d, B_d (the exact zero-order hold)."""
    raise NotImplementedError  # your few lines here


exercises.check("08.1", receding_horizon)

# %% [markdown]
# The library's controller solves the same problem from $(0, 0)$ to $p^\star = 1$ m, $N$ = 5, 10, 20.

# %%
HORIZONS = {5: "tab:orange", 10: "tab:blue", 20: "tab:green"}  # steps: the colour of the executed path
executed_1d = {}
fig_rhc, ax = plt.subplots(figsize=(9, 3.4))
for N, color in HORIZONS.items():
    predictions = []
    executed_1d[N] = mpc.receding_horizon_1d((0.0, 0.0), 1.0, 40, horizon_steps=N, predictions=predictions)
    gap = max(np.abs(predicted[: len(executed_1d[N]) - k, 0] - executed_1d[N][k: k + N + 1, 0]).max()
              for k, predicted in enumerate(predictions))  # each prediction against what then happened
    peak = executed_1d[N][:, 1].max()
    print(f"N = {N:2d} ({N * DT:.1f} s): peak speed {peak:.2f} m/s (a full stop from it takes {peak / 0.5:.1f} s), "
          f"overshoot {executed_1d[N][:, 0].max() - 1:+.3f} m; after 4 s p = {executed_1d[N][-1, 0]:.3f} m, v = "
          f"{executed_1d[N][-1, 1]:+.3f} m/s; a prediction and what then happened differ by at most {gap:.3f} m")
    ax.plot(DT * np.arange(len(executed_1d[N])), executed_1d[N][:, 0], color=color, lw=1.6, label=f"executed, N = {N}")
ax.axhline(1.0, color="k", ls="--", lw=0.8, label="target $p^\\star$")
ax.set(xlabel="t [s]", ylabel="position p [m]")
ax.legend(loc="lower right", fontsize=8)
plt.show()

# %% [markdown]
# A full stop from the printed peak speeds takes longer than 5 or 10 steps (0.5 and 1 s) can see: those
# horizons see the target too late, brake late and overshoot; 20 steps (2 s) see nearly the whole stop
# and overshoot by only about 2 cm. With nothing the model does not know, each prediction is nearly
# what then happens (the printed gap): feedback pays off when something unforeseen happens, as below.

# %% [markdown]
# ## Build it: forward invariance and the braking barrier
#
# A set $C = \{x : h(x) \ge 0\}$ is *forward invariant* if a state in it stays in it. The
# discrete-time barrier condition (Zeng et al. 2021) asks the input at $x_k$ to give
#
# $$h(x_{k+1}) \ge (1-\gamma)\, h(x_k), \qquad 0 < \gamma \le 1,$$
#
# so $h$ may shrink by at most the fraction $\gamma$ per step and $h(x_k) \ge (1-\gamma)^k h(x_0) \ge 0$:
# $C$ is forward invariant, *provided some admissible input meets the condition at every state of $C$*
# (`barriers.condition_holds` is this comparison, the one the MPC constrains).
#
# **Relative degree.** Take for $h$ the plain distance to the obstacle $O$. For $\dot p = v$,
# $\dot v = u$, its rate $\dot h = \nabla h \cdot v$ does not contain $u$; the input first appears in
# $\ddot h$ (relative degree 2). Over one sample it moves the next position by only $u\,\Delta t^2/2$
# (2.5 mm at 0.5 m/s², 0.1 s), so closing at speed $v$ gives $h(x_{k+1}) \approx h(x_k) - v\,\Delta t$
# whatever the input. Once $v\,\Delta t > \gamma h + a_{max}\Delta t^2/2$ no input meets the condition.
# Whether the agent then enters $O$ depends on how fast it is ($\gamma = 0.1$ below does not).
#
# **The braking barrier.** Measure instead the distance left *after braking at full input*. From speed
# $v$, braking at $a_{max}$ stops after $v^2/(2a_{max})$ in the direction of $v$, at
# $p + v|v|/(2a_{max})$, and the braking path runs from $p$ to there, so
#
# $$h_b(p, v) = \min\big(h(p),\; h(p + v|v|/(2a_{max}))\big).$$
#
# Full braking leaves the stopping point where it is (exactly, under the zero-order hold), so it never
# lowers $h_b$: $h_b(x_{k+1}) \ge h_b(x_k) \ge (1-\gamma)h_b(x_k)$ wherever $h_b \ge 0$, and
# $\{h_b \ge 0\} \subset C$ is forward invariant. Its rate contains $u$ (relative degree 1). In 2-D an
# oblique braking path can pass closer to $O$ (near a corner) than either of its ends, and $h_b$ must be
# the minimum along the whole path; on one axis, closing straight on a face, the two ends suffice.
#
# **08.2 · Write it.** `braking_barrier_1d(p, v, wall, a_max)`: $h_b$ above for one axis and a wall at
# $p = $ `wall` (free for $p <$ `wall`, $h(p) = $ `wall` $- p$), one value per state of arrays `p`, `v`.
# The check compares it with `barriers.braking_barrier` on states you do not see, on both sides.

# %%
def braking_barrier_1d(p, v, wall, a_max=0.5):
    """The braking barrier of one axis for a wall at p = wall: the wall's distance at the point where
    full braking from (p, v) stops, or where the agent is, whichever is smaller. Arrays in, array out."""
    raise NotImplementedError  # your line or two here


verdict_082 = exercises.check("08.2", braking_barrier_1d)
verdict_082

# %% [markdown]
# A *greedy* agent (`barriers.greedy_approach`) starts 1 m left of $O$ at rest, level with its centre,
# and at every step takes, of the inputs $|u_x| \le 0.5$, the one that brings it closest while
# `barriers.condition_holds` holds; where none does it brakes fully (a cross). Left, the condition on
# the plain distance; right, on your braking barrier (the reference solution until 08.2 says Right),
# its wall where the library's smoothed distance to $O$ is zero (a log-sum-exp of the faces' distances,
# sharpness $k$, minus $\ln 4/k$: zero `margin` $= \ln 4/k$ outside a face). Both conditions and both
# panels use that smoothed distance $h$ (0.85 m at the start), the plain distance minus `margin` here.

# %%
sc_demo = scenarios.get("either_or")
margin = np.log(4) / barriers.barrier_sharpness(sc_demo)  # ln 4 / k: the smoothed distance's zero, off the face
mine = braking_barrier_1d if verdict_082 else exercises.solution("08.2")  # yours once 08.2 says Right


def my_barrier(states):  # states (p_x, p_y, v_x, v_y): the x axis closes on O's left face
    return mine(states[..., 0], states[..., 2], sc_demo.regions["O"].lo[0] - margin, 0.5)


greedy_runs = {}  # (barrier, gamma): the greedy agent's run
fig_barrier, axes = plt.subplots(1, 2, figsize=(12, 3.6), sharey=True)
for ax, (kind, title) in zip(axes, {"distance": "the smoothed distance", "braking": "your braking barrier"}.items()):
    for gamma in (0.1, 0.3, 0.6):
        greedy = greedy_runs[kind, gamma] = barriers.greedy_approach(
            sc_demo, gamma, obstacle="O", gap=1.0, dt=DT, kind="distance" if kind == "distance" else my_barrier)
        print(f"{kind:>8}, gamma = {gamma}: least distance {greedy.min_distance:+.3f} m, top speed "
              f"{greedy.speeds.max():.2f} m/s, {len(greedy.stuck)} steps with no admissible input")
    plotting.draw_greedy_runs(ax, {g: greedy_runs[kind, g] for g in (0.1, 0.3, 0.6)}, f"condition on {title}")
axes[0].set_ylabel(f"smoothed distance h to O [m]\n(0 at {margin:.2f} m off the face)")
fig_barrier.tight_layout()
plt.show()
library_gap = max(np.abs(run.distances - barriers.greedy_approach(sc_demo, g, kind="braking").distances).max()
                  for (kind, g), run in greedy_runs.items() if kind == "braking")
print(f"margin {margin:.2f} m; with barriers.braking_barrier instead of yours the runs differ by {library_gap:.1e} m")

# %% [markdown]
# **Reading it.** For the first second all six curves coincide: the input bound, not the barrier, limits the
# approach. On the distance the condition then bites one step ahead only: with $\gamma = 0.1$ the agent
# is left without an admissible input for a few steps but keeps $h > 0$ (about `margin` from $O$'s face); with
# $0.3$ and $0.6$ it arrives faster and crosses into $O$. On your braking barrier it brakes sooner, always has
# an admissible input, and stays out for every $\gamma$. Exercise 08.4 asks why. The library's MPC keeps the
# smoothed distance but imposes the condition at every step of a 2 s prediction, long enough for a full stop
# from the speed limit: the horizon does what the braking barrier does in one step.

# %% [markdown]
# ## The controller at scale
#
# `mpc.simulate` runs the library's controller at every sample $\Delta t = 0.1$ s: 08.1's problem on
# both axes, tracking the MILP plan's own continuous trajectory $\bar x_{l|k}$, with the state bounds,
# a terminal set $\Gamma$ (the states that can brake to rest inside the map,
# $p_i + v_i|v_i|/(2a_{max})$ within the bounds) and, per obstacle and prediction step, the barrier
# condition on the smoothed distance $h^j$ of the figure above (`barriers.barrier`). Its numbers:
# $N = 20$ steps (2 s, the time full braking takes from the speed limit, 1 m/s at 0.5 m/s²);
# $\gamma = 0.3$, which caps the closing speed at $\gamma h/\Delta t$, below the speed limit only
# within $h = 0.1/0.3 = 0.33$ m of $O$; and a replan, from where the agent is with $O$ where it is
# now, when the agent is more than 0.5 m from its reference at one of the plan's 1 s samples (within
# $d$ of it the agent keeps all but $d$ of the plan's $\rho$: a box's distance moves no more than it).
#
# Beyond the paper, **recovery**: if the barrier problem has no solution, a softened one (violations
# paid for heavily) is solved; if that fails too, the controller applies the rest of its previous
# solution, brakes, or, inside $O$, leaves by the nearest face (`run.events`, marked in the figures).

# %% [markdown]
# ## Tracking the three reference plans, and Figs. 2 and 3 right
#
# The plans of notebook 07, executed three ways, nothing moving; the robustness is evaluated every
# $\Delta t = 0.1$ s and the clearance on ten points per interval, where a plan checked only at its
# samples shows. The paper's Figs. 2 and 3 draw such runs over the BRTs of notebook 05: scenario 2 at
# $T = 10$ and $11$ s, and the door puzzle, whose plan takes $T = 21$ s (notebook 07), over its 20 s set.

# %%
tracked = {}
for name, (T, _, _) in tqdm(milp.REFERENCE_PLANS.items(), desc="scenarios", unit="scenario"):
    sc, plan = scenarios.get(name), milp.reference_plan(name)
    runs = {c: mpc.simulate(sc, plan, dt=DT, controller=c, progress=False) for c in mpc.CONTROLLERS}
    tracked[name] = (sc, plan, runs)
    print(f"{name} (T = {T:g} s, plan rho {plan.rho:.3f}):", "; ".join(
        f"{LABELS[c]} rho {run.rho:+.3f}, clearance {run.min_clearance:+.2f} m" for c, run in runs.items()))
sc2, door, shown = scenarios.get("intersection"), scenarios.get("door_key"), ("open_loop", "mpc_cbf")
plan_11 = milp.plan(sc2, sc2.spec(11), x0=milp.REFERENCE_PLANS["intersection"][2], dt=1.0)
DOOR = "Scenario 3: BRT at T = 20 s, plan at T = 21 s"
over_sets = {"Scenario 2, T = 10 s": (sc2, 10, {c: tracked["intersection"][2][c] for c in shown}),
             "Scenario 2, T = 11 s": (sc2, 11, {c: mpc.simulate(sc2, plan_11, dt=DT, controller=c, progress=False)
                                               for c in shown}),
             DOOR: (door, 20, {c: tracked["door_key"][2][c] for c in shown})}
(fig2, axes2), (fig3, ax3) = plt.subplots(1, 2, figsize=(8, 6), layout="constrained"), plt.subplots(figsize=(8, 5.5))
h_start = {}  # the BRT's value at each run's start (feasible < 0)
for ax, (title, (sc, T, runs)) in zip((*axes2, ax3), over_sets.items()):
    tube = reach.feasible_set(sc, sc.spec(T))  # reads notebook 05's tubes; solves them (minutes) if absent
    h_start[title] = float(tube.value(runs["mpc_cbf"].states[0]))
    plotting.draw_runs_over_set(ax, sc, tube, runs, title)
    print(f"{title}: MPC with barriers {runs['mpc_cbf']}; the BRT at its start h = {h_start[title]:+.3f}")
plt.show()

# %% [markdown]
# All three executions meet the spec with positive clearance between samples, and the MPC's path
# (blue) lies on the open-loop plan's (dashed): the plans keep out of the walls between samples and can
# brake inside the map. Scenario 2's paths start inside their shaded sets; the door puzzle's start lies
# outside the $T = 20$ s BRT (printed $h > 0$), consistent with its plan taking 21 s, not a proof (the
# grid errs near its zero level, notebook 05; the 21 s set takes minutes to solve and is not drawn).

# %% [markdown]
# ## Fig. 1 right: the obstacle moves downward
#
# The paper runs this case at $T = 10$ s, where every feasible plan runs between $T_2$ and the goal,
# far from $O$ (notebook 05). So it is run at $T = 15$ s from $(2, 2)$ at rest: the plan passes under
# $O$ (the printed times and gaps), and $O$ moving down 1.5 m (0.5 m/s for 3 s) lands on it.

# %%
CASE = mpc.RUNTIME_ASSURANCE
sc1 = scenarios.get(CASE.scenario)
plan1 = CASE.plan()  # the paper's plan: the MILP knows O only where it is at the start
print(plan1, "| obstacle", CASE.obstacle, CASE.motion.describe())
box_o, dense_t = sc1.regions[CASE.obstacle], np.arange(0.0, CASE.T + 1e-9, 0.05)
dense = plan1.path(dense_t)  # the plan's continuous trajectory, every 0.05 s
under = (dense[:, 0] >= box_o.lo[0]) & (dense[:, 0] <= box_o.hi[0]) & (dense[:, 1] < box_o.lo[1])
below = box_o.lo[1] - dense[under, 1]
print(f"the plan passes under O from t = {dense_t[under].min():.2f} to {dense_t[under].max():.2f} s, "
      f"{below.min():.2f} to {below.max():.2f} m below it")
case_runs = {c: mpc.simulate(sc1, plan1, {CASE.obstacle: CASE.motion}, dt=DT, controller=c, progress=False)
             for c in mpc.CONTROLLERS}
print("\n".join(f"{LABELS[c]:>22}: {run}" for c, run in case_runs.items()))
fig_case = plotting.draw_runtime_case(sc1, case_runs, CASE.obstacle, f"Scenario 1, T = {CASE.T:g} s, O moving downward")
plt.show()

# %% [markdown]
# The red star marks where the open-loop plan and the barrier-free MPC first touch the obstacle; the
# MPC with barriers keeps its clearance (right) above zero. The robustness evaluates $\neg O$ where $O$
# *was* at each sample (`stl.robustness(..., region_offsets=...)`), so a collision shows as $\rho < 0$.
# Each step is one ipopt solve, warm-started from the previous, shifted solution; whether the solves
# fit the 0.1 s sample period depends on the machine ("Reproduce the paper" prints the worst-case ratio).

# %% [markdown]
# ## Monte Carlo over obstacle motions
#
# Seeded random motions of $O$: 0.1-0.5 m/s, any direction, starting at 0-5 s, lasting 2-6 s. Success
# is no contact (checked between samples too) and the spec met with $O$ where it actually was. A fourth
# run, beyond the paper, tracks a plan around $O$ grown by `mpc.MOVING_OBSTACLE_MARGIN` (its docstring
# derives it from a closing speed of 0.5 m/s; the plan closes faster, the first printed line: room, not
# a worst case).
#
# Not every contact is the controller's fault. For each motion a clairvoyant reference
# (`clairvoyant.avoidable`: one NLP over the mission with the true motion) looks for inputs that keep
# out of $O$; contacts are counted on the avoidable motions and on the rest (ipopt is local: "none
# found" means likely, not proven, unavoidable).

# %%
MC_SPEED = (0.1, 0.5)  # m/s, the range of the obstacle speeds drawn
MOTIONS = mpc.random_motions(by_fidelity(fast=12, paper=100), seed=0, speed=MC_SPEED)  # fast: the first 12 of 100
MARGIN = mpc.MOVING_OBSTACLE_MARGIN
closing = -np.gradient(box_o.value(dense), dense_t)[box_o.value(dense) < 2.0]  # the plan's speed toward O
print(f"the paper's plan within 2 m of O closes on it at up to {closing.max():.2f} m/s (the margin assumes 0.5)")
plan1_margin = CASE.plan(margin=MARGIN)
print(f"plan with a {MARGIN:g} m margin around O: {plan1_margin}")
LABELS["mpc_cbf_margin"] = f"MPC w/ barriers, {MARGIN:g} m plan"
RUNS = {**{c: (plan1, c) for c in mpc.CONTROLLERS}, "mpc_cbf_margin": (plan1_margin, "mpc_cbf")}  # (plan, controller)
trials = clairvoyant.motion_trials(sc1, RUNS, MOTIONS, CASE.obstacle, plan1, dt=DT, duration=CASE.T,
                                   count=("mpc_cbf", "mpc_cbf_margin"))
success = {label: trials.success(label) for label in RUNS}
contact_split = {c: trials.contact_split(c) for c in ("mpc_cbf", "mpc_cbf_margin")}
print(trials.describe(LABELS))

# %% [markdown]
# On the same motions, the plan open loop and the MPC without barrier touch $O$ where it moves onto
# them; the MPC with barriers keeps out wherever the clairvoyant check finds a way. The margin costs
# the plan robustness (the printed plans' rho) and buys room for the detours that a moving $O$ forces.

# %% [markdown]
# **08.3 · Room in the plan.** $O$ moves at 0.5 m/s heading $-45°$ (across the plan's way to $T_2$)
# for 3 s from the start. Predict what the MPC with barriers does on the paper's plan (no margin):
# `"meets the spec"`, `"contact with O"` or `"keeps out of O, misses the spec"`. The next section runs it.

# %%
motion_083 = mpc.Motion((0.5 * np.cos(np.radians(-45)), 0.5 * np.sin(np.radians(-45))), 0.0, 3.0)
answer = ...  # "meets the spec", "contact with O" or "keeps out of O, misses the spec"
exercises.check("08.3", answer)

# %% [markdown]
# ## The paper's guarantee, examined
#
# The paper says of eq. (mpc_single): "This formulation ensures recursive feasibility,
# reference-tracking performance, and provable safety". The standard argument (Rawlings, Mayne and
# Diehl 2017, ch. 2): if the problem at step $k$ has a solution, its tail, shifted by one step and
# extended by one step inside the terminal set $\Gamma$, is a solution at $k + 1$. That needs
#
# 1. **the constraints at $k+1$ to be those predicted at $k$**: a known environment. Here the
#    controller extrapolates $O$ at constant velocity; when $O$ starts, turns or stops, step $k+1$'s
#    barrier constraints are not those the tail was built for;
# 2. **$\Gamma$ to be control invariant and inside every constraint**: a state at rest inside the map
#    is safe from $O$ only while $O$ does not move onto it.
#
# So the claim holds for a known environment, not for "unexpected environmental changes". And two
# feasibilities differ: the barrier problem's (the claim's subject) and the mission's (a plan with
# $\rho \ge 0$ for what remains). Below, 08.3's run: the plan open loop and the MPC with barriers.

# %%
counter_runs = {c: mpc.simulate(sc1, plan1, {CASE.obstacle: motion_083}, dt=DT, controller=c, progress=False)
                for c in ("open_loop", "mpc_cbf")}
run_083 = counter_runs["mpc_cbf"]
off_reference = np.linalg.norm(run_083.states[:, :2] - run_083.reference[:, :2], axis=1)
print(f"O {motion_083.describe()}\nMPC with barriers: {run_083}; steps without a solution of the barrier "
      f"problem: {len(run_083.unsolved_steps)}; farthest from the reference {off_reference.max():.2f} m")
print("\n".join(f"  t = {t:4.1f} s  {text}" for t, text in run_083.events[:6]))
fig_counter = plotting.draw_runtime_case(sc1, counter_runs, CASE.obstacle, f"O {motion_083.describe()}")
plt.show()

# %% [markdown]
# **What it shows.** The plan open loop touches $O$ (the red star). Safety holds: no step without a
# solution of the barrier problem and a positive clearance, so eq. (mpc_single) stays recursively
# feasible here although $O$'s motion changed its constraints. What is lost is the *mission*: $O$ pushes
# the agent off its reference (the printed distance), the MILP's replans (the events) find no plan with
# $\rho \ge 0$, and the executed $\rho$ is negative. Nothing in the MPC's problem knows the spec's
# deadlines: a guarantee for the mission needs room in the plan, or the feasible set of what remains,
# which notebook 09 watches online.

# %% [markdown]
# ## Exercises
#
# Replace `...` with your answer and run the cell (08.1-08.3 come earlier).
#
# **08.4 · Why the one-step condition lets the agent in.** Dropping the input's $a_{max}\Delta t^2/2$,
# the condition on the plain distance admits closing speeds up to about $\gamma h/\Delta t$; a full stop
# within $h$ needs $v \le \sqrt{2a_{max}h}$. Beyond which distance $h$ does the condition admit speeds
# that cannot be stopped, at $\gamma = 0.3$ (metres, within 0.005)? Redo it at $\gamma = 0.1$ and
# compare with the 0.85 m the agent starts at: why does $\gamma = 0.1$ stay out in the figure?

# %%
answer = ...  # metres: beyond it gamma h / dt > sqrt(2 a_max h), gamma = 0.3, dt = 0.1 s, a_max = 0.5 m/s^2
exercises.check("08.4", answer)

# %% [markdown]
# **08.5 · Room in the plan.** The same motion as 08.3, on `plan1_margin`, the plan around $O$ grown
# by the margin. Predict what the MPC with barriers does: one of 08.3's three answers. The next cell
# runs it beside 08.3's run and asks the clairvoyant check whether any control keeps out of $O$.

# %%
answer = ...  # "meets the spec", "contact with O" or "keeps out of O, misses the spec"
exercises.check("08.5", answer)

# %%
run_085 = mpc.simulate(sc1, plan1_margin, {CASE.obstacle: motion_083}, dt=DT, controller="mpc_cbf", progress=False)
cert = clairvoyant.avoidable(sc1, plan1, {CASE.obstacle: motion_083}, dt=DT, duration=CASE.T)
print(f"MPC with barriers, O at -45 deg: paper's plan rho {run_083.rho:+.3f}, {MARGIN:g} m plan rho {run_085.rho:+.3f}"
      f"\nclairvoyant check for this motion: avoidable {cert.avoidable}, clearance {cert.min_clearance:+.3f} m")

# %% [markdown]
# ## Summary
#
# - A receding horizon solves over $N$ steps, applies the first input and solves again from the state
#   reached: the executed path is made of the predictions' first steps.
# - $h(x_{k+1}) \ge (1-\gamma)h(x_k)$ makes $\{h \ge 0\}$ forward invariant only where some input meets
#   it. A plain distance has relative degree 2 (a fast agent reaches states where no input does); the
#   braking barrier has relative degree 1. The MPC gets the same from a horizon long enough to stop.
# - Tracking the MILP plan with one such constraint per obstacle and prediction step keeps out of an
#   obstacle that moves onto the plan, where the plan and an MPC without barriers collide (Fig. 1 right).
# - Recursive feasibility and safety rest on a known environment and a safe control-invariant terminal
#   set, which a moving obstacle breaks; the barrier problem can keep its solution while the mission is
#   lost. A plan with room (a margin around $O$) keeps the mission where the paper's plan loses it, and
#   a clairvoyant check separates the controller's failures from the rest.
#
# ## Further reading
#
# - Rawlings, Mayne, Diehl (2017), *Model predictive control: theory, computation, and design*: the
#   receding horizon, recursive feasibility from terminal sets, and what it assumes.
# - Zeng, Zhang, Sreenath (2021), *Safety-critical model predictive control with discrete-time control
#   barrier function*: the constraint $h(x_{k+1}) \ge (1-\gamma)h(x_k)$ inside an MPC, as here.
# - Xiao & Belta (2019), *Control barrier functions for systems with high relative degree*: barriers
#   for a position constraint on a double integrator, the question of the braking barrier.

# %% [markdown]
# ## Move the obstacle yourself
#
# The sliders shift $O$, set its motion and the margin the MILP plans around it (0: the paper's plan; a
# new margin is one MILP solve), and re-run the plan open loop and the MPC with barriers (seconds).

# %%
obstacle_box, replay = widgets.moving_obstacle(CASE, {0.0: plan1, MARGIN: plan1_margin}, dt=DT, margin=MARGIN)
obstacle_box

# %% [markdown]
# ## Reproduce the paper
#
# **Reproduces** the local layer of section 3.3.2 (eq. (mpc_single)), the runtime assurance of Fig. 1
# right (the MILP plan collides with the moving obstacle, the MPC avoids it and meets the spec) and
# the executed trajectories of Figs. 2 and 3 right. **Needs** casadi (ipopt), highspy and the tubes of
# notebook 05. **Takes** about a minute at `STLREACH_FIDELITY=fast` on 2 cores, most of it the Monte
# Carlo, and 15-20 minutes at `paper`.
#
# The figures go to `paper_figures/` (`fast/` at `fast`), the rows to its `REPORT.md`, and the asserts
# check the lesson's claims. At `fast` the Monte Carlo runs the first 12 of the 100 motions of `paper`.
# The Monte Carlo's hardest run of the MPC with barriers (`trials.hardest`: the most steps without a
# solution, ties broken by a failed run, then by the least clearance) is printed below.
#
# **Real time.** Every ipopt solve of the MPC with barriers in the tracking runs and Fig. 1 right,
# against the sample period: a worst-case ratio above 1 means some step overran it on this machine.

# %%
step_ms = 1e3 * np.concatenate([case_runs["mpc_cbf"].step_seconds,
                                *(runs["mpc_cbf"].step_seconds for _, _, runs in tracked.values())])
ratio = step_ms.max() / (1e3 * DT)
print(f"MPC with barriers, {step_ms.size} solves on {os.cpu_count()} cores: median {np.median(step_ms):.1f} ms, "
      f"max {step_ms.max():.1f} ms, against dt = {1e3 * DT:.0f} ms: worst-case ratio {ratio:.2f}")
hardest = trials.hardest("mpc_cbf")
print(f"the Monte Carlo's hardest run of the MPC with barriers: O {MOTIONS[hardest].describe()}, "
      f"{trials.runs[hardest]['mpc_cbf']}")
fig_steps, ax = plt.subplots(figsize=(6, 3))
ax.hist(step_ms, bins=40)
ax.axvline(1e3 * DT, color="red", label="dt")
ax.set(xlabel="solve time per step [ms]", ylabel="steps")
ax.legend(loc="upper center")
plt.show()

# %%
report.save_figure(fig_rhc, "08_receding_horizon_one_axis")
report.save_figure(fig_barrier, "08_barrier_condition")
report.save_figure(fig_case, "fig1_right_runtime_assurance")
report.save_figure(fig_steps, "08_mpc_step_times")
report.save_figure(fig2, "fig2_center_right_brt")
report.save_figure(fig3, "fig3_right_brt")
for name, (_, plan, runs) in tracked.items():
    report.add_row(NOTEBOOK, "Tracking", f"executed rho at dt = 0.1 s, {name}", "satisfied (not quantified)",
                   ", ".join(f"{c} {runs[c].rho:+.3f}" for c in mpc.CONTROLLERS),
                   f"plan rho {plan.rho:.3f}, T = {milp.REFERENCE_PLANS[name][0]:g} s, continuous clearance "
                   f"{plan.clearance():+.2f} m")
door_run = over_sets[DOOR][2]["mpc_cbf"]
report.add_row(NOTEBOOK, "Fig. 3 right", "door puzzle executed, plan T = 21 s", "trajectory drawn (T = 20 s)",
               f"MPC with barriers: rho {door_run.rho:+.3f}, continuous clearance {door_run.min_clearance:+.2f} m",
               "at T = 20 s the planner found no plan kept out of the walls between samples that stops inside the "
               f"map (dt = 1 s, notebook 07); the T = 20 s BRT excludes the start (h = {h_start[DOOR]:+.2f})")
report.add_row(NOTEBOOK, "Fig. 1 right", "moving obstacle: plan collides, MPC avoids and satisfies", "yes (T = 10 s)",
               f"open loop clearance {case_runs['open_loop'].min_clearance:+.2f} m; MPC+barrier clearance "
               f"{case_runs['mpc_cbf'].min_clearance:+.2f} m, rho {case_runs['mpc_cbf'].rho:+.3f}",
               "T = 15 s from (2, 2): at T = 10 s no plan passes near O (see the notebook)")
report.add_row(NOTEBOOK, "MPC", "per-step solve time (median / max) vs dt = 100 ms", "real time (not quantified)",
               f"{np.median(step_ms):.1f} / {step_ms.max():.1f} ms, worst ratio {ratio:.2f}",
               f"{os.cpu_count()} CPU cores, ipopt warm-started, N = 20")
report.add_row(NOTEBOOK, "Monte Carlo", f"success over {len(MOTIONS)} obstacle motions", "-",
               ", ".join(f"{c} {s:.0%}" for c, s in success.items()),
               f"seeded: speed, heading, start, duration; MPC+barrier recovery steps and replans "
               f"{dict(trials.recoveries['mpc_cbf']) or 'none'}, runs ending inside O {trials.ended_inside}; "
               f"mpc_cbf_margin: beyond the paper, the plan keeps {MARGIN:g} m from O")
for c in ("mpc_cbf", "mpc_cbf_margin"):
    report.add_row(NOTEBOOK, "Monte Carlo", f"{c} contacts on motions a clairvoyant control avoids / on the rest",
                   "-", " / ".join(f"{hits} of {total}" for hits, total in contact_split[c].values()),
                   "clairvoyant: one NLP over the mission with the true motion, checked between samples"
                   + (f"; plan around O grown by {MARGIN:g} m (beyond the paper)" if c == "mpc_cbf_margin" else
                      f"; of its contacts, {sum(v[2] for v in trials.once_visible)} of {len(trials.once_visible)} "
                      "avoidable from the state at which O starts to move"))
assert all(np.abs(executed_1d[N][-1] - (1.0, 0.0)).max() < 0.05 for N in (10, 20))  # arrives and stops
assert executed_1d[5][:, 0].max() > executed_1d[10][:, 0].max() > executed_1d[20][:, 0].max()  # shorter: overshoots
assert greedy_runs["distance", 0.1].min_distance > 0 > greedy_runs["distance", 0.3].min_distance  # one-step trap
assert all(r.min_distance >= 0 and not r.stuck.size for (kind, _), r in greedy_runs.items() if kind == "braking")
assert all(run.success for _, _, runs in tracked.values() for run in runs.values()), tracked
assert case_runs["open_loop"].collided and case_runs["mpc"].collided and case_runs["mpc_cbf"].success
assert success["mpc_cbf"] >= 0.9 and success["mpc_cbf"] > success["open_loop"]
assert trials.ended_inside == 0  # recovery leaves a keep-out region instead of braking inside it
assert contact_split["mpc_cbf"]["avoidable"][0] == contact_split["mpc_cbf_margin"]["avoidable"][0] == 0
assert not run_083.unsolved_steps and not run_083.success  # the counterexample: the mission, not a step
assert counter_runs["open_loop"].collided and run_085.success  # the plan with room keeps the mission
assert all(run.success for *_, runs in over_sets.values() for run in runs.values()) and h_start[DOOR] > 0
assert all(h < 0 for title, h in h_start.items() if title != DOOR)  # scenario 2's starts lie inside its sets
assert replay(plan_margin=1.5) is None  # O grown by 1.5 m closes the way: the slider says so, no traceback
