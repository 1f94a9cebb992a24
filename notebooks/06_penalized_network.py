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
# # 06 · DeepSTLReach: the penalised value network
#
# **You will learn** how a network is fitted to an HJ value tube with the paper's loss (you write the
# loss yourself, in torch, and check it against the library's), what the penalty on false-safe
# errors does, how a margin $\delta$ (the learned set shrunk to $\{\tilde h_\theta < -\delta\}$)
# certifies it on held-out states, what the network buys at query time (Table 1) and what it costs in
# all (its HJ data and its training).
#
# **Builds on** notebook 05: the HJ tubes this network learns from. **Used in** lesson 09: there this
# lesson's loss trains the obstacle-conditioned family (the offset of $O$ as two more inputs) that
# the runtime monitor reads.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
import torch

from stlreach_lite import exercises, neural, plotting, query_cost, reach, report, scenarios, set_metrics
from stlreach_lite.config import by_fidelity, fidelity

NOTEBOOK = "06_penalized_network"
TABLE1 = {"either_or": (10.0, 39.488, 0.038), "intersection": (15.0, 9.153, 0.009)}  # T, paper baseline, proposed

# %% [markdown]
# ## Build it: the penalised loss
#
# The network $\tilde h_\theta(t, x)$ (four hidden layers of 128 ReLU units) is fitted to the dataset
# $\mathcal D = \{(t_j, x_k, h(t_j, x_k))\}$ of an HJ tube: every grid point at every stored time. Its
# loss, eq. (loss_function), is
# $$\mathcal L(\theta) = \underbrace{\mathbb E_{\mathcal D}\big[(\tilde h_\theta - h)^2\big]}_{\text{MSE}}
#   + \lambda\,\underbrace{\mathbb E_{\mathcal D}\big[\mathbf 1_{\{h>0\}}
#     \max(0, \varepsilon - \tilde h_\theta)\big]}_{\text{penalty term}},
#   \qquad \varepsilon = 0.1,\ \lambda = 0.05 .$$
# In this paper $h < 0$ means *feasible* (the BRT is the set from which the spec can be met), so the
# dangerous error is **false-safe**: $h \ge 0$ but $\tilde h_\theta < 0$, an infeasible state called
# feasible. The penalty looks only at infeasible states ($\mathbf 1_{\{h>0\}}$) and costs only while the
# guess is below $\varepsilon$: it pushes guesses below $\varepsilon$ upward; at the paper's $\lambda$ the
# fit settles only $\lambda/2 = 0.025$ above $h$ (derived next), and $\varepsilon$ caps the lift.
# (DeepReach learns the value from the HJ PDE's residual, with no such penalty, and its value is
# negative on the set to avoid: a conservative correction there acts on the other sign.)
#
# On a mini-batch of $n$ points both expectations are means over the batch. One infeasible point
# below $\varepsilon$ contributes the gradient $\frac1n\big(2(\tilde h_\theta - h) - \lambda\big)$: the MSE
# pulls the guess toward $h$, the penalty lifts it by a constant $\lambda$. The two balance at
# $\tilde h_\theta = h + \lambda/2$, and the penalty stops at $\varepsilon$, so a network with room enough
# settles each infeasible point at
# $$\tilde h_\theta^\star = \max\big(h,\ \min(h + \lambda/2,\ \varepsilon)\big)$$
# and each feasible one at $h$ itself (`neural.settled_guess`). The learned feasible set
# $\{\tilde h_\theta < 0\}$ shrinks: fewer false-safe errors, paid for with more false-unsafe ones, the
# safe way to be wrong. Beyond the paper the regression targets are clipped at 1 (signs kept, so the
# BRT is unchanged): the network then spends no capacity on values far from the boundary (the solver
# marks unreachable states $+10^4$), which matters on scenario 1's thin feasible set.
#
# **Your turn.** Write the loss as a torch function of one batch. The check runs your function on
# batches you do not see (of several sizes, with several $\varepsilon$ and $\lambda$) and compares it with
# `neural.penalised_loss`, the function the library's training minimises.

# %%
def penalised_loss(h_theta, h, epsilon, lam):
    """Eq. (loss_function) on one batch. h_theta: the network's guesses, h: the true values (1-D float
    tensors of one length; h < 0 is feasible); epsilon, lam: numbers (lam is lambda). Return the loss as a
    scalar tensor: the mean of (h_theta - h)^2 plus lam times the mean of 1{h > 0} max(0, epsilon - h_theta)."""
    raise NotImplementedError  # your few lines of torch here


