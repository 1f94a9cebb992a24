"""The engine's cost against plain hj-reachability, scenario 1 (either-or) at T = 10 s, per fidelity.

Side by side in one process, both warm (a first run of each compiles), cache off:

- *plain*: one hj-reachability reach-avoid solve, ``hj.solve`` with the postprocessor
  ``max(min(v, h_goal), h_avoid)`` for ``F[0,10] goal`` avoiding O and the state bounds, on the same
  grid, scheme and stored times;
- *engine*: ``reach.feasible_set`` of the whole spec (MRA over the dwell and the goal).

It prints the seconds (median of the repeats), the ratio engine / plain, JAX's compilation (the first
run's extra seconds) and where the engine's time goes, stage by stage: full-grid stages, dwell
sub-problems (batched over arrival times), and the host's share (terms, projections, copies).
Each fidelity runs in its own process so that peaks do not mix.

    .venv/bin/python benchmarks/bench_reach.py                 # both fidelities, median of 3
    .venv/bin/python benchmarks/bench_reach.py paper 1         # one fidelity, one timed run

The same script then checks convergence against ground truth: the free-space reach of
``tests/test_reach.py`` (``F[0,4] B``, bang-bang closed form) on each fidelity's grid, reporting the
farthest disagreement from the true boundary in cells, in 4D and on the figures' plane at rest.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time


def plain_reach_avoid(sc, horizon: float):
    """One plain hj-reachability solve of ``F[0,T] goal`` avoiding O, on the engine's grid and scheme."""
    from stlreach_lite import hjsolve, reach, stl
    from stlreach_lite.executor import Context, invariant_value

    ctx = Context(sc, reach.default_grid(sc), reach.by_fidelity(**reach.ACCURACY[sc.dynamics]),
                  reach.by_fidelity(**reach.TIME_STEP[sc.dynamics]), False, False)
    target = invariant_value(ctx, stl.parse("goal", sc.regions))
    avoid = invariant_value(ctx, stl.parse("!O", sc.regions)).clip(min=ctx.h_state)
    stored = len(ctx.times(horizon, [0.0, horizon]))
    bound = tuple(sc.input_bounds[1].tolist())
    return lambda: hjsolve.plain_reach_avoid(ctx.axes, sc.dynamics, bound, target, avoid, horizon, stored, ctx.accuracy)


def timed(fn, repeats: int) -> tuple[list[float], object]:
    """Seconds of each of ``repeats`` calls, and the last call's result."""
    out, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        out.append(time.perf_counter() - start)
    return out, result


def run_one(fidelity: str, repeats: int) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    from stlreach_lite import reach, scenarios

    sc = scenarios.get("either_or")
    spec = sc.spec(10)
    plain = plain_reach_avoid(sc, 10.0)
    engine = lambda: reach.feasible_set(sc, spec, progress=False, use_cache=False)  # noqa: E731
    cold_plain, cold_engine = timed(plain, 1)[0][0], timed(engine, 1)[0][0]
    plain_s, engine_s = [], []
    for _ in range(repeats):  # interleaved, so that a load on the machine hits both alike
        plain_s += timed(plain, 1)[0]
        seconds, tube = timed(engine, 1)
        engine_s += seconds
    p = tube.provenance
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB -> GiB
    plain_med, engine_med = statistics.median(plain_s), statistics.median(engine_s)
    print(f"{fidelity:>5}: grid {p.grid.describe()} ({tube.values[0].size:,} points), accuracy {p.accuracy}, "
          f"{len(tube.times)} stored times, {os.cpu_count()} cores")
    print(f"       plain hj-reachability F[0,10] goal avoiding O: {plain_med:.1f} s "
          f"({min(plain_s):.1f}-{max(plain_s):.1f}, median of {repeats}; first run {cold_plain:.1f} s)")
    print(f"       engine, whole spec: {engine_med:.1f} s ({min(engine_s):.1f}-{max(engine_s):.1f}; first run "
          f"{cold_engine:.1f} s, i.e. about {cold_engine - engine_med:.0f} s of JAX compilation)")
    print(f"       ratio engine / plain: {engine_med / plain_med:.2f}   peak RSS {peak:.2f} GiB, feasible share of "
          f"the rest slice {float((tube.slice(vx=0, vy=0).values < 0).mean()):.3f}")
    full = tube.values[0].size
    stages = [s for s in p.solves if s.points == full]
    dwells = [s for s in p.solves if s.points != full]
    print(f"       where the time goes (last run, {p.solve_seconds:.1f} s):")
    for s in stages:
        print(f"         full grid  {s.seconds:6.2f} s  {s.steps:5d} steps  host {s.host_seconds:5.2f} s  {s.name}")
    if dwells:
        print(f"         dwell sub-problems: {len(dwells)} batched solves, {sum(s.seconds for s in dwells):.2f} s, "
              f"{sum(s.steps for s in dwells)} steps over {sum(s.points for s in dwells) // len(dwells):,} points "
              "on average")
    rest = p.solve_seconds - sum(s.seconds for s in p.solves)
    print(f"         outside the solves (set values, dwell targets, unions): {rest:.2f} s")
    print("       " + str(reach.programme(sc, spec)).replace("\n", "\n       "))
    check_convergence()


def check_convergence() -> None:
    import numpy as np

    from stlreach_lite import closed_form, reach, scenarios, stl
    from stlreach_lite.regions import Box

    box = Box.from_extent(4, 6, 4, 6)
    sc = scenarios.free_space({"B": box})
    grid = reach.default_grid(sc)
    tube = reach.feasible_set(sc, stl.parse("F[0,4] B", sc.regions), progress=False, use_cache=False)
    states = grid.states()
    inside = sc.in_bounds(states)
    flat = states.reshape(-1, 4)
    tmin = closed_form.box_first_reach_time(flat, box, 0.5, 1.0, 4.0, step=0.01)
    walls = np.ones(len(flat), bool)
    for d in range(2):
        walls &= closed_form.axis_can_stay(flat[:, d], flat[:, 2 + d], 0.0, 10.0, 4.0, 0.5)
    truth = ((tmin <= 4.0) & walls).reshape(inside.shape)
    ours = tube.contains(flat).reshape(inside.shape)
    result = reach.compare_sets(ours, truth, inside)
    print(f"       convergence, free-space F[0,4] B on grid {grid.describe()}: {result.describe()}")
    # the figures' plane: (p_x, p_y) at rest (odd velocity cell counts put a grid point on v = 0)
    rest = tuple(int(np.argmin(abs(axis))) for axis in grid.axes()[2:])
    plane = (slice(None), slice(None), *rest)
    on_plane = reach.compare_sets(ours[plane], truth[plane], inside[plane], margin_cells=1)
    print(f"       on the (p_x, p_y) plane at rest, in position cells: {on_plane.describe()}")


def main(argv: list[str]) -> None:
    if len(argv) >= 2 and argv[1] in ("fast", "paper"):
        run_one(argv[1], int(argv[2]) if len(argv) > 2 else 3)
        return
    print(f"scenario 1 (either_or), T = 10 s, {os.cpu_count()} cores")
    for fidelity in ("fast", "paper"):
        subprocess.run([sys.executable, __file__, fidelity], check=True)


if __name__ == "__main__":
    main(sys.argv)
