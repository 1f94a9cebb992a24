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
# **You will learn** how a signal temporal logic (STL) formula turns a sampled trajectory into one
# number, its robustness $\rho$ (positive: satisfied, with that margin); that the robustness of a
# predicate is a signed distance; how each operator composes its children's values, by writing
# eventually, always and until on samples yourself; and how to check an implementation against an
# independent one (stlpy).
#
# **Builds on** Python and numpy only: this is the course's first lesson.

# %%
import ipywidgets as W
import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import exercises, plotting, report, scenarios, signals, stl, widgets

NOTEBOOK = "01_stl_robustness"

# %% [markdown]
# ## The course's map
#
# The paper builds a layered controller around one specification. Each block below is one or two
# notebooks of this course; this one is about the first block, the language the specification is
# written in and the number it assigns to a trajectory.

# %%
fig_architecture, ax = plt.subplots(figsize=(14, 4.4))
plotting.draw_architecture(ax)
plt.show()

# %% [markdown]
# Read it left to right: a specification is first *verified* (is it feasible at all from the start
# state?), then a mixed-integer programme (an optimisation over continuous and yes/no variables,
# notebook 07) plans a path that satisfies it, and a fast local MPC tracks that plan while keeping a
# barrier distance (a safety margin enforced as a constraint, notebook 08) from a moving obstacle;
# beside the loop, a monitor keeps evaluating the verification's network (the neural network that
# learns the reach-avoid values, notebooks 06 and 09) on the plant's state. The specification drives
# every block, so its language comes first.
#
# ## Predicates: robustness is a signed distance
#
# The atoms of STL are predicates on the state at one instant. The paper's eq. (stl_pred) gives a
# predicate $\pi(x(t)) \ge c$ the robustness $\pi(x(t)) - c$: how far the state is on the right
# side of the line $\pi = c$. Our predicates are half-planes $a \cdot x \le b$, with
# $\rho = b - a \cdot x(t)$ (the signed distance to the line when $|a| = 1$), and boxes, the conjunction of their
# four faces, whose robustness is the smallest face margin: the distance to the nearest face inside,
# minus how far the point is past its farthest face outside. Negation flips the sign,
# $\rho(\neg\phi) = -\rho(\phi)$.
#
# Scenario 1 has a target $T_1$ and an obstacle $O$. Here is $\rho$ of "in $T_1$" and of "not in
# $O$" for a state held still at every point of the map. The paper's map is $[0, 15]^2$; the plots of
# this notebook show its lower-left $[0, 10]^2$, where all of scenario 1's regions lie (the full map
# is drawn below, with the other scenarios).

# %%
either_or = scenarios.get("either_or")
fig_predicates, (ax_t1, ax_o) = plt.subplots(1, 2, figsize=(12, 5))
for ax, predicate in ((ax_t1, "T1"), (ax_o, "!O")):
    plotting.draw_robustness_map(either_or, predicate, ax, limit=3)
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
fig_predicates.tight_layout()
plt.show()

