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
# # 09 · Beyond the paper: a runtime monitor of what remains of the mission
#
# **You will learn**
# - how one network can know where the obstacle is (a *family*), and how its margins are calibrated
#   bin by bin of time (you write the calibration of one bin's margin);
# - how a monitor reads, at every step of a run, whether what remains of the mission can still be
#   done, and what a run must leave it (time, and room from the speed limit) to certify anything;
# - why a margin calibrated against the HJ tube says nothing of the HJ grid's own error, and how the
#   alarm's threshold allows for that error, measured against the closed form and the MILP;
# - how early the alarm comes when the obstacle takes a target away, and how to check it from outside;
#
# **Builds on** notebooks 04 (the stages of a mission), 05 (the grid's dissipation on the $p_y$ axis), 06
# (a network and its margin), 07 (the MILP that checks from outside) and 08 (the runs).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import exercises, families, meta, monitor, mpc, plotting, report, scenarios, stl
from stlreach_lite.exercises.runtime_monitor import calibration_tail
from stlreach_lite.set_metrics import allowed_violations
from stlreach_lite.widgets import MovingRegionView

NOTEBOOK = "09_runtime_monitor"
DT = 0.1

# %% [markdown]
# ## A network that knows where the obstacle is
#
# A network trained on one map (notebook 06) says nothing once $O$ has moved. A *family*
# (`families.fit`) adds the obstacle's offset $c = (\Delta x, \Delta y)$ as two more inputs,
# $\tilde h_\theta(t, x, c)$, trained with notebook 06's loss on the HJ tubes of scenario 1 at $T = 20$ s
# (the mission this lesson watches, `mpc.MONITORED`) with $O$ moved to each of 16 offsets (a 4 x 4
# lattice over $\pm 2$ m per axis).
#
# A monitor asks at the time of its sample, and a margin's promise is a rate over the times it was
# calibrated at: one margin over uniform times promises nothing at $t = 0$ alone, where the sets are
# widest. So the family has two margins per *bin* of time ($t = 0$ alone, then 8 intervals of $(0, T]$):
# below $-\delta(t)$ (the *safe margin*) its value *certifies* feasible, above $\delta_u(t)$ (the *unsafe
# margin*) infeasible on its grid. Each promises that at most a rate $p = 10^{-3}$ of the states of the
# other class at the bin's times are certified wrongly: unlike notebook 06's one margin over all states,
# a rate per class and per bin. They are calibrated (next section) on states drawn uniformly among those
# of the margin's class (`set_metrics.class_samples`), at times uniform in the bin, at 4 offsets held out
# of the lattice. The promise is for those offsets; at others nothing certifies it, and the report's
# last line measures both rates per bin at 10 further offsets against fresh HJ solves.

# %%
sc1 = scenarios.get("either_or")
family = families.fit(sc1, mpc.MONITORED.mission_T, moving="O")
print(f"{family.source}: {family.spec}, trained on {len(family.offsets)} offsets of O")
print("margins (certified feasible below -safe, infeasible above +unsafe):", family.margins.describe())

# %% [markdown]
# Drag $O$ with the two sliders: the learned feasible set at rest at $t = 0$ (light blue) and its
# certified part (dark blue) follow it, redrawn from the network alone. The button solves the HJ tube
# for the current offset and draws its zero level over both (a minute, with a progress bar; "Reproduce
# the paper" shows its figure for $O$ 1.5 m lower). The certified part lies well inside the learned
# set: at $t = 0$ the safe margin is the largest of its bins, the price of a promise that holds at the
# time the slider draws.

# %%
view = MovingRegionView(sc1, family, t=0.0)
view.widget()

