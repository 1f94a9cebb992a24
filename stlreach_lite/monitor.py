r"""Online feasibility of what remains of a spec during an execution (beyond the paper).

The paper's case for the network is monitoring: "the maximal BRT can be evaluated in real time ...
enabling online feasibility monitoring". Every sample of an execution asks: from the current state,
at the current time, can what remains of the spec still be satisfied?

What remains is the MRA stage of the obligations still pending (section 3.2.1). For a spec

.. math::

    \varphi = \bigwedge_k G_{[a_k, b_k]} \psi_k \land \bigwedge_{i=1}^N o_i, \qquad
    o_i = F_{[a_i, b_i]} \chi_i \text{ or } \lambda_i\, U_{[a_i, b_i]}\, \chi_i,

and a prefix that has met every obligation outside ``S``, what remains from ``(t, x)`` is the stage
tube ``W_S(t, x)`` of the MRA programme of ``varphi``: the tube of
``varphi_S = AND_k G psi_k AND AND_{i in S} o_i`` with the same windows (:func:`stage_spec`; its own
programme solves the same stages). Per sample (:func:`follow`):

- an obligation is *met* at the first sample in its window where ``chi_i`` holds (an until's
  ``lambda_i`` at every sample before); a dwell ``F_[a,b] (G_[0,d] psi | ...)`` once ``psi`` has held
  for ``d`` from the later of its entry and ``a``, that start no later than ``b`` (and ``T - d``; a
  disjunct's conjuncts must hold together for its longest ``d``);
- *broken*, for good (value ``+inf``): a ``G`` constraint or a pending until's ``lambda`` fails in its
  window, a pending obligation's window closes, or a conjunct without time fails at t = 0;
- *dwelling* since ``s``: the dwell sub-problem "keep ``psi`` over ``[t, s + d]``, then
  ``W_{S \ i}`` at ``s + d``". Its certificate: braking at full input, ``p_j`` moves by
  ``v_j |v_j| / (2 u_max)`` in ``|v_j| / u_max`` s along a monotone path; if that box lies in ``psi``
  and clear of every keep-out, stopping and holding until ``s + d`` completes the dwell, and the value
  is ``W_{S \ i}(s + d, (p_stop, 0))``. A fresh start, ``W_S(t, x)``, is the other certificate (none
  once the dwell's last start has passed);
- nothing pending: ``W_{empty}``, the keep stage, and brake and hold: the braking box's clearance from
  every keep-out still to come and the map's edges.

Braking certifies only where every ``G`` still to come and every pending until's ``lambda`` keeps out of
boxes of position.

Where two certificates apply the monitor takes the better verdict. A value below 0 is feasible, below
``-delta(t)`` (the stage source's safe margin at that time) certified; above ``delta_u(t) + e`` (its
unsafe margin plus its grid's error bound) *certified infeasible*, the alarm. The alarm is raised only
from a stage value itself (or a broken spec): during a dwell, and once nothing is pending, the
certificates are sufficient conditions, and their failing says nothing. The margins promise what the
source's calibration says (:class:`stlreach_lite.set_metrics.TimeMargins`: against the HJ tube on the
source's grid, with the moving region frozen where it is now), and a grid's sets lie inside the true
ones: ``delta_u(t)`` alone would say *infeasible on its grid*. The allowance ``e``
(:mod:`stlreach_lite.engine_error`) covers how far the grid's value can lie above the truth, so that the
engine's own error does not raise the alarm. A source with one ``delta`` and no unsafe margin (an HJ
tube: :class:`FixedMap`, :func:`hj_truth`) raises no alarm. A broken spec is certified infeasible.

The stage values come from a *source* per pending set: any object with ``value(x, t, offset)`` and
either ``margin_at(t)`` and ``unsafe_margin_at(t)`` or one ``delta`` (then no alarm), read at
``t - shift`` (:class:`Stage`). :func:`engine_stages` gives every stage of a fixed
map by the engine; :func:`family_stages` a family per stage for a moving region
(:func:`stlreach_lite.families.fit`), and :func:`hj_truth` their HJ truth. A pending set without a
source is read from the smallest one with a source that contains it: more obligations can only make
the value larger, so that reading is conservative.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from . import stl
from .dynamics import stopping_point
from .programme import Obligation, Programme, compile_formula, conjuncts_of, end_anchored_horizon, with_horizon
from .regions import Box
from .scenarios import Scenario


@dataclass(frozen=True)
class Stage:
    """The values of one pending set: ``values.value(x, t - shift, offset)``, with the source's
    margins at ``t - shift`` (:meth:`margins`). ``shift`` > 0 reads a shorter horizon's tube (the same
    values for an end-anchored stage, from ``shift`` on)."""

    values: object
    shift: float = 0.0

    @property
    def engine_error(self) -> float:
        """What the alarm allows for the source's grid lying above the truth (0 for a source that says
        nothing of it; :mod:`stlreach_lite.engine_error`)."""
        known = getattr(self.values, "engine_error", None)
        return 0.0 if known is None else float(known.bound)

    def margins(self, t, cover_engine_error: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The safe margin and the alarm's threshold at the run's times ``t``: the source's margins at
        ``t - shift``, the unsafe one plus :attr:`engine_error` (``cover_engine_error=False``: the unsafe
        margin alone, an alarm that says "infeasible on the grid"). A source with one ``delta`` has no
        unsafe margin: ``+inf``."""
        t = np.atleast_1d(np.asarray(t, dtype=float)) - self.shift
        if hasattr(self.values, "margin_at"):
            allowance = self.engine_error if cover_engine_error else 0.0
            return (np.broadcast_to(self.values.margin_at(t), t.shape).astype(float),
                    np.broadcast_to(self.values.unsafe_margin_at(t) + allowance, t.shape).astype(float))
        return np.full(t.shape, float(self.values.delta)), np.full(t.shape, np.inf)

    def value(self, x, t, offset) -> np.ndarray:
        return np.asarray(self.values.value(x, np.asarray(t, dtype=float) - self.shift, offset), dtype=float)


