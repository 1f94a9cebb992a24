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
# # 07 · Runtime assurance: MPC with barrier constraints
#
# **You will learn**
# - what the discrete-time barrier condition $h(x_{k+1}) \ge (1-\gamma)\,h(x_k)$ allows on one step,
#   and why it lets the agent approach an obstacle but never reach it, as long as some input meets it;
# - how an MPC that tracks the MILP plan uses it to stay safe when the obstacle moves;
# - what the paper's "recursive feasibility and provable safety" assumes, and a run of this
#   notebook's own Monte Carlo where the barrier problem keeps its solution and stays safe, yet the
#   mission is lost (its replans find no plan);
# - how to tell a controller's failure from a motion nobody could have avoided (a clairvoyant check);
# - beyond the paper, how a network that knows where the obstacle is monitors, at every step, whether
#   what remains of the mission can still be done; what its alarm is worth when the obstacle takes a
#   target away, how to check it from outside (the MILP from the run's state), and why calibrated
#   margins cannot cover the HJ grid's own error.
#
# **Reproduces** the local layer of section 3.3.2 (eq. (mpc_single)) and the runtime assurance of
# Fig. 1 right: the obstacle of scenario 1 moves downward during the mission, the MILP plan (which
# does not know) collides, and the MPC avoids the obstacle while still satisfying the spec.
#
# **Needs** casadi (ipopt) and highspy for the plans, torch for the monitor's networks (shipped).
# **Takes** about 2 minutes at `STLREACH_FIDELITY=fast` from an empty cache on 2 cores (about 70 s
# with the two HJ tubes that check the monitor cached, which take about 40 s to solve) and 15-20
# minutes at `paper` (100 motions), plus those two tubes.
#
# At every sample ($\Delta t = 0.1$ s) the controller solves
# $\min_{\mathbf u} \|x_{N|k}-\bar x_{N|k}\|_P^2 + \sum_l \|x_{l|k}-\bar x_{l|k}\|_Q^2 + \|u_{l|k}-u_{l-1|k}\|_R^2$
# over $N = 20$ steps, with the exact zero-order-hold model of $\dot p = v, \dot v = u$, the state and
# input bounds, a terminal set (the states that can brake to rest inside the map) and, per obstacle,
# the discrete-time barrier constraint $h(x_{l+1|k}) \ge (1-\gamma)\,h(x_{l|k})$. Each box obstacle is
# represented by a log-sum-exp smoothing of its $L_\infty$ signed distance: a rounded box that contains
# it and reaches at most 1 % of the map's shorter side beyond its faces (`stlreach_lite.mpc`'s
# docstring derives it). The reference $\bar x$ is the MILP plan's own continuous trajectory.
#
# Beyond the paper, two things keep the loop going when that problem fails. **Recovery**: if the
# barrier problem has no solution, a softened one (outside $O$ at every predicted sample, violations
# paid for heavily) is solved instead; only if that fails too does the controller apply the rest of
# its previous solution, brake, or, inside $O$, leave by the nearest face. **Replanning**: the paper
# keeps the MILP offline ("replanning with MILP can be computationally expensive"); here, when the
# agent is more than 0.5 m from the reference at one of the plan's 1 s samples, the MILP plans the
# rest of the mission from where the agent is, with the states visited so far fixed (so a dwell
# already begun counts) and $O$ where it is now. Each is recorded in `run.events` and marked in the
# figures below.

# %%
import collections
import dataclasses
import os

import ipywidgets as w
import matplotlib.pyplot as plt
import numpy as np
from tqdm.auto import tqdm

from stlreach_lite import (
    barriers,
    clairvoyant,
    exercises,
    milp,
    monitor,
    mpc,
    plotting,
    reach,
    report,
    scenarios,
    stl,
)
from stlreach_lite.config import by_fidelity
from stlreach_lite.widgets import live

NOTEBOOK = "07_mpc_runtime_assurance"
DT = 0.1
LABELS = {"open_loop": "MILP plan, open loop", "mpc": "MPC, no barrier", "mpc_cbf": "MPC with barriers"}
COLORS = {"open_loop": "k", "mpc": "tab:orange", "mpc_cbf": "tab:blue"}

# %% [markdown]
# ## The barrier condition on one step
#
# An agent 1 m left of $O$, at rest, heads straight for it. The condition
# $h(x_{k+1}) \ge (1 - \gamma)\,h(x_k)$ lets the distance $h$ shrink by at most the fraction $\gamma$
# per step, so $h_k \ge (1-\gamma)^k h_0 > 0$: as long as some admissible input meets the condition at
# every step, the agent may approach but never reach $O$. Below, a
# *greedy* controller (`barriers.greedy_approach`) takes, at each $\Delta t = 0.1$ s step, the admissible
# input that brings it closest (scanning $|u| \le 0.5$), for three values of $\gamma$; where no input
# satisfies the condition it brakes fully, marked with a cross.

# %%
sc_demo = scenarios.get("either_or")
fig_barrier, (ax_h, ax_v) = plt.subplots(1, 2, figsize=(11, 3.6))
for gamma, color in ((0.1, "tab:blue"), (0.3, "tab:orange"), (0.6, "tab:green")):
    greedy = barriers.greedy_approach(sc_demo, gamma, obstacle="O", gap=1.0, dt=DT)
    ax_h.plot(greedy.times, greedy.distances, color=color, label=f"gamma = {gamma}")
    ax_v.plot(greedy.times, greedy.speeds, color=color)
    ax_h.plot(greedy.times[greedy.stuck], greedy.distances[greedy.stuck], "x", color=color, ms=8, mew=2)
    print(f"gamma = {gamma}: least distance {greedy.min_distance:+.3f} m, {len(greedy.stuck)} steps with no "
          "admissible input")
ax_h.axhline(0, color="tab:red", lw=1)
ax_h.set(xlabel="t [s]", ylabel="barrier value h [m] (< 0: inside O)")
ax_v.set(xlabel="t [s]", ylabel="speed toward O [m/s]")
ax_h.legend(fontsize=8)
fig_barrier.tight_layout()
plt.show()

# %% [markdown]
# **Reading it.** For the first second the three curves coincide: the input bound $|u| \le 0.5$, not
# the barrier, limits the approach. Then the condition bites, one step ahead only. With $\gamma = 0.1$
# the agent slows early; it too is left without an admissible input for a few steps (crosses near
# 1.2-1.6 s) but brakes in time and stays outside $O$, barely (the least distance printed above). With
# $\gamma = 0.3$ and $0.6$ it arrives faster, finds a few steps later that no input keeps
# $h(x_{k+1}) \ge (1-\gamma)h(x_k)$, since it cannot brake in time, and crosses $h = 0$ into $O$: the
# guarantee holds only while the condition stays feasible. The MPC below imposes the condition at every step of its 2 s
# horizon ($\gamma = 0.3$), so it only chooses inputs after which braking is still possible.

# %% [markdown]
# ## Tracking the three reference plans (nothing moves)
#
# The plans of notebook 06, executed three ways. The robustness is evaluated on the executed
# trajectory at $\Delta t = 0.1$ s, ten times finer than the plan's own samples, and the clearance
# on ten points per sample interval: this is where a plan that is only checked at its samples shows.

# %%
tracked = {}
for name, (T, _, _) in tqdm(milp.REFERENCE_PLANS.items(), desc="scenarios", unit="scenario"):
    sc = scenarios.get(name)
    plan = milp.reference_plan(name)
    runs = {c: mpc.simulate(sc, plan, dt=DT, controller=c) for c in mpc.CONTROLLERS}
    tracked[name] = (sc, plan, runs)
    print(f"{name} (T = {T:g} s, plan rho {plan.rho:.3f} at its samples)")
    for c, run in runs.items():
        print(f"  {LABELS[c]:>22}: {run}")

