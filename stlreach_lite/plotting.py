"""Scenario maps and trajectories in the paper's colours (targets blue, goal green, obstacles red)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from .scenarios import Scenario

ROLE_STYLE = {
    "target": {"color": "tab:blue", "alpha": 0.55},
    "key": {"color": "tab:blue", "alpha": 0.55},
    "goal": {"color": "tab:green", "alpha": 0.6},
    "obstacle": {"color": "tab:red", "alpha": 0.6},
    "door": {"color": "saddlebrown", "alpha": 0.55},
    "gate": {"color": "gold", "alpha": 0.7},
    "road": {"color": "0.85", "alpha": 1.0},
}

# roads first so that everything else is drawn on top of them
_DRAW_ORDER = ("road", "gate", "door", "obstacle", "target", "key", "goal")


def draw_map(sc: Scenario, ax=None, labels: bool = True, label_size: float = 8, label_at: str = "center"):
    """Draw the scenario's regions over its position bounds and return the axes (``label_size``: the
    region names' font size, larger for a small map with few regions; ``label_at``: ``"center"`` or
    ``"upper left"``, the box's corner, where paths drawn through the boxes' centres leave it legible)."""
    if label_at not in ("center", "upper left"):
        raise ValueError(f"label_at is 'center' or 'upper left', not {label_at!r}")
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5 * _aspect(sc)))
    for role in _DRAW_ORDER:
        for name, box in sc.regions.items():
            if sc.roles[name] != role:
                continue
            xmin, xmax, ymin, ymax = box.extent
            ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, lw=0.8,
                                   ec="0.3" if role != "road" else "none", **ROLE_STYLE[role]))
            if labels and role != "road" and label_at == "center":
                ax.annotate(name, box.center, ha="center", va="center", fontsize=label_size)
            elif labels and role != "road":
                ax.annotate(name, (xmin, ymax), xytext=(2, -2), textcoords="offset points", ha="left", va="top",
                            fontsize=label_size)
    _map_frame(ax, sc, sc.title)
    return ax


def _map_frame(ax, sc: Scenario, title: str) -> None:
    """The ``(p_x, p_y)`` axes of a map: the scenario's position bounds, equal aspect, labels, title."""
    xmin, xmax, ymin, ymax = sc.position_bounds
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("$p_x$ [m]")
    ax.set_ylabel("$p_y$ [m]")
    ax.set_title(title)


def _aspect(sc: Scenario) -> float:
    xmin, xmax, ymin, ymax = sc.position_bounds
    return min(2.0, max(0.5, (ymax - ymin) / (xmax - xmin)))


def draw_trajectory(ax, signal, label: str | None = None, **style):
    """Draw the ``(p_x, p_y)`` path of a signal with its start (circle) and end (cross)."""
    line, = ax.plot(signal[:, 0], signal[:, 1], lw=1.8, label=label, **style)
    ax.plot(signal[0, 0], signal[0, 1], "o", color=line.get_color(), ms=5)
    ax.plot(signal[-1, 0], signal[-1, 1], "x", color=line.get_color(), ms=7, mew=2)
    return line


def draw_plan(ax, plan, **style):
    """A MILP plan's continuous path (its inputs held between samples, 20 points per sample), its samples
    (dots) and its start (circle); returns the path's line."""
    path = plan.path(np.linspace(0, plan.times[-1], 20 * len(plan.inputs) + 1))
    line, = ax.plot(*path[:, :2].T, lw=1.6, **style)
    ax.plot(*plan.states[:, :2].T, ".", color=line.get_color(), ms=5)
    ax.plot(*plan.states[0, :2], "o", color=line.get_color(), ms=6)
    return line


def draw_zero_level(ax, tube_slice, label: str | None = None, fill: bool = False, **style):
    """The BRT boundary ``h = 0`` of a :class:`~stlreach_lite.reach.TubeSlice` (feasible inside)."""
    style = {"colors": "k", "linewidths": 1.5, **style}
    if fill:
        ax.contourf(tube_slice.x, tube_slice.y, tube_slice.values, levels=[-1e9, 0], colors=[style["colors"]],
                    alpha=0.15)
    contour = ax.contour(tube_slice.x, tube_slice.y, tube_slice.values, levels=[0], **style)
    if label is not None:
        ax.plot([], [], color=style["colors"], ls=style.get("linestyles", "-"), label=label)
    return contour