exercises.check("06.1", penalised_loss)

# %% [markdown]
# ## The loss on five points
#
# Five states' true values $h$ (two feasible, three not) and a network's guesses $\tilde h_\theta$,
# through the library's loss. A push, $-\partial \mathcal L / \partial \tilde h_\theta$, is where gradient
# descent moves a guess (positive: up, toward "infeasible"); the last column is $\tilde h_\theta^\star$.

# %%
five_h = torch.tensor([-0.30, -0.05, 0.02, 0.08, 0.40])
five_guess = torch.tensor([-0.25, -0.10, -0.03, 0.12, 0.35], requires_grad=True)
LAMBDA, EPSILON = 0.05, 0.1
loss, mse, penalty_term = neural.penalised_loss(five_guess, five_h, epsilon=EPSILON, penalty=LAMBDA)
mse_push = -torch.autograd.grad(mse, five_guess, retain_graph=True)[0]  # -dL/dh_theta of each part
penalty_push = -LAMBDA * torch.autograd.grad(penalty_term, five_guess)[0]
settles = neural.settled_guess(five_h.numpy(), EPSILON, LAMBDA)
print(f"loss = MSE {mse.detach().item():.4f} + {LAMBDA} x penalty term {penalty_term.detach().item():.4f} "
      f"= {loss.detach().item():.4f}")
print("    h  guess  feasible  learned feasible  squared error  MSE push  penalty push  total push  settles at")
for h_i, g_i, m_i, p_i, s_i in zip(five_h.tolist(), five_guess.detach().tolist(), mse_push.tolist(),
                                   penalty_push.tolist(), settles):
    print(f"{h_i:5.2f} {g_i:6.2f} {str(h_i < 0):>9} {str(g_i < 0):>17} {(g_i - h_i) ** 2:14.4f} "
          f"{m_i:9.3f} {p_i:13.3f} {m_i + p_i:11.3f} {s_i:11.3f}")

# %% [markdown]
# **Reading the table.** The third state is **false-safe** ($h = 0.02 \ge 0$, guess $-0.03 < 0$). The
# MSE pushes it as hard as every other miss of 0.05: it counts every miss alike. The penalty adds
# $\lambda / 5$ (five points in the batch), and, more than the step, it moves *where the fit settles*:
# at $h + \lambda/2$, a margin on the safe side, instead of at $h$, right on the boundary. The fourth
# state's guess is above $\varepsilon$, where only the MSE acts; it pulls the guess down until the
# penalty lifts again below $\varepsilon$, so it settles at $\varepsilon$ (since $h + \lambda/2 >
# \varepsilon$). On the feasible states the penalty never acts. Exercise 06.2 asks what a heavier
# $\lambda$ does.

# %% [markdown]
# ## The library trains with this loss
#
# `neural.train`, the loop behind every network here, runs Adam on mini-batches with a cosine schedule
# and `neural.penalised_loss` at every step. On a 1-D toy ($h(x) = x - 0.3$ on $[0, 1]$, feasible below
# 0.3, the whole dataset in each batch) a small network with $\lambda = 0$ follows $h$; with $\lambda = 0.5$
# (ten times the paper's, so that the lift shows) it settles near $\tilde h_\theta^\star$, and its zero
# crossing moves into the feasible set.

# %%
toy_x = np.linspace(0.0, 1.0, 201, dtype=np.float32)
toy_h = toy_x - 0.3
toy_batch = (torch.from_numpy(2 * toy_x[:, None] - 1), torch.from_numpy(toy_h))  # input scaled to [-1, 1]
toy_fits = {}  # lambda -> the network's values at toy_x
for lam in (0.0, 0.5):
    toy_settings = neural.TrainingSettings(hidden=32, layers=2, steps=300, batch_size=len(toy_x), penalty=lam,
                                           learning_rate=1e-2).resolved()
    toy_net = neural.mlp(1, toy_settings)
    toy_history, toy_seconds = neural.train(toy_net, lambda: toy_batch, toy_settings, "toy", progress=False)
    with torch.no_grad():
        toy_fits[lam] = toy_net(toy_batch[0])[:, 0].numpy()
    print(f"lambda = {lam:g}: {toy_settings.steps} steps in {toy_seconds:.2f} s, final loss "
          f"{toy_history['loss'][-1]:.2e}, learned zero crossing x = {np.interp(0.0, toy_fits[lam], toy_x):.3f} "
          "(true 0.300)")
