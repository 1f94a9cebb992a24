"""Runs a :class:`~stlreach_lite.programme.Programme` on a grid with hj-reachability.

The executor turns the programme's sets into values on the grid, solves its stages in order
(:func:`stlreach_lite.hjsolve.solve_stage`), frees each tube after its last reader, and combines the
result, with the memory guard and the progress bars. It keeps nothing: the tubes a programme reads
and its keep stage come through the :class:`Context`'s ``nested`` and ``stored``, which
:mod:`stlreach_lite.tube_store` (the cache and the reuse of longer horizons) fills in.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import hjsolve, stl
from .grid import DWELL_PAD_CELLS, GridSpec, check_memory
from .mra import MRAOptions, solves_full_enumeration, solves_with_sharing
from .programme import (
    Dwell,
    NaiveConjunctionWarning,
    Programme,
    ReadAt,
    SetRef,
    Stage,
    Term,
    Union,
    compile_formula,
)
from .scenarios import Scenario
from .tube import BIG, MRARecord, SolveRecord, at_time
from .values import atom_value, keep_out_value


@dataclass
class Context:
    """What every solve of one ``feasible_set`` call shares. ``window`` restricts the solver to a box of
    grid indices (a sub-grid whose points are grid points), used for dwell sub-problems."""

    scenario: Scenario
    grid: GridSpec
    accuracy: str
    time_step: float
    progress: bool
    use_cache: bool | str  # cache.USE_CACHE, read by the tube store (cache.policy)
    options: MRAOptions = field(default_factory=MRAOptions)
    dwell_pad_cells: int | None = DWELL_PAD_CELLS  # cells around a dwell set in its sub-grid; None: all
    solves: list[SolveRecord] = field(default_factory=list)
    mra_log: list[MRARecord] = field(default_factory=list)
    window: tuple[slice, ...] | None = None
    set_values: dict = field(default_factory=dict)  # formula -> its time-invariant value on this grid
    cold_seconds: dict = field(default_factory=dict)  # what -> seconds of its solve with nothing cached
    read_from: dict = field(default_factory=dict)  # what -> the longer horizon's tube it was read from
    #: where nested tubes come from, ``(ctx, formula) -> (times, values, parts)``, and how a keep stage is
    #: kept, ``(ctx, what, regions, compute, times) -> compute()``'s result: the tube store's functions
    #: (:mod:`stlreach_lite.tube_store`); None: solved here and kept nowhere
    nested: Callable | None = field(default=None, repr=False)
    stored: Callable | None = field(default=None, repr=False)

    def sub(self, window: tuple[slice, ...]) -> Context:
        """The same settings on the grid points ``window`` (their logs are this one's)."""
        return dataclasses.replace(self, window=window, solves=self.solves, mra_log=self.mra_log, set_values={})

    @functools.cached_property
    def axes(self) -> tuple[np.ndarray, ...]:
        full = self.grid.axes()
        return full if self.window is None else tuple(a[w] for a, w in zip(full, self.window))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @functools.cached_property
    def states(self) -> np.ndarray:
        return np.stack(np.meshgrid(*self.axes, indexing="ij"), axis=-1)

    @functools.cached_property
    def solver(self) -> hjsolve.Solver:
        return hjsolve.Solver(self.axes, self.accuracy, self.scenario.dynamics,
                              tuple(self.scenario.input_limit.tolist()))

    @functools.cached_property
    def h_state(self) -> np.ndarray:
        """The state bounds as a value function (negative strictly inside)."""
        lo, hi = self.scenario.state_bounds
        return np.max(np.maximum(lo - self.states, self.states - hi), axis=-1).astype(np.float32)

    def times(self, horizon: float, edges) -> np.ndarray:
        grid = np.arange(0.0, horizon + 1e-9, self.time_step)
        points = np.concatenate([grid, [horizon], [e for e in edges if 0 <= e <= horizon]])
        points = np.unique(np.round(points, 9))
        keep = np.concatenate([[True], np.diff(points) > 1e-6])
        return points[keep]

    def solve(self, stage_label: str, times: np.ndarray, reaches, constraints, terminal=None) -> np.ndarray:
        """One HJ solve on this context's grid, logged, with a progress bar over its intervals."""
        from tqdm.auto import tqdm

        if self.window is None:
            check_memory(self.grid, len(times))
        bar = tqdm(total=len(times) - 1, desc=stage_label, unit="interval", disable=not self.progress, leave=False)
        out, steps, seconds, host = hjsolve.solve_stage(self.solver, self.h_state, times, reaches, constraints,
                                                        terminal, bar=bar)
        bar.close()
        self.solves.append(SolveRecord(stage_label, seconds, steps, host_seconds=host, points=int(np.prod(self.shape))))
        return out

    def solve_batch(self, label: str, times: np.ndarray, constraints, terminals: np.ndarray) -> np.ndarray:
        """A stack of target-free solves on this context's grid (their values at ``times[0]``), logged."""
        out, steps, seconds = hjsolve.solve_batch(self.solver, self.h_state, times, constraints, terminals)
        self.solves.append(SolveRecord(label, seconds, steps * len(terminals), points=int(np.prod(self.shape))))
        return out


# --------------------------------------------------------------------------------------------
# Sets on the grid


def invariant_value(ctx: Context, node: stl.Formula) -> np.ndarray:
    """A time-invariant value on the grid for ``node`` evaluated at the start of its own horizon."""
    if node not in ctx.set_values:
        ctx.set_values[node] = _compute_set_value(ctx, node)
    return ctx.set_values[node]


def _compute_set_value(ctx: Context, node: stl.Formula) -> np.ndarray:
    if isinstance(node, (stl.InRegion, stl.Predicate)):
        return atom_value(node, ctx.states, ctx.scenario).astype(np.float32)
    if isinstance(node, stl.Not):
        dims = node.child.box.dims if isinstance(node.child, stl.InRegion) else range(ctx.scenario.state_dim)
        return keep_out_value(-invariant_value(ctx, node.child), ctx.grid.spacing, dims, ctx.scenario)
    if isinstance(node, (stl.And, stl.Or)) and not SetRef(node).temporal:
        parts = [invariant_value(ctx, c) for c in node.children]
        return (np.max if isinstance(node, stl.And) else np.min)(parts, axis=0)
    return nested_tube(ctx, node)[1][0]


def mra_record(prog: Programme) -> MRARecord:
    """The record of a programme's MRA: its orderings and stage solves against the other policies'."""
    n = len(prog.obligations)
    return MRARecord(str(prog.formula), tuple(str(o.formula) for o in prog.obligations), prog.schedule.orderings,
                     prog.schedule.stage_solves, solves_with_sharing(n, prog.options.until_scope == "pending"),
                     solves_full_enumeration(n))


# --------------------------------------------------------------------------------------------
# Running a programme


def solved_tube(ctx: Context, formula: stl.Formula):
    """``(times, values, parts)``: ``formula`` compiled and run here, without the store."""
    return run(ctx, compile_formula(formula, ctx.options))


def nested_tube(ctx: Context, formula: stl.Formula):
    """The tube of a formula a programme reads (a nested spec, a set with time in it): from the store
    the context was given (:mod:`stlreach_lite.tube_store`), else solved here."""
    return ctx.nested(ctx, formula) if ctx.nested else solved_tube(ctx, formula)


def _dwell_window(ctx: Context, conj) -> tuple[slice, ...] | None:
    """The grid-index box around the states that satisfy every longest-lasting dwell set (they must be
    kept for the whole dwell), ``ctx.dwell_pad_cells`` wider on each side; ``None`` if there is none."""
    d = max(g.b for g in conj)
    inside = np.all([invariant_value(ctx, g.child) <= 0 for g in conj if g.b == d], axis=0)
    if not inside.any():
        return None
    pad = ctx.dwell_pad_cells
    if pad is None:
        return tuple(slice(0, n) for n in inside.shape)
    window = []
    for axis in range(inside.ndim):
        hits = np.flatnonzero(inside.any(axis=tuple(a for a in range(inside.ndim) if a != axis)))
        window.append(slice(max(0, hits[0] - pad), min(inside.shape[axis], hits[-1] + pad + 1)))
    return tuple(window)


def _dwell_targets(ctx: Context, dwell: Dwell, next_tube: np.ndarray, times: np.ndarray, span: slice,
                   constraints: list[hjsolve.ArrayTerm]) -> np.ndarray:
    """Target of a dwell reach at each arrival time ``s = times[k]``, ``k`` in ``span``, in its window:
    keep every ``psi`` of a disjunct over ``[s, s + d]`` (with the stage's constraints) and be in
    ``next_tube`` at ``s + d``.

    One small HJ solve per arrival time and disjunct, on the sub-grid around the dwell set; the
    arrival times whose constraints are active alike are solved together (:func:`hjsolve.solve_batch`).
    Outside the sub-grid the dwell is impossible; there the target is the dwell set's own (positive,
    Lipschitz) value rather than a huge constant, which the HJ scheme would smear into the front."""
    out = np.full((span.stop - span.start,) + ctx.shape, BIG, np.float32)
    for conj in dwell.disjuncts:
        d = dwell.duration(conj)
        kept = np.max([invariant_value(ctx, g.child) for g in conj if g.b == d], axis=0)
        window = _dwell_window(ctx, conj)
        arriving = [k for k in range(span.start, span.stop) if dwell.window[0] - 1e-9 <= times[k]
                    <= dwell.window[1] + 1e-9 and times[k] + d <= times[-1] + 1e-9]
        if window is None:
            for k in arriving:
                out[k - span.start] = np.minimum(out[k - span.start], kept)
            continue
        sub = ctx.sub(window)
        rel_times = ctx.times(d, [e for g in conj for e in (g.a, g.b)])
        intervals = [(a, b) for a, b in zip(rel_times[:-1], rel_times[1:])] + [(t, t) for t in rel_times]
        own = [hjsolve.ArrayTerm(invariant_value(ctx, g.child)[window], (g.a, g.b)) for g in conj]
        groups: dict[tuple, tuple[list[hjsolve.ArrayTerm], list[int]]] = {}  # activity -> (terms, arrivals)
        for k in arriving:
            s = times[k]
            terms = own + [hjsolve.ArrayTerm(c.values[window], (c.window[0] - s, c.window[1] - s)) for c in constraints]
            groups.setdefault(tuple(t.active(i) for i in intervals for t in terms), (terms, []))[1].append(k)
        label = "dwell " + " & ".join(map(str, conj))
        for terms, members in groups.values():
            terminals = np.stack([at_time(times, next_tube, times[k] + d, beyond=BIG)[window] for k in members])
            solved = np.full(terminals.shape, BIG, np.float32)
            live = [i for i, terminal in enumerate(terminals) if not np.all(terminal >= BIG)]
            if live:  # a terminal that is +BIG everywhere stays so: nothing to solve
                solved[live] = sub.solve_batch(f"{label} ({len(live)} arrival times)", rel_times, terms,
                                               terminals[live])
            for k, value_in_window in zip(members, solved):
                value = kept.copy()
                value[window] = value_in_window
                out[k - span.start] = np.minimum(out[k - span.start], value)
    return out


def _array_term(ctx: Context, term: Term, tubes: dict[str, np.ndarray], span: slice) -> hjsolve.ArrayTerm:
    """A term on the grid; a tube read at the same time is cut to the stored times ``span`` solved."""
    source = term.source
    if isinstance(source, SetRef):
        return hjsolve.ArrayTerm(invariant_value(ctx, source.formula), term.window)
    tube = tubes[source.node]
    if source.at == ReadAt.START:
        return hjsolve.ArrayTerm(tube[0], term.window)
    return hjsolve.ArrayTerm(tube[span], term.window, over_time=True)


def solved_span(stage: Stage, times: np.ndarray) -> tuple[int, int]:
    """The stored times ``times[first:end]`` a stage is solved over: from the last stored time at or
    before ``needed_from`` (a reader may interpolate from there) to ``active_until``."""
    end = int(np.searchsorted(times, stage.active_until + 1e-9))
    first = max(0, int(np.searchsorted(times, stage.needed_from + 1e-9)) - 1) if np.isfinite(stage.needed_from) else end
    return min(first, end), end


def _solve_stage(ctx: Context, stage: Stage, times: np.ndarray, tubes: dict[str, np.ndarray]) -> np.ndarray:
    """The stage's tube on ``times``, solved over :func:`solved_span`. After ``active_until`` the target
    is inactive everywhere, so the tube is ``+BIG`` there (an HJ step keeps a constant); before
    ``needed_from`` nothing reads it, and it is NaN there, so that a read would show."""
    first, end = solved_span(stage, times)
    out = np.full((len(times),) + ctx.shape, BIG, np.float32)
    out[:first] = np.nan
    if first == end:
        return out
    span = slice(first, end)
    constraints = [_array_term(ctx, t, tubes, span) for t in stage.constraints]
    reaches = []
    for reach in stage.reaches:
        if reach.dwell is not None:
            family = _dwell_targets(ctx, reach.dwell, tubes[reach.dwell.then], times, span, constraints)
            reaches.append([hjsolve.ArrayTerm(family, reach.dwell.window, over_time=True)])
        else:
            reaches.append([_array_term(ctx, t, tubes, span) for t in reach.targets])
    out[span] = ctx.solve(stage.label, times[span], reaches, constraints)
    return out


def _last_reads(prog: Programme) -> dict[str, int]:
    """For each node, the index of the last node that reads it (its tube can go after that)."""
    last: dict[str, int] = {}
    for index, node in enumerate(prog.nodes):
        reads = [r.node for r in node.reads] if isinstance(node, Stage) else list(node.members)
        for name in reads:
            last[name] = index
    return last


def run(ctx: Context, prog: Programme):
    """``(times, values, named)``: the programme's tube over its stored times and the named time-0
    values beside it."""
    times = ctx.times(prog.horizon, prog.edges)
    K = len(times)
    tubes: dict[str, np.ndarray] = {}
    if prog.keep is not None:
        keep = prog.keep
        regions = {k: v for term in keep.constraints for k, v in term.source.formula.regions().items()}
        first, _ = solved_span(keep, times)
        what = keep.label + (f" (solved from {times[first]:g} s)" if first else "")
        compute = lambda: (times, _solve_stage(ctx, keep, times, {}), {})  # noqa: E731
        tubes["keep"] = (ctx.stored(ctx, what, regions, compute, times) if ctx.stored else compute())[1]

    named: dict[str, np.ndarray] = {}
    if prog.nodes:
        n = len(prog.obligations)
        if ctx.window is None:  # the widest level of the subset programme is alive with the stage's tubes
            dwell_families = sum(o.dwells is not None for o in prog.obligations)  # one each, in a merged stage
            check_memory(ctx.grid, K, tubes=3 + math.comb(n, n // 2) + dwell_families)
        last = _last_reads(prog)
        wanted = set(prog.parts) | set(prog.named.values())
        for index, node in enumerate(prog.nodes):
            if isinstance(node, Union):
                value = tubes[node.members[0]]
                for member in node.members[1:]:
                    value = np.minimum(value, tubes[member])
                tubes[node.name] = value
            else:
                tubes[node.name] = _solve_stage(ctx, node, times, tubes)
            for label, name in prog.named.items():
                if name == node.name:
                    named[label] = tubes[name][0].copy()
            for name in [m for m, i in last.items() if i == index and m not in wanted and m in tubes]:
                del tubes[name]
        ctx.mra_log.append(mra_record(prog))

    parts = [tubes[name] for name in prog.parts]
    conjuncts = len(prog.formula.children) if isinstance(prog.formula, stl.And) else 1
    for formula in prog.separate:
        if conjuncts > 1:
            warnings.warn(f"{formula} is solved on its own and intersected with the rest of {prog.formula} (max), "
                          "which over-approximates if they conflict", NaiveConjunctionWarning, stacklevel=4)
        disjuncts = formula.children if isinstance(formula, stl.Or) else (formula,)
        parts.append(np.min([_resampled(ctx, d, times) for d in disjuncts], axis=0))
    if not parts:  # a state formula: only the bounds constrain later times
        parts.append(np.broadcast_to(ctx.h_state, (K,) + ctx.shape))
    values = np.max(parts, axis=0) if len(parts) > 1 else parts[0].copy()
    if prog.state_parts:
        values[0] = np.max([values[0], *(invariant_value(ctx, p.formula) for p in prog.state_parts)], axis=0)
    return times, values.astype(np.float32), named


def _resampled(ctx: Context, formula: stl.Formula, times: np.ndarray) -> np.ndarray:
    """A formula's own tube on ``times`` (constant after its own horizon ends)."""
    sub_times, sub_values, _ = nested_tube(ctx, formula)
    index = np.clip(np.searchsorted(sub_times, times - 1e-9), 0, len(sub_times) - 1)
    return sub_values[index]