fig_tracking, axes = plt.subplots(1, 3, figsize=(16, 5), gridspec_kw={"width_ratios": [1, 0.6, 1.4]})
for ax, (sc, _, runs) in zip(axes, tracked.values()):
    plotting.draw_map(sc, ax, labels=False)
    for c in ("open_loop", "mpc_cbf"):
        plotting.draw_trajectory(ax, runs[c].states, color=COLORS[c], ls="--" if c == "open_loop" else "-",
                                 label=f"{LABELS[c]}: rho {runs[c].rho:+.2f}")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(f"{sc.title}")
fig_tracking.tight_layout()
plt.show()

# %% [markdown]
# **What this shows.** All three executions satisfy the spec in every scenario, with positive
# clearance between samples, and the MPC's path (blue) lies on the open-loop plan's (dashed). That
# holds because the plans were made for it (notebook 06): they keep out of the walls between their
# samples and can always brake inside the map. The paper's sampled encoding plans the door puzzle at
# $T = 20$ s through two wall corners (0.23 m deep between its 1 s samples) and into the goal at
# 2 m/s, 0.8 m from the end wall: open loop its path enters a wall, and an MPC that keeps out of the
# walls and can always stop inside the map (its terminal set) cannot follow it into the goal.
# Keeping out on the segments and able to brake, the MILP needs $T = 21$ s, and the MPC with barriers
# follows that plan to the goal.

# %% [markdown]
# ## Fig. 1 right: the obstacle moves downward
#
# The paper runs this case at $T = 10$ s. There the feasible set is small (at rest 1.6 % of the map
# on the fast grid, 5.7 % on the paper grid, notebook 04): it lies around $T_2$ and in a patch at
# the goal, so every plan starts near $T_2$ or the goal and runs between the two, far from $O$, and
# an obstacle moving down cannot meet it. This case is run at $T = 15$ s from $(2, 2)$ at
# rest: the plan passes under $O$ between $t = 2$ and $4.3$ s, 1.4 to 2.5 m below it, and $O$ moving
# down 1.5 m (0.5 m/s for 3 s) lands on it.

# %%
CASE = mpc.RUNTIME_ASSURANCE
sc1 = scenarios.get(CASE.scenario)
plan1 = CASE.plan()  # the paper's plan: the MILP knows O only where it is at the start
print(plan1, "| obstacle", CASE.obstacle, CASE.motion.describe())
moving = {CASE.obstacle: CASE.motion}
case_runs = {c: mpc.simulate(sc1, plan1, moving, dt=DT, controller=c) for c in mpc.CONTROLLERS}
for c, run in case_runs.items():
    print(f"{LABELS[c]:>22}: {run}")


# %%
RECOVERY_MARKERS = {"relaxed": "o", "shifted": "s", "escape": "^", "braking": "x",
                    "replanned": "D", "replan failed": "X"}


def draw_case(runs, obstacle_offsets, title):
    """The runs over the map with the obstacle's motion (left) and their clearance to it (right)."""
    fig, (ax, ax_c) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1, 1.2]})
    plotting.draw_map(sc1, ax, labels=True)
    plotting.draw_moving_region(ax, sc1.regions[CASE.obstacle], obstacle_offsets)
    for c, run in runs.items():
        plotting.draw_trajectory(ax, run.states, color=COLORS[c], ls="--" if c == "open_loop" else "-",
                                 label=f"{LABELS[c]}: rho {run.rho:+.2f}")
        hit = np.flatnonzero(run.clearance <= 0)
        if hit.size:
            ax.plot(*run.states[hit[0], :2], "*", color="red", ms=14, mec="k")
        for kind, marker in RECOVERY_MARKERS.items():  # where the controller had to recover, and how
            at = [int(round(t / run.dt)) for t, text in run.events if text.startswith(kind)]
            if at:
                ax.plot(*run.states[at, :2].T, marker, color="k", ms=6, mfc="none", label=f"{kind} ({len(at)}x)")
        for _, new_plan in run.replans:  # the MILP's plan for the rest of the mission, where it replanned
            if new_plan.feasible:
                ax.plot(*new_plan.states[:, :2].T, ":", color=COLORS[c], lw=1.2)
        ax_c.plot(run.times[:-1], run.clearance, color=COLORS[c], label=LABELS[c])
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title)
    ax_c.axhline(0, color="red", lw=1)
    ax_c.set_xlabel("t [s]")
    ax_c.set_ylabel("clearance to the obstacle [m] ($L_\\infty$)")
    ax_c.legend(fontsize=8)
    fig.tight_layout()
    return fig


fig_case = draw_case(case_runs, case_runs["mpc_cbf"].obstacle_offsets[CASE.obstacle],
                     f"Scenario 1, T = {CASE.T:g} s, O moving downward")
plt.show()

# %% [markdown]
# The red star marks where the open-loop plan and the barrier-free MPC first touch the obstacle;
# their clearance (right) drops below zero while $O$ comes down, and the MPC with barriers keeps its
# own above zero. The robustness printed with each run evaluates $\neg O$ against the obstacle where
# it *was* at each sample (`stl.robustness(..., region_offsets=...)`), so a collision shows as $\rho < 0$.

# %% [markdown]
# ## Beyond the paper: is the rest of the mission still feasible?
#
# The barrier keeps the agent out of $O$, but it cannot say whether the mission can still be
# completed once $O$ has moved. A feasibility monitor can, if its network knows where $O$ is: the
# families of notebook 05 ($\tilde h_\theta(t, x, c)$, trained on HJ tubes for 16 offsets of $O$)
# are evaluated at every step, from the current state and time, with $O$ frozen where it is now, for
# what remains of the mission: the MRA stage of the obligations still pending (notebook 03, section
# 3.2.1). The monitor follows the spec's obligations along the run (`monitor.follow`): $o_1$, the 5 s
# dwell in $T_1$ or $T_2$, and $o_2$, reaching the goal.
#
# - While both are pending it reads the whole mission's family.
# - While a dwell is under way, the better of two certificates: brake to rest inside the target, hold
#   until the 5 s are up, then read the after-dwell stage there; or start the whole mission afresh.
# - Once the dwell is done, the stage $G_{[0,20]} \lnot O \land F_{[0,20]}\, goal$. Its own family is
#   the 15 s tube $G_{[0,15]} \lnot O \land F_{[0,15]}\, goal$ read at $t - 5$ (the second printed
#   line): the dwell cannot end before 5 s, and with 15 s left the two ask the same.
# - After the goal, nothing is pending: braking to rest clear of $O$ certifies the rest.
#
# A stage without its own family (the dwell alone, if the goal came first) is read from the whole
# mission's: more to do can only make the value larger, so that is conservative.
#
# Each family carries two margins per bin of time (notebook 05), the *safe margin* $\delta(t)$ and
# the *unsafe margin* $\delta_u(t)$, calibrated on held-out offsets of $O$ on states drawn from the
# whole state box: below $-\delta(t)$ the value *certifies* that what remains is feasible, above
# $\delta_u(t)$ it certifies that it is *infeasible*: the alarm. What
# "certifies" promises is a rate: of the infeasible states of the box at the times of a bin, at most
# $10^{-3}$ are called certified feasible (averaged over the bin's times), and the same for the
# feasible ones and the alarm. The alarm is raised from a stage's own value, or once the run has
# already violated the spec; during a dwell, and once nothing is pending, the monitor's certificates are sufficient
# conditions, their failing proves nothing, and the figure draws no dotted line $\delta_u$ there.
#
# **What a run must leave the monitor.** A certificate needs room, and Fig. 1 right's run leaves
# none: its plan uses all of its 15 s (robustness +0.16), so against its own 15 s deadline what
# remains is barely feasible at every step, and even the HJ tube on the family's grid calls 98 % of
# its samples after $O$ stops infeasible (`benchmarks/bench_family_grid.py`). More time is not enough:
# the state bounds are a constraint of every stage, so a state at the speed limit $|v_i| = 1$ has a
# value of at least 0 and is never certified, and a time-tight plan rides the limit: watched against
# a 20 s deadline (the upper panel below; the run ends at 15 s), 22 % of its samples after $O$ stops
# are at the limit (`benchmarks/bench_monitor_slack.py` measures such variants with the HJ truth).
# At $|v_i| = v$ the value is at least $v - 1$, so a certificate below $-\delta(t)$ needs
# $1 - v > \delta(t)$, and the safe margins before 5 s are 0.18 to 0.21.
# The monitor therefore watches `mpc.MONITORED` (the lower
# panel): the same start and the same motion of $O$, a mission that allows 20 s, a plan that aims to
# finish in 17 s, and plan and MPC that keep $|v_i| \le 0.8$ m/s. After its plan the run brakes to
# rest, and a replan first tries to keep the plan's 17 s, then the mission's 20 s.
#
# The families know only the map's $|v_i| \le 1$: a certificate says that what remains is feasible
# for an agent allowed 1 m/s, not necessarily for this slower one. An alarm (infeasible at 1 m/s)
# does carry over to it: a slower agent can do less.

