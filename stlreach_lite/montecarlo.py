"""Fig. 1 centre's Monte Carlo: initial states inside, outside and on the boundary of a BRT, each
planned by the MILP and, where a plan exists, executed by the MPC with barriers.

The paper (section 4.2) draws 100 random initial states over scenario 1's ``T = 8`` s BRT: green
crosses where the MILP finds a plan, red where it finds none, the MPC's executed trajectories in
white with blue crosses at their final states, and reports that every state inside the BRT succeeds
and every state outside fails.

Uniform samples over the map land almost all outside a BRT that covers a few per cent of it (a
checker that always answers "infeasible" would agree with the BRT 99 % of the time), so the states
here are **stratified**: ``inside`` of them lie strictly inside (the BRT's value is negative at the
state and at every state ``cells`` grid cells away along a position axis or diagonal), ``outside``
strictly outside in the same sense, and the rest in between: within ``cells`` cells of the zero
level, where the grid's own error decides, so they are counted apart. All are drawn uniformly over
the map at the slice's velocities (rest by default) and seeded.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import milp, mpc, stl
from .scenarios import Scenario
from .tube import Tube

STRATA = ("inside", "outside", "boundary")


def stratified_states(tube: Tube, counts: dict[str, int], velocity=(0.0, 0.0), cells: float = 1.0, seed: int = 0,
                      batch: int = 4000, max_batches: int = 50) -> tuple[np.ndarray, list[str], dict[str, int]]:
    """``counts[stratum]`` states per stratum (see the module docstring): the states ``(m, 4)``, each
    one's stratum, and the shortfall per stratum where the map has fewer such states than asked
    (for example an empty BRT has no state inside)."""
    unknown = set(counts) - set(STRATA)
    if unknown:
        raise ValueError(f"unknown strata {sorted(unknown)}; use {', '.join(STRATA)}")
    lo, hi = tube.state_bounds
    spacing = np.array([a[1] - a[0] for a in tube.axes[:2]]) * cells
    rings = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]) * spacing
    rng = np.random.default_rng(seed)
    chosen: dict[str, list[np.ndarray]] = {s: [] for s in counts}
    for _ in range(max_batches):
        if all(len(chosen[s]) >= counts[s] for s in counts):
            break
        p = rng.uniform(lo[:2], hi[:2], size=(batch, 2))
        around = np.concatenate([p[None], p[None] + rings[:, None]], axis=0)  # (9, batch, 2)
        states = np.concatenate([around, np.broadcast_to(np.asarray(velocity, float), around.shape)], axis=-1)
        values = tube.value(states.reshape(-1, 4)).reshape(len(around), batch)
        stratum = np.where(np.all(values < 0, axis=0), "inside",
                           np.where(np.all(values > 0, axis=0), "outside", "boundary"))
        for s in counts:
            room = counts[s] - len(chosen[s])
            if room > 0:
                chosen[s].extend(states[0][stratum == s][:room])
    states = [x for s in counts for x in chosen[s]]
    labels = [s for s in counts for _ in chosen[s]]
    shortfall = {s: counts[s] - len(chosen[s]) for s in counts if len(chosen[s]) < counts[s]}
    return np.array(states).reshape(-1, 4), labels, shortfall


@dataclass
class Trial:
    """One initial state: its stratum and BRT value, the MILP's plan and the MPC's run (``None``
    without a plan)."""

    state: np.ndarray
    stratum: str
    value: float
    plan: milp.Plan
    run: mpc.Run | None

    @property
    def planned(self) -> bool:
        return self.plan.feasible

    @property
    def executed(self) -> bool:
        """The MPC's run satisfies the spec with no contact, checked between samples."""
        return self.run is not None and self.run.success


@dataclass
class BRTCheck:
    """The Monte Carlo of one scenario and mission time; :meth:`table` prints its confusion table."""

    scenario: Scenario
    T: float
    tube: Tube
    trials: list[Trial]
    shortfall: dict[str, int] = field(default_factory=dict)

    def confusion(self) -> dict[tuple[str, str, str], int]:
        """Counts per (BRT stratum, MILP answer, executed answer)."""
        out: dict[tuple[str, str, str], int] = {}
        for t in self.trials:
            key = (t.stratum, "plans" if t.planned else "no plan",
                   ("satisfied" if t.executed else "failed") if t.planned else "-")
            out[key] = out.get(key, 0) + 1
        return out

    def count(self, stratum: str, planned: bool | None = None, executed: bool | None = None) -> int:
        return sum(t.stratum == stratum and (planned is None or t.planned == planned)
                   and (executed is None or t.executed == executed) for t in self.trials)

    def describe(self, brief: bool = False) -> str:
        """BRT stratum x MILP x MPC execution, one row per stratum; ``brief``: one line for the report,
        the paper's two claims counted on their own strata."""
        if brief:
            return (f"inside: {self.count('inside', True, True)} of {self.count('inside')} planned and executed; "
                    f"outside: {self.count('outside', False)} of {self.count('outside')} without plan; "
                    f"boundary (within the grid's error): {self.count('boundary', True, True)} of "
                    f"{self.count('boundary')} executed")
        head = (f"{'BRT':>9} | {'states':>6} | {'MILP plans':>10} | {'no plan':>7} | {'executed, satisfied':>19}"
                " | failed")
        rows = [head, "-" * len(head)]
        for s in STRATA:
            n = self.count(s)
            if not n and s not in self.shortfall:
                continue
            rows.append(f"{s:>9} | {n:>6} | {self.count(s, True):>10} | {self.count(s, False):>7} | "
                        f"{self.count(s, True, True):>19} | {self.count(s, True, False):>6}")
        if self.shortfall:
            rows.append("fewer states than asked: " + ", ".join(f"{s} {k} short" for s, k in self.shortfall.items()))
        return "\n".join(rows)


