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
# # 04 · HJ solving: the scenario BRTs
#
# **You will learn** what the engine solves for a whole STL mission (the *stage programme*: one
# backward HJ problem per subset of obligations still to do, each solved only over the times it is
# read), why one solve at the longest horizon holds every shorter one, how to read the resulting
# feasible sets at rest, and why a grid can miss a thin set that another method still finds.
#
# **Reproduces** the BRT zero levels (the black lines) of Fig. 1 centre (scenario 1, here at
# $T = 8, 9, 10$ s), Fig. 2 centre and right (scenario 2, $T = 10, 11$ s) and Fig. 3 right
# (scenario 3, $T = 20$ s), each on the $(p_x, p_y)$ slice at zero velocity. (Table 1 is timed in
# notebook 05, beside the network.)
#
# **Needs** jax + hj-reachability, and notebooks 02 (value functions, BRTs, the HJ equation) and
# 03 (the time-coupled multiple reach-avoid, MRA). Tubes are cached for notebooks 05-07.
#
# **Takes** under half a minute at `STLREACH_FIDELITY=fast` on 2 cores once the tubes are cached, 3-7
# minutes with an empty cache (scenario 1 on 35 x 35 x 15 x 15 grid points, scenario 2 on
# 25 x 45 x 11 x 11, scenario 3 on 35 x 25 x 13 x 13; the door puzzle's 20 s and 8 stages are the
# largest part), and most of an hour at `paper` (`reach.RESOLUTION`: 45 x 45 x 25 x 25,
# 35 x 65 x 15 x 15, 50 x 35 x 19 x 19).
#
# The dynamics are the continuous double integrator $\dot p = v$, $\dot v = u$ (the paper's
# $A = [[I, I], [0, I]]$ is stlpy's discrete model at $\Delta t = 1$; see `stlreach_lite.dynamics`).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from stlreach_lite import exercises, milp, plotting, reach, report, scenarios
from stlreach_lite.config import fidelity

NOTEBOOK = "04_hj_solving"
print("fidelity:", fidelity(), "| cores:", os.cpu_count())

# %% [markdown]
# ## What is solved: the stage programme
#
# Notebook 02 built the value function $h(t, x)$, its BRT $\{h < 0\}$ and the HJ equation that
# propagates it backward on one axis; here the engine solves the same problems in 4-D, one **stage**
# at a time. Before solving, the spec is compiled to stage problems (section 3.2.1). For scenario 1
# at $T = 10$ s:
#
# - `keep`, the invariance stage: $\Box_{[0,10]} \neg O$ must still hold once both obligations are
#   done (the complement of a minimal BRT, as in notebook 02);
# - `W{T1|T2}` and `W{goal}`: each obligation alone, what remains once the other is done (a tube is
#   named by the obligations still to do, each by its target's regions);
# - `W{T1|T2,goal}`, the BRT: one stage whose target is the `min` of its two reaches (do the dwell
#   first and end in `W{goal}`, or reach the goal first while `W{T1|T2}` still holds), since both
#   orderings share its constraint.
#
# The dwell $\Diamond_{[0,5]}(\Box_{[0,5]} T_1 \vee \Box_{[0,5]} T_2)$ ends in the next stage's tube
# at the end of the dwell, $s + 5$. Each stage is solved only over the times it is read: the
# printed `solve [a, b] s` of each line.

# %%
sc1 = scenarios.get("either_or")
print(reach.programme(sc1, sc1.spec(10)))

# %% [markdown]
# Read the lines from the bottom: the result `W{T1|T2,goal}` reads `W{goal}` where a dwell ends and
# `W{T1|T2}` at the same time $t$; both read `keep`. Nothing was solved to print this
# (`reach.programme` compiles only); `reach.feasible_set` solves the stages in this order, from
# `keep` up.