just_right = 1e-3  # a true value just above 0, and the lift each lambda settles at there
lifts = {lam: float(neural.settled_guess(just_right, EPSILON, lam)) - just_right for lam in (0.5, LAMBDA)}
print(f"lift just right of the boundary: lambda = 0.5 {lifts[0.5]:.3f} (epsilon caps it), lambda = {LAMBDA:g} "
      f"{lifts[LAMBDA]:.3f}: {lifts[LAMBDA] / lifts[0.5]:.2f} as large")
fig_toy, ax = plt.subplots(figsize=(7, 4))
plotting.draw_penalty_toy(ax, toy_x, toy_h, toy_fits, EPSILON)
fig_toy.tight_layout()
plt.show()

# %% [markdown]
# Just right of $x = 0.3$ (infeasible) the $\lambda = 0.5$ network lifts its guess toward $\varepsilon$
# (dotted), and a smooth network cannot jump there: its rise starts inside the feasible set, so its zero
# crossing lies left of the true one. That is the conservatism the penalty buys, a learned set smaller
# than the true one. The paper's $\lambda = 0.05$ lifts by $\lambda/2$ there, a quarter of what the cap
# $\varepsilon$ allows $\lambda = 0.5$ (printed above).

# %% [markdown]
# ## The baseline: hj-reachability, timed
#
# Scenario 1 at $T = 10$ s and scenario 2 at $T = 15$ s: the wall-clock seconds of the whole solve,
# every MRA stage, from scratch (nothing reused; where these seconds come from is in "Reproduce the
# paper").

# %%
tubes, hj_seconds, hj_sources = {}, {}, {}
for name, (T, paper_baseline, _) in TABLE1.items():
    sc = scenarios.get(name)
    tubes[name] = reach.feasible_set(sc, sc.spec(T))
    hj_seconds[name], hj_sources[name] = query_cost.hj_baseline_seconds(tubes[name], name, fidelity())
    print(f"{name}, T = {T:g} s: {hj_seconds[name]:.1f} s from scratch, grid "
          f"{tubes[name].provenance.grid.describe()}, {tubes[name].values.size:,} values; paper {paper_baseline} s")

# %% [markdown]
# ## Training
#
# One network per tube, and, for the ablation, the same network without the penalty ($\lambda = 0$) on
# scenario 1, each trained by `neural.fit` with the loss above (seeded and deterministic; how many
# steps, and how its batches are drawn, is in "Reproduce the paper"). Scenario 1's feasible set is a
# tiny share of its dataset (printed).

# %%
nets = {name: neural.fit(tube) for name, tube in tubes.items()}
ablation = neural.fit(tubes["either_or"], neural.TrainingSettings(penalty=0.0))
for name, net in {**nets, "either_or, lambda = 0": ablation}.items():
    feasible_share = np.mean(net.tube.values[:, net.tube.inside_bounds()] < 0)
    print(f"{name}: feasible share of the dataset {feasible_share:.2%}")

fig_training, axes = plt.subplots(1, 2, figsize=(12, 3.5))
plotting.draw_training_curves(axes, {f"{scenarios.get(n).title}, T = {TABLE1[n][0]:g} s": net.history
                                     for n, net in nets.items()})
fig_training.tight_layout()
plt.show()

# %% [markdown]
# **Reading it.** The MSE falls by orders of magnitude in the first few hundred steps, then flattens. The
# penalty term starts near $10^{-1}$: the untrained network's output is near 0, below $\varepsilon$ on
# nearly every (infeasible) point, and each pays about $\varepsilon$. On scenario 1 it then drops to the
# plot's floor ($10^{-8}$, next to nothing) by steps 15 to 30, once the network has risen toward the
# targets (mostly infeasible, clipped at 1) and lies above $\varepsilon$ everywhere; it comes back as
# the network carves out the feasible set, and levels off above zero: infeasible points near the
# boundary keep a guess below $\varepsilon$, where the MSE pulls them toward their own small $h$ (the
# third and fourth of the five points). Scenario 2's penalty term falls to its level without that dip.