class FixedMap:
    """A tube of one map in a source's shape: ``value(x, t, offset)`` at the one offset of the moving
    region the tube was solved with (``offset``, default none: the map as given)."""

    delta = 0.0

    def __init__(self, tube, offset=(0.0, 0.0)):
        self.tube, self.spec, self.offset = tube, tube.spec, np.asarray(offset, dtype=float)

    def value(self, x, t, offset=(0.0, 0.0)) -> np.ndarray:
        if not np.allclose(np.asarray(offset, dtype=float), self.offset, rtol=0, atol=1e-9):
            raise ValueError(f"this stage tube is for the moving region at offset {tuple(self.offset.tolist())} only; "
                             "a region that moves needs a family per stage (monitor.family_stages)")
        x = np.atleast_2d(np.asarray(x, dtype=float))
        t = np.broadcast_to(np.asarray(t, dtype=float), (len(x),))
        return self.tube.value(x, np.minimum(t, self.tube.times[-1]))


@dataclass(frozen=True)
class ObligationState:
    """The obligations at one sample: ``pending`` (indices into the programme's obligations), the dwell
    in progress that began first ``(obligation, disjunct, since)``, and what broke the spec."""

    pending: frozenset[int]
    dwell: tuple[int, int, float] | None = None
    broken: str | None = None


VERDICTS = ("certified", "feasible", "infeasible", "certified infeasible")


