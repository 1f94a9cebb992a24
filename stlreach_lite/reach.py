r"""STL to value tubes with hj-reachability: the engine's public face (section 2.2 and 3.2.1 of the
paper, after Chen et al. 2018).

``h(t, x) < 0`` means the spec can still be satisfied from ``x`` at ``t``; the BRT is the feasible
set ``{h < 0}``. A spec is first compiled to a :class:`~stlreach_lite.programme.Programme` of stage
problems (:func:`programme`, which needs no solver), then executed on hj-reachability
(:func:`feasible_set`). The pieces:

- :mod:`~stlreach_lite.programme`: STL to stage problems (targets, constraints, windows, MRA),
- :mod:`~stlreach_lite.mra`: orderings, suffix sharing and the MRA options,
- :mod:`~stlreach_lite.grid`: grids, default resolutions (a map of one's own: from its geometry),
  the memory guard,
- :mod:`~stlreach_lite.resolution`: what a grid resolves of a map, before solving (:func:`resolution`),
- :mod:`~stlreach_lite.values`: atoms and keep-out regions as values on the grid,
- :mod:`~stlreach_lite.executor` and :mod:`~stlreach_lite.hjsolve`: running a programme (the only
  code that imports JAX), with the tube cache,
- :mod:`~stlreach_lite.tube`: the result, with its provenance and slices.
"""

from __future__ import annotations

import time

from . import cache, stl
from .comparison import SetComparison, compare_sets
from .config import by_fidelity
from .grid import (
    ACCURACY,
    DWELL_PAD_CELLS,
    RESOLUTION,
    GridSpec,
    GridTooLargeError,
    default_accuracy,
    default_grid,
    estimate_stage_seconds,
    has_tuned_resolution,
)
from .meta import ENGINE_REVISION
from .mra import TIME_INVARIANT_MRA, MRAOptions
from .programme import NaiveConjunctionWarning, Programme, compile_formula
from .resolution import Resolution, resolution
from .scenarios import Scenario
from .tube import BIG, Provenance, Tube, TubeSlice, free_pair, slice_of
from .values import KEEP_OUT_FLOOR, box_beyond_bounds

__all__ = [
    "ACCURACY", "BIG", "ENGINE_REVISION", "KEEP_OUT_FLOOR", "RESOLUTION", "TIME_INVARIANT_MRA", "TIME_STEP",
    "GridSpec", "GridTooLargeError", "MRAOptions", "NaiveConjunctionWarning", "Programme", "Resolution",
    "SetComparison",
    "Tube", "TubeSlice", "box_beyond_bounds", "compare_sets", "default_grid", "feasible_set", "free_pair",
    "keep", "programme", "resolution", "settled_options", "slice_of", "time_feasible_set", "tube_key",
]

#: Spacing of a tube's stored times (seconds): time-coupled targets are interpolated between them.
TIME_STEP = {
    "double_integrator": {"fast": 0.5, "paper": 0.25},
    "single_integrator": {"fast": 0.02, "paper": 0.02},
}


def _check_spec(sc: Scenario, spec: stl.Formula) -> None:
    dim = spec.state_dim()
    if dim > sc.state_dim:
        raise ValueError(f"the spec uses state index {dim - 1}, but scenario {sc.name} has {sc.state_dim} states")
    for name, box in spec.regions().items():
        if max(box.dims) >= sc.state_dim:
            raise ValueError(f"region {name} constrains state {max(box.dims)}, beyond scenario {sc.name}'s states")


def _parsed(sc: Scenario, spec: stl.Formula | str) -> stl.Formula:
    if isinstance(spec, str):
        spec = stl.parse(spec, sc.regions)
    _check_spec(sc, spec)
    return spec


def programme(sc: Scenario, spec: stl.Formula | str, mra_options: MRAOptions | None = None) -> Programme:
    """The stage problems that :func:`feasible_set` solves for ``spec``: ``print(programme(sc, spec))``
    shows one line per stage (section 3.2.1 made visible). Needs neither JAX nor hj-reachability."""
    return compile_formula(_parsed(sc, spec), mra_options or MRAOptions())