# %% [markdown]
# Blue is satisfied, red violated, and the black zero level is exactly the box's boundary. The
# colour deepens with distance from it, linearly: $\rho$ measures *how robustly* the predicate holds.
# Inside a box, any push shorter than $\rho$ keeps the state in (the nearest face is $\rho$ away);
# outside, $\rho$ is minus the $L^\infty$ distance to the box (how far the point is past its farthest
# face), so the level lines there are squares, not circles. On the right, $\neg O$ is the same picture
# with the colours swapped.
#
# ## Temporal operators
#
# A signal $x$ sampled every $\Delta t$ seconds, and a formula $\phi$. The robustness
# $\rho(x, t, \phi)$ is positive exactly when $x$ satisfies $\phi$ at time $t$, and its size is the
# margin. Conjunction takes the worse child, until the best switching time:
#
# $$\rho(x,t,\pi(x(t))\geq c) = \pi(x(t))-c, \qquad \rho(x,t,\neg\phi) = -\rho(x,t,\phi), \qquad
#   \rho(x,t,\phi_1\wedge\phi_2) = \min(\rho_1, \rho_2),$$
#
# $$\rho(x,t,\phi_1\,\mathcal{U}_{[a,b]}\,\phi_2) = \max_{t'\in[t+a,t+b]}
#   \min\Big(\rho(x,t',\phi_2),\ \min_{t''\in[t,t']}\rho(x,t'',\phi_1)\Big).$$
#
# $\Diamond_{[a,b]}$ (eventually, `F`) is the max over the window, $\square_{[a,b]}$ (always, `G`)
# the min, and $\vee$ (`|`) the max of its children.
#
# ## Build it: F, G and U on a sampled signal
#
# On a signal sampled every $\Delta t$ seconds, the time $t = k\,\Delta t$ is sample $k$. Write a
# window $[a, b]$ in samples (whole numbers; the library takes it in seconds, $a\,\Delta t$ to
# $b\,\Delta t$) and the children's robustness as arrays, one value per sample,
# $\rho_1[k] = \rho(x, k\Delta t, \phi_1)$. Eq. (stl_until) then reads
#
# $$\rho_{\phi_1\,\mathcal{U}_{[a,b]}\,\phi_2}[k] = \max_{j=a}^{b}\ \min\Big(\rho_2[k+j],\
#   \min_{i=k}^{k+j}\rho_1[i]\Big),$$
#
# and with $\phi_1$ = true ($\rho_1 = +\infty$) it is eventually; always takes the min where
# eventually takes the max:
#
# $$\rho_{\Diamond_{[a,b]}\phi}[k] = \max_{j=a}^{b}\rho[k+j], \qquad
#   \rho_{\square_{[a,b]}\phi}[k] = \min_{j=a}^{b}\rho[k+j].$$
#
# Three details decide the numbers, and `stl.robustness` follows the formulas in each:
#
# - both ends of the window count, $j = a$ and $j = b$;
# - $\phi_1$ must hold from sample $k$ itself, not from $k + a$, up to and including the switching
#   sample $k + j$;
# - at sample $k$ the formula reads samples up to $k + b$, so a signal of $N$ samples has a value at
#   its first $N - b$ samples only. `stl.robustness_trace` returns exactly those: it neither pads
#   the signal past its end nor shortens a window there (and `stl.robustness` at a later time
#   refuses, saying how many samples are missing).
#
# The smallest example: a 1-D signal $x(t)$ (the state `x0` of the text syntax), $\phi_1$ = "$x \ge
# 1$" (stay above 1) and $\phi_2$ = "$x \ge 4$" (reach 4), so $\rho_1 = x - 1$ and $\rho_2 = x - 4$
# by eq. (stl_pred), with windows of 0 to 4 s, $b = 8$ samples at $\Delta t = 0.5$ s.

# %%
BUILD_DT = 0.5
t_build = np.arange(0.0, 12.0 + BUILD_DT / 2, BUILD_DT)
x_build = (2.5 + 2.2 * np.sin(0.8 * t_build))[:, None]  # one state, one row per sample
child_rho = {r"$\rho_1$ of $x \geq 1$": x_build[:, 0] - 1.0, r"$\rho_2$ of $x \geq 4$": x_build[:, 0] - 4.0}
operators = ["F[0,4] (x0 >= 4)", "G[0,4] (x0 >= 1)", "(x0 >= 1) U[0,4] (x0 >= 4)"]
traces = {text: stl.robustness_trace(stl.parse(text), x_build, BUILD_DT) for text in operators}
window = round(4 / BUILD_DT)
print(f"{len(t_build)} samples; each operator has a value at the first {len(traces[operators[0]])} "
      f"(N - b = {len(t_build)} - {window})")
t_valued = t_build[: len(t_build) - window]
until_below_f = t_valued[(traces[operators[2]] < 0) & (traces[operators[0]] > 0)]
print(f"F[0,4] phi2 > 0 but phi1 U[0,4] phi2 < 0 at t = {until_below_f} s")

fig_build, (ax_x, ax_children, ax_ops) = plt.subplots(3, 1, figsize=(10, 7.6), sharex=True)
ax_x.plot(t_build, x_build[:, 0], ".-", color="k")
for level, where, name in ((1.0, 1.2, r"$x = 1$: $\phi_1$'s line"), (4.0, 5.0, r"$x = 4$: $\phi_2$'s line")):
    ax_x.axhline(level, color="0.5", ls="--", lw=0.8)
    ax_x.text(where, level + 0.12, name, va="bottom", fontsize=9)
ax_x.set_ylabel("signal $x(t)$")
ax_x.set_title("a signal, its predicates' robustness per sample, and three operators over 0 to 4 s")
for (label, rho_child), colour in zip(child_rho.items(), ("tab:blue", "tab:orange")):
    ax_children.plot(t_build, rho_child, ".-", color=colour, label=label)
