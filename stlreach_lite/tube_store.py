"""The tube store: every programme and every keep stage the executor runs is stored under a key of
its formula, the scenario's geometry, every setting and the engine revision (:func:`tube_inputs`), and
an end-anchored spec is read from a longer horizon's stored tube where there is one
(:func:`compiled_tube`). :func:`context` makes the executor's :class:`~stlreach_lite.executor.Context`
with the store's functions in it, so that nested tubes come from here as well.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable

import numpy as np

from . import cache, hjsolve, stl
from .executor import Context, mra_record, solved_tube
from .grid import DWELL_PAD_CELLS
from .meta import ENGINE_REVISION
from .programme import compile_formula, end_anchored_horizon, horizon_family, with_horizon
from .tube import MRARecord, SolveRecord
from .values import KEEP_OUT_FLOOR, box_beyond_bounds


def context(*args, **kwargs) -> Context:
    """A :class:`~stlreach_lite.executor.Context` (the same arguments) whose nested tubes and keep
    stages go through this store."""
    return Context(*args, nested=compiled_tube, stored=cached, **kwargs)


def tube_inputs(ctx: Context, what: str, regions: dict) -> dict:
    """What a tube is stored under: ``what`` (its formula), the geometry of ``regions`` and the scenario,
    every setting and the engine revision."""
    sc = ctx.scenario
    return {
        "what": what,
        "regions": {name: list(box_beyond_bounds(box, sc).extent) for name, box in sorted(regions.items())},
        "state_bounds": [sc.state_bounds[0].tolist(), sc.state_bounds[1].tolist()],
        "input_bounds": [sc.input_bounds[0].tolist(), sc.input_bounds[1].tolist()],
        "dynamics": sc.dynamics,
        "grid": [ctx.grid.points, ctx.grid.pad],
        "accuracy": ctx.accuracy,
        "time_step": ctx.time_step,
        "keep_out_floor": KEEP_OUT_FLOOR,
        "mra": dataclasses.asdict(ctx.options),
        "hj_reachability": hjsolve.hj.__version__,
        "engine_revision": ENGINE_REVISION,
        # the default padding is not in the key, so that tubes keep their keys
        **({} if ctx.dwell_pad_cells == DWELL_PAD_CELLS else {"dwell_pad_cells": ctx.dwell_pad_cells}),
    }


def cached(ctx: Context, what: str, regions: dict, compute, times=None):
    """``compute()`` -> ``(times, values, parts)``, stored under a key of ``what`` (and ``times`` when
    they are given rather than derived from ``what``) and every setting."""
    inputs = tube_inputs(ctx, what, regions)
    if times is not None:
        inputs["times"] = np.round(times, 9).tolist()
    read, write = cache.policy(ctx.use_cache)
    if read:
        hit = cache.load("tubes", inputs)
        if hit is not None:
            ctx.solves.append(SolveRecord(what, 0.0, 0, cached=True))
            ctx.mra_log.extend(_stored_mra_log(hit))
            parts = {k.removeprefix("part:"): v for k, v in hit.items() if k.startswith("part:")}
            if "cold_seconds" in hit:
                ctx.cold_seconds[what] = float(hit["cold_seconds"])
            return hit["times"], hit["values"], parts
    logged, solved = len(ctx.mra_log), len(ctx.solves)
    start = time.perf_counter()
    times, values, parts = compute()
    seconds = time.perf_counter() - start
    cold = not any(s.cached for s in ctx.solves[solved:])  # nothing inside came from the cache
    if cold:
        ctx.cold_seconds[what] = seconds
    if write:
        cache.save("tubes", inputs, _entry(times, values, parts, ctx.mra_log[logged:], seconds if cold else None))
    return times, values, parts


def _entry(times, values, parts: dict, mra_log, cold_seconds: float | None) -> dict:
    """The arrays a tube is stored as: its times and values, the MRA records of its solve, the named
    time-0 values, and the seconds of a solve with nothing cached (when it was one)."""
    log = np.array(json.dumps([dataclasses.asdict(m) for m in mra_log]))
    record = {} if cold_seconds is None else {"cold_seconds": np.array(cold_seconds)}
    return {"times": times, "values": values, "mra_log": log, **record, **{f"part:{k}": v for k, v in parts.items()}}


def store(ctx: Context, formula: stl.Formula, tube, replace: bool = False) -> bool:
    """Store a tube of ``formula`` solved elsewhere (a worker's) under this context's key, unless one is
    there already (``replace=True``: in any case); ``True`` if it was stored. A tube whose inputs key is
    not this context's is refused: it answers another question."""
    inputs = tube_inputs(ctx, str(formula), formula.regions())
    if tube.provenance.inputs_key != cache.key(inputs):
        raise ValueError(f"this tube answers other inputs (key {tube.provenance.inputs_key}) than asked here "
                         f"(key {cache.key(inputs)}): another spec, other settings, or another version")
    if cache.contains("tubes", inputs) and not replace:
        return False
    cache.save("tubes", inputs, _entry(tube.times, tube.values, tube.parts, tube.provenance.mra,
                                       tube.provenance.cold_seconds))
    horizon = end_anchored_horizon(formula, ctx.options)
    if horizon is not None:
        _record_horizon(ctx, formula, horizon)
    return True


def compiled_tube(ctx: Context, formula: stl.Formula, before_solve: Callable[[], None] | None = None):
    """``(times, values, parts)`` of the tube of ``formula`` over its own horizon; ``before_solve()`` is
    called only if it is solved (not read from the cache, nor from a longer horizon's tube).

    An end-anchored spec (:func:`~stlreach_lite.programme.end_anchored_horizon`) solved before at a
    longer horizon ``T'`` is read from that tube, ``h_T(t) = h_{T'}(t + T' - T)``, rather than solved;
    such a tube carries no ``parts`` (they are time-0 values of the longer solve's stages), so a
    programme that enumerates its orderings to show them (``share_suffixes=False``) is always solved."""
    regions = formula.regions()
    horizon = end_anchored_horizon(formula, ctx.options)
    read, write = cache.policy(ctx.use_cache)
    readable = horizon is not None and read and ctx.options.share_suffixes
    if readable and not cache.contains("tubes", tube_inputs(ctx, str(formula), regions)):
        read = _from_longer_horizon(ctx, formula, horizon)
        if read is not None:
            return read
    def solve():
        if before_solve is not None:
            before_solve()
        return solved_tube(ctx, formula)

    result = cached(ctx, str(formula), regions, solve)
    if horizon is not None and write:
        _record_horizon(ctx, formula, horizon)
    return result


def _horizon_index(ctx: Context, formula: stl.Formula) -> tuple[dict, list[float]]:
    """The cache inputs of the list of cached horizons of ``formula``'s family, and the list."""
    inputs = tube_inputs(ctx, "horizons of " + horizon_family(formula), formula.regions())
    hit = cache.load("horizons", inputs)
    return inputs, ([] if hit is None else [float(h) for h in hit["horizons"]])


def _record_horizon(ctx: Context, formula: stl.Formula, horizon: float) -> None:
    """Add ``horizon`` to the index of its family (two writers at once may lose one: a missed read)."""
    inputs, horizons = _horizon_index(ctx, formula)
    if horizon not in horizons:
        cache.save("horizons", inputs, {"horizons": np.array(sorted([*horizons, horizon]))})


def _from_longer_horizon(ctx: Context, formula: stl.Formula, horizon: float):
    """The tube of ``formula`` read from the shortest cached longer horizon whose stored times, shifted
    by the difference, are this horizon's; ``None`` if there is none."""
    _, horizons = _horizon_index(ctx, formula)
    prog = compile_formula(formula, ctx.options)
    times = ctx.times(horizon, prog.edges)
    for longer in sorted(h for h in horizons if h > horizon + 1e-9):
        source = with_horizon(formula, longer)
        hit = cache.load("tubes", tube_inputs(ctx, str(source), formula.regions()))
        if hit is None:
            continue
        offset = longer - horizon
        from_offset = hit["times"] >= offset - 1e-9
        shifted = hit["times"][from_offset] - offset
        if len(shifted) != len(times) or not np.allclose(shifted, times, rtol=0, atol=1e-9):
            continue
        ctx.read_from[str(formula)] = f"the T = {longer:g} s tube from t = {offset:g} s"
        ctx.solves.append(SolveRecord(f"{formula} ({ctx.read_from[str(formula)]})", 0.0, 0, cached=True))
        # the nested programmes' records as stored; this programme's own is rebuilt for this horizon
        ctx.mra_log.extend(m for m in _stored_mra_log(hit) if m.spec != str(source.nnf()))
        if prog.schedule is not None:
            ctx.mra_log.append(mra_record(prog))
        return times, hit["values"][from_offset], {}
    return None


def _stored_mra_log(hit: dict) -> list[MRARecord]:
    """The MRA records stored with a cached tube."""
    return [MRARecord(**{**m, "obligations": tuple(m["obligations"])}) for m in json.loads(str(hit["mra_log"]))]