# %% [markdown]
# ## How good is the learned set?
#
# On the grid (the training points) and off it, truth from the tube's interpolation: states and times
# drawn uniformly ("off-grid") and around the feasible set ("near feasible": a feasible grid point moved
# by up to a cell and a time step). Rates are per class (false-safe among the truly infeasible,
# false-unsafe among the truly feasible) and over all points.

# %%
reports = {name: net.report() for name, net in nets.items()}
for name, r in reports.items():
    print(f"--- {name}\n{r}\n")
ablation_report = ablation.report()
print("--- the ablation, scenario 1 at lambda = 0.05 | lambda = 0 (grid; near feasible):")
for key in ("false-safe | infeasible", "false-unsafe | feasible", "IoU"):
    print(f"{key:>24}: " + "; ".join(f"{reports['either_or'].metrics[w][key]:.3g} | "
                                      f"{ablation_report.metrics[w][key]:.3g}" for w in ("grid", "near feasible")))

# %% [markdown]
# **Reading the numbers.** Scenario 1's feasible set is thin: empty after $t = 5$ s, when the 5 s dwell
# can no longer start, and at rest a small patch around $T_2$. Uniform samples hold only a handful of its
# states (the "feasible share (truth)" row), so for scenario 1 read the "near feasible" column. On the
# grid what remains wrong is mostly false-unsafe, the safe way to be wrong. Near the set, false-safe states
# appear along the boundary, where the value crosses zero between grid points: scenario 2's near rate
# is large, yet not a share of the map (compare its grid rate): the near samples' infeasible ones form
# a band a cell wide just outside the true boundary, and the learned boundary lies a fraction of a cell
# outside it along the long edges (the appendix figure shows where). That band is what the margin
# $\delta$ is for. The penalty's work is the ablation's first line: lower false-safe rates with it, on
# the grid and near the set (the closing cell asserts it).
#
# **The margin $\delta$.** After training, `neural.fit` draws $N$ calibration samples (times and states
# uniform over the tube's horizon and box, truth from the tube) and sets $\delta \ge 0$ to the smallest
# number such that no sample with $h \ge 0$ has $\tilde h_\theta < -\delta$ (`set_metrics.calibrated_margin`
# with no violation allowed). The certified set $\{\tilde h_\theta < -\delta\}$ holds no false-safe
# calibration sample. Were the false-safe states under $\delta$ of probability $p$, $N$ clean samples
# would occur with probability $(1 - p)^N$; how many samples rule out a given $p$ with confidence
# $1 - \beta$ is Exercise 06.3. (Notebook 09's family allows a few violations, $k$ of $N$.)
#
# **What $\delta$ is calibrated against**: the HJ tube of the grid the network learned. It bounds the
# network's error against the engine, not the engine's against the true set, which is the grid's
# (notebook 05 measures it on the $p_y$ axis; `reach.resolution` says where a grid is too coarse for its
# map). A certificate is as good as both.

# %% [markdown]
# ## The appendix figure
#
# The paper compares the two BRTs for scenario 1 at $T = 9$ s and scenario 2 at $T = 10$ s. By
# lesson 05's horizon identity the $T = 10$ tube at $t = 1$ *is* the $T = 9$ problem (and scenario
# 2's $T = 15$ tube at $t = 5$ the $T = 10$ one): the networks answer both from their time input,
# and the HJ lines are read from the longer tubes the same way.

# %%
APPENDIX = {"either_or": (9.0, 1.0), "intersection": (10.0, 5.0)}  # T of the figure, time in the network's tube
fig_appendix, axes = plt.subplots(1, 2, figsize=(10, 6), gridspec_kw={"width_ratios": [1.5, 0.5]})
appendix = {}
for ax, (name, (T, t_net)) in zip(axes, APPENDIX.items()):
    sc = scenarios.get(name)
    hj = reach.feasible_set(sc, sc.spec(T))
    hj_slice = hj.slice(vx=0, vy=0)
    net_slice = nets[name].slice(t_net, points=201, vx=0, vy=0)
    truth = reach.slice_of(hj.value, 0.0, hj.state_names, net_slice.x, net_slice.y, {"vx": 0.0, "vy": 0.0})
    wrong = (net_slice.values < 0) & (truth.values >= 0)  # false-safe: feasible for the network, not for HJ
    plotting.draw_learned_brt(ax, sc, hj_slice, net_slice, f"{sc.title}, T = {T:g} s", hj_label=f"HJ, T = {T:g} s",
                              false_safe=wrong)
    appendix[name] = {"false_safe": int(wrong.sum())}
    if name == "either_or":  # scenario 1's set is a patch on T2: zoom so its false-safe points can be seen
        ax.set(xlim=(6, 9), ylim=(3.5, 6.5), title=f"{sc.title}, T = {T:g} s (around $T_2$)")
    print(f"{name}, T = {T:g} s: the network at t = {t_net:g} s has {wrong.sum()} false-safe points on the "
          "201^2 plane")