def brt_check(sc: Scenario, spec: stl.Formula | str, tube: Tube, counts: dict[str, int], *, seed: int = 0,
              cells: float = 1.0, plan_dt: float = 1.0, mpc_dt: float = 0.1, time_limit: float = 60.0,
              progress: bool = True) -> BRTCheck:
    """Draw the stratified states of ``tube`` (the BRT of ``spec``) at rest, plan each with the MILP
    and execute each plan with the MPC with barriers (nothing moves)."""
    states, strata, shortfall = stratified_states(tube, counts, cells=cells, seed=seed)
    return check_states(sc, spec, tube, states, strata, shortfall=shortfall, plan_dt=plan_dt, mpc_dt=mpc_dt,
                        time_limit=time_limit, progress=progress)


def lattice_check(sc: Scenario, spec: stl.Formula | str, tube: Tube, velocity=(0.0, 0.0), **options) -> BRTCheck:
    """Every grid node of the BRT at ``velocity`` (inside the state bounds), planned and executed: does
    each state the grid calls feasible have a plan that the MPC carries out?"""
    lo, hi = tube.state_bounds
    gx, gy = np.meshgrid(tube.axes[0], tube.axes[1], indexing="ij")
    nodes = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, velocity[0]), np.full(gx.size, velocity[1])])
    nodes = nodes[np.all((nodes[:, :2] >= lo[:2]) & (nodes[:, :2] <= hi[:2]), axis=1)]
    inside = nodes[tube.value(nodes) < 0]
    return check_states(sc, spec, tube, inside, ["inside"] * len(inside), **options)


def check_states(sc: Scenario, spec: stl.Formula | str, tube: Tube, states: np.ndarray, strata: list[str], *,
                 shortfall: dict[str, int] | None = None, plan_dt: float = 1.0, mpc_dt: float = 0.1,
                 time_limit: float = 60.0, progress: bool = True) -> BRTCheck:
    """Plan each of ``states`` with the MILP and execute each plan with the MPC with barriers."""
    from tqdm.auto import tqdm

    spec = stl.parse(spec, sc.regions) if isinstance(spec, str) else spec
    T = spec.horizon()
    values = tube.value(states) if len(states) else np.zeros(0)
    trials = []
    for x0, stratum, value in tqdm(list(zip(states, strata, values)), desc=f"{sc.name} T = {T:g} s", unit="state",
                                   disable=not progress, leave=False):
        plan = milp.plan(sc, spec, x0=x0, dt=plan_dt, time_limit=time_limit)
        run = mpc.simulate(sc, plan, dt=mpc_dt, controller="mpc_cbf", progress=False) if plan.feasible else None
        trials.append(Trial(np.asarray(x0), stratum, float(value), plan, run))
    return BRTCheck(sc, float(T), tube, trials, shortfall or {})


def draw(ax, check: BRTCheck, velocity=(0.0, 0.0), legend: bool = True) -> None:
    """The paper's Fig. 1 centre: the BRT's value at ``velocity`` (colour, clipped to [-2, 2]; the yellow rim
    at O's edges, named in the legend, is the obstacle as the grid grows it) and zero level (black), one
    marker per stratum (o inside, x outside, + boundary), green where the MILP plans and red where it does
    not, the executed trajectories in white and blue dots at their final states; the legend (``legend``)
    below the axes, off the data."""
    from . import plotting

    cut = check.tube.slice(vx=velocity[0], vy=velocity[1])
    values = np.clip(cut.values, -2.0, 2.0)
    mesh = ax.pcolormesh(cut.x, cut.y, values, cmap="viridis", shading="auto", vmin=-2.0, vmax=2.0, zorder=0)
    ax.figure.colorbar(mesh, ax=ax, shrink=0.8, label="BRT value $h(0, x)$ (feasible < 0), clipped")
    plotting.draw_map(check.scenario, ax, labels=True)
    plotting.draw_zero_level(ax, cut, colors="k")
    for t in check.trials:
        if t.run is not None:
            ax.plot(*t.run.states[:, :2].T, color="white", lw=1.0, alpha=0.9)
            ax.plot(*t.run.states[-1, :2], ".", color="tab:blue", ms=7)
    planned = np.array([t.planned for t in check.trials], bool)
    starts = np.array([t.state for t in check.trials]).reshape(-1, 4)
    strata = np.array([t.stratum for t in check.trials])
    for stratum, marker in (("inside", "o"), ("outside", "x"), ("boundary", "+")):
        for ok, color, what in ((True, "lime", "plans"), (False, "red", "no plan")):
            where = (strata == stratum) & (planned == ok)
            if where.any():
                ax.plot(*starts[where, :2].T, marker, ls="none", color=color, ms=7, mew=2, mfc="none",
                        label=f"{stratum}: {what}")
    ax.plot([], [], color="white", lw=1.0, label="executed (MPC with barriers)")
    ax.plot([], [], ".", color="tab:blue", ms=7, label="final state")
    ax.plot([], [], "s", color=mesh.cmap(1.0), ms=8, label="yellow rim of O: O grown by the grid")
    ax.set_title(f"{check.scenario.title}, T = {check.T:g} s")
    if legend:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8, facecolor="0.8")