# %%
def brts(name: str, horizons):
    """The tube of each horizon, the longest solved first: the shorter ones are read from it."""
    sc = scenarios.get(name)
    tubes = {}
    for T in sorted(horizons, reverse=True):
        tube = tubes[T] = reach.feasible_set(sc, sc.spec(T))
        p = tube.provenance
        how = f"read from {p.read_from}" if p.read_from else "cached" if p.from_cache else f"{len(p.solves)} HJ solves"
        print(f"{name}, T = {T:g} s: {how}, {p.solve_seconds:.1f} s")
    return sc, dict(sorted(tubes.items()))


def draw_brts(sc, tubes, colors=("k", "tab:purple", "tab:orange"), ax=None):
    """Each tube's zero level at rest; a horizon whose set at rest is empty is said, not drawn."""
    ax = plotting.draw_map(sc, ax)
    for (T, tube), color in zip(tubes.items(), colors):
        at_rest = tube.slice(vx=0, vy=0)
        if np.any(at_rest.values < 0):
            plotting.draw_zero_level(ax, at_rest, label=f"BRT, T = {T:g} s", colors=color)
        else:
            print(f"{sc.name}, T = {T:g} s: no feasible state at rest on this grid, so no line is drawn")
    ax.legend(loc="lower right", fontsize=8)
    return ax


# %% [markdown]
# ## Scenario 1 (Fig. 1 centre): $T = 8, 9, 10$ s
#
# **One solve for three horizons.** Every window of `spec(T)` starts at 0 and ends a fixed time
# before $T$ (the dwell must start by $T - 5$, the goal be reached by $T$), and neither the dynamics
# nor the sets change with time. So what is asked at time $t$ depends only on the time left,
# $$h_T(t, x) = h_{T'}(t + T' - T, x), \qquad T' \ge T:$$
# the $T = 10$ s tube read from $t = 2$ s *is* the $T = 8$ s tube. The engine solves the longest
# horizon and reads the shorter ones from it, unless they are cached already (a test checks that a
# read tube and a solved one agree to $10^{-5}$; they differ by float rounding, about $10^{-6}$).
# The first line printed below says which.

# %%
sc1, tubes1 = brts("either_or", (8, 9, 10))
fig_brt1, ax = plt.subplots(figsize=(6, 6))
draw_brts(sc1, tubes1, ax=ax)
ax.set_title("Scenario 1: BRT at rest (Fig. 1 centre)")
plt.show()
fractions1 = {T: t.rest_fraction() for T, t in tubes1.items()}
print("feasible share of the map at rest:", {T: round(f, 4) for T, f in fractions1.items()})