ax_children.set_ylabel("robustness")
for text, colour, style in zip(operators, ("tab:orange", "tab:blue", "tab:purple"), (".-", ".-", ".--")):
    ax_ops.plot(t_valued, traces[text], style, color=colour, label=text.replace("x0", "x"))
ax_ops.axvspan(t_valued[-1] + BUILD_DT / 2, t_build[-1] + BUILD_DT / 2, color="0.9")
ax_ops.text((t_valued[-1] + t_build[-1]) / 2 + BUILD_DT / 2, 0.5, "no value here:\nthe 4 s window\nwould pass the end",
            transform=ax_ops.get_xaxis_transform(), ha="center", va="center", fontsize=9)
ax_ops.set_ylabel("robustness")
ax_ops.set_xlabel("time t (s)")
for ax in (ax_children, ax_ops):
    ax.axhline(0, color="k", lw=0.8)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9)
fig_build.tight_layout()
plt.show()

# %% [markdown]
# Read the bottom panel against the middle one. `F[0,4]` of $\phi_2$ is the best $\rho_2$ of the
# next 4 s, so it is positive whenever $x$ reaches 4 within 4 s; `G[0,4]` of $\phi_1$ is the worst
# $\rho_1$ of the next 4 s, negative as soon as the dip below 1 enters the window. The until is
# never above F: it asks for 4 within 4 s *and* $x \ge 1$ from now until then. It can be above G,
# which asks $x \ge 1$ over the whole window: at 1 s the signal reaches 4 before it dips, so the
# until holds and G does not. At the times of the second printed line it is the other way round:
# $x$ reaches 4 inside the window only after the dip, so F holds and the until fails. The last 4 s
# have no value: their windows would need samples the signal does not have.
#
# **01.1 · F and G from samples.** Write the robustness of $\Diamond_{[a,b]}$ (`op = np.max`) and of
# $\square_{[a,b]}$ (`op = np.min`) at every sample, from the child's robustness `rho` (one value
# per sample) and a window of `a` to `b` samples. The check runs it on signals you do not see and
# compares it with `stl.robustness_trace`.

# %%
def robustness_window(rho, a, b, op):
    """rho: the child's robustness per sample, shape (N,); a <= b: the window in samples; op: np.max
    (F) or np.min (G). Return the operator's robustness at samples 0 .. N - b - 1, shape (N - b,)."""
    raise NotImplementedError  # your few lines here


exercises.check("01.1", robustness_window)

# %% [markdown]
# **01.2 · Until from samples.** Write the robustness of $\phi_1\,\mathcal{U}_{[a,b]}\,\phi_2$ at
# every sample from the children's robustness `rho1`, `rho2` (the same length) and a window of `a`
# to `b` samples, eq. (stl_until) above. Once it says Right, `robustness_until(rho1, rho2, 0, 8)`
# with the two arrays of `child_rho` is the purple curve of the figure.

# %%
def robustness_until(rho1, rho2, a, b):
    """rho1, rho2: the children's robustness per sample, shape (N,); a <= b: the window in samples.
    Return rho of phi1 U[a,b] phi2 at samples 0 .. N - b - 1, shape (N - b,)."""
    raise NotImplementedError  # your few lines here


exercises.check("01.2", robustness_until)

# %% [markdown]
# `stl.robustness` evaluates a formula tree the same way, node by node from the predicates up, for
# every sample at once: a sliding-window maximum in linear time for `F` and `G`, and for `U` a
# running minimum of $\rho_1$ as the switching time moves out. From here on the lesson uses it on
# the 2-D paths of scenario 1.
#
# ## Scenario 1's specification
#
# In the package's text syntax (eq. scen1_stl): a 5 s dwell in $T_1$ or $T_2$ that starts within
# the first 15 s, never enter $O$, and reach the goal within 20 s.

# %%
spec = either_or.spec(T=20)
print(spec)
print("horizon:", spec.horizon(), "s")

# %% [markdown]
# ## The three scenario maps (left panels of Figs. 1-3)
#
# Targets and keys are blue, goals green, obstacles red, doors brown, the intersection's gates gold
# and its roads grey. This lesson uses scenario 1 only; the other two return in lessons 04 to 08.

# %%
MAPS = {"fig1_left_map": "either_or", "fig2_left_map": "intersection", "fig3_left_map": "door_key"}
fig_maps, axes = plt.subplots(1, 3, figsize=(14, 4.6), gridspec_kw={"width_ratios": [1, 0.6, 1.4]})
for ax, name in zip(axes, MAPS.values()):
    plotting.draw_map(scenarios.get(name), ax)
