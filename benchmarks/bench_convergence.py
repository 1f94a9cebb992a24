"""Does the engine converge under grid refinement? Scenario 1's T2 states at rest against the closed form.

The question: at T = 8 s every rest state strictly inside T2 with ``p_x`` in T2's and the goal's common
range can dwell in T2 and then reach the goal (:func:`stlreach_lite.closed_form.dwell_then_touch_time`:
7.5 s). :func:`stlreach_lite.closed_form.dwell_then_touch_margin` gives the robustness ``r`` with which
it can, so the engine's value there should be ``-r`` (0.1 m inside, 0.05 m on the lattice's outer rows),
and a converging engine moves towards it.

Two parts, each with a ``--...grids`` option (``NxM``: N position cells per axis over the 15 m map,
M velocity cells per axis; the paper grid is 41x21):

- **the full map**, ``sc.spec(10)`` at the paper fidelity's scheme and time step, read at t = 2 s for
  T = 8 s: the shares of the map at rest (T = 10 and 8 s), the 100 rest states of the lattice
  ``x in {7.05, ..., 7.95}, y in {4.55, ..., 5.45}`` that are feasible, and the engine's value minus the
  truth on them (negative: below the truth, i.e. more feasible than it is). A level the cache holds
  is read from it (its solve time is the stored one). 61x31 takes about 23 minutes on 2 cores.
- **the p_y axis alone** (:func:`stlreach_lite.scenarios.either_or_vertical`, the same grid lines in
  p_y), at many levels in seconds: the lattice's 10 heights and the same error.

    .venv/bin/python benchmarks/bench_convergence.py                                  # both parts
    .venv/bin/python benchmarks/bench_convergence.py --grids 41x21 --axis-grids 41x21,81x41
    .venv/bin/python benchmarks/bench_convergence.py --grids none                     # the axis alone

Each full-map level and the axis part add a row to ``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("STLREACH_FIDELITY", "paper")

from bench_dwell_crop import lattice, truth_margin  # noqa: E402

from stlreach_lite import closed_form, reach, report, scenarios  # noqa: E402

A_MAX, V_MAX, DWELL = 0.5, 1.0, 5.0
T2_Y, GOAL_Y = (4.5, 5.5), (8.0, 9.0)
HEIGHTS = np.arange(4.55, 5.5, 0.1)  # the lattice's heights (bench_dwell_crop.lattice), for the p_y axis alone


def parse_levels(text: str) -> list[tuple[int, int]]:
    if text.strip().lower() == "none":
        return []
    return [tuple(int(n) for n in level.lower().split("x")) for level in text.split(",")]


def full_map(levels: list[tuple[int, int]]) -> None:
    sc = scenarios.get("either_or")
    states = lattice()
    margin = truth_margin(states, 8.0)
    print(f"full map, scheme {reach.ACCURACY['double_integrator']['paper']}, time step "
          f"{reach.TIME_STEP['double_integrator']['paper']} s, {os.cpu_count()} cores")
    print(f"{'grid':>16} {'solve':>8} {'rest T=10':>10} {'rest T=8':>9} {'lattice T=8':>12} {'value - truth':>16}")
    for n, m in levels:
        points = (n, n, m, m)
        start = time.perf_counter()
        tube10 = reach.feasible_set(sc, sc.spec(10), grid_points=points)
        seconds = time.perf_counter() - start
        stored = tube10.provenance.cold_seconds
        tube8 = reach.feasible_set(sc, sc.spec(8), grid_points=points)
        values = tube8.value(states)
        error = values + margin
        solve = f"{stored:.0f} s*" if seconds < 0.5 * (stored or 0) else f"{seconds:.0f} s"
        grid = "x".join(map(str, tube10.values.shape[1:]))
        count = int((values < 0).sum())
        print(f"{grid:>16} {solve:>8} {tube10.rest_fraction():>10.4f} {tube8.rest_fraction():>9.4f} "
              f"{count:>8}/100 {error.min():+.3f}..{error.max():+.3f}", flush=True)
        report.add_row("bench_convergence", "Fig. 1 centre, convergence",
                       f"T2 at rest, T = 8 s, grid {grid}: lattice states feasible (closed form 100) / value "
                       "minus truth / shares at rest T = 10, 8 s",
                       "-", f"{count}/100 / {error.min():+.3f} to {error.max():+.3f} / "
                       f"{tube10.rest_fraction():.4f}, {tube8.rest_fraction():.4f}",
                       "truth: closed_form.dwell_then_touch_margin; below it (negative) where WENO5 undershoots "
                       "inside T2, 3 grid points wide in p_x at 45x45 (bench_dwell_crop.py --y-only removes it)")
    if levels:
        print("  * read from the cache: the solve time it was stored with")


def axis(levels: list[tuple[int, int]]) -> None:
    sc = scenarios.either_or_vertical()
    states = np.stack([HEIGHTS, 0 * HEIGHTS], axis=1)
    margin = closed_form.dwell_then_touch_margin(HEIGHTS, *T2_Y, DWELL, *GOAL_Y, 8.0, A_MAX, V_MAX)
    print("\nthe p_y axis alone, the same scheme and time step (truth: 0.1 inside, 0.05 on the outer heights)")
    print(f"{'grid':>10} {'solve':>7} {'lattice T=8':>12} {'value - truth':>16}")
    rows = []
    for n, m in levels:
        start = time.perf_counter()
        tube = reach.feasible_set(sc, sc.spec(10), grid_points=(n, m), use_cache=False, progress=False)
        seconds = time.perf_counter() - start
        error = tube.value(states, t=2.0) + margin
        count = int((tube.value(states, t=2.0) < 0).sum())
        print(f"{n:>5}x{m:<4} {seconds:>5.1f} s {count:>9}/10 {error.min():+.3f}..{error.max():+.3f}", flush=True)
        rows.append(f"{n}x{m}: {count}/10, {error.max():+.3f}")
    if rows:
        report.add_row("bench_convergence", "Fig. 1 centre, convergence",
                       "p_y axis alone, T2 at rest, T = 8 s: heights feasible / largest value minus truth",
                       "-", "; ".join(rows),
                       "conservative at every level (never below the truth); scenarios.either_or_vertical")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--grids", default="41x21,61x31", help="full-map levels NxM, or none")
    parser.add_argument("--axis-grids", default="41x21,61x31,81x41,121x61,161x81,241x121",
                        help="p_y-axis levels NxM, or none")
    args = parser.parse_args()
    full_map(parse_levels(args.grids))
    axis(parse_levels(args.axis_grids))
    report.write_report()


if __name__ == "__main__":
    main()
