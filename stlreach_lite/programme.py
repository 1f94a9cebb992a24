r"""STL compiled to a programme of HJ stage problems (section 2.2 and section 3.2.1 of the paper).

Each temporal operator is one reach-avoid problem solved backward over its horizon with
eq. (Bellman),

.. math::

    h(t,x) = \inf_u \min_{s\in[t,T]} \max\{h_T(s, \xi(s)), \max_{\tau\in[t,s]} h_C(\tau, \xi(\tau))\},

so a stage is a target, a constraint and their time windows:

- ``phi1 U_[a,b] phi2``, eq. (until): target ``h_phi2`` active on ``[a, b]``, constraint ``h_phi1``
  on ``[0, b]``; ``F_[a,b] phi`` is the same without constraint.
- ``G_[a,b] phi``: the states that can *keep* ``phi`` on ``[a, b]`` (the complement of the paper's
  minimal BRT of the complement, eq. (always_target)): constraint ``h_phi`` on ``[a, b]``, no target.
  Top-level ``G`` formulas (and the state bounds) are constraints of every stage, and once every
  obligation is done they must still hold until their windows end: the last stage ends in the
  *keep* stage, the invariance tube of the ``G`` constraints.
- A conjunction of reach obligations (``F``/``U``) is the conflict of section 3.2.1: multiple
  reach-avoid over their orderings (:mod:`stlreach_lite.mra`), each stage's target intersected
  with the next stage's tube at the same time, ``h̄_T(t, x) = max(h_T, h_R)(t, x)`` (step 2).
  Stages with the same pending obligations and constraint are one stage whose target is the
  ``min`` of their targets (:mod:`stlreach_lite.mra`; each target is one :class:`Reach`).
- A target that is a disjunction of dwells ``G[0,d] psi`` (``F[0,5] (G[0,5] T1 | G[0,5] T2)``)
  ends in the next stage's tube at the end of the dwell, ``s + d``, not at the arrival time ``s``:
  its target at ``s`` is one small solve per arrival time (beyond the paper).
- A nested temporal subformula is compiled inside-out: its own programme's value at ``t = 0`` is a
  time-invariant set that serves as a target or constraint here.
- A conjunct that is a disjunction with temporal parts is solved as its own programme and
  intersected (``max``) with the rest: an over-approximation if they conflict, said with a
  :class:`NaiveConjunctionWarning`.

A :class:`Programme` says all of this without solving anything (it needs neither JAX nor
hj-reachability): ``print(programme)`` shows one line per stage. :mod:`stlreach_lite.executor` runs
it on a grid.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import StrEnum

from . import mra, stl
from .mra import MRAOptions


class NaiveConjunctionWarning(UserWarning):
    """A spec conjoins parts that were solved apart and intersected (over-approximation)."""


@dataclass(frozen=True)
class SetRef:
    """The time-invariant value ``h_phi(x)`` of a formula: an atom or a boolean combination, or, for a
    temporal formula, its own programme's value at ``t = 0``."""

    formula: stl.Formula

    @property
    def temporal(self) -> bool:
        return stl.is_temporal(self.formula)

    def __str__(self) -> str:
        return str(self.formula)


class ReadAt(StrEnum):
    """When a stage reads an earlier node's tube: at its own time ``t``, at time 0, or (a dwell target)
    where the dwell that began at ``s`` ends, ``s + d``."""

    SAME_TIME = "t"
    START = "0"
    DWELL_END = "s + d"


@dataclass(frozen=True)
class TubeRead:
    """An earlier node's tube, read at a time :class:`ReadAt` says."""

    node: str
    at: ReadAt = ReadAt.SAME_TIME

    def __str__(self) -> str:
        node = f"[{self.node}]" if " " in self.node else self.node  # an enumerated ordering's stage
        return f"{node}({self.at})"


@dataclass(frozen=True)
class Term:
    """A target or constraint term, active on ``window`` (seconds from the programme's start)."""

    source: SetRef | TubeRead
    window: tuple[float, float]

    def __str__(self) -> str:
        return f"{self.source} on [{self.window[0]:g}, {self.window[1]:g}]"


@dataclass(frozen=True)
class Dwell:
    """The target at each arrival time ``s`` in ``window``: keep every ``psi`` of one disjunct (each
    ``G[0,b] psi`` over ``[s, s + b]``) with the stage's constraints, and be in the tube of ``then`` at
    ``s + d``, ``d`` the disjunct's longest dwell."""

    disjuncts: tuple[tuple[stl.Always, ...], ...]
    window: tuple[float, float]
    then: str

    def duration(self, disjunct: tuple[stl.Always, ...]) -> float:
        return max(g.b for g in disjunct)

    def __str__(self) -> str:
        parts = " | ".join(" & ".join(map(str, conj)) for conj in self.disjuncts)
        return (f"dwell ({parts}) from s in [{self.window[0]:g}, {self.window[1]:g}], "
                f"then {TubeRead(self.then, ReadAt.DWELL_END)}")