# %% [markdown]
# ## Build it: one bin's margin
#
# Take one bin and the safe side: $N$ calibration samples whose truth is infeasible ($h \ge 0$) and the
# network's values $\tilde h_\theta$ there. A sample *violates* the margin $\delta$ if $\tilde h_\theta <
# -\delta$; its *error* $e = -\tilde h_\theta$ is the margin it would slip past. Sort the errors,
# $e_{(1)} \ge e_{(2)} \ge \dots \ge e_{(N)}$: a $\delta$ below $e_{(k+1)}$ leaves $k + 1$ errors above it,
# $\delta = e_{(k+1)}$ at most $k$, and a margin is never negative, so
# $$\delta = \max\big(0,\ e_{(k+1)}\big) \quad (0 \text{ if } N \le k);$$
# the unsafe margin is the same rule with $e = \tilde h_\theta$ at the feasible samples (violations
# $\tilde h_\theta > \delta_u$).
#
# Why allow $k$ violations? With $k = 0$ (notebook 06) one unlucky sample sets the margin. Were the true
# violation rate $p$, the count among $N$ i.i.d. samples would be $\mathrm{Bin}(N, p)$: at most $k$ are
# seen with probability $P(\mathrm{Bin}(N, p) \le k)$. `set_metrics.allowed_violations` takes the largest
# $k$ for which that is at most $\beta / 18$ at $p = 10^{-3}$ (the confidence split over the 18 margins,
# so all hold together with confidence $1 - \beta$); seeing at most $k$ then rules out a rate above
# $10^{-3}$.
#
# **09.1 · Write it.** The check runs your function on arrays you do not see (ties, $k = 0$, all samples
# on the right side, both sides, one bin of the family's own) against `set_metrics.calibrated_margin`.

# %%
def bin_margin(h_theta, k, side):
    """h_theta: the network's values (a 1-D numpy array) at one bin's calibration samples of one class:
    the infeasible ones (side "safe") or the feasible ones (side "unsafe"); k: the violations allowed
    (an int >= 0). Return the smallest margin >= 0 that leaves at most k samples with h_theta < -margin
    (side "safe") or with h_theta > margin (side "unsafe"); 0 when there are k samples or fewer."""
    raise NotImplementedError  # your few lines of numpy here


verdict_091 = exercises.check("09.1", bin_margin)
verdict_091

# %% [markdown]
# **09.2 · The violations allowed.** A bin and side has $N = 40{,}000$ calibration samples and promises
# $p = 10^{-3}$ with confidence $\beta / 18$, $\beta = 10^{-6}$. How many violations $k$ may its margin
# leave? (`scipy.stats.binom` has the binomial's distribution; the next cell prints the library's.)

# %%
answer = ...  # k, an integer
exercises.check("09.2", answer)

# %% [markdown]
# **The family's 18 margins, from their samples.** The family calibrated with this rule on 10,000
# samples of each class per bin at each of the 4 calibration offsets. The largest 50 errors of each bin
# and side ship (`calibration_tail`: all that a margin with $k < 50$ depends on). The cell runs 09.1's
# rule (yours once it says Right, the reference solution until then) on them and compares with the
# family's margins.

# %%
tail = calibration_tail()
share = tail["beta"] / (2 * len(tail["bins"]))  # beta split over the 2 B margins
margin_rule = bin_margin if verdict_091.correct else exercises.solution("09.1")
differences = []
for b in tail["bins"]:
    for side in ("safe", "unsafe"):
        n = b["N"][side]
        k = allowed_violations(n, tail["false_safe"], share) if n else 0  # no samples: margin 0
        differences.append(abs(margin_rule(b["h_theta"][side], max(k, 0), side) - b["margin"][side]))
first = tail["bins"][0]
k0 = allowed_violations(first["N"]["safe"], tail["false_safe"], share)
print(f"N = {first['N']['safe']:,} per bin and side, rate {tail['false_safe']:g}, beta / 18 = {share:.1e}: "
      f"k = {k0} violations allowed; 09.1's rule reproduces all {len(differences)} margins of the family, "
      f"largest difference {max(differences):.1e}")
fig_tail, ax = plt.subplots(figsize=(8, 3.6))
plotting.draw_calibration_tail(ax, first, k0)  # the t = 0 bin
fig_tail.tight_layout()
plt.show()
print(family.report())  # both rates per bin at 10 test offsets, against fresh HJ solves