fig_appendix.tight_layout()
plt.show()

# %% [markdown]
# **Reading it.** On scenario 1 (zoomed on $T_2$) the network follows the small HJ patch, its few
# false-safe points on the patch's boundary. On scenario 2 it follows the upper arm, cuts into the crossing below
# $O_1$ and $O_2$ (false-unsafe, the safe way to be wrong) and oversteps the HJ line along the arm's
# edges, where the false-safe points are: all on the boundary, which is what $\delta$ is for.

# %% [markdown]
# ## Table 1
#
# Three queries, each timed here against the hj-reachability solve that produces the same answer:
# (a) the BRT on the figure's $(p_x, p_y)$ plane at rest (201 x 201 points), (b) the whole grid at
# $t = 0$, (c) one initial state. Inference runs without autograd, in float32, in batches
# (`neural.torch_threads`). A batch is bound by arithmetic, a fixed number of FLOPs per point
# (`net.flops_per_point`; Exercise 06.4 counts them for another network). But a network trained on
# one map answers only that map's queries, and on that map its tube answers them too: the last lines
# time (a) and (c) read from the tube (`query_cost.time_tube_queries`; (b) is the tube's stored array).

# %%
flop_rate = query_cost.measured_flop_rate()
rows, tube_rows = {}, {}
for name, net in nets.items():
    q = rows[name] = query_cost.time_queries(net)
    bound = q["slice_points"] * net.flops_per_point / flop_rate
    print(f"{name}: (a) {q['slice']:.4f} s, (b) {q['grid']:.4f} s for {q['grid_points']:,.0f} points, "
          f"(c) {1e6 * q['state']:.0f} us; HJ {hj_seconds[name]:.1f} s -> ratios "
          f"{hj_seconds[name] / q['slice']:,.0f} / {hj_seconds[name] / q['grid']:,.0f} / "
          f"{hj_seconds[name] / q['state']:,.0f}; (a)'s arithmetic alone at this machine's {flop_rate / 1e9:.0f} "
          f"GFLOP/s (float32 matmul): {bound / q['slice']:.0%} of its time")

print(f"{'':>12} {'Scenario 1':>24} {'Scenario 2':>24}")
print(f"{'Baseline':>12} " + " ".join(f"{hj_seconds[n]:>10.3f} (paper {TABLE1[n][1]:>6})" for n in TABLE1))
print(f"{'Proposed':>12} " + " ".join(f"{rows[n]['slice']:>10.4f} (paper {TABLE1[n][2]:>6})" for n in TABLE1))
for name, net in nets.items():
    tq = tube_rows[name] = query_cost.time_tube_queries(tubes[name])
    parameters = sum(p.numel() for p in net.model.parameters())
    print(f"{name}, read from the tube: (a) {1e3 * tq['slice']:.2f} ms on its {tq['slice_points']:,.0f} grid "
          f"points against the network's {1e3 * rows[name]['slice']:.1f} ms, (c) {1e6 * tq['state']:.0f} us "
          f"against {1e6 * rows[name]['state']:.0f} us; the network cost HJ {hj_seconds[name]:.1f} s + training "
          f"{net.train_seconds:.1f} s, {parameters:,} parameters against the tube's {net.tube.values.size:,} values")

# %% [markdown]
# **Reading it.** The ratios are how many times faster each query is than the solve (the paper reports
# about 1,000): (c), one state, wins by the most, (b), the whole grid, by the least. That is Table 1's
# comparison, and it is not the fair one: nobody solves HJ anew for a query on an unchanged map. The
# tube the network learned answers (a) and (c) too, without a network, and as fast or faster (the last
# lines); the network costs its solve plus its training on top. What it offers beyond the tube is its
# size (its parameters against the tube's values, printed) and a function of time and state to read
# anywhere, and, trained over many maps, the monitor that reads it online (notebook 09).