# %% [markdown]
# **Reading it.** The feasible set at rest is small (the shares printed above; 0.6 % and 1.6 % of the
# map at $T = 9$ and 10 s at the fast fidelity, 1.5 % and 5.7 % at the paper's): a state must reach a
# target, stay there 5 s, and still reach the goal by $T$ at $|v| \le 1$, $|u| \le 0.5$. At
# $T = 9$ s it is a patch on $T_2$, just below the goal (dwell there, then go up); at the paper
# fidelity a thin sliver inside the goal joins it (touch the goal first, then dwell in $T_2$),
# which the fast grid is too coarse to hold. At $T = 10$ s the set is wider around $T_2$, and the
# patch around the goal is there at both fidelities: there is time for that other ordering of the
# two obligations. With $T = 8$ only states in $T_2$ qualify, and only just: the dwell must end at
# $T_2$'s top edge near full speed ($v_y \approx 1$ after accelerating over the box's 1 m height),
# leaving 0.5 s of slack for the 2.5 m to the goal. That set is thin in $v_y$ and pressed against the
# bound $|v_y| \le 1$, and the grid's conservative error can be wider than it. That error is
# typically a cell or two: `benchmarks/bench_reach.py` finds the farthest wrong state of a
# free-space reach about two cells from the true boundary with the fast fidelity's ENO2 scheme, one
# with the paper fidelity's WENO5, on the figures' plane. It is worst, 3-4 cells, where the boundary
# has a corner (notebook 02's one-axis study), as this thin set's does. On the fast grid the $T = 8$
# set at rest comes out **empty** (the line printed above the figure), where the paper draws a
# small set; the paper fidelity resolves it (0.5 % of the map at rest).
#
# How close is the paper grid? The closed form gives more than feasibility here: the *robustness*
# with which a rest state in $T_2$ meets the $T = 8$ s spec (`closed_form.dwell_then_touch_margin`,
# which tightens every constraint by $r$) is $r = 0.1$ inside $T_2$, so the true value (minus this
# robustness) is $-0.1$: small everywhere in the set, which is what "thin" means. In a one-axis
# computation along $p_y$ through $T_2$ (`tests/test_engine_convergence.py`) the engine's value stays
# above $-0.1$ (conservative) and approaches it as the grid is refined. On the full paper grid its
# values inside $T_2$ come out up to 0.04 *below* the truth, on the unsafe side: $T_2$ is only three
# grid points wide in $p_x$, narrower than WENO5's stencil, and the scheme pulls the values inside it
# down (`benchmarks/bench_convergence.py`, in the report). The sign still holds where it matters:
# with 7.4 s to go, 0.1 s short of the 7.5 s every rest state in $T_2$ needs, the paper grid calls
# none of them feasible (`benchmarks/bench_dwell_crop.py`, a crop of the map on the same grid lines).
#
# **Is the $T = 8$ set really empty?** The MILP of notebook 06 is another method, exact at its
# samples: the input is held constant over each step of $\Delta t$ (a zero-order hold, under which
# the discretised double integrator is exact), and the specification is checked at the samples
# $0, \Delta t, 2\Delta t, \dots$ only (notebook 06 adds the obstacle between them). From rest at a
# 3 x 3 lattice of points in $T_2$, with $\Delta t = 0.5$ s, it plans.

# %%
T2 = sc1.regions["T2"]
starts8 = np.array([(x, y, 0.0, 0.0) for x in np.linspace(T2.lo[0], T2.hi[0], 3)
                    for y in np.linspace(T2.lo[1], T2.hi[1], 3)])
plans8 = [milp.plan(sc1, sc1.spec(8), x0, dt=0.5) for x0 in starts8]
planned8 = [p for p in plans8 if p.feasible]
h8 = tubes1[8].value(starts8)
print(f"MILP plans from {len(planned8)} of {len(starts8)} rest states in T2 "
      f"(rho {min((p.rho for p in planned8), default=np.nan):.3f} to "
      f"{max((p.rho for p in planned8), default=np.nan):.3f}); the HJ tube's h there: "
      f"{h8.min():.3f} to {h8.max():.3f} (feasible < 0)")

# %% [markdown]
# The MILP finds plans where the fast HJ grid says "infeasible" ($h > 0$ at every lattice point):
# the true set is not empty, and the grid's error is conservative (it loses feasible states, it
# does not invent them). A finer grid, or a sampled method like this one, recovers the thin set.

# %% [markdown]
# ## Scenario 2 (Fig. 2 centre and right): $T = 10, 11$ s
#
# (Notebook 06 draws these sets again with executed trajectories over them, as the paper does: those
# are the files in `paper_figures/`.) Every window here is $[0, T]$: one solve at $T = 15$ s (Table 1's
# case, timed in notebook 05) holds both horizons of the figure, which are read from it.
#
# Our geometry (the paper gives only bounds and roads; `print(scenarios._intersection.__doc__)` lists
# what we chose): visit $g_1$,
# then $g_2$ (the gate $t_1$ closes the right arm until $g_1$), never below the gate $t_2$ before
# $g_2$, on the roads, around the obstacles.

# %%
sc2, tubes2 = brts("intersection", (10, 11, 15))
fig_brt2, axes = plt.subplots(1, 2, figsize=(8, 6))
for ax, T in zip(axes, (10, 11)):
    draw_brts(sc2, {T: tubes2[T]}, ax=ax)
    ax.set_title(f"Scenario 2, T = {T:g} s")