# %% [markdown]
# ## The stages a monitor reads
#
# The barrier of notebook 08 keeps the agent out of $O$, but cannot say whether the mission can still be
# completed once $O$ has moved. A monitor with the family can. A *stage* is what remains of the mission
# as one MRA problem, the obligations still pending (notebook 04, section 3.2.1), with a family of its
# own, evaluated at the current state and time with $O$ frozen where it is now. The monitor follows
# the obligations along the run (`monitor.follow`): $o_1$, the 5 s dwell in $T_1$ or $T_2$, and $o_2$,
# reaching the goal; the *phase* names where the run stands (`to do: ...`, `dwelling in T2`, `done`).
#
# - While both are pending it reads the whole mission's family (the one above).
# - During a dwell, the better of two certificates: brake to rest inside the target, hold until the 5 s
#   are up and read the after-dwell stage there; or start the mission afresh.
# - After the dwell, the stage $G_{[0,20]} \lnot O \land F_{[0,20]}\, goal$: the 15 s tube of
#   $G_{[0,15]} \lnot O \land F_{[0,15]}\, goal$ read at $t - 5$ (the dwell cannot end before 5 s).
# - After the goal nothing is pending: braking to rest clear of $O$ certifies the rest.
#
# A stage without its own family (the dwell alone, if the goal came first) reads the whole mission's: more
# to do only raises the value, so its certificates hold, and it raises no alarm (threshold $+\infty$).
#
# The verdict on the stage value $v$ (`monitor.verdict`) is, in this order: *certified* if
# $v < -\delta(t)$; *feasible* if $v < 0$; *certified infeasible*, the **alarm**, if $v > \delta_u(t) +
# e_\Delta$, where $e_\Delta$ allows for the HJ grid's own error ("The grid's own error" below); else
# *infeasible*. The alarm is raised from a stage's own value, or once the run has violated the spec;
# during a dwell and once nothing is pending the certificates are sufficient conditions only, and the
# threshold is $+\infty$.

# %%
WATCHED = mpc.MONITORED
spec1 = sc1.spec(WATCHED.mission_T)
stages = monitor.notebook_families(sc1, WATCHED.mission_T, WATCHED.obstacle)  # pending -> the family of that stage
for pending, stage in stages.items():
    promised = stage.values.report().summary
    print(f"pending {sorted(i + 1 for i in pending)}: {stage.values.spec}, read at t - {stage.shift:g} s; on held-out "
          f"offsets, certified feasible | infeasible at most {promised['certified false-safe, worst bin']:.1e} per "
          f"bin, certified infeasible | feasible at most {promised['certified false-infeasible, worst bin']:.1e}")

# %% [markdown]
# ## What a run must leave the monitor
#
# A certificate needs room. Fig. 1 right's run (`mpc.RUNTIME_ASSURANCE`, notebook 08) uses all of its
# 15 s, so against a 15 s deadline what remains is barely feasible at every step. Time is not all: the
# state bounds are a constraint of every stage, so at $|v_i| = v$ the value is at least $v - 1$, and a
# certificate needs $1 - v > \delta(t)$, while a time-tight plan rides the limit. So the monitor watches
# `mpc.MONITORED`: the same start and motion of $O$, a 20 s mission, a plan that aims at 17 s, and
# $|v_i| \le 0.8$ m/s (after the plan the run brakes to rest). Both runs are watched against the 20 s
# mission. The families know the map's $|v_i| \le 1$: a certificate is for an agent allowed 1 m/s, while
# an alarm carries over to this slower one (a slower agent can do less).
#
# **09.3 · Room from the speed limit.** At $t = 0$ a state moves at $|v_x| = 0.9$ m/s. Can the family
# certify it feasible, wherever it is? Answer `"yes"` or `"no"` from the margins printed with the family.

# %%
answer = ...  # "yes" or "no"
exercises.check("09.3", answer)

# %%
FIG1 = mpc.RUNTIME_ASSURANCE
fig1_run = mpc.simulate(sc1, FIG1.plan(), {FIG1.obstacle: FIG1.motion}, dt=DT, progress=False)  # notebook 08's run
executed = mpc.simulate(WATCHED.controlled(), WATCHED.plan(), {WATCHED.obstacle: WATCHED.motion}, dt=DT,
                        mission=str(spec1), progress=False)  # the run lasts the mission's 20 s