fig_maps.tight_layout()
plt.show()

# %% [markdown]
# Scenario 1 (left) asks for a choice: dwell in $T_1$ or in $T_2$, on either side of $O$. Scenario 2
# (middle) is a crossing whose gates open and close; scenario 3 (right) is a puzzle of keys that open
# doors, where the order of the visits matters (notebooks 04 and 05).
#
# ## Three trajectories through scenario 1
#
# Piecewise-linear paths at $\Delta t = 0.5$ s from `signals.example_paths()` (robustness does not
# care about dynamics; the planners of notebooks 07 and 08 produce dynamically feasible ones):
#
# - **satisfies**: dwell in $T_1$ from 4 s to 10 s, then go to the goal above the obstacle;
# - **crosses the obstacle**: goes straight through $O$ to $T_2$;
# - **leaves too early**: the satisfying path again, but it leaves $T_1$ at 7 s instead of 10 s,
#   after 3 s of dwell (it still goes round the obstacle to the goal).

# %%
DT = signals.EXAMPLE_DT
trajectories = signals.example_paths(DT)
CONJUNCT_LABELS = ["F (G T1 | G T2)", "G !O", "F goal"]
conjuncts = spec.children  # in that order


def conjunct_margins(signal):
    """The robustness of each of the spec's three conjuncts on ``signal``."""
    return [stl.robustness(c, signal, DT) for c in conjuncts]


fig_trajectories, (ax_map, ax_bar) = plt.subplots(1, 2, figsize=(12, 4.8))
plotting.draw_map(either_or, ax_map, label_at="upper left")  # paths run through the centres
rho = {label: stl.robustness(spec, sig, DT) for label, sig in trajectories.items()}
for label, sig in trajectories.items():
    plotting.draw_trajectory(ax_map, sig, label=f"{label}: rho = {rho[label]:+.2f}",
                             ls="--" if label == "leaves too early" else "-")
ax_map.set_xlim(0, 10)
ax_map.set_ylim(0, 10)
ax_map.legend(loc="lower right", fontsize=8)
width = 0.25
for i, (label, sig) in enumerate(trajectories.items()):
    ax_bar.bar(np.arange(3) + (i - 1) * width, conjunct_margins(sig), width, label=label)
ax_bar.axhline(0, color="k", lw=0.8)
ax_bar.set_xticks(range(3), CONJUNCT_LABELS)
ax_bar.set_ylabel("robustness of each conjunct")
ax_bar.legend(fontsize=8)
ax_bar.set_title("rho(spec) is the smallest bar of each colour")
fig_trajectories.tight_layout()
plt.show()
print({label: round(value, 3) for label, value in rho.items()})
early = trajectories["leaves too early"]
never_o_bars = {label: conjunct_margins(sig)[1] for label, sig in trajectories.items()}
print("G !O bar: " + ", ".join(f"{label} {value:+.2f}" for label, value in never_o_bars.items()))
t_inside = np.arange(len(early))[stl.robustness_trace(stl.parse("T1", either_or.regions), early, DT) > 0] * DT
print(f"'leaves too early' is inside T1 at the samples from {t_inside[0]} s to {t_inside[-1]} s "
      f"({len(t_inside)} samples); G[0,5] T1 needs {round(5 / DT) + 1} in a row")

# %% [markdown]
# The satisfying path ($\rho = +0.5$) has its margin set by its weakest conjuncts: how deep it stays
# inside $T_1$ while dwelling and inside the goal (0.5 each, the half-width of the boxes). Crossing
# the obstacle makes $\rho(\square\neg O) = -0.83$: the path runs along the obstacle's centre line,
# one unit from its top and bottom faces, and its deepest sample, 0.83 m from the left face, just
# misses the middle (where it would be $-1$). Leaving the waypoint at 7 s (the box at 7.5 s), after
# 3 s of dwell, makes the dwell fail ($-0.375$) while the rest is that of the satisfying path (its
# $\square\neg O$ bar is the same, second printed line): the box holds about 4 s of samples,
# including the approach and departure (third line), so no 5 s window of $\square_{[0,5]} T_1$ fits
# inside it.
#
# ## Move a waypoint
#
# The sliders move the dwell point of the satisfying path (`signals.dwell_path(waypoint)`, which waits
# there from 4 s to 10 s). Inside $T_1$ the margin is the distance to the nearest face; outside, the
# dwell (and so the whole spec) fails. The figure updates when you release a slider.