fig_brt2.tight_layout()
plt.show()
fractions2 = {T: tubes2[T].rest_fraction() for T in (10, 11)}
print("feasible share of the map at rest:", {T: round(f, 4) for T, f in fractions2.items()})

# %% [markdown]
# **Reading it.** The feasible states at rest fill the upper arm around $g_1$ and reach down between
# $O_1$ and $O_2$ into the crossing: from there $g_1$ can be visited and then $g_2$, through the gate
# $t_1$ (open once $g_1$ is visited), within $T$. One second more ($T = 11$, right) reaches further
# down into the crossing. States on the other arms are too far from $g_1$ to do both in time.

# %% [markdown]
# ## Scenario 3 (Fig. 3 right): $T = 20$ s
#
# Two keys, two doors, one goal: three reach obligations, so $3! = 6$ orderings; with one stage per
# subset of obligations still to do, the programme needs $2^3 - 1 = 7$ stage solves (and the keep
# stage) instead of $3! \cdot 3 = 18$. The until constraints hold until their own key is reached,
# in every stage (notebook 03). Exercises 04.1 and 04.2 read its programme.

# %%
sc3, tubes3 = brts("door_key", (20,))
fig_brt3, ax = plt.subplots(figsize=(8, 5.5))
draw_brts(sc3, tubes3, ax=ax)
ax.set_title("Scenario 3: BRT at rest, T = 20 s (Fig. 3 right)")
plt.show()
print(tubes3[20].describe())
fractions3 = {20: tubes3[20].rest_fraction()}

# %% [markdown]
# **Reading it.** The feasible rest states are two patches, one around each key, at the far left of
# the map. A door stays closed until its key is held, so every mission fetches both keys before the
# corridor through $D_2$ and $D_1$ to the goal; only from near a key do the other key (around $O_4$),
# the corridor and the goal fit into 20 s.

# %% [markdown]
# ## Exercises
#
# Each check recompiles the programme (nothing is solved): replace `...` with your answer and run
# the cell.
#
# **04.1 · The door puzzle's stage count.** Print scenario 3's programme (the cell does). How many stage
# solves does its MRA need, the keep stage not counted? Compare with the $3! \cdot 3$ of
# enumerating every ordering (notebook 03).

# %%
sc3 = scenarios.get("door_key")
print(reach.programme(sc3, sc3.spec(20)))
answer = ...  # a number
exercises.check("04.1", answer)

# %% [markdown]
# **04.2 · Who reads the keep stage?** In the same programme, which stages read `keep`'s tube? Answer a
# list of stage names, e.g. `["W{K1}", "W{K1,goal}"]`.

# %%
answer = ...  # a list of stage names of reach.programme(sc3, sc3.spec(20))
exercises.check("04.2", answer)

# %% [markdown]
# **04.3 · The horizon identity.** Scenario 2's $T = 15$ s tube is solved. At which time $t$ of it do you
# read the $T = 11$ s BRT, the set from which the $T = 11$ s mission can start? (Every window of
# scenario 2's spec is $[0, T]$.)

# %%
sc2 = scenarios.get("intersection")
print("T = 15:", sc2.spec(15), "\nT = 11:", sc2.spec(11))
answer = ...  # a time in seconds
exercises.check("04.3", answer)

# %% [markdown]
# **04.4 · Solved over half the horizon.** In scenario 1's programme at $T = 10$ s, which stages are solved
# over $[5, 10]$ s only? Then say to yourself why no value of theirs before 5 s is ever read.

# %%
sc1 = scenarios.get("either_or")
print(reach.programme(sc1, sc1.spec(10)))
answer = ...  # a list of stage names
exercises.check("04.4", answer)