def draw_moving_region(ax, box, offsets, every: int = 10, color: str = "tab:red"):
    """A moving box: filled where it ends, dashed outlines along the way (every ``every`` samples)."""
    xmin, xmax, ymin, ymax = box.extent
    w, h = xmax - xmin, ymax - ymin
    for dx, dy in offsets[::every]:
        ax.add_patch(Rectangle((xmin + dx, ymin + dy), w, h, fill=False, ls="--", lw=0.7, ec=color, alpha=0.5))
    dx, dy = offsets[-1]
    ax.add_patch(Rectangle((xmin + dx, ymin + dy), w, h, color=color, alpha=0.35, lw=0))
    if np.any(offsets[-1] != offsets[0]):
        c = box.center
        ax.annotate("", c + offsets[-1], c + offsets[0], arrowprops={"arrowstyle": "->", "color": color})


VERDICT_COLORS = {"certified": "darkgreen", "feasible": "yellowgreen", "infeasible": "orange",
                  "certified infeasible": "darkred"}


#: how :func:`draw_runtime_case` draws each kind of run: controller -> (label, colour, line style)
RUN_STYLES = {"open_loop": ("MILP plan, open loop", "k", "--"), "mpc": ("MPC, no barrier", "tab:orange", "-"),
              "mpc_cbf": ("MPC with barriers", "tab:blue", "-")}
#: where a run had to recover or replan, and how (the first word of its event): the marker drawn there
RECOVERY_MARKERS = {"relaxed": "o", "shifted": "s", "escape": "^", "braking": "x", "replanned": "D",
                    "replan failed": "X"}


def draw_runtime_case(sc: Scenario, runs: dict, obstacle: str, title: str = "", axes=None):
    """Closed-loop runs (:class:`stlreach_lite.mpc.Run`, keyed by controller or by a label whose first
    word is one) over the map with ``obstacle``'s motion (left), and each run's clearance to it against
    time (right): a red star where a run first touches it, a marker where it recovered or replanned,
    dotted the MILP's new plans. Returns the figure."""
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1, 1.2]})
    ax, ax_c = axes
    draw_map(sc, ax, labels=True)
    first = next(iter(runs.values()))
    draw_moving_region(ax, sc.regions[obstacle], first.obstacle_offsets[obstacle])
    for key, run in runs.items():
        label, color, ls = RUN_STYLES.get(run.controller, (key, None, "-"))
        label = key if key not in RUN_STYLES else label
        line = draw_trajectory(ax, run.states, color=color, ls=ls, label=f"{label}: rho {run.rho:+.2f}")
        hit = np.flatnonzero(run.clearance <= 0)
        if hit.size:
            ax.plot(*run.states[hit[0], :2], "*", color="red", ms=14, mec="k")
        for kind, marker in RECOVERY_MARKERS.items():
            at = [int(round(t / run.dt)) for t, text in run.events if text.startswith(kind)]
            if at:
                ax.plot(*run.states[at, :2].T, marker, color="k", ms=6, mfc="none", label=f"{kind} ({len(at)}x)")
        for _, new_plan in run.replans:
            if new_plan.feasible:
                ax.plot(*new_plan.states[:, :2].T, ":", color=line.get_color(), lw=1.2)
        ax_c.plot(run.times[:-1], run.clearance, color=line.get_color(), label=label)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title)
    ax_c.axhline(0, color="red", lw=1)
    ax_c.set_xlabel("t [s]")
    ax_c.set_ylabel(f"clearance to {obstacle} [m] ($L_\\infty$)")
    ax_c.legend(fontsize=8)
    ax.figure.tight_layout()
    return ax.figure


def draw_runs_over_set(ax, sc: Scenario, tube, runs: dict, title: str = ""):
    """Closed-loop runs (:class:`stlreach_lite.mpc.Run` by controller, drawn in :data:`RUN_STYLES`) over the
    map and the BRT at rest of ``tube`` (shaded inside its zero level): the paper's Figs. 2 and 3 right.
    Each run's label gives its robustness and continuous clearance. Returns the axes."""
    draw_map(sc, ax, labels=False)
    draw_zero_level(ax, tube.slice(vx=0, vy=0), label=f"BRT at rest, T = {tube.times[-1]:g} s", fill=True)
    for controller, run in runs.items():
        label, color, ls = RUN_STYLES[controller]
        draw_trajectory(ax, run.states, color=color, ls=ls,
                        label=f"{label}: rho {run.rho:+.3f}, clearance {run.min_clearance:+.2f} m")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(title)
    return ax