# %%
def draw_with_waypoint(wx=1.5, wy=6.5):
    sig = signals.dwell_path((wx, wy), dt=DT)
    value = stl.robustness(spec, sig, DT)
    fig, (ax_map, ax_bar) = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    plotting.draw_map(either_or, ax_map, label_at="upper left")  # paths run through the centres
    plotting.draw_trajectory(ax_map, sig, color="k")
    ax_map.plot(wx, wy, "s", color="orange", ms=9)
    ax_map.set_xlim(0, 10)
    ax_map.set_ylim(0, 10)
    ax_map.set_title(f"rho = {value:+.3f} ({'satisfied' if value > 0 else 'violated'})")
    margins = conjunct_margins(sig)
    ax_bar.bar(range(3), margins, color=["tab:green" if m > 0 else "tab:red" for m in margins])
    ax_bar.axhline(0, color="k", lw=0.8)
    ax_bar.set_xticks(range(3), CONJUNCT_LABELS)
    ax_bar.set_ylim(-3.5, 1.5)  # fixed, so that bars compare across waypoints: every waypoint on the map fits
    ax_bar.set(ylabel="robustness of each conjunct", title="green: the conjunct holds, red: it fails")
    widgets.show_png(fig)  # one PNG: what the slider's output keeps (and the course site shows)
    return value


waypoint_view = widgets.live(
    draw_with_waypoint,
    wx=W.FloatSlider(value=1.5, min=0, max=10, step=0.1, description="waypoint x", continuous_update=False),
    wy=W.FloatSlider(value=6.5, min=0, max=10, step=0.1, description="waypoint y", continuous_update=False),
)
waypoint_view

# %% [markdown]
# At the default waypoint, the centre of $T_1$, every bar is positive. Move it and watch which bar
# shrinks first, and how fast: exercise 01.3 below asks where it reaches zero.
#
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

# %% [markdown]
# The two implementations agree to rounding on all three paths, violated ones included: the
# robustness values above are not an artefact of our code.
#
# ## Exercises
#
# Each exercise ends in a cell: replace `...` with your answer and run the cell; the check says
# whether it is right, with a hint if not. Compute in scratch cells of your own where it helps.
#
# **01.3 · Where the dwell gives way.** Move the dwell waypoint from the centre of $T_1 = [1, 2]
# \times [6, 7]$, (1.5, 6.5), along the straight line toward the centre of $O$, (4, 5). The dwell
# conjunct is the first bar to reach zero. After how many metres along that line does it? Work it out
# from $T_1$'s faces and the line's direction, then check it: with your unit vector `u` toward $O$'s
# centre and your distance `d`, `draw_with_waypoint(*((1.5, 6.5) + d * u))` should show the dwell's bar at zero.

# %%
answer = ...  # metres moved along the line from (1.5, 6.5) when the dwell's robustness is 0
exercises.check("01.3", answer)

# %% [markdown]
# **01.4 · F against G.** The "satisfies" path goes from (2, 3) at 0 s to the waypoint (1.5, 6.5) at
# 4 s, waits there until 10 s, reaches the goal's centre (7.5, 8.5) at 17 s and stays there until 20 s
# (straight lines between these points). The goal is $[7, 8] \times [8, 9]$. What is $\rho$ of
# `F[0,20] goal` minus $\rho$ of `G[0,20] goal` on it?

# %%
answer = ...  # a number: rho(F[0,20] goal) - rho(G[0,20] goal) on the "satisfies" path
exercises.check("01.4", answer)

# %% [markdown]
# **01.5 · Sampling.** The "crosses the obstacle" path goes straight from (2, 5) at 0 s to (7.5, 5)
# at 6 s, along the centre line of $O = [3, 5] \times [4, 6]$. Sampled every 0.5 s, its `G[0,20] !O`
# is the second bar of the figure above (printed under it). Sample it twice as often, every 0.25 s
# (the new samples include the old ones): what is $\rho$ of `G[0,20] !O` now?

# %%
answer = ...  # a number: rho of G[0,20] !O on the path sampled every 0.25 s
exercises.check("01.5", answer)

# %% [markdown]
# **01.6 · A predicate by hand.** A half-plane whose normal is not a unit vector: `2*x0 <= 4` (the
# state's column 0 is $p_x$, so the predicate says $p_x \le 2$, $T_1$'s right face). What is its
# $\rho$ for a state held still at $p_x = 3$, as `stl.robustness` computes it?

