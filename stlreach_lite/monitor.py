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
programme solves the same stages). Per sample (:func:`progress`):

- an obligation is *met* at the first sample in its window where ``chi_i`` holds (an until's
  ``lambda_i`` at every sample before); a dwell ``F_[a,b] (G_[0,d] psi | ...)`` once ``psi`` has held
  for ``d`` from an entry by ``b`` (a disjunct's conjuncts must hold together for its longest ``d``);
- *broken*, for good (value ``+inf``): a ``G`` constraint or a pending until's ``lambda`` fails in its
  window, or a pending obligation's window closes;
- *dwelling* since ``s``: the dwell sub-problem "keep ``psi`` over ``[t, s + d]``, then
  ``W_{S \ i}`` at ``s + d``". Its certificate: braking at full input, ``p_j`` moves by
  ``v_j |v_j| / (2 u_max)`` in ``|v_j| / u_max`` s along a monotone path; if that box lies in ``psi``
  and clear of every keep-out, stopping and holding until ``s + d`` completes the dwell, and the value
  is ``W_{S \ i}(s + d, (p_stop, 0))``. A fresh start, ``W_S(t, x)``, is the other certificate;
- nothing pending: ``W_{empty}``, the keep stage, or, where no source gives it, brake and hold: the
  braking box's clearance from every keep-out and the map's edges.

Where two certificates apply the monitor takes the better verdict. A value below 0 is feasible, below
``-delta`` (the stage source's calibrated margin) certified.

The stage values come from a *source* per pending set: any object with ``value(x, t, offset)`` and
``delta``, read at ``t - shift`` (:class:`Stage`). :func:`engine_stages` gives every stage of a fixed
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
    """The values of one pending set: ``values.value(x, t - shift, offset)``, certified below
    ``-values.delta``. ``shift`` > 0 reads a shorter horizon's tube (the same values for an
    end-anchored stage, from ``shift`` on)."""

    values: object
    shift: float = 0.0

    @property
    def delta(self) -> float:
        return float(self.values.delta)

    def value(self, x, t, offset) -> np.ndarray:
        return np.asarray(self.values.value(x, np.asarray(t, dtype=float) - self.shift, offset), dtype=float)


class FixedMap:
    """A tube of the map as given in a source's shape: ``value(x, t, offset)`` with offset 0 only."""

    delta = 0.0

    def __init__(self, tube):
        self.tube, self.spec = tube, tube.spec

    def value(self, x, t, offset=(0.0, 0.0)) -> np.ndarray:
        if np.any(np.asarray(offset, dtype=float) != 0):
            raise ValueError("this stage tube is for the map as given; a moving region needs a family per "
                             "stage (monitor.family_stages)")
        x = np.atleast_2d(np.asarray(x, dtype=float))
        t = np.broadcast_to(np.asarray(t, dtype=float), (len(x),))
        return self.tube.value(x, np.minimum(t, self.tube.times[-1]))


@dataclass(frozen=True)
class Step:
    """The state of the obligations at one sample: ``pending`` (indices into the programme's
    obligations), a dwell in progress ``(obligation, disjunct, since)``, and what broke the spec."""

    pending: frozenset[int]
    dwell: tuple[int, int, float] | None = None
    broken: str | None = None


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


def earliest(o: Obligation) -> float:
    """The earliest time obligation ``o`` can be met: its window's start, plus the shortest dwell."""
    return o.window[0] + (min(max(g.b for g in conj) for conj in o.dwells) if o.dwells else 0.0)


def deadline(o: Obligation, horizon: float) -> float:
    """The last time ``o``'s target can be entered (a dwell must also end by the horizon)."""
    if o.dwells:
        return min(o.window[1], horizon - min(max(g.b for g in conj) for conj in o.dwells))
    return o.window[1]


def stage_start(prog: Programme, pending) -> float:
    """The earliest time a run can have met every obligation outside ``pending``."""
    done = [prog.obligations[i] for i in range(len(prog.obligations)) if i not in frozenset(pending)]
    return max((earliest(o) for o in done), default=0.0)


def describe_pending(prog: Programme, step: Step) -> str:
    """A phase's name: what is left, or the dwell in progress, or what broke."""
    if step.broken:
        return step.broken
    if step.dwell is not None:
        i, j, _ = step.dwell
        return "dwelling in " + " & ".join(sorted(prog.obligations[i].dwells[j][0].child.regions()))
    if not step.pending:
        return "done"
    return "to do: " + ", ".join(_label(prog.obligations[i]) for i in sorted(step.pending))


def _label(o: Obligation) -> str:
    """``dwell in T1 | T2``, ``reach goal``, ``reach K1 (until then !D1)``."""
    if o.dwells:
        return "dwell in " + " | ".join("&".join(sorted(g.child.regions())) for conj in o.dwells for g in conj[:1])
    reach = "reach " + (" ".join(sorted(o.target.formula.regions())) or str(o.target.formula))
    return reach + (f" (until then {o.constraint})" if o.constraint is not None else "")


def _holds(formula: stl.Formula, states: np.ndarray, offsets: dict) -> np.ndarray:
    """Whether the state formula ``formula`` holds at each sample (robustness >= 0)."""
    moved = {name: shift for name, shift in offsets.items() if name in formula.regions()}
    return stl.robustness_trace(formula, states, 1.0, moved) >= 0


def progress(sc: Scenario, spec: stl.Formula | str, times, states, *, offsets=None,
             moving: str | None = None) -> list[Step]:
    """Per sample, which obligations remain (:class:`Step`), ``moving`` shifted by ``offsets[k]``."""
    prog = programme_of(sc, spec)
    times, states = np.asarray(times, dtype=float), np.asarray(states, dtype=float)
    shifts = _shifts(times, offsets, moving)
    eps = 1e-9
    always = [(g, _holds(g.child, states, shifts)) for g in _always(prog)]
    obligations = list(prog.obligations)
    target = [None if o.dwells else _holds(o.target.formula, states, shifts) for o in obligations]
    left = [None if o.constraint is None else _holds(o.constraint.formula, states, shifts) for o in obligations]
    dwell_sets = [[[_holds(g.child, states, shifts) for g in conj] for conj in o.dwells] if o.dwells else None
                  for o in obligations]
    entered = [[None] * len(o.dwells) if o.dwells else None for o in obligations]
    pending, broken, out = set(range(len(obligations))), None, []
    for k, t in enumerate(times):
        in_dwell = None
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
                s = entered[i][j]
                if s is None or not (o.window[0] - eps <= s <= deadline(o, prog.horizon) + eps):
                    continue
                if t - s >= max(g.b for g in conj) - eps:
                    pending.discard(i)
                elif in_dwell is None or s < in_dwell[2]:
                    in_dwell = (i, j, s)
        if in_dwell is not None and in_dwell[0] not in pending:
            in_dwell = None
        for g, holds in always:
            if broken is None and g.a - eps <= t <= g.b + eps and not holds[k]:
                broken = f"broken: {g}"
        late = [i for i in pending if t > deadline(obligations[i], prog.horizon) + eps
                and not (in_dwell is not None and in_dwell[0] == i)]
        if broken is None and late:
            broken = "too late for " + _label(obligations[late[0]])
        out.append(Step(frozenset(pending), in_dwell, broken))
    return out


# --------------------------------------------------------------------------------------------
# The monitor


def _shifts(times: np.ndarray, offsets, moving: str | None) -> dict[str, np.ndarray]:
    if moving is None:
        if offsets is not None and np.any(np.asarray(offsets, dtype=float) != 0):
            raise ValueError("offsets without a moving region: name the region they move (moving=...)")
        return {}
    offsets = np.zeros(2) if offsets is None else np.asarray(offsets, dtype=float)
    return {moving: np.array(np.broadcast_to(offsets, (len(times), 2)))}


def _keep_outs(formula: stl.Formula) -> list[str] | None:
    """The regions a state formula keeps out of, if it is a conjunction of negated regions, else ``None``."""
    parts = formula.children if isinstance(formula, stl.And) else (formula,)
    names = [p.child.name for p in parts if isinstance(p, stl.Not) and isinstance(p.child, stl.InRegion)
             and p.child.box.dims == (0, 1)]
    return names if len(names) == len(parts) else None


def _braking(sc: Scenario, state: np.ndarray) -> tuple[Box, float]:
    """Where full braking takes a state: the path's bounding box in position, and the time it takes."""
    u = sc.input_limit
    p, v = state[:2], state[2:4]
    stop = stopping_point(p, v, u)
    return Box(tuple(np.minimum(p, stop)), tuple(np.maximum(p, stop))), float(np.max(np.abs(v) / u))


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
              moving: str | None = None, samples=None) -> Timeline:
    """The monitor over an execution: ``states[k]`` at ``times[k]``, with region ``moving`` shifted by
    ``offsets[k]`` (one offset, or one per sample), read from ``stages`` (pending set -> :class:`Stage`:
    :func:`engine_stages` or :func:`family_stages`). ``samples`` (indices) asks at those samples only;
    the obligations are still followed over the whole execution."""
    prog = programme_of(sc, spec)
    times, states = np.asarray(times, dtype=float), np.asarray(states, dtype=float)
    shifts = _shifts(times, offsets, moving)
    offset_at = shifts[moving] if moving else np.zeros((len(times), 2))
    steps = progress(sc, prog.formula, times, states, offsets=offsets, moving=moving)
    if samples is not None:
        index = np.asarray(samples, dtype=int)
        times, states, offset_at, steps = times[index], states[index], offset_at[index], [steps[k] for k in index]
    always = _always(prog)
    keep_out_names = [_keep_outs(g.child) for g in always]
    values, margins = np.full(len(times), np.inf), np.zeros(len(times))
    # samples that read the same stage are asked in one call
    asked: dict[frozenset[int], list[int]] = {}
    for k, step in enumerate(steps):
        if step.broken is None and (step.pending or frozenset() in stages):
            asked.setdefault(step.pending, []).append(k)
    for pending, rows in asked.items():
        found = _source(stages, pending)
        if found is None:
            continue
        rows = np.array(rows)
        values[rows] = found[1].value(states[rows], times[rows], offset_at[rows])
        margins[rows] = found[1].delta

    for k, step in enumerate(steps):
        if step.broken is not None:
            values[k], margins[k] = np.inf, 0.0
            continue
        best = (values[k], margins[k])
        regions = {n: (b.shifted(offset_at[k]) if n == moving else b) for n, b in sc.regions.items()}
        active = [names for g, names in zip(always, keep_out_names) if g.a <= times[k] + 1e-9 and g.b >= times[k]]
        pending_left = [_keep_outs(prog.obligations[i].constraint.formula) for i in step.pending
                        if prog.obligations[i].constraint is not None]
        rules = active + pending_left
        if all(r is not None for r in rules):  # every constraint is a keep-out: braking can certify
            keep_out = [regions[n] for r in rules for n in r]
            box, stop_time = _braking(sc, states[k])
            if step.dwell is not None:
                i, j, since = step.dwell
                conj = prog.obligations[i].dwells[j]
                inside = [g.child for g in conj]
                end = since + max(g.b for g in conj)
                rest = step.pending - {i}
                found = _source(stages, rest) if rest or frozenset() in stages else None
                if times[k] > deadline(prog.obligations[i], prog.horizon) + 1e-9:
                    best = (np.inf, 0.0)  # too late to begin the dwell afresh
                if (all(isinstance(f, stl.InRegion) and f.box.dims == (0, 1) for f in inside)
                        and times[k] + stop_time <= end + 1e-9):
                    margin_here = _hold_margin(sc, box, keep_out, [regions[f.name] for f in inside])
                    if np.isfinite(margin_here):
                        stop = np.array([*(np.array(box.lo) + np.array(box.hi) - states[k, :2]), 0.0, 0.0])
                        if found is not None:
                            best = _better(best, (float(found[1].value(stop[None], [end], offset_at[k][None])[0]),
                                                  found[1].delta))
                        elif not rest:
                            best = _better(best, (_hold_margin(sc, Box(tuple(stop[:2]), tuple(stop[:2])),
                                                               keep_out, []), 0.0))
            if not step.pending:
                best = _better(best, (_hold_margin(sc, box, keep_out, []), 0.0))
        values[k], margins[k] = best
    return Timeline(times, [describe_pending(prog, s) for s in steps], values, margins)


# --------------------------------------------------------------------------------------------
# Stage sources


def pending_sets(prog: Programme) -> list[frozenset[int]]:
    """Every subset of the obligations, the whole set first."""
    n = len(prog.obligations)
    return [frozenset(c) for size in range(n, -1, -1) for c in itertools.combinations(range(n), size)]


def engine_stages(sc: Scenario, spec: stl.Formula | str, **solve_options) -> dict[frozenset[int], Stage]:
    """Every stage of ``spec`` on the map as given, by the engine
    (:func:`stlreach_lite.reach.feasible_set` of each :func:`stage_spec`, cached; ``solve_options`` go
    to it). The keep stage is there when the spec has ``G`` conjuncts."""
    from . import reach

    prog = programme_of(sc, spec)
    out = {}
    for pending in pending_sets(prog):
        formula = stage_spec(prog, pending)
        if formula is not None:
            out[pending] = Stage(FixedMap(reach.feasible_set(sc, formula, **solve_options)))
    return out


def _shifted_spec(prog: Programme, pending: frozenset[int]) -> tuple[stl.Formula, float]:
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
    it), of the shortest horizon that serves (:func:`_shifted_spec`)."""
    from .families import fit

    prog = programme_of(sc, spec)
    out = {}
    for stage in map(frozenset, pending):
        formula, shift = _shifted_spec(prog, stage)
        out[stage] = Stage(fit(sc, formula.horizon(), moving, spec=str(formula), **options), shift)
    return out


def families(sc: Scenario, T: float, moving: str = "O", **options) -> dict:
    """The families notebook 07 reads (shipped for scenario 1 at ``T = 15`` s): the whole mission's and
    the stage that remains once its dwells are done (for scenario 1, ``G[0,T-5] !O & F[0,T-5] goal``
    read at ``t - 5``)."""
    prog = programme_of(sc, sc.spec(T))
    everything = frozenset(range(len(prog.obligations)))
    after_dwells = frozenset(i for i in everything if not prog.obligations[i].dwells)
    return family_stages(sc, prog.formula, moving, [everything, after_dwells], **options)


def hj_truth(sc: Scenario, stages: dict, moving: str = "O", progress: bool = True) -> dict:
    """The HJ truth of family stages in the same shape (:class:`stlreach_lite.families.TubeFamily`: one
    solve per offset and stage, on the family's grid), to check the network's verdicts."""
    from .families import TubeFamily

    return {pending: Stage(TubeFamily(sc, stage.values.spec, moving, progress), stage.shift)
            for pending, stage in stages.items()}