def draw_greedy_runs(ax, runs: dict, title: str = ""):
    """Greedy one-step barrier runs (:func:`stlreach_lite.barriers.greedy_approach`, keyed by gamma): the
    smoothed distance h to the obstacle (``run.distances``, :func:`stlreach_lite.barriers.barrier`, zero a
    margin off the face) against time, a cross at each step with no admissible input, and h = 0 (red), all
    in the legend. Returns the axes."""
    for (gamma, run), color in zip(runs.items(), ("tab:blue", "tab:orange", "tab:green", "tab:purple")):
        ax.plot(run.times, run.distances, color=color, label=f"gamma = {gamma}")
        ax.plot(run.times[run.stuck], run.distances[run.stuck], "x", color=color, ms=8, mew=2)
    ax.plot([], [], "x", color="0.3", ms=8, mew=2, label="no admissible input: full brake")
    ax.axhline(0, color="tab:red", lw=1, label="h = 0")
    ax.set(xlabel="t [s]", title=title)
    ax.legend(loc="upper right", fontsize=8)
    return ax


def draw_timeline(ax, timeline, title: str | None = None):
    """A :class:`~stlreach_lite.monitor.Timeline`: the monitor's value against time (feasible below 0,
    certified below the dashed margin, certified infeasible above the dotted one), coloured by verdict,
    with the phases named along the top, the share certified in the title and the first alarm marked."""
    t, values = timeline.times, np.clip(timeline.values, -2, 2)
    for verdict, color in VERDICT_COLORS.items():
        where = np.array([v == verdict for v in timeline.verdicts])
        ax.scatter(t[where], values[where], s=8, color=color, label=f"{verdict} ({where.sum()})")
    ax.step(t, -timeline.margins, where="mid", color="k", ls="--", lw=0.8, label="safe margin $-\\delta(t)$")
    finite = np.isfinite(timeline.unsafe_margins)
    if finite.any():
        ax.step(t, np.where(finite, timeline.unsafe_margins, np.nan), where="mid", color="darkred", ls=":", lw=0.8,
                label="alarm threshold $\\delta_u(t) + e_\\Delta$")
    ax.axhline(0, color="0.4", lw=0.8)
    changes = [0] + [k for k in range(1, len(t)) if timeline.phases[k] != timeline.phases[k - 1]]
    for k in changes:
        ax.axvline(t[k], color="0.7", lw=0.6)
    rows = _phase_labels(ax, [(t[k], timeline.phases[k]) for k in changes], t[-1] if len(t) else 1.0)
    first = timeline.first_infeasible
    if first is not None:
        ax.axvline(first, color="tab:orange", lw=1.2)
        ax.annotate(f"first sample not shown feasible: {first:.1f} s", (first, 0.04),
                    xycoords=("data", "axes fraction"),
                    xytext=(14, 0), textcoords="offset points", color="tab:orange", fontsize=8, va="bottom",
                    bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
    alarm = timeline.first_alarm
    if alarm is not None:
        ax.axvline(alarm, color="darkred", lw=1.8)
        ax.annotate(f"alarm at {alarm:.1f} s", (alarm, 0.9), xycoords=("data", "axes fraction"),
                    xytext=(14, 0), textcoords="offset points", color="darkred", fontsize=8, va="bottom",
                    bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
    ax.set_xlabel("t [s]")
    ax.set_ylabel("value of what remains [m]\n(clipped at $\\pm 2$)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)  # beside: covers nothing
    share = float(np.mean(timeline.certified)) if len(t) else 0.0
    ax.set_title(f"{title + chr(10) if title else ''}certified feasible at {share:.0%} of {len(t)} samples",
                 pad=4 + 10 * rows)  # above the phase labels
    return ax


def _phase_labels(ax, starts: list[tuple[float, str]], end: float, fontsize: float = 7) -> int:
    """The phases' names in a band above the axes, each from the time it starts (on its grey line),
    level, in as many rows as keep neighbours apart (no label over the dots); returns the rows used."""
    width_pt = ax.get_position().width * ax.figure.get_figwidth() * 72  # the axes' width in points
    t0 = starts[0][0] if starts else 0.0
    per_pt = max(end - t0, 1e-9) / max(width_pt, 1.0)  # seconds per point along the time axis
    row_ends: list[float] = []
    for start, name in starts:
        extent = (0.62 * fontsize * len(name) + 6) * per_pt  # a generous estimate of the label's width
        row = next((r for r, free in enumerate(row_ends) if start >= free), len(row_ends))
        if row == len(row_ends):
            row_ends.append(0.0)
        row_ends[row] = start + extent
        ax.annotate(name, (start, 1.0), xycoords=("data", "axes fraction"), xytext=(2, 2 + 10 * row),
                    textcoords="offset points", fontsize=fontsize, va="bottom", ha="left", annotation_clip=False)
    return len(row_ends)


# lesson figures: the course's map, a predicate's robustness over the plane, the MRA lattice -------

#: the layered architecture of the paper, as boxes: key -> (centre x, centre y, width, height, text,
#: colour); the last line of each text names the notebooks that teach it
_ARCHITECTURE = {
    "spec": (1.6, 3.0, 2.9, 1.45, "STL specification $\\varphi$\ntext syntax, robustness $\\rho$\nnotebook 01", "0.9"),
    "brt": (6.0, 3.0, 3.9, 1.45, "BRT verification\nHJ tube or DeepSTLReach network:\nis $\\varphi$ feasible "
                                  "from $x_0$?\nnotebooks 02-05 · 06 network", "#cfe2f3"),
    "milp": (10.4, 3.0, 2.9, 1.45, "MILP global plan\nwaypoints that satisfy $\\varphi$\nnotebook 07", "#d9ead3"),
    "mpc": (14.35, 3.0, 3.0, 1.45, "MPC with barrier\nconstraints (local, 10 Hz)\nnotebook 08", "#fff2cc"),
    "plant": (18.3, 3.0, 2.9, 1.45, "plant\ndouble integrator\n$x = (p, v)$", "0.9"),
    "env": (14.35, 5.5, 3.0, 1.0, "environment\nmoving obstacle", "#f4cccc"),
    "monitor": (10.4, 0.6, 3.4, 1.0, "runtime monitor: the network's\nvalue of what remains at $x$\nnotebook 09",
                "#fff2cc"),
}


def draw_architecture(ax=None):
    """The layered control architecture of the paper as a block diagram, each block labelled with the
    notebooks that teach it: the STL spec is verified on a backward reachable tube (HJ or the
    DeepSTLReach network), a MILP plans globally, an MPC with control-barrier constraints tracks the
    plan at 10 Hz around the moving obstacle, and a runtime monitor evaluates the network on the
    plant's state."""
    from matplotlib.patches import FancyBboxPatch

    if ax is None:
        _, ax = plt.subplots(figsize=(14, 4.2))
    for x, y, w, h, text, colour in _ARCHITECTURE.values():
        ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.05", fc=colour,
                                    ec="0.3", lw=1.0))
        ax.text(x, y, text, ha="center", va="center", fontsize=8)

    def edge(key, side):
        x, y, w, h = _ARCHITECTURE[key][:4]
        return {"left": (x - w / 2 - 0.08, y), "right": (x + w / 2 + 0.08, y), "top": (x, y + h / 2 + 0.08),
                "bottom": (x, y - h / 2 - 0.08)}[side]

    def arrow(start, end, label="", rad=0.0, at=None):
        ax.annotate("", end, start, arrowprops={"arrowstyle": "-|>", "color": "0.2", "lw": 1.2,
                                                "connectionstyle": f"arc3,rad={rad}"})
        if label:
            x, y = at or ((start[0] + end[0]) / 2, (start[1] + end[1]) / 2 + 0.12)
            ax.text(x, y, label, ha="center", va="bottom", fontsize=8, color="0.2")

    for a, b, label in (("spec", "brt", "$\\varphi$"), ("brt", "milp", "feasible"), ("milp", "mpc", "reference"),
                        ("mpc", "plant", "$u$")):
        arrow(edge(a, "right"), edge(b, "left"), label)
    arrow(edge("env", "bottom"), edge("mpc", "top"), "obstacle", at=(15.05, 4.2))
    x_plant, y_plant, w_plant, h_plant = _ARCHITECTURE["plant"][:4]
    arrow((x_plant - 0.4, y_plant - h_plant / 2 - 0.08), (14.8, 3.0 - 1.45 / 2 - 0.08), "state $x$", rad=-0.5,
          at=(16.5, 1.75))
    arrow((x_plant + 0.4, y_plant - h_plant / 2 - 0.08), edge("monitor", "right"), rad=-0.3)
    arrow(edge("brt", "bottom"), edge("monitor", "left"), "network", rad=0.3, at=(6.9, 1.0))
    ax.set_xlim(-0.1, 20.0)
    ax.set_ylim(-0.1, 6.1)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("The layered architecture: verify, plan globally, track locally, monitor")
    return ax


def robustness_map(sc: Scenario, formula, points: int = 201):
    r"""``(xs, ys, rho)``: the robustness :math:`\rho(x, 0, \phi)` of a formula without temporal
    operators (a predicate such as ``"T1"`` or ``"!O"``, or a boolean combination of them) for a state
    ``x = (p_x, p_y, 0, 0)`` held still at each point of a ``points`` by ``points`` grid over the
    scenario's position bounds; ``rho[j, i]`` belongs to ``(xs[i], ys[j])``.

    Such a formula reads only the current sample, so :func:`stl.robustness_trace` over a "signal"
    that visits the grid points one per sample gives every point's value at once. For a box,
    :math:`\rho` is a signed distance: the distance to the nearest face inside, minus the distance
    (L-infinity) to the box outside."""
    from . import stl

    formula = stl.parse(formula, sc.regions) if isinstance(formula, str) else formula
    if stl.is_temporal(formula):
        raise ValueError(f"{formula} has temporal operators: its robustness depends on a whole path, not a point")
    xmin, xmax, ymin, ymax = sc.position_bounds
    xs, ys = np.linspace(xmin, xmax, points), np.linspace(ymin, ymax, points)
    px, py = np.meshgrid(xs, ys)
    states = np.zeros((px.size, max(sc.state_dim, 2, formula.state_dim())))
    states[:, 0], states[:, 1] = px.ravel(), py.ravel()
    rho = stl.robustness_trace(formula, states, 1.0).reshape(px.shape)
    return xs, ys, rho


def draw_robustness_map(sc: Scenario, formula, ax=None, points: int = 201, limit: float | None = None,
                        colorbar: bool = True):
    """The robustness of a predicate over the plane (:func:`robustness_map`) as a heat map, blue where
    it holds and red where it fails, white at 0, with the zero level (the region's boundary) in black
    and the scenario's regions outlined. ``limit`` clips the colour scale at ``+/- limit``."""
    from matplotlib.colors import TwoSlopeNorm

    from . import stl

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5 * _aspect(sc)))
    text = str(stl.parse(formula, sc.regions) if isinstance(formula, str) else formula)
    xs, ys, rho = robustness_map(sc, formula, points)
    limit = limit or float(np.abs(rho).max())
    image = ax.pcolormesh(xs, ys, np.clip(rho, -limit, limit), cmap="RdBu", shading="auto",
                          norm=TwoSlopeNorm(0.0, -limit, limit))
    ax.contour(xs, ys, rho, levels=[0], colors="k", linewidths=1.5)
    for name, box in sc.regions.items():
        (x0, y0), (x1, y1) = box.lo, box.hi
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="0.35", lw=0.7, ls=":"))
        ax.annotate(name, box.center, ha="center", va="center", fontsize=8)
    if colorbar:
        ax.figure.colorbar(image, ax=ax, shrink=0.85, label="$\\rho$ (state held still)")
    _map_frame(ax, sc, f"$\\rho$ of  {text}")
    return ax