offsets_o = executed.obstacle_offsets[WATCHED.obstacle]
after_motion = np.flatnonzero(executed.times >= WATCHED.motion.start + WATCHED.motion.duration)
FIG1_RUN = "Fig. 1 right's run (15 s plan, |v| <= 1)"
WATCHED_RUN = f"mpc.MONITORED ({WATCHED.T:g} s plan, |v| <= {WATCHED.speed_limit:g})"
timelines, certified_after_stop, at_limit = {}, {}, {}
for name, run in ((FIG1_RUN, fig1_run), (WATCHED_RUN, executed)):
    timelines[name] = monitor.watch(sc1, spec1, run, stages, WATCHED.obstacle)
    late = run.times >= WATCHED.motion.start + WATCHED.motion.duration
    certified_after_stop[name] = np.mean(timelines[name].certified[late])
    at_limit[name] = np.mean(np.abs(run.states[late, 2:]).max(axis=1) >= 0.999)
    print(f"{name}: {run}\n  {timelines[name]}\n  after O stops: {certified_after_stop[name]:.0%} of "
          f"{late.sum()} samples certified feasible, {at_limit[name]:.0%} at the map's speed limit")
timeline = timelines[WATCHED_RUN]
fig_monitor, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
for ax, (name, line) in zip(axes, timelines.items()):
    plotting.draw_timeline(ax, line, f"{name}, watched against the 20 s mission")
fig_monitor.tight_layout()
plt.show()

# %% [markdown]
# Dots are dark green where certified (below the dashed $-\delta(t)$), light green where feasible, orange
# where infeasible but not certified so, dark red above the dotted alarm threshold; phases are named
# above each panel from the grey line where each begins. The orange line marks the first sample not
# shown feasible (on the grid), not a verdict on the rest of the run.
#
# **Reading the verdicts.** The upper run rides the speed limit (the printed share), where its value
# cannot go below 0. The lower run's uncertified samples lie where it passes just under $O$, and as the
# dwell ends. Under $O$ both values rise above 0 (orange) on runs that succeed: what remains is feasible
# there by less than the grid resolves. Neither rises above the alarm threshold; why it sits where it
# does is the next two sections' story.
#
# ## Checked against HJ
#
# The same monitor with fresh HJ tubes for $O$ where it stopped (`monitor.hj_truth`: one solve per
# stage, on the family's grid) instead of the networks, at every sample after $O$ stops.

# %%
hj_stages = monitor.hj_truth(sc1, stages, progress=True)
truth = monitor.remaining(sc1, spec1, executed.times, executed.states, hj_stages, offsets=offsets_o,
                          moving=WATCHED.obstacle, samples=after_motion)
network = timeline.values[after_motion]
agree = np.sum((network < 0) == (truth.values < 0))
wrongly_certified = np.sum(timeline.certified[after_motion] & (truth.values >= 0))
false_alarms = np.sum(timeline.certified_infeasible[after_motion] & (truth.values < 0))
print(f"after O stops ({len(after_motion)} samples): network and HJ agree on feasibility at {agree}; the network "
      f"certifies {np.sum(timeline.certified[after_motion])}, HJ calls {np.sum(truth.values < 0)} feasible; "
      f"certified but HJ-infeasible: {wrongly_certified}; alarms where HJ calls it feasible: {false_alarms}")
for phase in dict.fromkeys(truth.phases):  # the first sample of each phase
    j = truth.phases.index(phase)
    k = after_motion[j]
    print(f"t = {executed.times[k]:4.1f} s, {phase:>36}: network {timeline.values[k]:+.3f} ({timeline.verdicts[k]}), "
          f"HJ {truth.values[j]:+.3f}")

