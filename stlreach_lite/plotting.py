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


def draw_map(sc: Scenario, ax=None, labels: bool = True):
    """Draw the scenario's regions over its position bounds and return the axes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5 * _aspect(sc)))
    for role in _DRAW_ORDER:
        for name, box in sc.regions.items():
            if sc.roles[name] != role:
                continue
            xmin, xmax, ymin, ymax = box.extent
            ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, lw=0.8,
                                   ec="0.3" if role != "road" else "none", **ROLE_STYLE[role]))
            if labels and role != "road":
                ax.annotate(name, box.center, ha="center", va="center", fontsize=8)
    xmin, xmax, ymin, ymax = sc.position_bounds
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("$p_x$")
    ax.set_ylabel("$p_y$")
    ax.set_title(sc.title)
    return ax


def _aspect(sc: Scenario) -> float:
    xmin, xmax, ymin, ymax = sc.position_bounds
    return min(2.0, max(0.5, (ymax - ymin) / (xmax - xmin)))


def draw_trajectory(ax, signal, label: str | None = None, **style):
    """Draw the ``(p_x, p_y)`` path of a signal with its start (circle) and end (cross)."""
    line, = ax.plot(signal[:, 0], signal[:, 1], lw=1.8, label=label, **style)
    ax.plot(signal[0, 0], signal[0, 1], "o", color=line.get_color(), ms=5)
    ax.plot(signal[-1, 0], signal[-1, 1], "x", color=line.get_color(), ms=7, mew=2)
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


VERDICT_COLORS = {"certified": "darkgreen", "feasible": "yellowgreen", "infeasible": "tab:red"}


def draw_timeline(ax, timeline, title: str | None = None):
    """A :class:`~stlreach_lite.monitor.Timeline`: the monitor's value against time (feasible below 0,
    certified below the dashed margin), coloured by verdict, with the phases named along the top."""
    t, values = timeline.times, np.clip(timeline.values, -2, 2)
    for verdict, color in VERDICT_COLORS.items():
        where = np.array([v == verdict for v in timeline.verdicts])
        ax.scatter(t[where], values[where], s=8, color=color, label=f"{verdict} ({where.sum()})")
    ax.step(t, -timeline.margins, where="mid", color="k", ls="--", lw=0.8, label="margin $-\\delta$")
    ax.axhline(0, color="0.4", lw=0.8)
    changes = [0] + [k for k in range(1, len(t)) if timeline.phases[k] != timeline.phases[k - 1]]
    for k in changes:
        ax.axvline(t[k], color="0.7", lw=0.6)
        ax.annotate(timeline.phases[k], (t[k], 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                    rotation=90, va="top", ha="right")
    first = timeline.first_infeasible
    if first is not None:
        ax.axvline(first, color="tab:red", lw=1.5)
        ax.annotate(f"infeasible from {first:.1f} s", (first, 0.05), xycoords=("data", "axes fraction"),
                    color="tab:red", fontsize=8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("value of what remains (clipped at $\\pm 2$)")
    ax.legend(fontsize=7, loc="lower left")
    if title:
        ax.set_title(title)
    return ax