_OBLIGATION_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink")


def draw_mra_lattice(n: int = 3, ax=None, names=None):
    r"""The lattice of pending-obligation subsets of multiple reach-avoid with ``n`` obligations, read
    from :func:`stlreach_lite.mra.schedule`: a node per subset :math:`S` of obligations still to do (its
    tube :math:`W_S`; the empty set is ``keep``), rows by :math:`|S|`, an edge :math:`S \to S
    \setminus \{i\}` per obligation :math:`i \in S` ("reach :math:`i` first, then end in
    :math:`W_{S \setminus i}`"), coloured by :math:`i`. Each scheme's stage solves are counted on it:
    one per node (one stage per subset, :math:`2^n - 1`), one per edge (one per obligation and subset,
    :math:`n 2^{n-1}`), one per edge of every top-to-bottom path (full enumeration, :math:`n!\, n`).
    ``names`` labels the obligations (default ``o1 .. on``)."""
    import math

    from . import mra

    names = list(names) if names is not None else [f"o{i + 1}" for i in range(n)]
    if len(names) != n:
        raise ValueError(f"need {n} names, got {len(names)}")
    per_subset = mra.schedule(n, one_per_subset=True, labels=names)
    per_edge = mra.schedule(n).stage_solves
    enumeration = mra.schedule(n, share_suffixes=False).stage_solves
    stages = [s for s in per_subset.steps if isinstance(s, mra.PlannedStage)]
    rows: dict[int, list] = {}
    for stage in stages:
        rows.setdefault(len(stage.pending), []).append(stage)
    if ax is None:
        _, ax = plt.subplots(figsize=(max(6.0, 2.2 * math.comb(n, n // 2) + 3.5), 1.5 * (n + 1) + 0.5))
    position = {"keep": (0.0, 0.0)}
    for size, members in rows.items():
        members.sort(key=lambda s: sorted(s.pending))
        for k, stage in enumerate(members):
            position[stage.name] = ((k - (len(members) - 1) / 2) * 2.2, float(size))
    labelled = set()
    for stage in stages:
        x0, y0 = position[stage.name]
        for reach in stage.reaches:
            x1, y1 = position[reach.then]
            colour = _OBLIGATION_COLOURS[reach.obligation % len(_OBLIGATION_COLOURS)]
            label = None if reach.obligation in labelled else f"reach {names[reach.obligation]} first"
            labelled.add(reach.obligation)
            ax.plot([x0, x1], [y0 - 0.18, y1 + 0.18], color=colour, lw=1.6, label=label, zorder=1)
            ax.annotate("", (x1, y1 + 0.18), (x0 + 0.85 * (x1 - x0), y0 - 0.18 + 0.85 * (y1 - y0 + 0.36)),
                        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.6})
    for name, (x, y) in position.items():
        todo = "nothing: keep" if name == "keep" else "to do: " + ", ".join(
            names[i] for i in sorted(next(s.pending for s in stages if s.name == name)))
        title = "$W_\\emptyset$" if name == "keep" else name
        ax.text(x, y, f"{title}\n{todo}", ha="center", va="center",
                fontsize=8.5, zorder=2, bbox={"boxstyle": "round", "fc": "white", "ec": "0.3"})
    ax.text(0.99, 0.02,
            f"stage solves for n = {n}:\none stage per subset (nodes): $2^n - 1$ = {per_subset.stage_solves}\n"
            f"one per obligation and subset (edges): $n\\,2^{{n-1}}$ = {per_edge}\n"
            f"full enumeration ({math.factorial(n)} top-to-bottom paths of {n} edges): $n!\\,n$ = {enumeration}\n"
            "keep ($W_\\emptyset$, the G constraints) is one more solve in every scheme",
            transform=ax.transAxes, ha="right", va="bottom", multialignment="left", fontsize=8,
            bbox={"boxstyle": "round", "fc": "0.96", "ec": "0.6"})
    xs = [p[0] for p in position.values()]
    ax.set_xlim(min(xs) - 1.4, max(xs) + 4.0)
    ax.set_ylim(-0.6, n + 0.6)
    ax.set_yticks(range(n + 1), [f"|S| = {k}" for k in range(n + 1)])
    ax.set_xticks([])
    for side in ("top", "right", "bottom"):
        ax.spines[side].set_visible(False)
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.set_title(f"MRA with {n} obligations: the tubes $W_S$ of the obligations $S$ still to do")
    return ax


def draw_brts(sc: Scenario, tubes: dict, ax=None, colors=("k", "tab:purple", "tab:orange"), label_size: float = 8):
    """Each tube's BRT zero level at rest (``v = 0``) over the scenario's map, one colour per horizon
    (``tubes``: horizon in s -> :class:`~stlreach_lite.tube.Tube`). A horizon whose set at rest is empty
    on the tube's grid gets a legend entry that says so instead of a line. The legend sits below the map."""
    ax = draw_map(sc, ax, label_size=label_size)
    for (T, tube), color in zip(tubes.items(), colors):
        at_rest = tube.slice(vx=0, vy=0)
        if np.any(at_rest.values < 0):
            draw_zero_level(ax, at_rest, label=f"BRT, T = {T:g} s", colors=color)
        else:
            ax.plot([], [], color=color, ls=":", label=f"T = {T:g} s: none at rest on this grid")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=min(3, len(tubes)), fontsize=8, frameon=False)
    return ax


def draw_refinement(study):
    """A grid-refinement study (:class:`~stlreach_lite.convergence.AxisRefinement`). Left: the value at
    rest at each level beside the closed form's truth. Right: the largest error against the cell on
    log-log axes, with lines of slope 1/2 and 1 through the coarsest level. Returns the figure."""
    from .convergence import axis_truth

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4))
    heights = np.union1d(study.levels[0].heights, [4.5, 4.6, 5.4, 5.5])  # the truth's kinks among them
    left.axvspan(4.5, 5.5, color="tab:green", alpha=0.08)
    left.axhline(0, color="0.6", lw=0.8)
    left.text(5.0, 0.006, "above 0: infeasible", ha="center", va="bottom", fontsize=9, color="0.35")
    left.plot(heights, axis_truth(heights), "k--", lw=1.5, label="truth (closed form)")
    for level, color in zip(study.levels, plt.cm.viridis(np.linspace(0.15, 0.8, len(study.levels)))):
        n, m = level.points
        left.plot(level.heights, level.values, "o-", color=color, ms=4, label=f"{n} x {m} cells")
    left.set(xlabel="$p_y$ at rest (m); $T_2$ is 4.5 to 5.5 m", ylabel="value with 8 s to go (m)",
             title="The value at rest, approaching from above")
    left.legend(loc="upper left", bbox_to_anchor=(0.0, -0.2), ncol=2, fontsize=9, frameon=False)
    cells, worst = study.cell_sizes, study.worst_errors
    right.loglog(cells, worst, "o-", color="tab:blue", lw=2,
                 label=f"largest value - truth over the {len(study.levels[0].heights)} heights")
    guide = np.array([cells.min() * 0.9, cells.max() * 1.05])
    for order, style in ((0.5, ":"), (1.0, "-.")):
        line = worst[0] * (guide / cells[0]) ** order
        right.loglog(guide, line, style, color="0.35", lw=1.2)
        right.annotate(f"slope {order:g}", (guide[0], line[0]), textcoords="offset points", xytext=(-6, 0),
                       ha="right", va="center", fontsize=9, color="0.25")
    right.set_xlim(guide[0] / 1.7, guide[1] * 1.1)
    right.set_xticks(cells, [f"{c:.2f}\n({lv.points[0]} cells)" for c, lv in zip(cells, study.levels)])
    right.set_yticks([0.02, 0.04, 0.06, 0.1], ["0.02", "0.04", "0.06", "0.1"])
    right.minorticks_off()
    right.set(xlabel="$p_y$ cell $\\Delta$ (m)", ylabel="value - truth (m)", title="The error against the cell")
    right.legend(loc="upper left", bbox_to_anchor=(0.0, -0.2), fontsize=9, frameon=False)
    fig.tight_layout()
    return fig