# %% [markdown]
# Network and HJ agree on nearly every sample, and none is certified that HJ calls infeasible. HJ itself
# calls samples under $O$ infeasible on this successful run (its $O$, on the grid, is half a cell larger
# than the true one): where the network says infeasible it follows its teacher.
#
# **What the two margins guarantee, and what they do not.** Their rates are measured on states uniform
# in the box; a run's states lie near the set's boundary, where the errors are, so on a run a verdict is
# wrong more often. And they promise about the network *against the HJ tube of its grid*, for $O$ frozen
# where it is now: nothing about where $O$ goes next.
#
# ## The grid's own error
#
# The grid's sets lie inside the true ones, so a value above $\delta_u(t)$ says only *infeasible on this
# grid*. Under $O$ above, what remains is feasible by less than the grid resolves, and an alarm at
# $\delta_u(t)$ would abort runs that succeed. So the alarm asks for more:
#
# $$\tilde h_\theta(t, x, c) > \delta_u(t) + e_\Delta, \qquad e_\Delta \approx \sup\,(V_\Delta - V),$$
#
# with $V_\Delta$ the grid's value and $V$ the true one, and $e_\Delta$ an estimate of how far the
# first can lie above the second: above the threshold neither the network's error against its grid
# (within $\delta_u$, at the promised rate) nor the grid's against the truth (within $e_\Delta$, as far
# as it was measured) explains the value. `engine_error.bound` builds $e_\Delta$ from what the engine
# does to a value, each part measured against a truth no one here wrote:
#
# - **Keep-out inflation.** Every region to keep out of is inflated by half the largest position cell
#   $\Delta_p$, which shifts that constraint's value by exactly $\Delta_p / 2$. The value is a min over
#   controls of a max over the constraints along the path (eq. HJ-VI), and shifting one constraint by
#   $d$ moves a max, and then a min, by at most $d$.
# - **The scheme's dissipation.** The largest excess over the closed form on the $p_y$ axis (notebook
#   05's Build it) at this grid's cells and scheme.
# - **The MILP's witnesses.** From states drawn near $O$ at whole seconds of the mission (none on a run
#   here), a MILP plan whose continuous path keeps the spec and the bounds with robustness $\rho$ is a
#   trajectory, so $V \le -\rho$ and $V_\Delta + \rho$ bounds the grid's error there from below. Where
#   the worst of them exceeds the first two parts' sum, the bound takes it.

# %%
allowance = next(iter(stages.values())).values.engine_error  # both stages' families share one grid
print(allowance)
print(f"the family's targets are clipped at {family.clip:g}: the highest alarm threshold, "
      f"{max(family.margins.unsafe) + allowance.bound:.3f}, leaves the alarm room below it")
alarm_samples = {}  # run -> (alarm samples at delta_u alone, at delta_u + e)
for name, run in ((FIG1_RUN, fig1_run), (WATCHED_RUN, executed)):
    plain = monitor.watch(sc1, spec1, run, stages, WATCHED.obstacle, cover_engine_error=False)
    alarm_samples[name] = (int(plain.certified_infeasible.sum()), int(timelines[name].certified_infeasible.sum()))
    print(f"{name}: alarm samples at delta_u(t) alone {alarm_samples[name][0]} (first at {plain.first_alarm:.1f} s); "
          f"at delta_u(t) + e {alarm_samples[name][1]}")

# %% [markdown]
# **Reading it.** The first line is the bound and its parts. At $\delta_u(t)$ alone both successful runs
# raised alarms under $O$; with the allowance neither does. The MILP's worst witness exceeds the two
# closed-form parts together: moving fast beside an obstacle, the 4-D scheme dissipates more than the
# axis at rest, so the axis alone would not have been enough. Nor is the allowance a theorem: it is the
# largest error seen, and a state where the grid errs more could still raise a false alarm. It shrinks
# with the cell (both closed-form parts do), so a finer grid buys an earlier alarm.

# %% [markdown]
# ## An alarm
#
# `mpc.ALARMED` is a run whose mission $O$ takes away. $O$ starts 2 m above its place in the map and at
# 2 s slides 2 m left in 2 s, onto $T_1$, which the plan (from (1, 3), at most 0.8 m/s) is heading for,
# at the corner of the offsets the families were trained on ($[-2, 2]^2$: no extrapolation). Then $T_2$
# is too far to dwell in and still reach the goal by 20 s. The same plan runs twice: ignoring the
# monitor, and with the runtime assurance acting on its alarm (`monitor.alarm(sc1, spec1, stages, "O")`):
# at the next plan sample the MILP replans, and only if it finds no plan does the agent brake and hold.
#
# When does a run *fail*? The *robust satisfaction interval* of a prefix is the least and greatest
# robustness over every continuation (Deshmukh et al. 2017); `stl.violation_time` returns the first
# sample at which its upper end is below 0, when the run is *seen to fail*: the run alone proves the
# failure then, while the mission may have become impossible much earlier. The MILP from the executed
# state at whole seconds from 3 s to the alarm, with $O$ held there (`mpc.plan_from`), checks the alarm
# from outside, at this agent's 0.8 m/s and at the map's 1 m/s, the model the families learned.