# %%
WATCHED = mpc.MONITORED
spec1 = sc1.spec(WATCHED.mission_T)
stages = monitor.notebook_families(sc1, WATCHED.mission_T, WATCHED.obstacle)  # pending -> the family of that stage
for pending, stage in stages.items():
    print(f"pending {sorted(i + 1 for i in pending)}: {stage.values.spec}, read at t - {stage.shift:g} s")
watched_plan = WATCHED.plan()
executed = mpc.simulate(WATCHED.controlled(), watched_plan, {WATCHED.obstacle: WATCHED.motion}, dt=DT,
                        mission=str(spec1))  # the run lasts the mission's 20 s: after its plan, it brakes to rest
print(f"plan {watched_plan}\nMPC with barriers, |v| <= {WATCHED.speed_limit:g}: {executed}")
offsets_o = executed.obstacle_offsets[WATCHED.obstacle]
after_motion = np.flatnonzero(executed.times >= WATCHED.motion.start + WATCHED.motion.duration)
FIG1_RUN = "Fig. 1 right's run (15 s plan, |v| <= 1)"
WATCHED_RUN = f"mpc.MONITORED ({WATCHED.T:g} s plan, |v| <= {WATCHED.speed_limit:g})"
timelines, certified_after_stop = {}, {}
for name, run in ((FIG1_RUN, case_runs["mpc_cbf"]), (WATCHED_RUN, executed)):
    timelines[name] = monitor.remaining(sc1, spec1, run.times, run.states, stages, moving=WATCHED.obstacle,
                                        offsets=run.obstacle_offsets[WATCHED.obstacle])
    late = run.times >= WATCHED.motion.start + WATCHED.motion.duration
    certified_after_stop[name] = np.mean(timelines[name].certified[late])
    print(f"{name}: {timelines[name]}\n  after O stops: {certified_after_stop[name]:.0%} of {late.sum()} samples "
          "certified feasible")
timeline = timelines[WATCHED_RUN]
fig_monitor, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
for ax, (name, line) in zip(axes, timelines.items()):
    plotting.draw_timeline(ax, line, f"{name}, watched against the 20 s mission")
fig_monitor.tight_layout()
plt.show()

# %% [markdown]
# In the figure, dots are dark green where certified (below the dashed line $-\delta(t)$), light green
# where feasible (below 0), orange where infeasible but not certified so, and dark red where certified
# infeasible (above the dotted line $\delta_u(t)$). The phases run along the top; vertical lines mark
# the first infeasible sample (orange) and the first alarm (dark red); each title gives the share
# certified feasible.
#
# **Checked against HJ.** The same monitor with fresh HJ tubes for $O$ where it stopped
# (`monitor.hj_truth`: one solve per stage, on the family's grid) instead of the networks, at every
# sample after $O$ stops.

# %%
hj_stages = monitor.hj_truth(sc1, stages)
truth = monitor.remaining(sc1, spec1, executed.times, executed.states, hj_stages, offsets=offsets_o,
                          moving=WATCHED.obstacle, samples=after_motion)
network = timeline.values[after_motion]
agree = np.sum((network < 0) == (truth.values < 0))
wrongly_certified = np.sum(timeline.certified[after_motion] & (truth.values >= 0))
false_alarms = np.sum(timeline.certified_infeasible[after_motion] & (truth.values < 0))
print(f"after O stops ({len(after_motion)} samples): network and HJ agree on feasibility at {agree}; the network "
      f"certifies {np.sum(timeline.certified[after_motion])}, HJ calls {np.sum(truth.values < 0)} feasible; "
      f"certified but HJ-infeasible: {wrongly_certified}; alarms where HJ calls it feasible: {false_alarms}")
by_phase = {}
for k, phase in zip(after_motion, truth.phases):  # one sample of each phase
    by_phase.setdefault(phase, k)
for phase, k in by_phase.items():
    j = int(np.flatnonzero(after_motion == k)[0])
    print(f"t = {executed.times[k]:4.1f} s, {phase:>36}: network {timeline.values[k]:+.3f} ({timeline.verdicts[k]}), "
          f"HJ {truth.values[j]:+.3f}")

# %% [markdown]
# **Reading the verdicts.** Recorded at `fast` (the printed lines above say what this machine found):
# Fig. 1 right's run (upper panel) is certified at 49 % of its 121 samples after $O$ stops; where it
# rides the speed limit its value cannot go below 0. `mpc.MONITORED` (lower panel) is certified at
# 85 % of its 171 (the aim was 80 %; at $|v_i| \le 0.9$ it was 75 %, its values held at $-0.1$ by the
# speed limit, inside the early margins). The 26 samples not certified are those from 3.0 to 5.1 s,
# while the agent passes 0.15 m under $O$, and 12.2 to 12.5 s, as the dwell ends. HJ itself calls 15
# of them infeasible although the run succeeds (the grid's error: its $O$ is half a cell larger), and
# the network raises 10 alarms there (3.9 to 4.8 s), one of them where HJ calls the sample feasible.
# Network and HJ agree on feasibility at 168 of the 171 samples, and no sample is certified that HJ
# calls infeasible.
#
# **What the two margins guarantee, and what they do not.** Measured at 10 offsets of $O$ held out of
# training and calibration, per bin of time ($t = 0$ included), at most 5.2e-4 of the infeasible
# states are certified feasible and at most 4.8e-4 of the feasible ones certified infeasible
# (`family.report()`, notebook 05). The rates are over states uniform in the box; a run's states lie
# near the boundary of the set, where the errors are, so on this run the alarm is wrong more often.
# That is a promise about the network *against the HJ tube of its grid*, for $O$ frozen where it is
# now. It is not a promise about the mission: the grid's sets lie inside the true ones (by 0.23 to
# 0.32 on Fig. 1 right's run, more than that run's robustness of 0.16), so a state the monitor
# certifies infeasible may still be feasible, and it knows nothing of where $O$ will go next. The runtime
# assurance can act on the alarm (`mpc.simulate(..., alarm=monitor.alarm(sc, spec, stages, "O"))`
# replans with the MILP, or brakes to rest and holds, and says why in `run.events`).

# %% [markdown]
# ### An alarm
# `mpc.ALARMED` is a run whose mission $O$ takes away. $O$ starts 2 m above its place in the map,
# and at 2 s slides 2 m left in 2 s, onto $T_1$, which the plan (from (1, 3), at most 0.8 m/s) is
# heading for. There, 2 m up and 2 m left, $O$ covers $T_1$ entirely, and that is the corner of the
# offsets the families were trained on ($[-2, 2]^2$), so the monitor does not extrapolate. Once
# $T_1$ is covered, $T_2$ is too far for this agent to dwell in and still reach the goal by the 20 s
# deadline (the map's 1 m/s agent could, below). The same plan runs twice: once ignoring the
# monitor, and once with the runtime assurance acting on its alarm
# (`alarm=monitor.alarm(sc1, spec1, stages, "O")`). The alarm does not stop the agent by itself: at
# the next plan sample the MILP replans, and only if it finds no plan does the agent brake to rest
# and hold.
#
# When does a run *fail*? For a prefix of the run, the *robust satisfaction interval* is the least
# and the greatest robustness over every possible continuation (Deshmukh et al. 2017).
# `stl.violation_time` returns the first sample at which its upper end is below 0: from then on no
# continuation can satisfy the spec, and we say the run is *seen to fail*. That is when the run alone
# proves the failure, not when the mission became impossible, which can be much earlier.
#
# The MILP from the executed state at the whole seconds around the alarm, with $O$ held where
# it is then (`mpc.plan_from`), checks the alarm from outside: at this agent's 0.8 m/s, and at the
# map's 1 m/s, which is what the families were trained on.

