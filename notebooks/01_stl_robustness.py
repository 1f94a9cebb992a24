# ---
# jupyter:
#   execution:
#     timeout: 120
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
# # 01 · STL robustness
#
# **You will learn** how an STL formula turns a sampled trajectory into one number, its robustness
# $\rho$ (positive: satisfied with that margin), how each operator composes its children's values,
# and how to check an implementation against an independent one (stlpy).
#
# **Reproduces** the scenario maps, the left panels of the paper's Figs. 1, 2 and 3, and the
# quantitative semantics of section 2.1, eqs. (stl_pred)-(stl_until), checked against stlpy.
#
# **Needs** numpy, matplotlib, stlpy and ipywidgets (all in `make reproduce` / `make test`).
#
# **Takes** a few seconds at both fidelities (`STLREACH_FIDELITY=fast` and `paper`): nothing here
# depends on a grid or a training run.

# %%
import ipywidgets as W
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import plotting, report, scenarios, signals, stl, widgets

NOTEBOOK = "01_stl_robustness"

# %% [markdown]
# ## The semantics
#
# A signal $x$ sampled every $\Delta t$ seconds, and a formula $\phi$. The robustness $\rho(x, t, \phi)$
# is positive exactly when $x$ satisfies $\phi$ at time $t$, and its size is the margin:
#
# $$\rho(x,t,\pi(x(t))\geq c) = \pi(x(t))-c, \qquad \rho(x,t,\neg\phi) = -\rho(x,t,\phi), \qquad
#   \rho(x,t,\phi_1\wedge\phi_2) = \min(\rho_1, \rho_2),$$
#
# $$\rho(x,t,\phi_1\,\mathcal{U}_{[a,b]}\,\phi_2) = \max_{t'\in[t+a,t+b]}
#   \min\Big(\rho(x,t',\phi_2),\ \min_{t''\in[t,t']}\rho(x,t'',\phi_1)\Big).$$
#
# $\Diamond_{[a,b]}$ (`F`) is the max over the window, $\square_{[a,b]}$ (`G`) the min. Our predicates
# are boxes and half-planes $a\cdot x \le b$, so for being inside a box the robustness is the
# smallest distance to a face, positive inside.
#
# Scenario 1's specification (eq. scen1_stl), in the package's text syntax:

# %%
either_or = scenarios.get("either_or")
spec = either_or.spec(T=20)
print(spec)
print("horizon:", spec.horizon(), "s")

# %% [markdown]
# ## The three scenario maps (left panels of Figs. 1-3)
#
# Targets and keys are blue, goals green, obstacles red, doors brown, the intersection's gates gold
# and its roads grey. Scenario 2's geometry is ours: the paper gives only its bounds and roads
# (see `scenarios.get("intersection").__doc__` or `DESIGN.md`).

# %%
maps = {"fig1_left_map": "either_or", "fig2_left_map": "intersection", "fig3_left_map": "door_key"}
fig, axes = plt.subplots(1, 3, figsize=(14, 4.6), gridspec_kw={"width_ratios": [1, 0.6, 1.4]})
for ax, name in zip(axes, maps.values()):
    plotting.draw_map(scenarios.get(name), ax)
fig.tight_layout()
for figure_name, name in maps.items():
    single, ax = plt.subplots(figsize=(4.5, 4.5))
    plotting.draw_map(scenarios.get(name), ax)
    saved = report.save_figure(single, figure_name)
    plt.close(single)
    report.add_row(NOTEBOOK, f"Fig. {figure_name[3]} (left)", "scenario map", "drawn",
                   str(saved.relative_to(report.project_root())),
                   "our geometry (the paper gives only bounds and roads)" if name == "intersection" else "")

# %% [markdown]
# ## Three trajectories through scenario 1
#
# Piecewise-linear paths at $\Delta t = 0.5$ s (robustness does not care about dynamics; the
# planners of notebooks 06 and 07 produce dynamically feasible ones):
#
# - **satisfies**: dwell in $T_1$ for 5 s, then go to the goal above the obstacle;
# - **crosses the obstacle**: goes straight through $O$ to $T_2$;
# - **leaves too early**: dwells in $T_1$ for only 3 s.

# %%
DT = 0.5


def through(waypoints, times):
    return signals.waypoint_signal(waypoints, times, DT)


trajectories = {
    "satisfies": through([[2, 3], [1.5, 6.5], [1.5, 6.5], [7.5, 8.5], [7.5, 8.5]], [0, 4, 10, 17, 20]),
    "crosses the obstacle": through([[2, 5], [7.5, 5], [7.5, 5], [7.5, 8.5], [7.5, 8.5]], [0, 6, 12, 17, 20]),
    "leaves too early": through([[2, 3], [1.5, 6.5], [1.5, 6.5], [7.5, 8.5], [7.5, 8.5]], [0, 4, 7, 14, 20]),
}
conjuncts = spec.children  # F(G T1 | G T2), G !O, F goal


def conjunct_margins(signal):
    return [stl.robustness(c, signal, DT) for c in conjuncts]


fig, (ax_map, ax_bar) = plt.subplots(1, 2, figsize=(12, 4.8))
plotting.draw_map(either_or, ax_map)
rho = {}
for label, sig in trajectories.items():
    rho[label] = stl.robustness(spec, sig, DT)
    plotting.draw_trajectory(ax_map, sig, label=f"{label}: rho = {rho[label]:+.2f}",
                             ls="--" if label == "leaves too early" else "-")