# %%
ALARM_CASE = mpc.ALARMED
alarm_plan = ALARM_CASE.plan()
moves = {ALARM_CASE.obstacle: ALARM_CASE.motion}
print(f"plan {alarm_plan} | obstacle O {ALARM_CASE.motion.describe()}")
alarm_runs = {name: mpc.simulate(ALARM_CASE.controlled(), alarm_plan, moves, dt=DT, mission=str(spec1), alarm=alarm,
                                 progress=False)
              for name, alarm in (("ignoring its alarm", None),
                                  ("acting on its alarm", monitor.alarm(sc1, spec1, stages, ALARM_CASE.obstacle)))}
alarm_lines, seen_to_fail = {}, {}
for name, run in alarm_runs.items():
    alarm_lines[name] = monitor.watch(sc1, spec1, run, stages, ALARM_CASE.obstacle)
    seen_to_fail[name] = stl.violation_time(spec1, run.states, DT, {"O": run.obstacle_offsets["O"]})
    print(f"{name}: {run}\n  first alarm at {alarm_lines[name].first_alarm:.1f} s; seen to fail at "
          f"{seen_to_fail[name]:.1f} s; least clearance to O {run.min_clearance:+.2f} m")
    for t, text in run.events[:3]:
        print(f"  t = {t:4.1f} s  {text}")
assured = alarm_runs["acting on its alarm"]
abort_t, abort = next(((t, text) for t, text in assured.events if text.startswith("abort")), (None, None))
last_plan = {}  # the last whole second from which each MILP still finds a plan
first_alarm = alarm_lines["acting on its alarm"].first_alarm
for t in [3, 4, 5, 6, int(first_alarm)]:  # from before O covers T1 to the alarm
    found = [mpc.plan_from(bounds, spec1, assured, float(t)) for bounds in (ALARM_CASE.controlled(), sc1)]
    for speed, p in zip((ALARM_CASE.speed_limit, 1.0), found):
        last_plan[speed] = t if p.feasible else last_plan.get(speed)
    said = [f"a plan, rho {p.rho:+.3f}" if p.feasible else "no plan" for p in found]
    print(f"from the state at {t} s, O held there: |v| <= {ALARM_CASE.speed_limit:g}: {said[0]}; |v| <= 1: {said[1]}")
early = seen_to_fail["ignoring its alarm"] - first_alarm
plain_alarm = monitor.watch(sc1, spec1, alarm_runs["ignoring its alarm"], stages, ALARM_CASE.obstacle,
                            cover_engine_error=False).first_alarm  # the unsafe margin alone
print(f"the alarm comes {early:.1f} s before the run ignoring it is seen to fail (at delta_u(t) alone it came at "
      f"{plain_alarm:.1f} s); the network at the state at {last_plan[1.0]} s, the 1 m/s model's last plan: "
      f"{alarm_lines['acting on its alarm'].values[int(round(last_plan[1.0] / DT))]:+.3f}")
fig_alarm = plotting.draw_alarm_case(alarm_lines, seen_to_fail, {"acting on its alarm": abort_t}, "mpc.ALARMED")
plt.show()

# %% [markdown]
# The dots are the monitor's verdicts, coloured as above (the upper run computes them but does not act
# on them); the black dash-dot line is when the run is seen to fail, the blue one the abort.
#
# **Reading the alarm.** $O$ stops over $T_1$ at 4 s. From then on the value climbs, and once it passes
# the threshold the alarm comes, seconds before the run ignoring it is seen to fail (when the last dwell
# could have begun; both printed). That run keeps out of $O$ (the barrier), misses both dwells and
# fails; the run acting on the alarm finds no plan at the next plan sample and brakes to rest, clear of
# $O$. Neither can meet the mission: the alarm tells it early, so that the mission can be handed back.
#
# **Checked from outside.** At this agent's 0.8 m/s the MILP finds a plan from the state at 3 s and none
# from 4 s on; at the map's 1 m/s a plan at 4 s and none from 5 s on (printed). The alarm comes after
# both models' last plan: it is right for the map and for this slower agent (at the seconds asked).
#
# **What the allowance costs.** At $\delta_u(t)$ alone the alarm came earlier (printed), while the map's
# 1 m/s still had a plan: that early alarm was the grid's error, the same that raised alarms on the
# successful runs. The network's value at the state of that last plan is printed: positive, infeasible
# on the grid, where the MILP finds a plan. Covering that error makes the alarm later; a finer grid,
# with a smaller $e_\Delta$, would make it earlier again. There is a ceiling too: the family learned
# targets clipped at 1 (notebook 06), so an allowance with $\delta_u + e_\Delta \ge 1$ would leave no
# value that could raise the alarm (the printed clip beside the allowance above).