# %%
ALARM_CASE = mpc.ALARMED
alarm_plan = ALARM_CASE.plan()
moves = {ALARM_CASE.obstacle: ALARM_CASE.motion}
print(f"plan {alarm_plan} | obstacle O {ALARM_CASE.motion.describe()}")
alarm_runs = {
    "ignoring its alarm": mpc.simulate(ALARM_CASE.controlled(), alarm_plan, moves, dt=DT, mission=str(spec1)),
    "acting on its alarm": mpc.simulate(ALARM_CASE.controlled(), alarm_plan, moves, dt=DT, mission=str(spec1),
                                        alarm=monitor.alarm(sc1, spec1, stages, ALARM_CASE.obstacle)),
}
alarm_lines, seen_to_fail = {}, {}
for name, run in alarm_runs.items():
    where_o = {ALARM_CASE.obstacle: run.obstacle_offsets[ALARM_CASE.obstacle]}
    alarm_lines[name] = monitor.remaining(sc1, spec1, run.times, run.states, stages, moving=ALARM_CASE.obstacle,
                                          offsets=where_o[ALARM_CASE.obstacle])
    seen_to_fail[name] = stl.violation_time(spec1, run.states, DT, where_o)
    print(f"{name}: {run}\n  first alarm at {alarm_lines[name].first_alarm} s; seen to fail at {seen_to_fail[name]} s; "
          f"least clearance to O {run.min_clearance:+.2f} m")
    for t, text in run.events[:3]:
        print(f"  t = {t:4.1f} s  {text}")
assured = alarm_runs["acting on its alarm"]
abort_t, abort = next(((t, text) for t, text in assured.events if text.startswith("abort")), (None, None))
last_plan = {}  # the last whole second from which each MILP still finds a plan
for t in range(3, 6):  # the whole seconds around the alarm
    found = [mpc.plan_from(bounds, spec1, assured, float(t)) for bounds in (ALARM_CASE.controlled(), sc1)]
    for speed, p in zip((ALARM_CASE.speed_limit, 1.0), found):
        last_plan[speed] = t if p.feasible else last_plan.get(speed)
    said = [f"a plan, rho {p.rho:+.3f}" if p.feasible else "no plan" for p in found]
    print(f"from the state at {t} s, O held there: |v| <= {ALARM_CASE.speed_limit:g}: {said[0]}; |v| <= 1: {said[1]}")
print(f"the network at the state at 4 s: {alarm_lines['acting on its alarm'].values[int(round(4.0 / DT))]:+.3f}")
fig_alarm, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
for ax, (name, line) in zip(axes, alarm_lines.items()):
    plotting.draw_timeline(ax, line, f"mpc.ALARMED {name}")
    ax.axvline(seen_to_fail[name], color="black", lw=1.5, ls="-.", label="seen to fail")
    if alarm_runs[name] is assured and abort_t is not None:
        ax.axvline(abort_t, color="tab:blue", lw=1.5, label="abort: brake to rest and hold")
    ax.legend(loc="lower right", fontsize=8)
fig_alarm.tight_layout()
plt.show()

# %% [markdown]
# In each panel the dots are the monitor's verdicts, coloured as in the figure above (the upper run
# computes them but does not act on them). The dark red line is the first alarm, the black dash-dot
# line is when the run is seen to fail, and the blue line (lower panel) is the abort.
#
# **Reading the alarm.** Recorded at `fast`: the monitor raises its alarm at 3.7 s, while $O$ is still
# sliding, and 11.3 s before the run ignoring it is seen to fail (at 15 s, when the last dwell could
# have begun). The run that acts on it finds no plan at 4 s and brakes to rest at (0.97, 5.83), just
# left of and below $O$'s corner (least clearance over the run 0.16 m; at rest it is safe as long as
# $O$ stays put). The run ignoring it keeps out of $O$ too (the barrier), misses both dwells and is
# seen to fail at 15 s. Neither can meet the mission: the alarm tells it early, so that the mission
# can be handed back 11 s before the run alone would show its failure, not success.
#
# The outside check says how right the alarm was. At this agent's 0.8 m/s the MILP still finds a plan
# from the state at 3 s and none from 4 s, so the alarm is consistent with the MILP for this agent.
# The MILP is asked only at whole seconds, and with $O$ frozen at 3.7 s a 0.3 m strip of $T_1$ is
# still free, less than one cell of the family's grid: the alarm is right about where $O$ was going,
# not provably about where it was. At the map's 1 m/s, the model the families learned, there is
# still a plan at 4 s (robustness +0.12, through $T_2$); the state at 5 s is already the braking
# run's, so what can be said is that for that model the alarm came at least 0.3 s early, although its
# rate of false alarms is at most 4.8e-4 against the HJ tube of its grid. Had the agent been allowed
# 1 m/s, the replan at 4 s would have found that plan and the early alarm would have cost one MILP
# solve: this is why an alarm asks for a replan rather than stopping the agent.
#
# The network was not what erred. At the 4 s state it reads +0.22 (the printed line) and its teacher,
# the HJ tube of the family's grid, +0.37 (`benchmarks/bench_alarm_truth.py`). From there the MILP
# finds a plan even at 0.9 m/s, whose path keeps the spec by only +0.075 between its samples, below the
# error of every grid tried: +0.34 with twice the velocity cells, +0.38 with 51 x 51 positions, +0.24
# with the paper's scheme. That error is the engine's, and no margin calibrated against the engine can
# bound it: a monitor that must never stop a mission the map still allows needs HJ tubes that converge
# to the truth.

# %% [markdown]
# ## Real time
# Every ipopt solve (warm-started from the previous, shifted solution) against the sample period.

# %%
step_ms = 1e3 * np.concatenate([case_runs["mpc_cbf"].step_seconds,
                                *(runs["mpc_cbf"].step_seconds for _, _, runs in tracked.values())])
ratio = step_ms.max() / (1e3 * DT)
print(f"MPC with barriers, {step_ms.size} solves on {os.cpu_count()} cores: median {np.median(step_ms):.1f} ms, "
      f"max {step_ms.max():.1f} ms, against dt = {1e3 * DT:.0f} ms: worst-case ratio {ratio:.2f}")
fig_steps, ax = plt.subplots(figsize=(6, 3))
ax.hist(step_ms, bins=40)
ax.axvline(1e3 * DT, color="red", label="dt")
ax.set_xlabel("solve time per step [ms]")
ax.set_ylabel("steps")
ax.legend()
plt.show()

# %% [markdown]
# Most solves take a small fraction of the 100 ms period: the histogram's mass lies far left of the
# red line, and the printed median is about a tenth of the period (recorded runs on 2 cores: median
# 7.6 ms, max 59 ms, ratio 0.59 at `fast`; 8.3 / 28 ms, ratio 0.28 at `paper`; these vary with the
# machine's load). The worst case is what real time needs: the printed worst-case ratio says whether
# any step overran the period on this machine (it did if the ratio exceeds 1).

# %% [markdown]
# ## Monte Carlo over obstacle motions
#
# Seeded random motions of $O$: speed 0.1-0.5 m/s, any direction, starting between 0 and 5 s and
# lasting 2-6 s; 100 at the `paper` fidelity, the first 12 of the same sequence at `fast`. Success
# means no contact with the obstacle (checked between samples too) and the spec satisfied with the
# obstacle where it actually was. Some motions push $O$ onto $T_2$'s approach or away from the plan
# entirely; the table counts them all.
#
# Not every contact is the controller's fault: a fast obstacle can run into an agent that cannot
# accelerate out of its way. For each motion a clairvoyant reference (`clairvoyant.avoidable`: one
# NLP over the whole mission with the true obstacle trajectory) looks for inputs that keep out of
# $O$, checked on the plant between samples. Contacts are then counted on the avoidable motions and
# on the rest separately. (ipopt is local: "no avoiding control found" means likely, not proven, unavoidable.)