def _context(sc: Scenario, spec: stl.Formula | str, grid_points, accuracy, time_step, mra_options, progress,
             use_cache, dwell_pad_cells):
    from .tube_store import context

    spec = _parsed(sc, spec)
    settled = settled_options(sc, grid_points=grid_points, accuracy=accuracy, time_step=time_step)
    grid = default_grid(sc, settled["grid_points"])
    accuracy, time_step = settled["accuracy"], settled["time_step"]
    if accuracy not in ("low", "medium", "high", "very_high"):
        raise ValueError(f"accuracy {accuracy!r}: use low, medium, high or very_high")
    cache.policy(use_cache)  # checks it
    if dwell_pad_cells is not None and not (isinstance(dwell_pad_cells, int) and dwell_pad_cells >= 0):
        raise ValueError(f"dwell_pad_cells must be a number of cells >= 0 or None, got {dwell_pad_cells!r}")
    return spec, context(sc, grid, accuracy, time_step, progress, use_cache, options=mra_options or MRAOptions(),
                         dwell_pad_cells=dwell_pad_cells)


def tube_key(sc: Scenario, spec: stl.Formula | str, *, grid_points: tuple[int, ...] | None = None,
             accuracy: str | None = None, time_step: float | None = None,
             mra_options: MRAOptions | None = None, dwell_pad_cells: int | None = DWELL_PAD_CELLS) -> str:
    """The cache key of the tube :func:`feasible_set` returns for these arguments (a hash of every
    input, the engine revision included), computed without solving: ``tube.provenance.inputs_key``."""
    from .tube_store import tube_inputs

    spec, ctx = _context(sc, spec, grid_points, accuracy, time_step, mra_options, False, True, dwell_pad_cells)
    return cache.key(tube_inputs(ctx, str(spec), spec.regions()))


def feasible_set(sc: Scenario, spec: stl.Formula | str, *, grid_points: tuple[int, ...] | None = None,
                 accuracy: str | None = None, time_step: float | None = None, mra_options: MRAOptions | None = None,
                 progress: bool = True, use_cache: bool | str = True,
                 dwell_pad_cells: int | None = DWELL_PAD_CELLS) -> Tube:
    """The value tube of ``spec`` for scenario ``sc``: ``tube.contains(x)`` is the BRT of the paper.

    Conjunctions of reach obligations are solved by multiple reach-avoid (:class:`MRAOptions`,
    default time-coupled with suffix sharing). Defaults come from the fidelity: grid points per axis
    inside the state bounds (:data:`RESOLUTION`), solver accuracy (:data:`ACCURACY`) and the spacing
    of stored times (:data:`TIME_STEP`). Tubes, nested sets included, are cached on disk
    (:mod:`stlreach_lite.cache`); ``use_cache="refresh"`` solves anew and stores the result, ``False``
    neither reads nor writes. A spec whose windows all start at 0 and end a fixed time before the
    horizon is read from a longer horizon's cached tube where there is one
    (:func:`~stlreach_lite.programme.end_anchored_horizon`). ``dwell_pad_cells``: the cells around a
    dwell set that its sub-problems are solved on (``None``: the whole grid).
    """
    from .tube_store import compiled_tube, tube_inputs

    spec, ctx = _context(sc, spec, grid_points, accuracy, time_step, mra_options, progress, use_cache,
                         dwell_pad_cells)
    def announce() -> None:
        if progress:
            announce_grid(sc, spec, ctx.grid.points, ctx.accuracy, given=grid_points is not None)

    start = time.perf_counter()
    times, values, parts = compiled_tube(ctx, spec, before_solve=announce)
    provenance = Provenance(
        grid=ctx.grid, accuracy=ctx.accuracy, time_step=ctx.time_step, dynamics=sc.dynamics,
        state_bounds=(tuple(sc.state_bounds[0].tolist()), tuple(sc.state_bounds[1].tolist())),
        mra_options=ctx.options, solves=tuple(ctx.solves), mra=tuple(ctx.mra_log),
        solve_seconds=time.perf_counter() - start, engine_revision=ENGINE_REVISION,
        inputs_key=cache.key(tube_inputs(ctx, str(spec), spec.regions())), cold_seconds=ctx.cold_seconds.get(str(spec)),
        read_from=ctx.read_from.get(str(spec), ""))
    names = tuple(stl.STATE_NAMES[: sc.state_dim]) if sc.dynamics == "double_integrator" else ("px", "py")
    return Tube(values, times, ctx.grid.axes(), str(spec), sc, names, provenance, parts)