# %% [markdown]
# **Going further** (no check). Run `mpc.ALARMED` with `ALARM_CASE.controlled()` replaced by `sc1` (the
# map's 1 m/s): does the replan at the alarm find the plan the outside check found? Lesson 10 takes every
# layer, the monitor included, to a map of your own.

# %% [markdown]
# ## Summary
#
# - A feasibility monitor reads, at every sample, the value of what remains of the mission: the MRA
#   stage of the obligations still pending, from a family $\tilde h_\theta(t, x, c)$ that takes the
#   obstacle's offset as an input and so follows a moving obstacle.
# - Each margin is the $(k+1)$-th largest error of a bin's calibration samples of one class (at least 0),
#   $k$ the violations the scenario approach allows for $N$, the rate and $\beta$ (you wrote it in 09.1).
#   Below $-\delta(t)$ a value certifies feasible, above $\delta_u(t)$ infeasible, against the HJ tube of
#   its grid, at rates measured on states uniform in the box; near a run's boundary it errs more often.
# - The grid's own error is not in those margins: the alarm adds an estimate of it, $e_\Delta$ (keep-out
#   inflation, the scheme's dissipation, the MILP's witnesses); with it, neither successful run here nor
#   any successful run of notebook 08's Monte Carlo raises an alarm (the benchmark's rows, printed in
#   "Reproduce the paper"). It makes the alarm later; a finer
#   grid buys it back.
# - A certificate needs room: time, and at $|v_i| = v$ a value of at least $v - 1$.
# - When $O$ took $T_1$ away the alarm came seconds before the run alone showed the failure, after the
#   last plan the MILP finds: it asks for a replan, not a stop.
#
# ## Further reading
#
# - Deshmukh, Donzé, Ghosh, Jin, Juniwal, Seshia (2017), *Robust online monitoring of signal temporal
#   logic*: the robust satisfaction interval of a prefix, which `stl.violation_time` reads.
# - Hobbs, Mote, Abate, Coogan, Feron (2023), *Runtime assurance for safety-critical systems: an
#   introduction to safety filtering approaches for complex control systems*: the survey of runtime assurance.
# - Bansal, Chen, Herbert, Tomlin (2017), *Hamilton-Jacobi reachability: a brief overview and recent
#   advances*: reachable sets as the certificates a monitor reads.
# - Lindemann & Dimarogonas (2019), *Control barrier functions for signal temporal logic tasks*: barrier
#   functions that enforce STL specifications themselves, not only keep-out regions.

# %% [markdown]
# ## Reproduce the paper
#
# **Reproduces** nothing of the paper: its runtime assurance (Fig. 1 right, notebook 08) keeps the agent
# out of the obstacle, and this lesson asks the next question, whether the mission can still be met.
# **Needs** torch (the shipped families), casadi and highspy. **Takes** about 40 s at
# `STLREACH_FIDELITY=fast` on 2 cores with the HJ tubes that check the monitor cached (about a minute
# more to solve them the first time); at `paper` the same, plus those tubes solved once at the paper's
# accuracy. The HJ truth for a moved obstacle waits for a button.
#
# The figures go to `paper_figures/` (`paper_figures/fast/` at `fast`) and three rows to its `REPORT.md`
# ("online monitor on mpc.MONITORED's run", "... false alarms", "... alarm on mpc.ALARMED"); the asserts
# check the lesson's claims. The families are trained at the fast grid and shipped (`python -m
# stlreach_lite ship-networks`), so both fidelities read the same networks, with the Build it's
# calibration tails (`scripts/ship_calibration_tail.py`); the HJ tubes of "Checked against HJ" are
# solved once and cached. The benchmarks behind the text, each with its REPORT row:
# `bench_engine_error.py` (the MILP's witnesses, shipped in `stlreach_lite/pretrained/engine_error_milp.json`:
# "the family grid's value above the truth near O"), `bench_false_alarms.py` (the false alarms over
# notebook 08's 100 obstacle motions, before and after the allowance), `bench_family_grid.py` and
# `bench_monitor_slack.py` (the HJ truth on finer grids: "HJ truth on notebook 09's run / case after O
# stops"), and `bench_alarm_truth.py` (the alarm's 4 s state by HJ on several grids and by the MILP at
# several speed limits: "mpc.ALARMED: HJ value of the mission at the state where the runtime assurance
# aborted", "mpc.ALARMED: the MILP from the state where ...").