ax_map.set_xlim(0, 10)
ax_map.set_ylim(0, 10)
ax_map.legend(loc="lower right", fontsize=8)
width = 0.25
for i, (label, sig) in enumerate(trajectories.items()):
    ax_bar.bar(np.arange(3) + (i - 1) * width, conjunct_margins(sig), width, label=label)
ax_bar.axhline(0, color="k", lw=0.8)
ax_bar.set_xticks(range(3), ["F (G T1 | G T2)", "G !O", "F goal"])
ax_bar.set_ylabel("robustness of each conjunct")
ax_bar.legend(fontsize=8)
ax_bar.set_title("rho(spec) is the smallest bar of each colour")
fig.tight_layout()
report.save_figure(fig, "01_robustness_trajectories")
rho

# %% [markdown]
# The satisfying path's margin is set by its weakest conjuncts: how deep it stays inside $T_1$ while
# dwelling and inside the goal (0.5 each, the half-width of the boxes). Crossing the obstacle makes
# $\rho(\square\neg O)$ negative, close to $-1$: the path runs along the obstacle's centre line, one
# unit from its top and bottom faces, and the samples every 0.5 s just miss the middle. Leaving after
# 3 s makes the dwell fail: the box is occupied for about 4.2 s, including the approach and departure,
# so no 5 s window of $\square_{[0,5]} T_1$ fits inside it.

# %% [markdown]
# ## Move a waypoint
#
# The slider moves the dwell point of the satisfying path (where it waits for 6 s). Inside $T_1$
# the margin is the distance to the nearest face; outside, the dwell (and so the whole spec) fails.

# %%
def draw_with_waypoint(wx=1.5, wy=6.5):
    sig = through([[2, 3], [wx, wy], [wx, wy], [7.5, 8.5], [7.5, 8.5]], [0, 4, 10, 17, 20])
    value = stl.robustness(spec, sig, DT)
    fig, (ax_map, ax_bar) = plt.subplots(1, 2, figsize=(11, 4.4))
    plotting.draw_map(either_or, ax_map)
    plotting.draw_trajectory(ax_map, sig, color="k")
    ax_map.plot(wx, wy, "s", color="orange", ms=9)
    ax_map.set_xlim(0, 10)
    ax_map.set_ylim(0, 10)
    ax_map.set_title(f"rho = {value:+.3f} ({'satisfied' if value > 0 else 'violated'})")
    margins = conjunct_margins(sig)
    ax_bar.bar(range(3), margins, color=["tab:green" if m > 0 else "tab:red" for m in margins])
    ax_bar.axhline(0, color="k", lw=0.8)
    ax_bar.set_xticks(range(3), ["F (G T1 | G T2)", "G !O", "F goal"])
    ax_bar.set_ylim(-3, 1.5)
    plt.show()
    return value


widgets.live(
    draw_with_waypoint,
    wx=W.FloatSlider(value=1.5, min=0, max=10, step=0.1, description="waypoint x"),
    wy=W.FloatSlider(value=6.5, min=0, max=10, step=0.1, description="waypoint y"),
)

# %% [markdown]
# ## Checked against stlpy
#
# stlpy (Kurtz and Lin) evaluates the same formula through its own tree. For `F`, `G`, `and`, `or`
# and `not` the two must agree to rounding. Its `until` (release 0.3.0) asks $\phi_1$ only on
# $[t+a, t'-1]$ instead of the paper's $[t, t']$: `stl.robustness` follows the paper, and the tests
# compare `U` with stlpy only where the definitions provably coincide.

# %%
theirs = {label: float(stl.to_stlpy(spec, DT).robustness(sig.T, 0)[0]) for label, sig in trajectories.items()}
gap = max(abs(rho[k] - theirs[k]) for k in rho)
print({k: (round(rho[k], 6), round(theirs[k], 6)) for k in rho})
print(f"largest difference from stlpy: {gap:.1e}")
report.add_row(NOTEBOOK, "eqs. (stl_pred)-(stl_until)", "max |rho_ours - rho_stlpy| on 3 trajectories",
               "-", f"{gap:.1e}", "stlpy 0.3.0 as reference; U checked separately (stlpy's until differs)")

# %% [markdown]
# ## Exercises
#
# 1. **Which conjunct decides?** Move the waypoint slider until $\rho$ changes sign. Before moving it:
#    which of the three bars will cross zero first if the waypoint moves toward $O$?
# 2. **F against G.** For the "satisfies" trajectory, compute `stl.robustness` of `F[0,20] goal` and
#    of `G[0,20] goal` (`stl.parse(..., sc.regions)`). Which is larger, and must it always be?
# 3. **Sampling.** Evaluate the same trajectory at half the time step (interpolate it). Can $\rho$
#    of `G[0,20] !O` only fall, only rise, or either?
#
# <details><summary>Checks</summary>
#
# 1. The "G !O" bar: it is the trajectory's least distance to $O$ over the whole mission, and the
#    waypoint pulls the path across $O$ before it changes the dwell or the goal.
# 2. $\rho(\Diamond\phi) = \max_t \rho_t(\phi) \ge \min_t \rho_t(\phi) = \rho(\Box\phi)$: always, on the
#    same window. Here the G value is negative (the path starts outside the goal).
# 3. Only fall (or stay): G takes a minimum over the samples, and the finer samples include the old
#    ones. This is why a plan checked only at 1 s samples can hide a collision (notebook 06).
#
# </details>

# %% [markdown]
# ## Reproduction check

# %%
assert gap <= 1e-9, gap
assert rho["satisfies"] > 0 and rho["crosses the obstacle"] < 0 and rho["leaves too early"] < 0
assert abs(draw_with_waypoint(1.5, 6.5) - rho["satisfies"]) < 1e-12  # the slider's function, called directly