@dataclass(frozen=True)
class Reach:
    """One way to leave a stage: reach obligation ``obligation``'s target. The target at time ``t`` is
    the ``max`` of the target terms (it exists only while every one is active) or the dwell family;
    after ``active_until`` it is never active. ``label``: the obligation's name in the printout
    (:func:`obligation_labels`)."""

    obligation: int
    targets: tuple[Term, ...]
    active_until: float
    dwell: Dwell | None = None
    label: str = ""

    @property
    def reads(self) -> tuple[TubeRead, ...]:
        found = [t.source for t in self.targets if isinstance(t.source, TubeRead)]
        if self.dwell is not None:
            found.append(TubeRead(self.dwell.then, ReadAt.DWELL_END))
        return tuple(found)

    def __str__(self) -> str:
        return str(self.dwell) if self.dwell is not None else " & ".join(map(str, self.targets))


@dataclass(frozen=True)
class Stage:
    """One backward HJ problem. Its target at time ``t`` is the ``min`` over its reaches' targets; the
    constraint is the ``max`` of the active constraint terms and the state bounds. Without reaches
    (the keep stage) the constraint alone must hold at the end.

    ``active_until``: the last time a target can be active. After it the tube is ``+BIG``
    (nothing feasible). ``needed_from``: the first time any reader asks for the tube (the result
    from 0; a dwell that ends in it from its earliest end). The stage is solved backward over
    ``[needed_from, active_until]`` only: no value outside is ever read."""

    name: str
    label: str  # what it solves, for progress bars and the solve log
    reaches: tuple[Reach, ...]
    constraints: tuple[Term, ...]
    active_until: float
    needed_from: float = 0.0
    pending: frozenset[int] = frozenset()

    @property
    def terms(self) -> tuple[Term, ...]:
        """The constraint terms and every reach's target terms."""
        return self.constraints + tuple(t for reach in self.reaches for t in reach.targets)

    @property
    def reads(self) -> tuple[TubeRead, ...]:
        found = [t.source for t in self.constraints if isinstance(t.source, TubeRead)]
        return tuple(found) + tuple(r for reach in self.reaches for r in reach.reads)

    def __str__(self) -> str:
        return self.line()

    def line(self, width: int = 12) -> str:
        """The printout's line, the name in a column ``width`` wide."""
        if not self.reaches:
            target = "none (keep the constraint to the end)"
        elif len(self.reaches) == 1:
            target = str(self.reaches[0])
        else:
            target = "min(" + "; ".join(f"{r.label or r.obligation + 1}: {r}" for r in self.reaches) + ")"
        constraint = " & ".join(["bounds", *map(str, self.constraints)])
        span = (f"[{self.needed_from:g}, {self.active_until:g}] s" if self.needed_from <= self.active_until
                else "nothing (never active when read)")
        return (f"{self.name:<{width}} solve {span}  {self.label}  |  target: {target}  |  "
                f"constraint: {constraint}")


@dataclass(frozen=True)
class Union:
    """``min`` over the member nodes' tubes: the union over orderings."""

    name: str
    members: tuple[str, ...]
    active_until: float
    needed_from: float = 0.0

    def __str__(self) -> str:
        return self.line()

    def line(self, width: int = 12) -> str:
        return f"{self.name:<{width}} = min({', '.join(self.members)})"


@dataclass(frozen=True)
class Obligation:
    """A reach obligation of a conjunction: ``F``/``U`` with its target and constraint."""

    formula: stl.Formula
    window: tuple[float, float]
    target: SetRef
    constraint: SetRef | None  # an until's left side

    @property
    def dwells(self) -> tuple[tuple[stl.Always, ...], ...] | None:
        return dwell_disjuncts(self.target.formula)