# %% [markdown]
# ## Exercises
#
# Replace `...` with your answer and run the cell (the keys need no training).
#
# **06.2 · A heavier penalty.** Take the five states of the loss section with $\lambda = 0.5$ instead of
# 0.05. What is the push up, $-\partial \mathcal L / \partial \tilde h_\theta$, on the third (false-safe)
# state? And which of the five states' settle points change (numbered 1 to 5, top to bottom)?

# %%
answer = (..., ...)  # (the push on the third state at lambda = 0.5, a number; the states, e.g. [1, 2])
exercises.check("06.2", answer)

# %% [markdown]
# **06.3 · What a certificate costs.** The shipped fast network of scenario 1 chose $\delta$ so that none
# of its $N$ calibration samples is false-safe under it (printed below). From $(1 - p)^N \le \beta$,
# derive the $N$ that certifies $p = 10^{-4}$ at $\beta = 10^{-6}$.

# %%
net1 = neural.pretrained("either_or", "fast")  # scenario 1, T = 10 s, lambda = 0.05, the fast weights
print(f"delta = {net1.delta:.4f}, N = {net1.calibration['N']:,.0f}, beta = {net1.settings.beta:g}")
answer = ...  # N, a number
exercises.check("06.3", answer)

# %% [markdown]
# **06.4 · What a bigger network's query costs.** A variant has seven inputs $(t, p_x, p_y, v_x, v_y,
# o_x, o_y)$ (the offset of $O$ too, as lesson 09's family), three hidden layers of 256 units and one
# output. Counting a multiply-add as 2 FLOPs (the linear layers only), how many FLOPs does its query
# (a), the 201 x 201 slice, cost?

# %%
print(net1.model)  # the lesson's network, for the layers' shapes
answer = ...  # FLOPs, a number
exercises.check("06.4", answer)

# %% [markdown]
# **Going further** (no check: each costs a training). Train with
# `neural.fit(tubes["either_or"], neural.TrainingSettings(penalty=0.5))` (about a minute) and compare its
# `report()` with the one above: did the false-safe rate fall and the false-unsafe rate rise, and did
# $\delta$? Time `net1.value` on one state and on 10,000 with `%timeit`: why does one state cost so
# much more per state?

# %% [markdown]
# ## Summary
#
# - DeepSTLReach fits $\tilde h_\theta(t, x)$ to an HJ tube with the MSE plus a one-sided penalty (you
#   wrote it in 06.1): both means over the batch, $\lambda$ on the penalty alone, which lifts guesses on
#   infeasible states ($h > 0$ here, the opposite of DeepReach's sign) to $\max(h, \min(h + \lambda/2,
#   \varepsilon))$, a margin against false-safe errors.
# - The learned set is judged per class (false-safe among the infeasible, false-unsafe among the
#   feasible), on and off the grid; a thin set must be measured where it is ("near feasible").
# - A margin $\delta$ with no false-safe sample among $N$ certifies a false-safe probability of at most
#   $\ln(1/\beta)/N$ with confidence $1 - \beta$, against the grid tube.
# - A query is many times faster than a solve ((c) the most, (b) the least), Table 1's comparison; but
#   the network costs the solve plus its training, and on its own map the tube answers the same queries
#   as fast or faster.
#
# ## Further reading
#
# - Bansal & Tomlin (2021), *DeepReach: a deep learning approach to high-dimensional reachability*:
#   learning the HJ value function itself, the idea the paper's network comes from.
# - Raissi, Perdikaris, Karniadakis (2019), *Physics-informed neural networks*: fitting a network to
#   a PDE's residual instead of to a solver's data, as DeepReach does.
# - Campi & Garatti (2008), *The exact feasibility of randomized solutions of uncertain convex
#   programs*: the scenario approach behind the margin's $\ln(1/\beta)/N$.
# - Lin & Bansal (2023), *Generating formal safety assurances for high-dimensional reachability*: a
#   learned value function verified by sampling and corrected by a margin, as the $\delta$ here.
# - Chen, Tam, Livingston, Pavone (2018), *Signal temporal logic meets reachability: connections and
#   applications* (WAFR 2018): the tubes this network is trained on.