# %%
answer = ...  # your answer: a number, rho of 2*x0 <= 4 at p_x = 3
exercises.check("01.6", answer)

# %% [markdown]
# ## Summary
#
# - The robustness $\rho(x, t, \phi)$ of an STL formula is one number per trajectory: positive exactly
#   when the formula holds, and its size is how far the trajectory can be perturbed before it stops
#   holding.
# - A predicate's robustness is a signed distance to its boundary (for a box, the smallest face
#   margin); negation flips the sign.
# - Conjunction and always take minima, disjunction and eventually maxima, until a max over
#   switching times of a min: so one weak conjunct at one instant sets the margin of the whole spec.
# - On samples, a window $[a, b]$ includes both ends, the until's $\phi_1$ is asked from the current
#   sample to the switching one, and a signal of $N$ samples has a value at its first $N - b$ only
#   (exercises 01.1 and 01.2).
# - On sampled signals, `G` can only get worse with finer samples when the fine samples contain the
#   coarse ones (exercise 01.5: a sample nearer the obstacle's middle appears): a check at the samples
#   is not a check between them.
# - `stl.robustness` agrees with stlpy, an independent implementation, to rounding.
#
# ## Further reading
#
# - Maler & Nickovic, 2004, *Monitoring temporal properties of continuous signals*: the paper that
#   defines STL and its boolean semantics.
# - Fainekos & Pappas, 2009, *Robustness of temporal logic specifications for continuous-time signals*:
#   robustness as a distance to the set of violating signals, the idea behind $\rho$.
# - Donzé & Maler, 2010, *Robust satisfaction of temporal logic over real-valued signals*: the
#   quantitative (space-robust) semantics used here, eqs. (stl_pred)-(stl_until).
# - Belta, Yordanov & Gol, 2017, *Formal Methods for Discrete-Time Dynamical Systems*: a textbook on
#   temporal logics for control, with robustness and synthesis.
# - Kurtz & Lin, 2022, *Mixed-integer programming for signal temporal logic with fewer binary
#   variables* (stlpy): the reference implementation checked above, and the MILP encoding of
#   notebook 07.
#
# ## Reproduce the paper
#
# This lesson reproduces the scenario maps (the left panels of the paper's Figs. 1, 2 and 3) and the
# quantitative semantics of section 2.1, eqs. (stl_pred)-(stl_until), checked against stlpy. It needs
# numpy, matplotlib, stlpy and ipywidgets (all in `make reproduce` / `make test`) and takes a few
# seconds at both fidelities (`STLREACH_FIDELITY=fast` and `paper`): nothing here depends on a grid
# or a training run. The cell below saves the figures and the maps, adds the report's rows, and
# asserts what the lesson showed.
#
# Scenario 2's geometry is ours: the paper gives only its bounds and its two roads, and we chose the
# two goals (one at the top of the vertical road, one at the right end of the horizontal road), the
# two gates (the mouth of the right arm, so $g_1$ must come before $g_2$, and a bar across the lower
# arm) and three obstacles (two leaving a 0.3 m gap on the way to $g_1$, one in the left arm);
# `scenarios.get("intersection").regions` lists their boxes.

# %%
for figure_name, name in MAPS.items():
    single, ax = plt.subplots(figsize=(4.5, 4.5))
    plotting.draw_map(scenarios.get(name), ax)
    saved = report.save_figure(single, figure_name)
    plt.close(single)
    report.add_row(NOTEBOOK, f"Fig. {figure_name[3]} (left)", "scenario map", "drawn",
                   str(saved.relative_to(report.project_root())),
                   "our geometry (the paper gives only bounds and roads)" if name == "intersection" else "")
report.save_figure(fig_trajectories, "01_robustness_trajectories")
report.add_row(NOTEBOOK, "eqs. (stl_pred)-(stl_until)", "max |rho_ours - rho_stlpy| on 3 trajectories",
               "-", f"{gap:.1e}", "stlpy 0.3.0 as reference; U checked separately (stlpy's until differs)")
assert gap <= 1e-9, gap
assert rho["satisfies"] > 0 and rho["crosses the obstacle"] < 0 and rho["leaves too early"] < 0
assert abs(waypoint_view.first_result - rho["satisfies"]) < 1e-12  # the slider's function, called directly by live