@dataclass(frozen=True)
class Programme:
    """The stage problems of one formula over ``[0, horizon]`` and how their tubes combine.

    The value is the ``max`` over ``parts`` (node names, and formulas in ``separate``, each solved as
    its own programme; for a disjunction, the ``min`` over its disjuncts' programmes), with the
    state formulas ``state_parts`` intersected at ``t = 0``. ``keep`` is the invariance stage, cached
    apart because many specs share it."""

    formula: stl.Formula
    horizon: float
    edges: tuple[float, ...]  # window edges: stored times, so they are hit exactly
    keep: Stage | None
    nodes: tuple[Stage | Union, ...]
    parts: tuple[str, ...]
    separate: tuple[stl.Formula, ...] = ()
    state_parts: tuple[SetRef, ...] = ()
    obligations: tuple[Obligation, ...] = ()
    options: MRAOptions = field(default_factory=MRAOptions)
    schedule: mra.MRASchedule | None = None
    #: label -> node whose time-0 value is kept beside the result, where the plan has one node per
    #: ordering or first obligation ("order A -> B", "first F[0,10] goal")
    named: dict[str, str] = field(default_factory=dict)

    @property
    def stages(self) -> tuple[Stage, ...]:
        return ((self.keep,) if self.keep else ()) + tuple(n for n in self.nodes if isinstance(n, Stage))

    def nested(self) -> tuple[stl.Formula, ...]:
        """The temporal formulas whose sets this programme reads: each is a programme of its own."""
        found: list[stl.Formula] = []

        def visit(formula: stl.Formula) -> None:
            if stl.is_temporal(formula) and formula not in found:
                found.append(formula)

        for stage in self.stages:
            for term in stage.terms:
                if isinstance(term.source, SetRef):
                    visit(term.source.formula)
            for reach in stage.reaches:
                for conj in reach.dwell.disjuncts if reach.dwell else ():
                    for g in conj:
                        visit(g.child)
        return tuple(found)

    def __str__(self) -> str:
        return self.text()

    def text(self, brief: bool = False) -> str:
        """The printout: a title, the MRA's counts and options (left out when ``brief``), a line per
        stage, and how the tubes combine into the result."""
        lines = [f"programme of {self.formula} over [0, {self.horizon:g}] s"]
        if self.obligations and not brief:
            names = "; ".join(f"{label} = {o.formula}" for label, o in zip(obligation_labels(self.obligations),
                                                                            self.obligations))
            p = self.schedule
            how = ("one stage per subset" if p.one_per_subset else
                   "suffix sharing" if p.share_suffixes else "full enumeration")
            lines.append(f"MRA over {len(self.obligations)} obligations ({names}): {p.orderings} orderings, "
                         f"{p.stage_solves} stage solves by {how} (one per subset "
                         f"{mra.solves_with_sharing(p.n, one_per_subset=True)}, a stage per obligation "
                         f"{mra.solves_with_sharing(p.n)}, enumeration {mra.solves_full_enumeration(p.n)}); "
                         f"{describe_options(self.options)}")
        nodes = ((self.keep,) if self.keep else ()) + self.nodes
        width = max([12, *(len(node.name) for node in nodes)])
        for node in nodes:
            lines.append("  " + node.line(width))
        combined = [*self.parts, *(f"[{f}]" for f in self.separate)]
        result = "max(" + ", ".join(combined) + ")" if len(combined) > 1 else (combined[0] if combined else
                                                                                  "the state bounds")
        if self.state_parts:
            result += " & at t = 0: " + " & ".join(map(str, self.state_parts))
        lines.append(f"result: {result}")
        for formula in self.separate:
            lines.append(f"  [{formula}] is solved as its own programme and intersected (over-approximates)")
        for formula in self.nested():
            lines.append(f"  set {formula}: its own programme's value at t = 0")
        return "\n".join(lines)


def describe_options(options: MRAOptions) -> str:
    coupling = "time-coupled (next tube at t)" if options.time_coupling else "time-invariant (next set at 0)"
    return f"{coupling}, until constraints {options.until_scope}"


def conjuncts_of(formula: stl.Formula) -> tuple[stl.Formula, ...]:
    """The top-level conjuncts of ``formula`` (itself alone if it is no conjunction)."""
    return formula.children if isinstance(formula, stl.And) else (formula,)


def end_anchored_horizon(formula: stl.Formula, options: MRAOptions | None = None) -> float | None:
    """The mission time ``T`` of ``formula`` when each of its conjuncts is ``F``, ``G`` or ``U`` over a
    window ``[0, T - c]`` (``c >= 0`` fixed, nested operators anywhere inside) and the MRA is
    time-coupled (``options``, default :class:`MRAOptions`), else ``None``.

    Such a spec asks the same of the time that remains at every ``t``: with time-invariant dynamics
    and sets its value depends on ``T - t`` only, ``h_T(t, x) = h_{T'}(t + T' - T, x)`` for ``T' >= T``
    (the :func:`with_horizon` member), so a longer horizon's tube holds every shorter one. The
    time-invariant MRA variant reads the next stage at ``t = 0``, i.e. with the whole horizon left,
    which ties it to ``T``.
    """
    if not (options or MRAOptions()).time_coupling:
        return None
    if all(isinstance(c, (stl.Eventually, stl.Always, stl.Until)) and c.a == 0 for c in conjuncts_of(formula)):
        return formula.horizon()
    return None


