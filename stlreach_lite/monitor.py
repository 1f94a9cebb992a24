r"""Online feasibility of what remains of scenario 1's mission while its obstacle moves (beyond the paper).

The paper's case for the network is monitoring: "the maximal BRT can be evaluated in real time ...
enabling online feasibility monitoring". With a family ``h_theta(t, x, c)`` conditioned on the
obstacle's offset ``c`` (:func:`stlreach_lite.families.fit`), every sample of an execution asks:
from the current state, at the current time, with ``O`` frozen where it is now, can what remains of

.. math::

    \varphi = F_{[0,T-5]}(G_{[0,5]} T_1 \lor G_{[0,5]} T_2) \land G_{[0,T]} \lnot O \land F_{[0,T]}\,goal

still be satisfied? What remains is the MRA stage of the obligations still pending (section 3.2.1):

- *dwell pending* (no 5 s stay in ``T_1`` or ``T_2`` yet): the whole mission's value
  ``h_theta^{mission}(t, x, c)``, conservative if the goal was already visited;
- *dwelling in* ``T_i`` *since* ``s``: stop and hold. Braking at full input, ``p_i`` moves by
  ``v_i |v_i| / (2 u_max)`` in ``|v_i| / u_max`` s along a monotone path; if that box lies in ``T_i``
  and clear of ``O``, holding until ``s + 5`` completes the dwell, and the value is the goal stage's
  at ``(s + 5, (p_stop, 0))``. The whole mission's value (a fresh dwell from now) is the other
  certificate; the monitor takes the smaller (either suffices);
- *goal pending* (dwell done at ``t >= 5``): reach the goal avoiding ``O`` by ``T``: the family of
  ``G[0,T-5] !O & F[0,T-5] goal`` read at ``t - 5``;
- *done*: keep clear of ``O`` until ``T``: the braking box's distance to ``O`` (negative: clear).

A value below 0 is feasible, below ``-delta`` (that family's calibrated margin) certified. Any object
with ``value(x, t, offset)`` and ``delta`` serves as a family: :class:`stlreach_lite.families.TubeFamily`
gives the HJ truth the same way, to check the network's verdicts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics import stopping_point
from .regions import Box
from .scenarios import Scenario

DWELL = 5.0
TARGETS = ("T1", "T2")


@dataclass
class Timeline:
    """The monitor's verdict at every sample: phase, value, the margin that applies, and the verdicts."""

    times: np.ndarray
    phases: list[str]
    values: np.ndarray
    margins: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        return self.values < 0

    @property
    def certified(self) -> np.ndarray:
        return self.values < -self.margins

    @property
    def verdicts(self) -> list[str]:
        return ["certified" if c else "feasible" if f else "infeasible" for c, f in zip(self.certified, self.feasible)]

    @property
    def first_infeasible(self) -> float | None:
        """The first time the monitor finds what remains infeasible (``None``: never)."""
        hits = np.flatnonzero(~self.feasible)
        return float(self.times[hits[0]]) if hits.size else None

    def describe(self) -> str:
        counts = {v: self.verdicts.count(v) for v in ("certified", "feasible", "infeasible")}
        first = self.first_infeasible
        return (f"{len(self.times)} samples: " + ", ".join(f"{n} {v}" for v, n in counts.items())
                + (f"; infeasible from t = {first:.1f} s" if first is not None else "; never infeasible"))

    def __str__(self) -> str:
        return self.describe()


def goal_stage_spec(T: float) -> str:
    """What remains once the dwell is done, as its own spec: from ``t >= 5`` s of a ``T`` s mission its
    tube is ``G[0,T-5] !O & F[0,T-5] goal``'s read at ``t - 5`` (the windows end at the horizon)."""
    from .stl import format_number

    return f"G[0,{format_number(T - DWELL)}] !O & F[0,{format_number(T - DWELL)}] goal"


def families(sc: Scenario, T: float, moving: str = "O", **options):
    """The two families the monitor reads (:func:`stlreach_lite.families.fit`, shipped for
    scenario 1 at ``T = 15`` s): ``(mission, goal_stage)``."""
    from .families import fit

    return (fit(sc, T, moving, **options),
            fit(sc, T - DWELL, moving, spec=goal_stage_spec(T), **options))