# %%
MC_SPEED = (0.1, 0.5)  # m/s, the range of the obstacle speeds drawn
MOTIONS = mpc.random_motions(by_fidelity(fast=12, paper=100), seed=0, speed=MC_SPEED)  # fast: the first 12 of 100
MARGIN = mpc.MOVING_OBSTACLE_MARGIN
plan1_margin = CASE.plan(margin=MARGIN)
print(f"plan with a {MARGIN:g} m margin around O: {plan1_margin}")
LABELS["mpc_cbf_margin"] = f"MPC w/ barriers, {MARGIN:g} m plan"
# label: (plan, controller)
RUNS = {**{c: (plan1, c) for c in mpc.CONTROLLERS}, "mpc_cbf_margin": (plan1_margin, "mpc_cbf")}
outcomes = {label: [] for label in RUNS}
mc_runs = []  # per motion, every label's run: the counterexample below is picked from them
recoveries = {label: collections.Counter() for label in ("mpc_cbf", "mpc_cbf_margin")}  # steps by how it recovered
once_visible = []  # contacts of the MPC with barriers, re-asked from its state when O starts moving
ended_inside = 0  # runs of the MPC with barriers (either plan) that end inside O
avoidable = []  # could any control, knowing the motion in advance, have kept out of O?
for motion in tqdm(MOTIONS, desc="Monte Carlo", unit="motion"):
    avoidable.append(clairvoyant.avoidable(sc1, plan1, {CASE.obstacle: motion}, dt=DT, duration=CASE.T).avoidable)
    mc_runs.append({})
    for label, (plan, c) in RUNS.items():
        run = mpc.simulate(sc1, plan, {CASE.obstacle: motion}, dt=DT, controller=c, progress=False)
        mc_runs[-1][label] = run
        outcomes[label].append((run.success, run.collided, run.rho >= 0))
        if label == "mpc_cbf" and run.collided:  # could a control that sees O only once it moves have avoided it?
            k = int(np.ceil(motion.start / DT - 1e-9))
            seen = clairvoyant.avoidable(sc1, plan1, {CASE.obstacle: motion}, dt=DT, duration=CASE.T,
                                         start=(k * DT, run.states[k]))
            once_visible.append((motion.describe(), run.min_clearance, seen.avoidable, seen.min_clearance))
        if label in recoveries:
            recoveries[label].update(text.split(":")[0] for _, text in run.events)
            ended_inside += bool(sc1.regions[CASE.obstacle].shifted(run.obstacle_offsets[CASE.obstacle][-1])
                                 .contains(run.states[-1, :2]))
success = {}
print(f"{len(MOTIONS)} motions        success   collided   spec satisfied")
for c, rows in outcomes.items():
    rows = np.array(rows)
    success[c] = float(rows[:, 0].mean())
    print(f"{LABELS[c]:>22}   {rows[:, 0].mean():6.0%}   {rows[:, 1].mean():8.0%}   {rows[:, 2].mean():8.0%}")
print(f"MPC with barriers, recovery steps and replans: {dict(recoveries['mpc_cbf']) or 'none'} (with the {MARGIN:g} m "
      f"plan: {dict(recoveries['mpc_cbf_margin']) or 'none'}); runs that end inside O: {ended_inside}")
avoidable = np.array(avoidable)
contact_split = {}
for c in ("mpc_cbf", "mpc_cbf_margin"):
    contact = np.array([collided for _, collided, _ in outcomes[c]])
    contact_split[c] = {"avoidable": (int(contact[avoidable].sum()), int(avoidable.sum())),
                        "the rest": (int(contact[~avoidable].sum()), int((~avoidable).sum()))}
    print(f"{LABELS[c]}: contact on " + ", ".join(f"{hits} of {total} {kind}" for kind, (hits, total)
                                                  in contact_split[c].items()) + " motions")
for describe, clearance, avoidable_then, best in once_visible:
    print(f"  contact (clearance {clearance:+.3f} m), O {describe}: from the agent's state at the first sample O "
          f"moves, {'avoidable' if avoidable_then else 'no avoiding control found'} (best clearance {best:+.3f} m)")

# %% [markdown]
# **Reading the split.** In the fast run's 12 motions the MPC with barriers succeeds on every one, with
# either plan, and the clairvoyant control keeps out of $O$ on every one; the plan open loop and the
# MPC without barrier each touch $O$ once. At the paper fidelity (100 motions, `paper_figures/REPORT.md`)
# the MPC with barriers keeps out of $O$ on all of them and meets the spec on 98; with the margin plan
# on all 100. Room under $O$ matters: the plan keeps out of $O$ between its samples (notebook 06), so it
# passes 1.4 to 2.5 m below it. From the moment $O$ starts down toward an agent passing under it at full
# speed, the agent needs about 2 s at $|u| \le 0.5$ to move away as fast and closes about 1 m on it
# meanwhile: a controller that sees $O$ only as it moves needs that room in the plan.
# **Beyond the paper:** planning around $O$ grown by `mpc.MOVING_OBSTACLE_MARGIN` = 1 m (its
# derivation is in the code) costs the plan robustness (0.12 instead of 0.20) and makes the missions
# that a moving $O$ delays succeed as well. No run ends inside $O$.

# %% [markdown]
# ## The paper's guarantee, examined
#
# The paper says of eq. (mpc_single): "This formulation ensures recursive feasibility,
# reference-tracking performance, and provable safety". The standard argument (Rawlings, Mayne and
# Diehl 2017, ch. 2) goes: if the problem at step $k$ has a solution, its tail, shifted by one step and
# extended by one step that stays in the terminal set $\Gamma$, is a solution of the problem at
# $k + 1$. That needs two things.
#
# 1. **The constraints at $k+1$ are those predicted at $k$**: a static environment, or one whose
#    motion the controller knows in advance. Here the controller sees $O$ where it is now and
#    extrapolates it at constant velocity; when $O$ starts, turns or stops, the barrier constraints of
#    step $k+1$ are not those the tail was built for.
# 2. **$\Gamma$ is control invariant and inside every constraint.** $\Gamma$ here is "can brake to
#    rest inside the map": invariant for the map's bounds (rest is kept with $u = 0$), but a state
#    at rest is safe from $O$ only as long as $O$ does not move onto it.
#
# So the claim holds for a known environment, which is what the paper assumes in its setup, not for
# "unexpected environmental changes". Two feasibilities are at stake, and they differ: that of the
# barrier problem (eq. (mpc_single), the claim's subject) and that of the mission (a plan with $\rho
# \ge 0$ for what remains, the MILP's question when it replans). The rule below picks the
# counterexample from the Monte Carlo's runs of the MPC with barriers on the paper's plan: the one
# with the most steps at which the barrier problem had no solution (`relaxed`, `shifted`, `escape`,
# `braking` events), ties broken by a failed run first, then by the smallest clearance. Where the
# sample holds no such step and no failed run (the fast run's 12 motions), the pick is its closest
# call, and the same motion (heading, start, duration) is run again at the top of the Monte Carlo's
# speed range.

# %%
INFEASIBLE_STEP = ("relaxed", "shifted", "escape", "braking")


def infeasible_steps(run):
    """The steps at which the barrier MPC had no solution and the recovery logic acted."""
    return [(t, text) for t, text in run.events if text.split(":")[0] in INFEASIBLE_STEP]


runs_cbf = [runs["mpc_cbf"] for runs in mc_runs]
pick = max(range(len(MOTIONS)), key=lambda i: (len(infeasible_steps(runs_cbf[i])), not runs_cbf[i].success,
                                              -runs_cbf[i].min_clearance))