def with_horizon(formula: stl.Formula, horizon: float) -> stl.Formula:
    """The member of an :func:`end_anchored_horizon` formula's family with mission time ``horizon``:
    each top-level window ``[0, b]`` becomes ``[0, b + horizon - T]``."""
    if end_anchored_horizon(formula) is None:
        raise ValueError(f"{formula} is not end-anchored: not every conjunct is F, G or U over a window [0, b]")
    shift = float(horizon) - formula.horizon()
    conjuncts = conjuncts_of(formula)
    if min(c.b for c in conjuncts) + shift < 0:
        raise ValueError(f"{formula} has no member with horizon {horizon:g} s: a window would end before 0")
    moved = tuple(dataclasses.replace(c, b=round(c.b + shift, 9)) for c in conjuncts)
    return stl.And(moved) if isinstance(formula, stl.And) else moved[0]


def horizon_family(formula: stl.Formula) -> str:
    """A name of an end-anchored formula's family: its member with the shortest horizon."""
    return str(with_horizon(formula, formula.horizon() - min(c.b for c in conjuncts_of(formula))))


def target_label(formula: stl.Formula) -> str | None:
    """A short name of a target by its regions: ``K1``, ``T1|T2`` (a dwell in either), ``!D``; ``None``
    where a part is no region (a linear predicate)."""
    if isinstance(formula, stl.InRegion):
        return formula.name
    if isinstance(formula, stl.Not):
        inner = target_label(formula.child)
        return None if inner is None else "!" + inner
    if isinstance(formula, (stl.Eventually, stl.Always)):
        return target_label(formula.child)
    if isinstance(formula, (stl.And, stl.Or)):
        parts = [target_label(c) for c in formula.children]
        return None if None in parts else ("&" if isinstance(formula, stl.And) else "|").join(parts)
    return None


def obligation_labels(obligations) -> tuple[str, ...]:
    """The obligations' names in stage names and printouts: each by its target's regions
    (:func:`target_label`: ``W{K1,goal}`` has ``K1`` and ``goal`` still to do), ``o<i>`` where the
    target is no region, and ``<name>#<i>`` where two obligations share a target."""
    labels = [target_label(o.target.formula) or f"o{i + 1}" for i, o in enumerate(obligations)]
    return tuple(f"{label}#{i + 1}" if labels.count(label) > 1 else label for i, label in enumerate(labels))


def dwell_disjuncts(node: stl.Formula) -> tuple[tuple[stl.Always, ...], ...] | None:
    """``node`` as a disjunction of conjunctions of ``G[0,d] psi`` (``psi`` without time), or ``None``."""
    out = []
    for disjunct in node.children if isinstance(node, stl.Or) else (node,):
        conj = conjuncts_of(disjunct)
        if not all(isinstance(c, stl.Always) and c.a == 0 and not stl.is_temporal(c.child) for c in conj):
            return None
        out.append(tuple(conj))
    return tuple(out)


def compile_formula(formula: stl.Formula, options: MRAOptions | None = None) -> Programme:
    """The programme of ``formula`` (any STL formula; conjunctions at the top level are split)."""
    options = options or MRAOptions()
    node = formula.nnf()
    horizon = node.horizon()
    conjuncts = list(conjuncts_of(node))

    state_parts, always, obligations, separate = [], [], [], []
    for c in conjuncts:
        if not stl.is_temporal(c):
            state_parts.append(SetRef(c))
        elif isinstance(c, stl.Always):
            always.append(Term(SetRef(c.child), (c.a, c.b)))
        elif isinstance(c, stl.Eventually):
            obligations.append(Obligation(c, (c.a, c.b), SetRef(c.child), None))
        elif isinstance(c, stl.Until):
            obligations.append(Obligation(c, (c.a, c.b), SetRef(c.right), SetRef(c.left)))
        else:
            separate.append(c)

    edges = [0.0, horizon] + [e for t in always for e in t.window] + [e for o in obligations for e in o.window]
    keep = None
    if always or obligations:
        kept = [c for c in conjuncts if isinstance(c, stl.Always)]
        label = f"keep {' & '.join(map(str, kept)) or 'the state bounds'} until {horizon:g} s"
        keep = Stage("keep", label, (), tuple(always), horizon)

    nodes: list[Stage | Union] = []
    parts: list[str] = []
    named: dict[str, str] = {}
    schedule = None
    if obligations:
        labels = obligation_labels(obligations)
        schedule = mra.schedule(len(obligations), options.share_suffixes, one_per_subset=shares_constraints(options),
                                labels=labels)
        active = {"keep": horizon}
        for step in schedule.steps:
            if isinstance(step, mra.PlannedUnion):
                planned = Union(step.name, step.members, max(active[m] for m in step.members))
            else:
                planned = _mra_stage(step, obligations, labels, always, options, active, horizon)
            active[planned.name] = planned.active_until
            nodes.append(planned)
        parts.append(schedule.result)
        for order, stage_name in schedule.orderings_by_stage.items():
            named["order " + " -> ".join(str(obligations[i].formula) for i in order)] = stage_name
        for first, stage_name in schedule.firsts.items():
            named[f"first {obligations[first].formula}"] = stage_name
    elif keep is not None:
        parts.append("keep")
    keep, nodes = _with_needed_times(keep, nodes, set(parts) | set(named.values()))
    return Programme(formula=node, horizon=horizon, edges=tuple(edges), keep=keep, nodes=tuple(nodes),
                     parts=tuple(parts), separate=tuple(separate), state_parts=tuple(state_parts),
                     obligations=tuple(obligations), options=options, schedule=schedule, named=named)