def verdict(value: float, margin: float, unsafe_margin: float) -> str:
    r"""The monitor's verdict on one stage value :math:`v` with the safe margin :math:`\delta(t)` and the
    unsafe margin :math:`\delta_u(t)` that apply at its time: ``"certified"`` (feasible, certified) if
    :math:`v < -\delta`; else ``"feasible"`` if :math:`v < 0`; else ``"certified infeasible"`` (the
    alarm) if :math:`v > \delta_u`; else ``"infeasible"`` (not shown feasible, no alarm). Where no
    alarm may be raised (a source with one ``delta``, a stage read from a source with more to do, a
    dwell under way, nothing pending and no keep stage) :func:`remaining` sets the unsafe margin to
    ``+inf``, so the alarm cannot occur. The inequalities are strict: a value exactly at a margin is
    not certified either way. :attr:`Timeline.verdicts` is this rule at every sample."""
    if value < -margin:
        return VERDICTS[0]
    if value < 0:
        return VERDICTS[1]
    return VERDICTS[3] if value > unsafe_margin else VERDICTS[2]


@dataclass
class Timeline:
    """The monitor's verdict at every sample: phase, value, the safe margin and the alarm's threshold
    that apply (``unsafe_margins``: the unsafe margin plus the grid's error bound, ``+inf`` where no
    alarm may be raised), and the verdicts ("certified", "feasible", "infeasible", "certified
    infeasible": the alarm)."""

    times: np.ndarray
    phases: list[str]
    values: np.ndarray
    margins: np.ndarray
    unsafe_margins: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        return self.values < 0

    @property
    def certified(self) -> np.ndarray:
        return self.values < -self.margins

    @property
    def certified_infeasible(self) -> np.ndarray:
        return self.values > self.unsafe_margins

    @property
    def verdicts(self) -> list[str]:
        return [verdict(v, m, u) for v, m, u in zip(self.values, self.margins, self.unsafe_margins)]

    @property
    def first_alarm(self) -> float | None:
        """The first time the monitor certifies what remains infeasible (``None``: never)."""
        hits = np.flatnonzero(self.certified_infeasible)
        return float(self.times[hits[0]]) if hits.size else None

    @property
    def first_infeasible(self) -> float | None:
        """The first time the monitor finds what remains infeasible (``None``: never)."""
        hits = np.flatnonzero(~self.feasible)
        return float(self.times[hits[0]]) if hits.size else None

    def describe(self) -> str:
        verdicts = self.verdicts
        counts = {v: verdicts.count(v) for v in ("certified", "feasible", "infeasible", "certified infeasible")}
        shown = [f"{n} {v}" for v, n in counts.items() if n or v != "certified infeasible"]
        first, alarm = self.first_infeasible, self.first_alarm
        return (f"{len(self.times)} samples: " + ", ".join(shown)
                + (f"; infeasible from t = {first:.1f} s" if first is not None else "; never infeasible")
                + (f"; alarm (certified infeasible) from t = {alarm:.1f} s" if alarm is not None else ""))

    def __str__(self) -> str:
        return self.describe()


# --------------------------------------------------------------------------------------------
# What remains of a spec


def programme_of(sc: Scenario, spec: stl.Formula | str) -> Programme:
    """The programme whose stages the monitor reads; refuses what it cannot follow."""
    formula = stl.parse(spec, sc.regions) if isinstance(spec, str) else spec
    prog = compile_formula(formula)
    if prog.separate:
        raise ValueError(f"the monitor follows conjunctions of F, G and U; {prog.separate[0]} is a disjunction with "
                         "time in it, solved apart: write the spec without it")
    return prog


def _always(prog: Programme) -> list[stl.Always]:
    return [c for c in conjuncts_of(prog.formula) if isinstance(c, stl.Always)]


def stage_spec(prog: Programme, pending) -> stl.Formula | None:
    """``varphi_S``: the spec's ``G`` conjuncts and the obligations in ``pending``, in the spec's order
    (``None`` if that leaves nothing)."""
    pending = frozenset(pending)
    wanted = {prog.obligations[i].formula for i in pending} | set(_always(prog))
    kept = tuple(c for c in conjuncts_of(prog.formula) if c in wanted)
    return None if not kept else kept[0] if len(kept) == 1 else stl.And(kept)


def dwell_length(disjunct: tuple[stl.Always, ...]) -> float:
    """How long a dwell disjunct ``G[0,d_1] psi_1 & ...`` must be held: its longest ``d``."""
    return max(g.b for g in disjunct)