counter_motion = MOTIONS[pick]
print(f"picked motion {pick} of {len(MOTIONS)}: O {counter_motion.describe()}; {runs_cbf[pick]}")
if runs_cbf[pick].success and not infeasible_steps(runs_cbf[pick]):  # a close call only: the same motion, faster
    heading = np.asarray(counter_motion.velocity) / np.hypot(*counter_motion.velocity)
    counter_motion = mpc.Motion(tuple(MC_SPEED[1] * heading), counter_motion.start, counter_motion.duration)
    print(f"in this sample the barrier problem was solved at every step and every run succeeded: the closest "
          f"call again, at {MC_SPEED[1]:g} m/s")
counter_runs = {c: mpc.simulate(sc1, plan1, {CASE.obstacle: counter_motion}, dt=DT, controller=c)
                for c in ("open_loop", "mpc_cbf")}
counter_run = counter_runs["mpc_cbf"]
off_reference = np.linalg.norm(counter_run.states[:, :2] - counter_run.reference[:, :2], axis=1)
print(f"O {counter_motion.describe()}\nMPC with barriers: {counter_run}")
print(f"steps without a solution of the barrier problem: {len(infeasible_steps(counter_run))}; farthest from "
      f"the reference {off_reference.max():.2f} m")
for t, text in counter_run.events[:6]:
    print(f"  t = {t:4.1f} s  {text}")
fig_counter = draw_case(counter_runs, counter_run.obstacle_offsets[CASE.obstacle], f"O {counter_motion.describe()}")
plt.show()

# %% [markdown]
# **What it shows** (the fast run: its closest call is O at 0.26 m/s heading $-40°$ from 1.1 s, which
# the MPC passes 0.17 m from $O$; at 0.5 m/s the same motion carries $O$ across the plan's way to
# $T_2$). Safety holds: the barrier problem has a solution at every step (the printed count of steps
# without one), and the clearance stays positive. So eq. (mpc_single) stays recursively feasible in
# this run: its problem at every step has a solution, although $O$'s motion changed its constraints.
# What is lost is the *mission's* feasibility, which the MPC's problem does not contain: tracking, and
# with it the spec. $O$ pushes the agent up to about 2.4 m off the reference, and from 5 s on every
# replan of the MILP finds no plan with $\rho \ge 0$ for the rest of the mission: the mission,
# feasible at $t = 0$, is infeasible from the state the closed loop has reached, and the executed
# $\rho$ is about $-1.2$ (the plan open loop runs into $O$: the red star). At the paper fidelity the
# Monte Carlo's own sample holds such runs (2 of its 100 miss the spec, with 2 failed replans and no
# step without a solution of the barrier problem, `paper_figures/REPORT.md`) and the rule picks one
# unchanged. Nothing in the MPC's problem (a tracking cost and a terminal set for the map) knows the
# spec's deadlines: a guarantee for the mission needs the feasible set of what remains (the monitor
# above) or room in the plan.

# %% [markdown]
# ## Move the obstacle yourself
#
# The sliders shift $O$ before the start, set its speed, heading and start time, and re-run the plan
# open loop and the MPC with barriers; the last one plans around $O$ grown by that margin: 1 m by
# default, 0 for the paper's plan. Below them, the monitor's timeline for the MPC's run, watched
# against the 20 s mission as in the upper panel above. Each change
# costs one or two closed-loop simulations and the monitor (a second or more), so the figure redraws
# when you release a slider. Exercises 07.2 and 07.3 use the heading $-45°$.

# %%
def replay(shift_x=0.0, shift_y=0.0, speed=0.5, heading=-90.0, start=0.0, duration=3.0, plan_margin=0.0):
    a = np.radians(heading)
    motion = mpc.Motion((speed * np.cos(a), speed * np.sin(a)), start, duration, (shift_x, shift_y))
    plan = plan1 if plan_margin == 0 else CASE.plan(margin=plan_margin)
    if not plan.feasible:  # O grown this much closes the way: the MILP says so, and there is nothing to track
        print(f"no plan to track: with O grown by {plan_margin:g} m the MILP finds the spec {plan.status}")
        return None, None
    runs = {c: mpc.simulate(sc1, plan, {CASE.obstacle: motion}, dt=DT, controller=c, progress=False)
            for c in ("open_loop", "mpc_cbf")}
    draw_case(runs, runs["mpc_cbf"].obstacle_offsets[CASE.obstacle], motion.describe())
    plt.show()
    run = runs["mpc_cbf"]
    line = monitor.remaining(sc1, spec1, run.times, run.states, stages, offsets=run.obstacle_offsets[CASE.obstacle],
                             moving=CASE.obstacle)
    fig, ax = plt.subplots(figsize=(10, 2.8))
    plotting.draw_timeline(ax, line, "the monitor on the MPC with barriers")
    plt.show()
    return runs, line


SLIDER = {"style": {"description_width": "initial"}, "continuous_update": False}  # each redraw costs seconds
live(replay, shift_x=w.FloatSlider(value=0, min=-2, max=2, step=0.25, description="O shift x [m]", **SLIDER),
     shift_y=w.FloatSlider(value=0, min=-2, max=2, step=0.25, description="O shift y [m]", **SLIDER),
     speed=w.FloatSlider(value=0.5, min=0, max=1, step=0.05, description="speed [m/s]", **SLIDER),
     heading=w.FloatSlider(value=-90, min=-180, max=180, step=15, description="heading [deg]", **SLIDER),
     start=w.FloatSlider(value=0, min=0, max=10, description="starts at [s]", **SLIDER),
     duration=w.FloatSlider(value=3, min=0, max=8, step=0.5, description="moves for [s]", **SLIDER),
     plan_margin=w.FloatSlider(value=MARGIN, min=0, max=1.5, step=0.25, description="plan margin around O [m]",
                               **SLIDER))

# %%
replayed, replayed_monitor = replay(shift_y=-0.5, speed=0.3, plan_margin=0.0)  # the slider's function, once
assert replay(plan_margin=1.5) == (None, None)  # O grown by 1.5 m closes the way: it says so, no traceback
print({c: r for c, r in replayed.items()}, replayed_monitor, sep="\n")

# %% [markdown]
# ## Your own map and mission
#
# Everything above ran on the paper's maps, but every layer takes any map of boxes. A
# `Scenario` is the regions (boxes, or their extents `(x_min, x_max, y_min, y_max)`), a role for each
# (`obstacle` regions are what the barriers keep out of; `target` and `goal` only set the colour, the
# spec says what to do with them), the state and input bounds, and the spec with `{T}` for the mission
# time. It checks what it is given and names what is wrong. Here: visit $A$ and the goal (the spec does
# not order them), never touching the wall. It is verified (the BRT, on a coarse grid for speed), planned (the MILP) and
# executed (the MPC with barriers) in the same calls as before. Change a box and run it again.

# %%
own = scenarios.Scenario(
    "over_the_wall", "Over the wall", regions={"A": (1, 2, 6, 7), "wall": (4, 5, 0, 6), "goal": (8, 9, 1, 2)},
    roles={"A": "target", "wall": "obstacle", "goal": "goal"},
    state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
    spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)
own_start = np.array([1.0, 1.0, 0.0, 0.0])
own_tube = reach.feasible_set(own, own.spec(), grid_points=(21, 21, 9, 9), progress=False)  # verify
own_plan = milp.plan(own, own.spec(), x0=own_start)                                           # plan
own_run = mpc.simulate(own, own_plan, progress=False)                                         # execute
fig_own, ax = plt.subplots(figsize=(5, 5))
plotting.draw_map(own, ax)
plotting.draw_zero_level(ax, own_tube.slice(vx=0, vy=0), label="BRT at rest, T = 20 s", fill=True)
plotting.draw_trajectory(ax, own_plan.states, label="MILP plan", color="tab:blue", ls="--")
plotting.draw_trajectory(ax, own_run.states, label="MPC run", color="tab:orange")
ax.plot(*own_start[:2], "k*", ms=10, label="start")
ax.legend(loc="upper right", fontsize=8)
plt.show()
print(f"BRT value at the start {own_tube.value(own_start):+.3f}; plan rho {own_plan.rho:+.3f}; "
      f"run rho {own_run.rho:+.3f}, least clearance to the wall {own_run.min_clearance:+.2f} m")