# %% [markdown]
# ## Summary
#
# - A spec with several reach obligations compiles to a **stage programme**: one backward HJ problem
#   per subset of obligations still to do ($2^n - 1$ stages, not $n! \cdot n$), plus the keep stage
#   of the invariants, which the last reaches end in.
# - Each stage is solved only over the times it is read: a dwell's next stage from the dwell's
#   earliest end, the result from 0.
# - For an end-anchored spec (every window $[0, T - c]$), $h_T(t, x) = h_{T'}(t + T' - T, x)$: one
#   solve at the longest horizon answers every shorter one.
# - The grid's error is conservative: a thin set (scenario 1 at $T = 8$ s at the fast fidelity) can
#   vanish on a coarse grid, while a sampled planner (the MILP) still finds plans there.
#
# ## Further reading
#
# - Chen, Tam, Livingston, Pavone (2018), *Signal temporal logic meets reachability* (WAFR): the STL
#   to BRT correspondence and the reach-avoid stages these programmes are made of.
# - Bansal, Chen, Herbert, Tomlin (2017), *Hamilton-Jacobi reachability: a brief overview and recent
#   advances*: the HJ-VI, maximal and minimal BRTs, and why grids scale exponentially with the state.
# - Mitchell (2007), *A toolbox of level set methods*: the numerical schemes (ENO, WENO) behind
#   hj-reachability's solves and their dissipation.
# - Osher & Fedkiw (2003), *Level set methods and dynamic implicit surfaces*: the textbook on the
#   schemes and on why a coarse grid smears a thin set.
# - Bansal & Tomlin (2021), *DeepReach*: learning the value function instead of gridding it, the
#   idea notebook 05 builds on.

# %% [markdown]
# ## Reproduce the paper
#
# The figure of scenario 1 is saved, and the share of the map at rest of each drawn set is reported
# (the paper draws them without a number). The BRT figures of scenarios 2 and 3
# (`fig2_center_right_brt`, `fig3_right_brt`) are saved by notebook 06, which draws these same sets
# with executed trajectories over them, as the paper does; this notebook's `fig_brt2` and `fig_brt3`
# are shown only. Table 1's baseline row (hj-reachability for scenario 1 at
# $T = 10$ s and scenario 2 at $T = 15$ s) is reported by notebook 05, beside the network that answers
# the same queries.

# %%
report.save_figure(fig_brt1, "fig1_center_brt")
for fractions, item in ((fractions1, "Fig. 1 centre"), (fractions2, "Fig. 2"), (fractions3, "Fig. 3 right")):
    for T, share in fractions.items():
        report.add_row(NOTEBOOK, item, f"BRT at rest, T = {T:g} s: share of the map", "drawn (no number)",
                       f"{share:.3f}",
                       "time-coupled MRA, the paper's step 2 (the time-invariant variant is larger: notebook 03)")
assert planned8, "the MILP found no T = 8 plan from T2"  # the claim above: the true set is not empty
if fractions1[8] == 0:
    report.add_row(NOTEBOOK, "Fig. 1 centre", "BRT at rest, T = 8 s", "non-empty (drawn)", "empty",
                   f"grid {tubes1[8].provenance.grid.describe()}: the true set is thin (the dwell ends near "
                   f"|v| = 1 at T2's edge) and the grid's conservative error "
                   f"({tubes1[8].provenance.accuracy} scheme) is wider; "
                   f"the MILP (dt = 0.5 s) plans "
                   f"from {len(planned8)} of {len(starts8)} rest states in T2 (rho up to "
                   f"{max(p.rho for p in planned8):.2f}), so the true set is not empty")
all_fractions = [fractions1[9], fractions1[10], *fractions2.values(), *fractions3.values()]
assert all(0 < f < 1 for f in all_fractions), all_fractions  # non-empty and smaller than the map
assert fractions1[8] < 1
# grows with T (for horizons read from one tube: the value can only fall as the time left grows)
assert fractions1[8] <= fractions1[9] <= fractions1[10] and fractions2[10] <= fractions2[11]
for tubes in (tubes1, tubes2):
    Ts = sorted(tubes)
    for small, large in zip(Ts, Ts[1:]):
        inside_small = tubes[small].values[0] < 0
        inside_large = tubes[large].values[0] < 0
        assert np.mean(inside_small & ~inside_large) < 0.001  # a longer mission keeps every feasible state
print("reproduction checks passed")