def earliest(o: Obligation) -> float:
    """The earliest time obligation ``o`` can be met: its window's start, plus the shortest dwell."""
    return o.window[0] + (min(map(dwell_length, o.dwells)) if o.dwells else 0.0)


def deadline(o: Obligation, horizon: float) -> float:
    """The last time ``o``'s target can be entered (a dwell must also end by the horizon)."""
    if o.dwells:
        return min(o.window[1], horizon - min(map(dwell_length, o.dwells)))
    return o.window[1]


def stage_start(prog: Programme, pending) -> float:
    """The earliest time a run can have met every obligation outside ``pending``."""
    done = [prog.obligations[i] for i in range(len(prog.obligations)) if i not in frozenset(pending)]
    return max((earliest(o) for o in done), default=0.0)


def _regions_of(disjunct: tuple[stl.Always, ...]) -> str:
    return "&".join(sorted({name for g in disjunct for name in g.child.regions()}))


def describe_state(prog: Programme, state: ObligationState) -> str:
    """A phase's name: what is left, or the dwell in progress, or what broke."""
    if state.broken:
        return state.broken
    if state.dwell is not None:
        i, j, _ = state.dwell
        return "dwelling in " + _regions_of(prog.obligations[i].dwells[j])
    if not state.pending:
        return "done"
    return "to do: " + ", ".join(_label(prog.obligations[i]) for i in sorted(state.pending))


def _label(o: Obligation) -> str:
    """``dwell in T1 | T2``, ``reach goal``, ``reach K1 (until then !D1)``."""
    if o.dwells:
        return "dwell in " + " | ".join(_regions_of(conj) for conj in o.dwells)
    reach = "reach " + (" ".join(sorted(o.target.formula.regions())) or str(o.target.formula))
    return reach + (f" (until then {o.constraint})" if o.constraint is not None else "")


def _holds(formula: stl.Formula, states: np.ndarray, offsets: dict) -> np.ndarray:
    """Whether the state formula ``formula`` holds at each sample (robustness >= 0)."""
    moved = {name: shift for name, shift in offsets.items() if name in formula.regions()}
    return stl.robustness_trace(formula, states, 1.0, moved) >= 0


def follow(sc: Scenario, spec: stl.Formula | str, times, states, *, offsets=None,
           moving: str | None = None) -> list[ObligationState]:
    """Per sample, which obligations remain (:class:`ObligationState`), ``moving`` shifted by
    ``offsets[k]``. A dwell counts from the later of its entry and its window's start; a spec's
    conjuncts without time (``state_parts``) are checked at the first sample, which must be at t = 0."""
    times, states = np.asarray(times, dtype=float), np.asarray(states, dtype=float)
    return _follow(programme_of(sc, spec), times, states, _shifts(sc, times, offsets, moving))