# %% [markdown]
# **Reading it.** The filled region is the set of rest states from which the spec can be met in 20 s,
# as the coarse grid computes it; the start (the star) is inside, its value negative. The plan (dashed)
# meets the spec with margin $\rho = 0.5$ m; the MPC's run (orange) keeps a little less, since it only
# tracks the plan, and its least distance to the wall is one of the terms inside that $\rho$. The grid
# certifies much less than the plan's margin (0.13 against 0.5): the coarse grid gives away about a
# cell (0.48 m) here. Keep that in mind for 07.4.

# %% [markdown]
# **Monitor it.** The monitor of "Beyond the paper" follows any conjunction of $F$, $G$ and $U$
# terms (it refuses a disjunction with time in it). Here the obligations are $F A$ and
# $F\, goal$, and with the map fixed the engine (`reach.feasible_set`, as for the BRT) solves one tube
# per set of pending obligations (`monitor.engine_stages`): {A, goal}, {A}, {goal}, and none (the keep
# stage $G\, \lnot wall$ of notebook 04), on the same coarse grid, about 15 s on 2 cores the first time,
# then cached. Nothing moves and no network is involved, so $\delta = 0$: feasible and certified
# coincide. An HJ tube raises no alarm: its sets lie inside the true ones, so its "feasible" is
# conservative and its "infeasible" is not.

# %%
own_stages = monitor.engine_stages(own, own.spec(), grid_points=(21, 21, 9, 9), progress=False)
own_line = monitor.remaining(own, own.spec(), own_run.times, own_run.states, own_stages)
print(own_line)
fig_own_monitor, ax = plt.subplots(figsize=(10, 2.8))
plotting.draw_timeline(ax, own_line, "the monitor on the MPC's run over the wall")
plt.show()

# %% [markdown]
# **Reading the timeline.** At the start the monitor reads the whole spec's tube (the first dot,
# $-0.13$, is the BRT value printed above); once $A$ is reached, the stage labelled `to do: reach goal`
# (keep off the wall, reach the goal). It certifies 0-5.5 s and 5.7-8.7 s; the single orange sample
# at 5.6 s is what the line "infeasible from 5.6 s" marks. From 8.8 s to 18.1 s it is orange, apart
# from 14.7-14.9 s, although the run gets there: the values are small and positive, at most about
# 0.12, a quarter of a cell (0.48 m). That is the coarse grid's error again, as in scenario 1's
# timeline above: "infeasible" near zero means *not shown feasible at this resolution*. Once the goal is
# reached nothing is pending, and the keep stage (phase `done`) certifies the rest.

# %% [markdown]
# ## Exercises
#
# Each exercise cell names what it asks about; replace `...` with your answer and run the cell.
#
# **07.1 · The largest safe gamma.** The greedy agent of "The barrier condition on one step" starts
# 1 m left of $O$ at rest and heads for it under the one-step condition. Of
# $\gamma \in \{0.05, 0.1, 0.15, 0.2, 0.25\}$, which is the largest that keeps it outside $O$ over its
# 6 s (least distance $> 0$)? Predict from the figure above, then run the agent yourself.

# %%
sc_071 = scenarios.get("either_or")
gammas_071 = (0.05, 0.1, 0.15, 0.2, 0.25)
answer = ...  # one of gammas_071: the largest that keeps the greedy agent (gap 1 m) outside O
exercises.check("07.1", answer)

# %% [markdown]
# **07.2 · Room in the plan.** $O$ moves at 0.5 m/s heading $-45°$ (down and right, across the
# plan's way to $T_2$) for 3 s from the start. Predict, before you run it, what the MPC with barriers
# does on the paper's plan (no margin): `"meets the spec"`, `"contact with O"` or
# `"keeps out of O, misses the spec"`. Then run it: the sliders of "Move the obstacle yourself"
# (heading $-45°$, plan margin 0) or `mpc.simulate` with `motion_072`.

# %%
motion_072 = mpc.Motion((0.5 * np.cos(np.radians(-45)), 0.5 * np.sin(np.radians(-45))), 0.0, 3.0)
plan_072 = mpc.RUNTIME_ASSURANCE.plan()  # the paper's plan, margin 0
answer = ...  # "meets the spec", "contact with O" or "keeps out of O, misses the spec"
exercises.check("07.2", answer)

# %% [markdown]
# **07.3 · Whose fault?** For the motion of 07.2 (built again below), the clairvoyant check
# (`clairvoyant.avoidable`) asks whether any control that knows the motion in advance keeps out of
# $O$. Combine its answer with 07.2's outcome: what does the run's outcome blame? Answer one of
# `"the controller"` (a control keeping out of $O$ existed, and the MPC touched $O$), `"the plan"` ($O$
# was kept out of, but the mission was missed: the plan left no room for the detour), `"no one"` (no
# control keeps out of $O$) or `"nothing failed"` (the MPC met the spec).

# %%
motion_073 = mpc.Motion((0.5 * np.cos(np.radians(-45)), 0.5 * np.sin(np.radians(-45))), 0.0, 3.0)
plan_073 = mpc.RUNTIME_ASSURANCE.plan()  # the paper's plan, margin 0
answer = ...  # "the controller", "the plan", "no one" or "nothing failed"
exercises.check("07.3", answer)

# %% [markdown]
# **07.4 · A shorter mission on your own map.** On the map as given (if you changed a box, run that
# section again with the original boxes first), with the mission time cut to $T = 16$ s, the MILP still
# plans from `own_start` with a margin $\rho \approx 0.48$. Is the start inside the BRT that the coarse
# grid of "Your own map and mission" computes for $T = 16$ s? Predict `"yes"` or `"no"`, then look at
# `own_tube_16.value(own_start)` (no new solve: every window of this spec starts at 0 and ends at $T$,
# so the set with 16 s to go is the $T = 20$ s tube read at $t = 4$ s).

# %%
own_16 = dataclasses.replace(own, default_T=16)
own_tube_16 = reach.feasible_set(own_16, own_16.spec(), grid_points=(21, 21, 9, 9), progress=False)
answer = ...  # "yes" or "no"
exercises.check("07.4", answer)

# %% [markdown]
# **Going further** (no check: each costs closed-loop runs of a few seconds). Run 07.2's motion on the
# plan made around $O$ grown by 0.5 m and by 1 m (`CASE.plan(margin=...)`, or the plan-margin slider):
# which is the smallest margin of the two that meets the spec, and what does it cost the plan's
# $\rho$? And for the Fig. 1 right case, `mpc.simulate(sc1, plan1, moving, settings=mpc.Settings(gamma=g))`
# with $\gamma = 0.1$ and $0.6$: does the closed loop, which replans, keep the one-step ordering of
# 07.1 (a smaller $\gamma$, a larger least distance)?