def announce_grid(sc: Scenario, spec: stl.Formula, points: tuple[int, ...], accuracy: str, given: bool) -> None:
    """Before a solve: one printed line for a grid chosen from the map's geometry (its estimated time per
    stage solve) and one for a grid that under-resolves the map (:func:`resolution`), nothing otherwise."""
    found = resolution(sc, spec, grid_points=points if given else None, accuracy=accuracy)
    if not given and not has_tuned_resolution(sc):
        seconds = estimate_stage_seconds(sc, found.grid, accuracy, spec.horizon())
        print(f"{sc.name}: grid {'x'.join(map(str, found.grid.points))} cells from the map's geometry "
              f"({found.source}), about {seconds:.0f} s a stage solve on 2 cores (estimated)")
    if not found.resolved:
        print(f"{sc.name}: this grid under-resolves the map: {found.what_is_unresolved()} "
              "(reach.resolution says more)")


def settled_options(sc: Scenario, *, grid_points: tuple[int, ...] | None = None, accuracy: str | None = None,
                    time_step: float | None = None, **options) -> dict:
    """:func:`feasible_set`'s options with this process's fidelity defaults written out (grid points,
    accuracy, time step), so that a worker with another ``STLREACH_FIDELITY`` solves the same question."""
    accuracy = accuracy or default_accuracy(sc)
    return {"grid_points": default_grid(sc, grid_points, accuracy).points,
            "accuracy": accuracy,
            "time_step": float(time_step or by_fidelity(**TIME_STEP[sc.dynamics])), **options}


def keep(tube: Tube, sc: Scenario, spec: stl.Formula | str, *, replace: bool = False, grid_points=None,
         accuracy=None, time_step=None, mra_options=None, dwell_pad_cells=DWELL_PAD_CELLS, **ignored) -> bool:
    """Store a tube solved elsewhere (a worker's, :mod:`stlreach_lite.workers`) in this process's cache,
    under the key :func:`tube_key` gives for the same arguments (``progress`` and ``use_cache`` are
    ignored); ``False`` if one is there already and ``replace`` is not set."""
    from .tube_store import store

    unknown = sorted(set(ignored) - {"progress", "use_cache"})
    if unknown:
        raise TypeError(f"unknown option(s) {', '.join(unknown)}")
    spec, ctx = _context(sc, spec, grid_points, accuracy, time_step, mra_options, False, True, dwell_pad_cells)
    return store(ctx, spec, tube, replace)


def time_feasible_set(sc: Scenario, spec: stl.Formula | str, runs: int = 1, **options) -> tuple[list[float], Tube]:
    """Solve ``spec`` ``runs`` times without reading the cache (Table 1's baseline): the wall-clock
    seconds of each run (the first includes JAX's compilation for a new grid) and the tube. The last
    run stores its tube, so that later notebooks load it."""
    seconds = []
    for run in range(runs):
        start = time.perf_counter()
        store = "refresh" if run == runs - 1 else False
        tube = feasible_set(sc, spec, progress=False, use_cache=store, **options)
        seconds.append(time.perf_counter() - start)
    return seconds, tube