# %% [markdown]
# ## Reproduce the paper
#
# **Reproduces** Table 1 (both rows: hj-reachability's solve, timed when the tube was solved, against
# the network's queries timed in this run, with the tube's own queries and the network's whole cost
# beside them), the learned sets' metrics of section 3.2.2 with the ablation, and the appendix figure
# "Comparison of BRT between baseline and proposed framework" with its false-safe counts: one row each
# in `paper_figures/REPORT.md` at this run's fidelity; the figures are saved; the asserts check the
# learned sets' quality and the margin's guarantee on its calibration sample. **Needs** torch (CPU
# build) and notebook 05's HJ tubes (cached, or solved here). **Takes** about a minute at `fast` once
# the tubes are there; the networks' weights ship with the package.
#
# **Fidelities.** `STLREACH_FIDELITY=fast` (the default, and the test suite's) trains 1,500 steps per
# network on the coarse grid, half of each batch drawn from the points whose value is below 0.25 (the
# feasible set and a band around it, `TrainingSettings.focus`, beyond the paper: a uniform batch of
# 4,096 holds too few of scenario 1's feasible points to learn them in that many steps; its
# near-feasible IoU was 0.42 uniform against 0.83 focused); `paper` trains 30,000 uniform steps on the
# 45 x 45 x 25 x 25 grid (about 12 minutes per network on one PyTorch thread). Both fidelities'
# networks ship (`python -m stlreach_lite ship-networks` trains them anew; `neural.fit(tube,
# use_cache=False)` one), with the training seconds and report of the maintainers' machine; the line
# below says where this run's weights came from. Its figure draws the shipped paper-fidelity networks
# over this run's HJ tubes: at `fast` scenario 1's is larger than this run's HJ set (a coarse grid errs
# on the conservative side, notebook 05); on scenario 2 they nearly coincide at either fidelity.
#
# **Table 1's baseline.** A tube's cache entry keeps the seconds of its solve when nothing was reused
# (every MRA stage; the first solve on a grid includes JAX's compilation, about 20 s of scenario 1's
# paper-grid run; `benchmarks/bench_reach.py` times warm solves). `reach.feasible_set(sc, sc.spec(T),
# use_cache="refresh")` solves a tube again from scratch and records its seconds (about 30 s and 100 s
# at `fast`, 290 s and 792 s at `paper`, on the maintainers' 2 cores); a tube read without a record
# takes those maintainers' seconds (`query_cost.MAINTAINERS_HJ_SECONDS`). A tube read from a longer
# one (the appendix figure's) agrees with a direct solve to $10^{-5}$ (the test suite checks it). The
# queries ran on this machine's CPU (printed below); the paper's ran on an AMD Ryzen 7 8845HS with an
# RTX 4050 GPU.

# %%
WHERE = {"computed": "trained here", "cache": "read from the cache", "shipped": "shipped with the package"}
with neural.torch_threads() as query_torch:
    query_threads = query_torch.get_num_threads()  # the threads every query ran on
print("fidelity:", fidelity(), "| HJ seconds: " + "; ".join(f"{n} {hj_sources[n]}" for n in tubes))
for name, net in {**nets, "either_or, lambda = 0": ablation}.items():
    print(f"{name}: {net.settings.steps} steps, {net.train_seconds:.1f} s of training")
print("weights: " + "; ".join(f"{n} {WHERE[net.source]}" for n, net in {**nets, "ablation": ablation}.items())
      + f" | queries on {os.cpu_count()} CPU cores ({neural.device()}, {query_threads} PyTorch thread(s))")
fig_paper_nets, axes = plt.subplots(1, 2, figsize=(10, 6), gridspec_kw={"width_ratios": [1.5, 0.5]})
for ax, (name, tube) in zip(axes, tubes.items()):
    paper_net = neural.pretrained(name)
    plotting.draw_learned_brt(ax, scenarios.get(name), tube.slice(0.0, vx=0, vy=0),
                              paper_net.slice(0.0, points=201, vx=0, vy=0),
                              f"{scenarios.get(name).title}\nT = {TABLE1[name][0]:g} s, t = 0, at rest",
                              hj_label=f"HJ ({fidelity()} fidelity)", legend_below=True,
                              net_label=f"network trained at paper fidelity (delta {paper_net.delta:.3f})",
                              net_style={"colors": "tab:green", "linestyles": ":"})
fig_paper_nets.tight_layout()
plt.show()