# %% [markdown]
# ## Summary
#
# - The discrete-time barrier condition $h(x_{k+1}) \ge (1-\gamma)h(x_k)$ lets the distance shrink by
#   at most the fraction $\gamma$ per step: a small $\gamma$ approaches slowly; one step ahead alone it
#   cannot see that a fast agent will be unable to brake, which the MPC's 2 s horizon can.
# - An MPC that tracks the MILP plan with one such constraint per obstacle and prediction step keeps out
#   of an obstacle that moves onto the plan, where the plan itself and a tracking MPC without the
#   barrier collide (Fig. 1 right).
# - Recursive feasibility and safety of the MPC rest on a known environment and a control-invariant
#   terminal set that is safe; an obstacle that moves into the path breaks those assumptions. In this
#   notebook's Monte Carlo (both fidelities) the barrier problem still has a solution at every step;
#   what fails is the mission: replans of the MILP that find no plan with $\rho \ge 0$.
# - Keeping out of $O$ is not the mission: a detour can cost the dwell its deadline. Room in the plan
#   (planning around $O$ grown by a margin) and a clairvoyant check separate the controller's failures
#   from what no control could do; a feasibility monitor says, where it can certify, whether what
#   remains can still be done, for $O$ frozen where it is and the map's own speed limit.
# - A monitor's certificate needs room: a run that ends at its deadline can never be certified, and
#   at $|v_i| = v$ the value is at least $v - 1$, so a speed limit must leave more than the margin.
#   Its margins (one per bin of time, on each side) promise rates against the HJ tube of its grid,
#   for states uniform in the box; on a run's states, near the set's boundary, it errs more often,
#   and the grid's own error is not in them.
# - An alarm tells early: when $O$ took $T_1$ away it came 11 s before the run alone could show the
#   failure, and within a second of when the MILP stopped finding plans for this agent. It asks for a
#   replan, not a stop: checked from outside (the MILP from the run's state) it was early for the
#   map's faster agent, by the HJ grid's own error, which no calibrated margin covers.
#
# ## Further reading
#
# - Ames, Coogan, Egerstedt, Notomista, Sreenath, Tabuada (2019), *Control barrier functions: theory
#   and applications*: the barrier conditions this controller discretises.
# - Zeng, Zhang, Sreenath (2021), *Safety-critical model predictive control with discrete-time control
#   barrier function*: the constraint $h(x_{k+1}) \ge (1-\gamma)h(x_k)$ inside an MPC, as here.
# - Rawlings, Mayne, Diehl (2017), *Model predictive control: theory, computation, and design*: recursive
#   feasibility from terminal sets, and what it assumes.
# - Wabersich & Zeilinger (2021), *A predictive safety filter for learning-based control of
#   constrained nonlinear dynamical systems*: an MPC as a safety layer around another controller.
# - Deshmukh, Donzé, Ghosh, Jin, Juniwal, Seshia (2017), *Robust online monitoring of signal temporal
#   logic*, Formal Methods in System Design: the robust satisfaction interval of a prefix, which
#   `stl.violation_time` reads.
# - Hobbs, Mote, Abate, Coogan, Feron (2023), *Runtime assurance for safety-critical systems: an
#   introduction to safety filtering approaches for complex control systems*: the survey of runtime assurance.
# - Lindemann & Dimarogonas (2019), *Control barrier functions for signal temporal logic tasks*: barrier
#   functions that enforce STL specifications themselves, not only keep-out regions.

# %% [markdown]
# ## Reproduce the paper
#
# The rows of the reproduction report, the figures of `paper_figures/`, and the claims checked.

# %%
report.save_figure(fig_tracking, "07_tracking_three_scenarios")
report.save_figure(fig_case, "fig1_right_runtime_assurance")
report.save_figure(fig_monitor, "07_feasibility_monitor")
report.save_figure(fig_alarm, "07_monitor_alarm")
report.save_figure(fig_steps, "07_mpc_step_times")
for name, (_, plan, runs) in tracked.items():
    report.add_row(NOTEBOOK, "Tracking", f"executed rho at dt = 0.1 s, {name}", "satisfied (not quantified)",
                   ", ".join(f"{c} {runs[c].rho:+.3f}" for c in mpc.CONTROLLERS),
                   f"plan rho {plan.rho:.3f}, continuous clearance {plan.clearance():+.2f} m"
                   + (f"; T = {milp.REFERENCE_PLANS[name][0]:g} s (at 20 s no plan safe between samples can stop in "
                      "the map)" if name == "door_key" else ""))
report.add_row(NOTEBOOK, "Fig. 1 right", "moving obstacle: plan collides, MPC avoids and satisfies",
               "yes (T = 10 s)",
               f"open loop clearance {case_runs['open_loop'].min_clearance:+.2f} m; MPC+barrier clearance "
               f"{case_runs['mpc_cbf'].min_clearance:+.2f} m, rho {case_runs['mpc_cbf'].rho:+.3f}",
               "T = 15 s from (2, 2): at T = 10 s no plan passes near O (see the notebook)")
report.add_row(NOTEBOOK, "Beyond the paper", "online monitor on mpc.MONITORED's run: samples after O stops certified "
               "feasible by the families; agreement with HJ on the family's grid", "- (80 % wanted)",
               f"{certified_after_stop[WATCHED_RUN]:.0%} of {len(after_motion)}; HJ agrees at {agree}, "
               f"certified but HJ-infeasible {wrongly_certified}, alarms where HJ is feasible {false_alarms}",
               f"{WATCHED.mission_T:g} s mission, {WATCHED.T:g} s plan, |v| <= {WATCHED.speed_limit:g}; "
               "Fig. 1 right's run against the same mission: "
               f"{certified_after_stop[FIG1_RUN]:.0%}")
report.add_row(NOTEBOOK, "Beyond the paper", "online monitor's alarm on mpc.ALARMED (O slides onto T1): the first "
               "alarm, when the run ignoring it is seen to fail, and the runtime assurance's response",
               "- (an alarm at least 1 s before the failure wanted)",
               f"alarm at {alarm_lines['acting on its alarm'].first_alarm:g} s; seen to fail at "
               f"{seen_to_fail['ignoring its alarm']:g} s; {abort.split(';')[1].strip()}",
               f"the MILP from the run's state with O held: last plan at {last_plan[ALARM_CASE.speed_limit]} s for "
               f"|v| <= {ALARM_CASE.speed_limit:g}, at {last_plan[1.0]} s for |v| <= 1 (the families' model): "
               "there the alarm came early; stl.violation_time")
report.add_row(NOTEBOOK, "MPC", "per-step solve time (median / max) vs dt = 100 ms", "real time (not quantified)",
               f"{np.median(step_ms):.1f} / {step_ms.max():.1f} ms, worst ratio {ratio:.2f}",
               f"{os.cpu_count()} CPU cores, ipopt warm-started, N = 20")
report.add_row(NOTEBOOK, "Monte Carlo", f"success over {len(MOTIONS)} obstacle motions", "-",
               ", ".join(f"{c} {s:.0%}" for c, s in success.items()),
               f"seeded: speed, heading, start, duration; MPC+barrier recovery steps and replans "
               f"{dict(recoveries['mpc_cbf']) or 'none'}, runs ending inside O {ended_inside}; "
               f"mpc_cbf_margin: beyond the paper, the plan keeps {MARGIN:g} m from O")
for c in ("mpc_cbf", "mpc_cbf_margin"):
    report.add_row(NOTEBOOK, "Monte Carlo", f"{c} contacts on motions a clairvoyant control avoids / on the rest",
                   "-", " / ".join(f"{hits} of {total}" for hits, total in contact_split[c].values()),
                   "clairvoyant: one NLP over the mission with the true motion, checked between samples"
                   + (f"; plan around O grown by {MARGIN:g} m (beyond the paper)" if c == "mpc_cbf_margin" else
                      f"; of its contacts, {sum(v[2] for v in once_visible)} of {len(once_visible)} avoidable from "
                      "the state at which O starts to move"))
assert agree >= 0.95 * len(after_motion) and wrongly_certified <= 2  # the network as its teacher, nearly
assert certified_after_stop[WATCHED_RUN] >= 0.8, certified_after_stop  # what the monitor aims at on a run that succeeds
alarmed, unwatched = alarm_lines["acting on its alarm"], alarm_runs["ignoring its alarm"]
assert not unwatched.success and alarmed.first_alarm <= seen_to_fail["ignoring its alarm"] - 1.0  # an early alarm
assert abort is not None and assured.min_clearance > 0  # the runtime assurance aborts, clear of O
assert all(run.success for _, _, runs in tracked.values() for run in runs.values()), tracked
assert case_runs["open_loop"].collided and case_runs["mpc"].collided
assert case_runs["mpc_cbf"].success
assert success["mpc_cbf"] >= 0.9 and success["mpc_cbf"] > success["open_loop"]
assert ended_inside == 0  # recovery leaves a keep-out region instead of braking inside it
assert contact_split["mpc_cbf_margin"]["avoidable"][0] == 0  # with room in the plan, no avoidable contact
assert infeasible_steps(counter_run) or not counter_run.success  # the counterexample: a step or the mission fails