def draw_learned_brt(ax, sc: Scenario, hj_slice, net_slice, title: str, hj_label: str = "HJ",
                     net_label: str = "network", net_style: dict | None = None, false_safe=None,
                     legend_below: bool = False):
    """A learned BRT against an HJ tube on one ``(p_x, p_y)`` slice (both :class:`~stlreach_lite.reach.TubeSlice`):
    the map, the tube's zero level in blue and the network's (red, dashed, unless ``net_style`` says
    otherwise). ``false_safe``, a boolean mask on ``net_slice``'s points, marks in black where the network
    says feasible ($\\tilde h_\\theta < 0$) and the tube does not. The legend sits in the lower right, or
    below the map with ``legend_below`` (where the sets reach that corner). Returns the axes."""
    draw_map(sc, ax, labels=True)
    draw_zero_level(ax, hj_slice, colors="tab:blue", label=hj_label)
    draw_zero_level(ax, net_slice, label=net_label, **(net_style or {"colors": "tab:red", "linestyles": "--"}))
    if false_safe is not None:
        gx, gy = np.meshgrid(net_slice.x, net_slice.y)
        ax.plot(gx[false_safe], gy[false_safe], ".", color="k", ms=2,
                label=f"false-safe ({false_safe.sum()} of {false_safe.size})")
    if legend_below:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8)  # below the map: covers nothing
    else:
        ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title)
    return ax