# %%
report.save_figure(fig_training, "06_training_curves")
report.save_figure(fig_appendix, "appendix_brt_hj_vs_network")
false_safe, false_unsafe = "false-safe | infeasible", "false-unsafe | feasible"
for name, r in reports.items():
    (T, paper_baseline, paper_proposed), q, hj, net = TABLE1[name], rows[name], hj_seconds[name], nets[name]
    report.add_row(NOTEBOOK, "Table 1, Baseline", f"hj-reachability seconds, {name} T = {T:g} s", f"{paper_baseline}",
                   f"{hj:.1f}" if np.isfinite(hj) else "not timed",
                   f"{os.cpu_count()} CPU cores, grid {tubes[name].provenance.grid.describe()}, "
                   "one solve with nothing cached, every MRA stage; paper: RTX 4050 GPU, grid not stated")
    report.add_row(NOTEBOOK, "Table 1, Proposed", f"network seconds, {name}: (a) 201^2 slice / (b) grid / (c) state",
                   f"{paper_proposed} (query not stated)", f"{q['slice']:.4f} / {q['grid']:.3f} / {q['state']:.5f}",
                   "ratios " + " / ".join(f"{hj / q[k]:,.0f}" for k in ("slice", "grid", "state"))
                   + f" (paper about 1,000); CPU float32, {query_threads} PyTorch thread(s)")
    tq = tube_rows[name]
    report.add_row(NOTEBOOK, "Table 1, the tube's own queries",
                   f"tube seconds, {name}: (a) slice on its grid / (c) state; the network's whole cost",
                   "not stated", f"{tq['slice']:.5f} / {tq['state']:.6f}; {hj + net.train_seconds:.1f} = "
                   f"{hj:.1f} + {net.train_seconds:.1f}",
                   f"the network's (a) / (c): {q['slice']:.4f} / {q['state']:.5f}; whole cost = HJ + training "
                   f"(training seconds recorded with the weights, {WHERE[net.source]})")
    g, m = r.metrics["grid"], r.metrics["near feasible"]
    report.add_row(NOTEBOOK, "Section 3.2.2", f"learned BRT, {name} T = {T:g} s: grid / near the feasible set",
                   "figure only", f"IoU {g['IoU']:.2f} / {m['IoU']:.2f}, false-safe {g[false_safe]:.1e} / "
                   f"{m[false_safe]:.1e}, false-unsafe {g[false_unsafe]:.2f} / {m[false_unsafe]:.2f}, "
                   f"delta {r.delta:.3f}",
                   f"{net.settings.steps} steps; delta keeps {r.calibration['feasible_kept']:.0%} of the feasible grid")
with_penalty, without = reports["either_or"].metrics, ablation_report.metrics
report.add_row(NOTEBOOK, "Section 3.2.2 ablation", "either_or T = 10 s, lambda = 0.05 vs 0: false-safe | infeasible, "
               "grid / near the feasible set", "penalty reduces false-safe (claim)",
               " / ".join(f"{with_penalty[w][false_safe]:.1e} vs {without[w][false_safe]:.1e}"
                          for w in ("grid", "near feasible")),
               f"false-unsafe | feasible on the grid {with_penalty['grid'][false_unsafe]:.2f} vs "
               f"{without['grid'][false_unsafe]:.2f}")
for name, a in appendix.items():
    report.add_row(NOTEBOOK, "Appendix figure",
                   f"{name} T = {APPENDIX[name][0]:g}: false-safe points on the 201^2 plane", "drawn",
                   f"{a['false_safe']}", "network read at a later time of the longer tube; see the notebook")

print(f"smallest speed-up for query (a): {min(hj_seconds[n] / rows[n]['slice'] for n in rows):,.0f}")
assert reports["intersection"].metrics["grid"]["IoU"] > by_fidelity(fast=0.5, paper=0.8)
assert reports["either_or"].metrics["near feasible"]["IoU"] >= 0.8  # off-grid, around the thin set
for where in ("grid", "near feasible"):  # the ablation: the penalty lowers the false-safe rate
    assert with_penalty[where][false_safe] < without[where][false_safe], (where, with_penalty, without)
for net in nets.values():  # no false-safe calibration sample survives the margin
    s = net.settings
    t_cal, x_cal, truth_cal = set_metrics.uniform_samples(net.tube, s.calibration_samples, s.seed + 1)
    assert not np.any(net.certified_contains(x_cal, t_cal) & (truth_cal >= 0))
print("reproduction checks passed")
