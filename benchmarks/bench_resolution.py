"""How narrow a passage the HJ grid keeps open: the threshold behind ``reach.resolution``'s gap check.

A wall across a small map (3 m x 2 m, the double integrator of scenario 1: ``|v_i| <= 1``,
``|u_i| <= 0.5``) with one slot of width ``g``; the mission ``F[0,6] goal & G[0,6] !wall`` from rest on
the slot's left, the goal on its right. A point robot can always pass (the truth: feasible for every
``g > 0``, with robustness ``g / 2`` at most), so the engine's value at the start says whether the grid
keeps the slot open. Keep-out regions are inflated by half a cell (``values.keep_out_value``), so a
slot narrower than one cell is closed by construction; this measures how much wider it must be, per
scheme, with the slot's edges on grid nodes and between them.

    .venv/bin/python benchmarks/bench_resolution.py          # about 2 minutes on 2 cores

It adds one row to ``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import os
import sys
import time

from stlreach_lite import reach, report, scenarios

CELL = 0.1  # the grid's position cell (m): 30 x 20 cells over the 3 m x 2 m map
SLOT_CELLS = (1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0)
START = (0.5, 1.0, 0.0, 0.0)


def slot_scenario(width: float, centre: float) -> scenarios.Scenario:
    below, above = centre - width / 2, centre + width / 2
    return scenarios.Scenario(
        "slot", f"A {width:.3f} m slot", regions={
            "low": (1.4, 1.6, 0.0, below), "high": (1.4, 1.6, above, 2.0), "goal": (2.3, 2.7, 0.8, 1.2)},
        roles={"low": "obstacle", "high": "obstacle", "goal": "goal"},
        state_bounds=([0, 0, -1, -1], [3, 2, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
        spec_template="F[0,{T}] goal & G[0,{T}] !low & G[0,{T}] !high", default_T=6)


def main(accuracies: list[str]) -> None:
    points = (30, 20, 9, 9)
    print(f"slot across a wall, position cell {CELL} m, grid points {points}, {os.cpu_count()} cores")
    print(f"{'scheme':>10} {'slot (cells)':>12} {'edges':>10} {'value at start':>15} {'open':>5} {'solve':>7}")
    smallest_open = {}
    for accuracy in accuracies:
        for cells in SLOT_CELLS:
            verdicts = []
            # centre 1.0 puts an even-cell slot's edges on the cell faces; 1.05 between them (on nodes)
            for centre, edges in ((1.0, "faces"), (1.05, "nodes")):
                sc = slot_scenario(cells * CELL, centre)
                start = time.perf_counter()
                tube = reach.feasible_set(sc, sc.spec(), grid_points=points, accuracy=accuracy, progress=False,
                                          use_cache=False)
                value = float(tube.value(START))
                verdicts.append(value < 0)
                print(f"{accuracy:>10} {cells:>12.2f} {edges:>10} {value:>+15.3f} {str(value < 0):>5} "
                      f"{time.perf_counter() - start:>5.1f} s", flush=True)
            if all(verdicts) and accuracy not in smallest_open:
                smallest_open[accuracy] = cells
    summary = ", ".join(f"{a}: {smallest_open.get(a, 'none')} cells" for a in accuracies)
    print(f"narrowest slot open at both placements: {summary}")
    report.add_row("bench_resolution", "beyond the paper: grid resolution",
                   "narrowest slot the grid keeps open (truth: any width), in position cells",
                   "-", summary, "walls inflated by half a cell; reach.resolution's gap threshold")
    report.write_report()


if __name__ == "__main__":
    main(sys.argv[1].split(",") if len(sys.argv) > 1 else ["medium", "very_high"])