def draw_training_curves(axes, histories: dict):
    """Training curves, one panel per network (``histories``: panel title -> a training history with
    ``step``, ``loss``, ``mse`` and ``penalty``): the batch loss of eq. (loss_function) and its two terms,
    the penalty term before $\\lambda$, on a log scale."""
    for ax, (title, history) in zip(axes, histories.items()):
        ax.semilogy(history["step"], history["loss"], label="loss")
        ax.semilogy(history["step"], history["mse"], label="MSE", ls="--")
        ax.semilogy(history["step"], np.maximum(history["penalty"], 1e-8), label="penalty term (before lambda)",
                    ls=":")
        ax.set(title=title, xlabel="training step", ylabel="batch loss and its terms (log scale)")
        ax.legend(fontsize=8)
    return axes


def draw_calibration_tail(ax, calibration_bin: dict, k: int, ranks: int = 30):
    """One time bin's calibration (an entry of ``calibration_tail()["bins"]``): the largest errors of each
    side by rank, $e = -\\tilde h_\\theta$ at the infeasible samples (safe margin, blue) and
    $e = \\tilde h_\\theta$ at the feasible ones (unsafe margin, red). The ``k`` largest, the violations
    allowed, are filled, the rest open; each margin, the (k+1)-th largest error, is dashed."""
    rank = np.arange(1, ranks + 1)
    for side, color, name in (("safe", "tab:blue", "$e = -h_\\theta$ at infeasible samples"),
                              ("unsafe", "tab:red", "$e = h_\\theta$ at feasible samples")):
        errors = (-1 if side == "safe" else 1) * np.asarray(calibration_bin["h_theta"][side][:ranks])
        margin = calibration_bin["margin"][side]
        ax.plot(rank[:k], errors[:k], "o", color=color, ms=4, label=f"{name}: margin {margin:.3f}")
        ax.plot(rank[k:], errors[k:], "o", color=color, ms=4, mfc="white")
        ax.axhline(margin, color=color, lw=0.8, ls="--")
    ax.axvline(k + 0.5, color="0.4", lw=1)
    between = (calibration_bin["margin"]["safe"] + calibration_bin["margin"]["unsafe"]) / 2  # clear of both sides
    for x, text, align in ((k + 0.2, f"filled: the {k} largest,\ndiscarded", "right"),
                           (k + 0.8, "open: kept, at or\nbelow the margin", "left")):
        ax.annotate(text, (x, between), ha=align, va="center", fontsize=8)
    samples = calibration_bin["N"]["safe"]
    ax.set(xlabel=f"rank of the error among the side's {samples:,} samples (1: the largest)", ylabel="error $e$ [m]")
    low, high = calibration_bin["bin"]
    which = f"t = {low:g} s" if low == high else f"t in ({low:g}, {high:g}] s"
    ax.set_title(f"{which} bin: each margin is the (k+1)-th largest error (dashed)", fontsize=10)
    ax.legend(loc="center right", fontsize=8)
    return ax


