"""HJ solve cost of scenario 1 (either-or) at T = 10 s in each fidelity.

Prints the grid, its points, the solver's CFL steps, seconds (median of 3 runs after a JIT warm-up
run, cache off) and the peak resident memory of the process. Each fidelity runs in its own
process so that peaks do not mix. The spec's two reach obligations (the dwell and the goal) are
solved by time-coupled multiple reach-avoid: the describe() lines list every solve.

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


def run_one(fidelity: str, repeats: int) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    from stlreach_lite import reach, scenarios

    sc = scenarios.get("either_or")
    spec = sc.spec(10)
    reach.feasible_set(sc, spec, progress=False, use_cache=False)  # JIT warm-up
    seconds, tube = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        tube = reach.feasible_set(sc, spec, progress=False, use_cache=False)
        seconds.append(time.perf_counter() - start)
    s = tube.settings
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB -> GiB
    print(f"{fidelity:>5}: grid {s['grid']} ({tube.values[0].size:,} points), accuracy {s['accuracy']}, "
          f"{len(tube.times)} stored times, {len(s['solves'])} solves, {s['solver_steps']} solver steps, "
          f"{statistics.median(seconds):.1f} s (median of {repeats}; {min(seconds):.1f}-{max(seconds):.1f}), "
          f"peak RSS {peak:.2f} GiB, feasible at rest-slice fraction "
          f"{float((tube.slice(vx=0, vy=0).values < 0).mean()):.3f}")
    print("       " + tube.describe().replace("\n", "\n       "))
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
    print(f"       convergence, free-space F[0,4] B on grid {grid.describe()}: {result.summary()}")
    # the figures' plane: (p_x, p_y) at rest (odd velocity cell counts put a grid point on v = 0)
    rest = tuple(int(np.argmin(abs(axis))) for axis in grid.axes()[2:])
    plane = (slice(None), slice(None), *rest)
    on_plane = reach.compare_sets(ours[plane], truth[plane], inside[plane], margin_cells=1)
    print(f"       on the (p_x, p_y) plane at rest, in position cells: {on_plane.summary()}")


def main(argv: list[str]) -> None:
    if len(argv) >= 2 and argv[1] in ("fast", "paper"):
        run_one(argv[1], int(argv[2]) if len(argv) > 2 else 3)
        return
    print(f"scenario 1 (either_or), T = 10 s, {os.cpu_count()} cores")
    for fidelity in ("fast", "paper"):
        subprocess.run([sys.executable, __file__, fidelity], check=True)


if __name__ == "__main__":
    main(sys.argv)