def _follow(prog: Programme, times: np.ndarray, states: np.ndarray, shifts: dict) -> list[ObligationState]:
    eps = 1e-9
    if prog.state_parts and abs(times[0]) > eps:
        raise ValueError(f"the spec holds conjuncts at t = 0 ({', '.join(map(str, prog.state_parts))}): the execution "
                         f"must start at t = 0, not {times[0]:g}")
    first = {name: shift[:1] for name, shift in shifts.items()}
    at_start = all(_holds(part.formula, states[:1], first)[0] for part in prog.state_parts)
    always = [(g, _holds(g.child, states, shifts)) for g in _always(prog)]
    obligations = list(prog.obligations)
    target = [None if o.dwells else _holds(o.target.formula, states, shifts) for o in obligations]
    left = [None if o.constraint is None else _holds(o.constraint.formula, states, shifts) for o in obligations]
    dwell_sets = [[[_holds(g.child, states, shifts) for g in conj] for conj in o.dwells] if o.dwells else None
                  for o in obligations]
    entered = [[None] * len(o.dwells) if o.dwells else None for o in obligations]
    pending, out = set(range(len(obligations))), []
    broken = None if at_start else f"broken at t = 0: {' & '.join(map(str, prog.state_parts))}"
    for k, t in enumerate(times):
        dwelling: list[tuple[int, int, float]] = []
        for i in sorted(pending):
            o = obligations[i]
            if o.dwells is None:
                if o.window[0] - eps <= t <= o.window[1] + eps and target[i][k]:
                    pending.discard(i)
                elif left[i] is not None and not left[i][k] and broken is None:
                    broken = f"broken: {o.constraint} before {' '.join(sorted(o.target.formula.regions()))}"
                continue
            for j, conj in enumerate(o.dwells):
                inside = all(h[k] for h in dwell_sets[i][j])
                entered[i][j] = (entered[i][j] if entered[i][j] is not None else t) if inside else None
                if entered[i][j] is None or t < o.window[0] - eps:
                    continue
                since = max(entered[i][j], o.window[0])
                if since > deadline(o, prog.horizon) + eps:
                    continue
                if t - since >= dwell_length(conj) - eps:
                    pending.discard(i)
                else:
                    dwelling.append((i, j, since))
        dwelling = [d for d in dwelling if d[0] in pending]
        for g, holds in always:
            if broken is None and g.a - eps <= t <= g.b + eps and not holds[k]:
                broken = f"broken: {g}"
        in_progress = {d[0] for d in dwelling}
        late = [i for i in sorted(pending) if t > deadline(obligations[i], prog.horizon) + eps and i not in in_progress]
        if broken is None and late:
            broken = "too late for " + _label(obligations[late[0]])
        out.append(ObligationState(frozenset(pending), min(dwelling, key=lambda d: d[2]) if dwelling else None,
                                   broken))
    return out


# --------------------------------------------------------------------------------------------
# The monitor


def _shifts(sc: Scenario, times: np.ndarray, offsets, moving: str | None) -> dict[str, np.ndarray]:
    """``{moving: one shift per sample}`` (empty for a fixed map), checked."""
    if moving is None:
        if offsets is not None and np.any(np.asarray(offsets, dtype=float) != 0):
            raise ValueError("offsets without a moving region: name the region they move (moving=...)")
        return {}
    if moving not in sc.regions:
        raise ValueError(f"moving={moving!r} is no region of {sc.name}; its regions are "
                         f"{', '.join(sorted(sc.regions))}")
    offsets = np.zeros(2) if offsets is None else np.asarray(offsets, dtype=float)
    return {moving: np.array(np.broadcast_to(offsets, (len(times), 2)))}


def _keep_outs(formula: stl.Formula) -> list[str] | None:
    """The regions a state formula keeps out of, if it is a conjunction of negated regions, else ``None``."""
    parts = formula.children if isinstance(formula, stl.And) else (formula,)
    names = [p.child.name for p in parts if isinstance(p, stl.Not) and isinstance(p.child, stl.InRegion)
             and p.child.box.dims == (0, 1)]
    return names if len(names) == len(parts) else None


def _braking(sc: Scenario, state: np.ndarray) -> tuple[Box, np.ndarray, float]:
    """Where full braking takes a state: the path's bounding box in position, the stop point, and the
    time it takes."""
    u = sc.input_limit
    p, v = state[:2], state[2:4]
    stop = stopping_point(p, v, u)
    return Box(tuple(np.minimum(p, stop)), tuple(np.maximum(p, stop))), stop, float(np.max(np.abs(v) / u))


def _hold_margin(sc: Scenario, box: Box, keep_out: list[Box], inside: list[Box]) -> float:
    """How far the braking box lies clear of every keep-out and inside every required box and the map
    (negative: by that much; ``+inf`` if it fails)."""
    xmin, xmax, ymin, ymax = sc.position_bounds
    room = [box.lo[0] - xmin, xmax - box.hi[0], box.lo[1] - ymin, ymax - box.hi[1]]
    room += [keep.gap(box) for keep in keep_out]
    room += [min(np.subtract(box.lo, need.lo).min(), np.subtract(need.hi, box.hi).min()) for need in inside]
    least = min(room)
    return -least if least > 0 else np.inf