def draw_verified_mission(ax, sc: Scenario, tube_slice, plan, run, start, T: float):
    """Verify, plan, execute on one map: the BRT at rest (filled), the MILP plan's samples (dashed), the
    MPC's run (orange) and the start (star)."""
    draw_map(sc, ax)
    draw_zero_level(ax, tube_slice, label=f"BRT at rest, T = {T:g} s", fill=True)
    draw_trajectory(ax, plan.states, label="MILP plan", color="tab:blue", ls="--")
    draw_trajectory(ax, run.states, label="MPC run", color="tab:orange")
    ax.plot(*start[:2], "k*", ms=10, label="start")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8, frameon=False)  # below the map
    return ax


def draw_alarm_case(lines: dict, seen_to_fail: dict, abort: dict | None = None, title: str = ""):
    """The monitor's timelines of runs of one case (``lines``: run name -> Timeline), one panel each, with
    the time each run is seen to fail (black dash-dot, ``stl.violation_time``) and, where ``abort`` names
    it (run name -> time), the runtime assurance's abort (blue). Returns the figure."""
    fig, axes = plt.subplots(len(lines), 1, figsize=(10, 3.5 * len(lines)), sharex=True, squeeze=False)
    for ax, (name, line) in zip(axes[:, 0], lines.items()):
        draw_timeline(ax, line, f"{title} {name}".strip())
        ax.axvline(seen_to_fail[name], color="black", lw=1.5, ls="-.", label="seen to fail")
        if abort and abort.get(name) is not None:
            ax.axvline(abort[name], color="tab:blue", lw=1.5, label="abort: brake to rest and hold")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)  # beside the dots
    fig.tight_layout()
    return fig