def progress(sc: Scenario, times: np.ndarray, states: np.ndarray,
             latest_start: float = np.inf) -> list[tuple[str, float]]:
    """Per sample, which obligations remain: ``(phase, since)``, ``since`` the dwell's entry time while
    dwelling (else NaN). Phases: ``dwell pending``, ``dwelling in T1`` / ``T2``, ``goal pending``, ``done``.
    A stay counts as the dwell only if it began by ``latest_start`` (``T - 5`` for a ``T`` s mission:
    ``F[0,T-5] G[0,5]``); a later one is still ``dwelling``, which the monitor finds infeasible."""
    out, done_at, goal_seen = [], None, False
    entered = {name: None for name in TARGETS}
    for t, x in zip(times, states):
        for name in TARGETS:
            inside = bool(sc.regions[name].contains(x[:2]))
            entered[name] = (entered[name] if entered[name] is not None else t) if inside else None
            if (done_at is None and inside and t - entered[name] >= DWELL - 1e-9
                    and entered[name] <= latest_start + 1e-9):
                done_at = t
        goal_seen |= bool(sc.regions["goal"].contains(x[:2]))
        if done_at is not None:
            out.append(("done" if goal_seen else "goal pending", np.nan))
        else:
            dwelling = [n for n in TARGETS if entered[n] is not None]
            out.append((f"dwelling in {dwelling[0]}", entered[dwelling[0]]) if dwelling else ("dwell pending", np.nan))
    return out


def _braking_boxes(sc: Scenario, states: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where full braking takes each state: the path's bounding box ``(lo, hi)`` and the time it takes."""
    u = sc.input_limit
    p, v = states[:, :2], states[:, 2:4]
    stop = stopping_point(p, v, u)
    return np.minimum(p, stop), np.maximum(p, stop), np.max(np.abs(v) / u, axis=1)


def remaining_mission(sc: Scenario, T: float, times, states, offsets, mission, goal_stage,
                      moving: str = "O") -> Timeline:
    """The monitor over an execution: ``states[k]`` at ``times[k]`` with ``moving`` at ``offsets[k]``.
    ``mission``: a family of ``sc.spec(T)``; ``goal_stage``: of ``G[0,T-5] !O & F[0,T-5] goal``."""
    times, states = np.asarray(times, dtype=float), np.asarray(states, dtype=float)
    offsets = np.broadcast_to(np.asarray(offsets, dtype=float), (len(times), 2))
    phases = progress(sc, times, states, latest_start=T - DWELL)
    values = np.full(len(times), np.inf)
    margins = np.zeros(len(times))
    lo, hi, stop_time = _braking_boxes(sc, states)
    moved = [sc.regions[moving].shifted(c) for c in offsets]
    gaps = np.array([moved[k].gap(Box(tuple(lo[k]), tuple(hi[k]))) for k in range(len(times))])
    clear = gaps > 0
    names = [p for p, _ in phases]

    def where(predicate):
        return np.array([k for k, name in enumerate(names) if predicate(name)], dtype=int)

    pending = where(lambda n: n == "dwell pending" or n.startswith("dwelling"))
    if pending.size:
        live = pending[times[pending] <= T - DWELL + 1e-9]
        values[live] = mission.value(states[live], times[live], offsets[live])
        margins[pending] = mission.delta
    goal = where(lambda n: n == "goal pending")
    if goal.size:
        values[goal] = goal_stage.value(states[goal], times[goal] - DWELL, offsets[goal])
        margins[goal] = goal_stage.delta
    dwelling = where(lambda n: n.startswith("dwelling"))
    for k in dwelling:
        region = sc.regions[names[k].removeprefix("dwelling in ")]
        end = phases[k][1] + DWELL
        inside = bool(np.all(lo[k] >= np.asarray(region.lo)) and np.all(hi[k] <= np.asarray(region.hi)))
        in_time = phases[k][1] <= T - DWELL + 1e-9 and times[k] + stop_time[k] <= end + 1e-9
        if inside and clear[k] and in_time:
            rest = np.array([*(lo[k] + hi[k] - states[k, :2]), 0.0, 0.0])  # the stop point, at rest
            hold = float(goal_stage.value(rest, end - DWELL, offsets[k]))
            if hold - goal_stage.delta < values[k] - margins[k]:
                values[k], margins[k] = hold, goal_stage.delta
    done = where(lambda n: n == "done")
    for k in done:
        values[k] = -gaps[k] if clear[k] else np.inf
    return Timeline(times, names, values, margins)
