r"""STL to value tubes with hj-reachability: the engine's public face (section 2.2 and 3.2.1 of the
paper, after Chen et al. 2018).

``h(t, x) < 0`` means the spec can still be satisfied from ``x`` at ``t``; the BRT is the feasible
set ``{h < 0}``. A spec is first compiled to a :class:`~stlreach_lite.programme.Programme` of stage
problems (:func:`programme`, which needs no solver), then executed on hj-reachability
(:func:`feasible_set`). The pieces:

- :mod:`~stlreach_lite.programme`: STL to stage problems (targets, constraints, windows, MRA),
- :mod:`~stlreach_lite.mra`: orderings, suffix sharing and the MRA options,
- :mod:`~stlreach_lite.grid`: grids, default resolutions, the memory guard,
- :mod:`~stlreach_lite.values`: atoms and keep-out regions as values on the grid,
- :mod:`~stlreach_lite.executor` and :mod:`~stlreach_lite.hjsolve`: running a programme (the only
  code that imports JAX), with the tube cache,
- :mod:`~stlreach_lite.tube`: the result, with its provenance and slices.
"""

from __future__ import annotations

import time

from . import stl
from .comparison import SetComparison, compare_sets
from .config import by_fidelity
from .grid import RESOLUTION, GridSpec, GridTooLargeError, default_grid
from .meta import ENGINE_REVISION
from .mra import TIME_INVARIANT_MRA, MRAOptions
from .programme import NaiveConjunctionWarning, Programme, compile_formula
from .scenarios import Scenario
from .tube import BIG, Provenance, Tube, TubeSlice, free_pair, slice_of
from .values import KEEP_OUT_FLOOR, box_beyond_bounds

__all__ = [
    "ACCURACY", "BIG", "ENGINE_REVISION", "KEEP_OUT_FLOOR", "RESOLUTION", "TIME_INVARIANT_MRA", "TIME_STEP",
    "GridSpec", "GridTooLargeError", "MRAOptions", "NaiveConjunctionWarning", "Programme", "SetComparison",
    "Tube", "TubeSlice", "box_beyond_bounds", "compare_sets", "default_grid", "feasible_set", "free_pair",
    "programme", "slice_of", "time_feasible_set", "tube_key",
]

#: hj-reachability accuracy per dynamics and fidelity, chosen against the closed forms
#: (``benchmarks/bench_reach.py``: free-space ``F[0,4] B``, the boundary's distance from the true one in
#: cells; all errors conservative). Double integrator, 45 x 45 x 25 x 25 (the paper grid): "medium"
#: (ENO2, RK2) and "high" (WENO3) 2 cells on the figures' (p_x, p_y) plane at rest, "very_high" (WENO5,
#: RK3) 1 cell (2 in 4D) at 1.3 to 1.9 times medium's time. The error shrinks only like the square
#: root of the cell (0.43 -> 0.33 m from 35 to 61 position cells with medium), so a finer grid is
#: further off in cells: the paper fidelity takes the higher-order scheme, the fast one the cheaper.
#: "low" is too dissipative (1024 free-space points wrong more than two cells from the boundary).
#: 2D problems are cheap enough for "high", which chained MRA stages need.
ACCURACY = {
    "double_integrator": {"fast": "medium", "paper": "very_high"},
    "single_integrator": {"fast": "high", "paper": "high"},
}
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
             use_cache):
    from .executor import Context

    spec = _parsed(sc, spec)
    grid = default_grid(sc, grid_points)
    accuracy = accuracy or by_fidelity(**ACCURACY[sc.dynamics])
    if accuracy not in ("low", "medium", "high", "very_high"):
        raise ValueError(f"accuracy {accuracy!r}: use low, medium, high or very_high")
    time_step = float(time_step or by_fidelity(**TIME_STEP[sc.dynamics]))
    if use_cache not in (True, False, "refresh"):
        raise ValueError(f"use_cache must be True, False or 'refresh', got {use_cache!r}")
    return spec, Context(sc, grid, accuracy, time_step, progress, use_cache, options=mra_options or MRAOptions())


def tube_key(sc: Scenario, spec: stl.Formula | str, *, grid_points: tuple[int, ...] | None = None,
             accuracy: str | None = None, time_step: float | None = None,
             mra_options: MRAOptions | None = None) -> str:
    """The cache key of the tube :func:`feasible_set` returns for these arguments (a hash of every
    input, the engine revision included), computed without solving: ``tube.provenance.inputs_key``."""
    from . import cache

    spec, ctx = _context(sc, spec, grid_points, accuracy, time_step, mra_options, False, True)
    return cache.key(ctx.cache_inputs(str(spec), spec.regions()))


def feasible_set(sc: Scenario, spec: stl.Formula | str, *, grid_points: tuple[int, ...] | None = None,
                 accuracy: str | None = None, time_step: float | None = None, mra_options: MRAOptions | None = None,
                 progress: bool = True, use_cache: bool | str = True) -> Tube:
    """The value tube of ``spec`` for scenario ``sc``: ``tube.contains(x)`` is the BRT of the paper.

    Conjunctions of reach obligations are solved by multiple reach-avoid (:class:`MRAOptions`,
    default time-coupled with suffix sharing). Defaults come from the fidelity: grid points per axis
    inside the state bounds (:data:`RESOLUTION`), solver accuracy (:data:`ACCURACY`) and the spacing
    of stored times (:data:`TIME_STEP`). Tubes, nested sets included, are cached on disk
    (:mod:`stlreach_lite.cache`); ``use_cache="refresh"`` solves anew and stores the result, ``False``
    neither reads nor writes. A spec whose windows all start at 0 and end a fixed time before the
    horizon is read from a longer horizon's cached tube where there is one
    (:func:`~stlreach_lite.programme.end_anchored_horizon`).
    """
    from . import cache
    from .executor import compiled_tube

    spec, ctx = _context(sc, spec, grid_points, accuracy, time_step, mra_options, progress, use_cache)
    start = time.perf_counter()
    times, values, parts = compiled_tube(ctx, spec)
    provenance = Provenance(
        grid=ctx.grid, accuracy=ctx.accuracy, time_step=ctx.time_step, dynamics=sc.dynamics,
        state_bounds=(tuple(sc.state_bounds[0].tolist()), tuple(sc.state_bounds[1].tolist())),
        mra_options=ctx.options, solves=tuple(ctx.solves), mra=tuple(ctx.mra_log),
        solve_seconds=time.perf_counter() - start, engine_revision=ENGINE_REVISION,
        inputs_key=cache.key(ctx.cache_inputs(str(spec), spec.regions())), cold_seconds=ctx.cold_seconds.get(str(spec)),
        read_from=ctx.read_from.get(str(spec), ""))
    names = tuple(stl.STATE_NAMES[: sc.state_dim]) if sc.dynamics == "double_integrator" else ("px", "py")
    return Tube(values, times, ctx.grid.axes(), str(spec), sc.name, names, provenance, parts)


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