def draw_penalty_toy(ax, x, h, fits: dict, epsilon: float):
    """A 1-D toy of eq. (loss_function): the true value ``h(x)`` (feasible below 0), each network's fit
    (``fits``: lambda -> the fitted values at ``x``, dashed, its zero crossing in the legend) and, dotted,
    where the largest lambda settles, ``neural.settled_guess``. The view is the band around the boundary."""
    from .neural import settled_guess

    ax.plot(x, h, color="k", lw=2.5, label="true value $h$ (where $\\lambda = 0$ settles)")
    colors = ("tab:orange", "tab:blue", "tab:purple", "tab:brown")[:len(fits)]
    for (lam, fitted), color in zip(fits.items(), colors):
        zero = float(np.interp(0.0, fitted, x))  # the fit rises with x
        ax.plot(x, fitted, color=color, ls="--", lw=1.8, label=f"network, $\\lambda = {lam:g}$: feasible below "
                f"x = {zero:.3f}")
    heaviest = max(fits)
    ax.plot(x, settled_guess(h, epsilon, heaviest), color=colors[-1], ls=":", lw=1.5,
            label=f"where $\\lambda = {heaviest:g}$ settles: $\\max(h, \\min(h + \\lambda/2, \\varepsilon))$")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.axhline(epsilon, color="0.5", lw=0.8, ls=":")
    ax.annotate("$\\varepsilon$", (0.6, epsilon), xytext=(4, 0), textcoords="offset points", va="center")
    ax.set(xlim=(0.1, 0.6), ylim=(-0.2, 0.3), xlabel="state $x$ (1-D toy, no unit)", ylabel="value (feasible below 0)")
    ax.legend(loc="upper left", fontsize=8)
    return ax