def _source(stages: dict, pending: frozenset[int]) -> tuple[frozenset[int], Stage] | None:
    """The stage that answers for ``pending``: its own, else the smallest with a source that holds it."""
    if pending in stages:
        return pending, stages[pending]
    bigger = sorted((s for s in stages if s >= pending), key=len)
    return (bigger[0], stages[bigger[0]]) if bigger else None


def _better(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    """Of two (value, margin) certificates, the one with the better verdict (certified, then feasible),
    then the lower value plus margin."""
    def rank(c):
        return (0 if c[0] < -c[1] else 1 if c[0] < 0 else 2, c[0] + c[1])

    return a if rank(a) <= rank(b) else b


def remaining(sc: Scenario, spec: stl.Formula | str, times, states, stages: dict, *, offsets=None,
              moving: str | None = None, samples=None, cover_engine_error: bool = True) -> Timeline:
    """The monitor over an execution: ``states[k]`` at ``times[k]``, with region ``moving`` shifted by
    ``offsets[k]`` (one offset, or one per sample), read from ``stages`` (pending set -> :class:`Stage`:
    :func:`engine_stages` or :func:`family_stages`). ``samples`` (indices) asks at those samples only;
    the obligations are still followed over the whole execution. A pending set that no source holds is
    an error (nothing pending needs none: braking and holding certifies it). The alarm's threshold is
    each source's unsafe margin plus its grid's error bound (``cover_engine_error=False``: the unsafe
    margin alone, as before that bound, to compare)."""
    prog = programme_of(sc, spec)
    times, states = np.asarray(times, dtype=float), np.asarray(states, dtype=float)
    shifts = _shifts(sc, times, offsets, moving)
    offset_at = shifts[moving] if moving else np.zeros((len(times), 2))
    followed = _follow(prog, times, states, shifts)
    if samples is not None:
        index = np.asarray(samples, dtype=int)
        times, states, offset_at = times[index], states[index], offset_at[index]
        followed = [followed[k] for k in index]
    always = _always(prog)
    keep_out_names = [_keep_outs(g.child) for g in always]
    values, margins, unsafe = np.full(len(times), np.inf), np.zeros(len(times)), np.full(len(times), np.inf)
    # samples that read the same stage are asked in one call
    asked: dict[frozenset[int], list[int]] = {}
    for k, state in enumerate(followed):
        if state.broken is None and (state.pending or frozenset() in stages):
            asked.setdefault(state.pending, []).append(k)
    for pending, rows in asked.items():
        found = _source(stages, pending)
        if found is None:
            names = ", ".join(_label(prog.obligations[i]) for i in sorted(pending))
            raise ValueError(f"no stage source holds the pending obligations {sorted(pending)} ({names}): give "
                             "one for them, or for a set that contains them")
        rows = np.array(rows)
        values[rows] = found[1].value(states[rows], times[rows], offset_at[rows])
        margins[rows], unsafe[rows] = found[1].margins(times[rows], cover_engine_error)
        if found[0] != pending:  # read from a stage with more to do: an upper bound, no alarm from it
            unsafe[rows] = np.inf
        unsafe[rows] = np.where(np.isfinite(values[rows]), unsafe[rows], np.inf)  # a source that knows nothing there

    for k, state in enumerate(followed):
        if state.broken is not None:
            values[k], margins[k], unsafe[k] = np.inf, 0.0, 0.0
            continue
        if state.dwell is not None or not (state.pending or frozenset() in stages):
            unsafe[k] = np.inf  # a dwell under way, or holding: sufficient conditions only, no alarm from them
        best = (values[k], margins[k])
        if state.dwell is not None and times[k] > deadline(prog.obligations[state.dwell[0]], prog.horizon) + 1e-9:
            best = (np.inf, 0.0)  # too late to begin the dwell afresh: only holding this one can still do
        regions = {n: (b.shifted(offset_at[k]) if n == moving else b) for n, b in sc.regions.items()}
        # holding still must keep every G that is active now or later, and every pending until's left side
        rules = [names for g, names in zip(always, keep_out_names) if g.b >= times[k] - 1e-9]
        rules += [_keep_outs(prog.obligations[i].constraint.formula) for i in state.pending
                  if prog.obligations[i].constraint is not None]
        if all(r is not None for r in rules):  # every constraint is a keep-out: braking can certify
            keep_out = [regions[n] for r in rules for n in r]
            box, stop, stop_time = _braking(sc, states[k])
            if state.dwell is not None:
                best = _better(best, _dwell_hold(sc, prog, state, times[k], box, stop, stop_time, keep_out,
                                                 regions, stages, offset_at[k]))
            if not state.pending:
                best = _better(best, (_hold_margin(sc, box, keep_out, []), 0.0))
        values[k], margins[k] = best
    return Timeline(times, [describe_state(prog, s) for s in followed], values, margins, unsafe)


def watch(sc: Scenario, spec: stl.Formula | str, run, stages: dict, moving: str | None = None, **options) -> Timeline:
    """:func:`remaining` over an executed :class:`stlreach_lite.mpc.Run`: its times and states, with
    ``moving`` at the offsets the run recorded (``options`` go to :func:`remaining`)."""
    offsets = None if moving is None else run.obstacle_offsets[moving]
    return remaining(sc, spec, run.times, run.states, stages, moving=moving, offsets=offsets, **options)


def alarm(sc: Scenario, spec: stl.Formula | str, stages: dict, moving: str | None = None, *,
          cover_engine_error: bool = True):
    """The runtime assurance's question for :func:`stlreach_lite.mpc.simulate` (its ``alarm=``): at each
    sample, is what remains certified infeasible? ``check(times, states, offsets)`` (the execution so
    far, each moving region's offsets so far) runs :func:`remaining` at the latest sample and returns
    why, or ``None``."""
    formula = programme_of(sc, spec).formula

    def check(times, states, offsets) -> str | None:
        line = remaining(sc, formula, times, states, stages, offsets=None if moving is None else offsets[moving],
                         moving=moving, samples=[len(times) - 1], cover_engine_error=cover_engine_error)
        if not line.certified_infeasible[0]:
            return None
        return (f"what remains ({line.phases[0]}) is certified infeasible: value {line.values[0]:+.3f} above the "
                f"alarm threshold {line.unsafe_margins[0]:.3f}")

    return check


def _dwell_hold(sc, prog, state, t, box, stop, stop_time, keep_out, regions, stages, offset) -> tuple[float, float]:
    """The stop-and-hold certificate of a dwell in progress: brake inside the dwell's regions, clear of
    every keep-out, by the dwell's end; then what remains, read at the stop point at rest at the end."""
    i, j, since = state.dwell
    conj = prog.obligations[i].dwells[j]
    inside = [g.child for g in conj]
    end = since + dwell_length(conj)
    if not (all(isinstance(f, stl.InRegion) and f.box.dims == (0, 1) for f in inside) and t + stop_time <= end + 1e-9):
        return np.inf, 0.0
    if not np.isfinite(_hold_margin(sc, box, keep_out, [regions[f.name] for f in inside])):
        return np.inf, 0.0
    rest = state.pending - {i}
    found = _source(stages, rest) if rest or frozenset() in stages else None
    at_rest = np.array([*stop, 0.0, 0.0])
    if found is not None:
        return float(found[1].value(at_rest[None], [end], offset[None])[0]), float(found[1].margins([end])[0][0])
    if not rest:  # nothing left after the dwell: hold at the stop point
        return _hold_margin(sc, Box(tuple(stop), tuple(stop)), keep_out, []), 0.0
    raise ValueError(f"no stage source holds what remains after the dwell ({sorted(rest)})")


# --------------------------------------------------------------------------------------------
# Stage sources


def pending_sets(prog: Programme) -> list[frozenset[int]]:
    """Every subset of the obligations, the whole set first."""
    n = len(prog.obligations)
    return [frozenset(c) for size in range(n, -1, -1) for c in itertools.combinations(range(n), size)]


def engine_stages(sc: Scenario, spec: stl.Formula | str, *, executor=None, progress: bool = True,
                  **solve_options) -> dict[frozenset[int], Stage]:
    """Every stage of ``spec`` on the map as given, by the engine
    (:func:`stlreach_lite.reach.feasible_set` of each :func:`stage_spec`, cached; ``solve_options`` go
    to it), solved here or on ``executor``'s workers (:func:`stlreach_lite.workers.solve_all`). The keep
    stage is there when the spec has ``G`` conjuncts."""
    from .workers import solve_all

    prog = programme_of(sc, spec)
    wanted = [(pending, stage_spec(prog, pending)) for pending in pending_sets(prog)]
    wanted = [(pending, formula) for pending, formula in wanted if formula is not None]
    tubes = solve_all([(sc, str(formula), solve_options) for _, formula in wanted], executor, progress=progress,
                      desc="stage tubes")
    return {pending: Stage(FixedMap(tube)) for (pending, _), tube in zip(wanted, tubes)}


def stage_family_spec(prog: Programme, pending: frozenset[int]) -> tuple[stl.Formula, float]:
    """A stage's spec and the shift it is read at: an end-anchored stage that starts at ``t_0 > 0`` is the
    ``T - t_0`` member of its family, read at ``t - t_0``; any other, itself at shift 0."""
    formula = stage_spec(prog, pending)
    start = stage_start(prog, pending)
    if start > 0 and end_anchored_horizon(formula) is not None:
        return with_horizon(formula, formula.horizon() - start), start
    return formula, 0.0


def family_stages(sc: Scenario, spec: stl.Formula | str, moving: str, pending: list, **options) -> dict:
    """A family per pending set in ``pending`` (each a set of obligation indices): ``h_theta(t, x, c)`` of
    its stage with ``moving`` translated by ``c`` (:func:`stlreach_lite.families.fit`, ``options`` go to
    it), of the shortest horizon that serves (:func:`stage_family_spec`)."""
    from .families import fit

    prog = programme_of(sc, spec)
    out = {}
    for stage in map(frozenset, pending):
        formula, shift = stage_family_spec(prog, stage)
        out[stage] = Stage(fit(sc, formula.horizon(), moving, spec=str(formula), **options), shift)
    return out


def notebook_pending_sets(prog: Programme) -> tuple[frozenset[int], frozenset[int]]:
    """The two stages notebook 09's monitor has families for: every obligation, and what remains once
    the dwells are done."""
    everything = frozenset(range(len(prog.obligations)))
    return everything, frozenset(i for i in everything if not prog.obligations[i].dwells)


def notebook_families(sc: Scenario, T: float, moving: str = "O", **options) -> dict:
    """The families notebook 09 reads (shipped for scenario 1 at ``T = 20`` s, ``mpc.MONITORED``), one per
    :func:`notebook_pending_sets`: the whole mission's and the stage after the dwell (for scenario 1,
    ``G[0,T-5] !O & F[0,T-5] goal`` read at ``t - 5``)."""
    prog = programme_of(sc, sc.spec(T))
    return family_stages(sc, prog.formula, moving, list(notebook_pending_sets(prog)), **options)


def hj_truth(sc: Scenario, stages: dict, progress: bool = True) -> dict:
    """The HJ truth of family stages in the same shape (:class:`stlreach_lite.families.TubeFamily`: one
    solve per offset and stage, on the family's grid, with the family's moving region), to check the
    network's verdicts."""
    from .families import TubeFamily

    return {pending: Stage(TubeFamily(sc, stage.values.spec, stage.values.moving, progress), stage.shift)
            for pending, stage in stages.items()}