def shares_constraints(options: MRAOptions) -> bool:
    """Whether the stages of one subset of pending obligations share their constraint (and so merge
    into one stage, :func:`stlreach_lite.mra.schedule`'s ``one_per_subset``): every pending until's
    constraint holds in each of them."""
    return options.share_suffixes and options.until_scope == "pending"


def _mra_stage(step: mra.PlannedStage, obligations: list[Obligation], labels: tuple[str, ...], always: list[Term],
               options: MRAOptions, active: dict[str, float], horizon: float) -> Stage:
    """The stage policy: reach one of ``step.reaches`` first, with ``step.pending`` still to do."""
    scope = step.pending if options.until_scope == "pending" else {r.obligation for r in step.reaches}
    constraints = tuple(always) + tuple(Term(obligations[j].constraint, (0.0, obligations[j].window[1]))
                                        for j in sorted(scope) if obligations[j].constraint is not None)
    reaches = tuple(dataclasses.replace(_reach(obligations[r.obligation], r, options, active, horizon),
                                        label=labels[r.obligation]) for r in step.reaches)
    rest = len(step.pending) - 1
    first = " or ".join(str(obligations[r.obligation].formula) for r in step.reaches)
    label = first + (f" then {rest} more" if rest else "")
    return Stage(step.name, label, reaches, constraints, max(r.active_until for r in reaches), pending=step.pending)


def _reach(o: Obligation, planned: mra.PlannedReach, options: MRAOptions, active: dict[str, float],
           horizon: float) -> Reach:
    i, then = planned.obligation, planned.then
    if not options.time_coupling:
        return Reach(i, (Term(o.target, o.window), Term(TubeRead(then, ReadAt.START), o.window)), o.window[1])
    if o.dwells is not None:
        # the dwell target exists at arrival times s with s + d within the horizon
        until = min(o.window[1], horizon - min(max(g.b for g in conj) for conj in o.dwells))
        return Reach(i, (), until, dwell=Dwell(o.dwells, o.window, then))
    target = (Term(o.target, o.window), Term(TubeRead(then, ReadAt.SAME_TIME), o.window))
    return Reach(i, target, min(o.window[1], active[then]))


def _with_needed_times(keep: Stage | None, nodes: list[Stage | Union], results: set[str]):
    """Each node with the first time any reader asks for its tube (readers come after what they read)."""
    needed = {name: 0.0 for name in results}
    for node in reversed(nodes):
        start = needed.get(node.name, math.inf)
        if isinstance(node, Union):
            for member in node.members:
                needed[member] = min(needed.get(member, math.inf), start)
            continue
        for term in node.terms:
            if isinstance(term.source, TubeRead):
                at = 0.0 if term.source.at == ReadAt.START else start
                needed[term.source.node] = min(needed.get(term.source.node, math.inf), at)
        for dwell in (reach.dwell for reach in node.reaches if reach.dwell is not None):
            shortest = min(dwell.duration(conj) for conj in dwell.disjuncts)
            needed[dwell.then] = min(needed.get(dwell.then, math.inf), max(start, dwell.window[0]) + shortest)
    nodes = [dataclasses.replace(n, needed_from=needed.get(n.name, math.inf)) for n in nodes]
    if keep is not None:
        keep = dataclasses.replace(keep, needed_from=needed.get("keep", math.inf))
    return keep, nodes