# %% [markdown]
# **The slider, timed, and the button's figure.** What a slider move runs, timed on this machine; the
# button's figure for $O$ 1.5 m lower, drawn when its tube is cached (or with `SOLVE_HJ_TRUTH = True`):
# the learned line (blue, filled) against a fresh HJ solve's (black) at an offset the network never saw,
# the certified part dashed; and the rows of `bench_false_alarms.py` (the Monte Carlo's false alarms
# before and after the allowance) as stored.

# %%
for dx, dy in np.random.default_rng(0).uniform(-2, 2, size=(20, 2)):  # what a slider move runs, timed
    view.frame(dx, dy)
redraw_ms = 1e3 * np.array(view.seconds[1:])
print(f"{len(redraw_ms)} moves: redraw median {np.median(redraw_ms):.0f} ms, max {redraw_ms.max():.0f} ms "
      f"({view.points}^2 network queries and the picture; {os.cpu_count()} cores)")

# %%
SOLVE_HJ_TRUTH = False  # True: solve the HJ tube for O 1.5 m lower if it is not cached (about a minute)
if SOLVE_HJ_TRUTH or view.truth_cached(0.0, -1.5):
    fig_truth = view.truth_figure(0.0, -1.5)  # the button's function, called directly
    plt.show()
else:
    print("not cached: set SOLVE_HJ_TRUTH = True, or move O to dy = -1.5 and press the button")

# %%
for row in report.rows(meta.project_root() / "paper_figures"):
    if row["notebook"] == "bench_false_alarms":
        print(f"{row['quantity']}: {row['ours']} ({row['fidelity']})")

# %%
report.save_figure(fig_monitor, "09_feasibility_monitor")
report.save_figure(fig_alarm, "09_monitor_alarm")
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
               f"|v| <= {ALARM_CASE.speed_limit:g}, at {last_plan[1.0]} s for |v| <= 1 (the families' model); "
               f"at delta_u alone the alarm came at {plain_alarm:g} s; stl.violation_time")
report.add_row(NOTEBOOK, "Beyond the paper", "online monitor's false alarms on runs that meet their mission (alarm "
               "samples), at the unsafe margin alone and with the engine-error allowance",
               "- (none wanted)", "; ".join(f"{name}: {before} before, {after} after"
                                            for name, (before, after) in alarm_samples.items()),
               f"allowance e = {allowance.bound:.3f} ({allowance.witnesses} MILP witnesses); "
               "benchmarks/bench_false_alarms.py has the Monte Carlo's")
assert agree >= 0.95 * len(after_motion) and wrongly_certified <= 2  # the network as its teacher, nearly
assert certified_after_stop[WATCHED_RUN] >= 0.8, certified_after_stop  # what the monitor aims at on a run that succeeds
assert certified_after_stop[FIG1_RUN] < certified_after_stop[WATCHED_RUN]  # a run at its limits leaves less to certify
alarmed, unwatched = alarm_lines["acting on its alarm"], alarm_runs["ignoring its alarm"]
assert not unwatched.success and alarmed.first_alarm <= seen_to_fail["ignoring its alarm"] - 1.0  # an early alarm
assert abort is not None and assured.min_clearance > 0  # the runtime assurance aborts, clear of O
assert last_plan[ALARM_CASE.speed_limit] == 3 and last_plan[1.0] == 4  # the outside check, as the text reads it
assert alarmed.first_alarm > last_plan[1.0] and plain_alarm < last_plan[1.0] + 1  # after the last plan; early without e
assert all(after == 0 < before for before, after in alarm_samples.values())  # the grid's error raises no alarm now
assert max(differences) < 1e-5  # 09.1's rule on the shipped tails gives the family's 18 margins
