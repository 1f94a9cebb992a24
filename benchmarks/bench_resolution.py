"""How thin a wall and how narrow a passage the HJ grid resolves: the thresholds behind
``reach.resolution``'s checks.

The double integrator of scenario 1 (``|v_i| <= 1``, ``|u_i| <= 0.5``) on a 3 m x 2 m map, position
cell 0.1 m, the mission ``F[0,6] goal & G[0,6] !low & G[0,6] !high`` from rest at (0.5, 1), the goal
at (2.3-2.7, 0.8-1.2) behind a wall across the map:

- **walls**: a wall ``w`` thick with no slot. The truth: infeasible (the value at the start is
  positive). A negative value means the scheme's values leak through the wall (below the truth).
- **slots**: a wall 0.6 m (6 cells) thick with one slot ``g`` wide, its edges on the cell faces and on
  the nodes. The truth: feasible for every ``g > 0`` with robustness at most ``g / 2``, so a value
  below ``-g / 2`` lies below the truth. Keep-out regions are inflated by half a cell
  (``values.keep_out_value``), so a slot one cell wide has no free width left; a closed slot errs
  conservative.

Measured (2 cores, busy: the solves' times are not the point): every wall from one cell thick holds at
medium (ENO2) and very_high (WENO5); walls of 0.3 and 0.5 cells (asked by hand, not in the sweep) let
the value through, -0.012 and -0.001 at medium, -0.088 and -0.069 at very_high. A slot of one cell
is closed at both; 1.5 cells is open with its
edges on the cell faces and closed with them on the nodes; from 2 cells it is open at both
placements. Every open slot's value lies below the truth: at 1.5, 2 and 2.5 cells by up to 0.12, 0.11 and
0.11 (medium) and 0.24, 0.27 and 0.30 (very_high); a 4-cell slot by 0.03 (medium) and an 8-cell one
not at all; the first-order scheme (low) keeps even a 4-cell slot's value above the truth.

    .venv/bin/python benchmarks/bench_resolution.py                  # medium and very_high
    .venv/bin/python benchmarks/bench_resolution.py medium

It adds one row per part to ``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import os
import sys
import time

from stlreach_lite import reach, report, scenarios

CELL = 0.1  # the grid's position cell (m): 30 x 20 cells over the 3 m x 2 m map
POINTS = (30, 20, 9, 9)
START = (0.5, 1.0, 0.0, 0.0)
WALL_CELLS = (1, 2, 3, 4, 5)
SLOT_CELLS = (1.0, 1.5, 2.0, 2.5)


def wall_scenario(thickness: float, slot: float, centre: float = 1.0) -> scenarios.Scenario:
    """A wall across the map from x = 1.5 - thickness / 2, with a slot ``slot`` wide around ``centre``
    (no slot: ``slot = 0``)."""
    left, right = 1.5 - thickness / 2, 1.5 + thickness / 2
    below, above = centre - slot / 2, centre + slot / 2
    return scenarios.Scenario(
        "slot", f"A {thickness:g} m wall with a {slot:g} m slot", regions={
            "low": (left, right, 0.0, below), "high": (left, right, above, 2.0), "goal": (2.3, 2.7, 0.8, 1.2)},
        roles={"low": "obstacle", "high": "obstacle", "goal": "goal"},
        state_bounds=([0, 0, -1, -1], [3, 2, 1, 1]), input_bounds=([-0.5, -0.5], [0.5, 0.5]),
        spec_template="F[0,{T}] goal & G[0,{T}] !low & G[0,{T}] !high", default_T=6)


def value_at_start(sc: scenarios.Scenario, accuracy: str) -> tuple[float, float]:
    start = time.perf_counter()
    tube = reach.feasible_set(sc, sc.spec(), grid_points=POINTS, accuracy=accuracy, progress=False,
                              use_cache=False)
    return float(tube.value(START)), time.perf_counter() - start


def walls(accuracy: str) -> int | None:
    """The thinnest wall (cells) from which every thicker one holds, or None."""
    holds = {}
    for cells in WALL_CELLS:
        value, seconds = value_at_start(wall_scenario(cells * CELL, 0.0), accuracy)
        holds[cells] = value > 0
        print(f"{accuracy:>10} wall {cells} cells thick: value at start {value:+.3f} "
              f"({'holds' if value > 0 else 'LEAKS: below the truth'}) {seconds:5.1f} s", flush=True)
    thick = [c for c in WALL_CELLS if all(holds[d] for d in WALL_CELLS if d >= c)]
    return min(thick) if thick else None


def slots(accuracy: str) -> float | None:
    """The narrowest slot (cells) open at both placements, from which every wider one is."""
    is_open = {}
    for cells in SLOT_CELLS:
        verdicts = []
        # centre 1.0 puts an even-cell slot's edges on the cell faces; 1.05 on the nodes
        for centre, edges in ((1.0, "faces"), (1.05, "nodes")):
            value, seconds = value_at_start(wall_scenario(6 * CELL, cells * CELL, centre), accuracy)
            verdicts.append(value < 0)
            below = ", below the truth" if value < -cells * CELL / 2 else ""
            print(f"{accuracy:>10} slot {cells:.2f} cells, edges on the {edges}: value at start {value:+.3f} "
                  f"({'open' if value < 0 else 'closed'}{below}; truth <= {-cells * CELL / 2:+.3f}) "
                  f"{seconds:5.1f} s", flush=True)
        is_open[cells] = all(verdicts)
    wide = [c for c in SLOT_CELLS if all(is_open[d] for d in SLOT_CELLS if d >= c)]
    return min(wide) if wide else None


def main(accuracies: list[str]) -> None:
    print(f"position cell {CELL} m, grid points {POINTS}, {os.cpu_count()} cores")
    wall_rows, slot_rows = [], []
    for accuracy in accuracies:
        wall_rows.append(f"{accuracy}: {walls(accuracy)} cells")
        slot_rows.append(f"{accuracy}: {slots(accuracy)} cells")
    print("thinnest wall that holds:", ", ".join(wall_rows))
    print("narrowest slot open at both placements:", ", ".join(slot_rows))
    report.add_row("bench_resolution", "beyond the paper: grid resolution",
                   "thinnest wall the grid holds (truth: every wall holds), in position cells",
                   "-", ", ".join(wall_rows), "thinner walls leak: values below the truth; reach.resolution")
    report.add_row("bench_resolution", "beyond the paper: grid resolution",
                   "narrowest slot the grid keeps open at both placements (truth: any width), in position cells",
                   "-", ", ".join(slot_rows), "walls inflated by half a cell; reach.resolution's passage threshold")
    report.write_report()


if __name__ == "__main__":
    main(sys.argv[1].split(",") if len(sys.argv) > 1 else ["medium", "very_high"])
