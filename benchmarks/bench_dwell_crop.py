"""Scenario 1 cropped around T2 and the goal: does refining the grid keep the T2 states that can meet
``F[0,T-5] G[0,5] T2 & F[0,T] goal`` at T = 8 s? (The convergence question of the engine; the full
map's finer grid costs over 20 minutes a solve, the crop a few.)

The crop keeps T2 and the goal only (T1 and O are far from the states asked about) on bounds that lie
on the full map's grid lines, so its grid points are the full map's. It solves ``F[0,5] G[0,5] T2 &
F[0,10] goal`` and reads it at t = 2 s (the T = 8 s question, as the engine reads a shorter horizon
from a longer tube) at the 100 rest states of a lattice inside T2 (x in {7.05, ..., 7.95}, y in
{4.55, ..., 5.45}). :func:`stlreach_lite.closed_form.dwell_then_touch_time` says every one of them
touches the goal at 7.5 s (x never binds: it stays in T2's and the goal's x range), so every one is
feasible.

    .venv/bin/python benchmarks/bench_dwell_crop.py                       # 41x21 and 61x31
    .venv/bin/python benchmarks/bench_dwell_crop.py --time-left 7.4       # none may be feasible
    .venv/bin/python benchmarks/bench_dwell_crop.py --grids 61x21 --time-step 0.25 --pad none

``--grids NxM``: N position cells per 15 m of the full map and M velocity cells (the paper grid is
41x21, a 1.5 times finer one 61x31). ``--pad``: the dwell sub-grid's padding in cells, or ``none``
for the whole grid (:data:`stlreach_lite.grid.DWELL_PAD_CELLS`). ``--node-at Y``: shift the crop's
y bounds so that a grid point lies at height Y (the grid then no longer matches the full map's).

Measured on 2 cores (scheme ``very_high``, time step 0.5 s unless said; lattice states feasible out of
100): 41x21 96 (68 s; the four corners lost), 41x31 96, 61x31 90 (238 s; the whole top row y = 5.45
lost), 61x31 with time step 0.25 s 90, 61x31 with the dwell on the whole grid 90, 61x21 18 (16 with time
step 0.1 s, the same values), and 41x21 with a grid point at y = 5.533 (as on 61x31) 96.

Against the truth (:func:`stlreach_lite.closed_form.dwell_then_touch_margin`: the value is -0.1 inside,
-0.05 on the lattice's outer rows and columns), 41x21's values are -0.034 to +0.071 off it: up to 0.034
*below* it. ``--y-only`` (T2 and the goal as intervals of p_y, the same truth on the lattice) gives 90/100
and +0.004 to +0.088, the values of the p_y axis alone: a WENO5 artefact of T2 being three grid points
wide in p_x lowers the values inside it, by up to 0.09 (WENO3 shows none), and that is what keeps
41x21's top row. ``--time-left 7.4`` (0.1 s short of the 7.5 s every state needs): 0/100 at 41x21,
values +0.093 to +0.157, so the undershoot puts no infeasible rest state in the set there.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from stlreach_lite import closed_form, convergence, reach, report, scenarios, stl
from stlreach_lite.grid import DWELL_PAD_CELLS


def run(n: int, m: int, time_step: float, node_at: float | None, y_only: bool = False,
        pad: int | None = DWELL_PAD_CELLS, time_left: float = 8.0) -> None:
    sc, points = convergence.crop(n, m, node_at, y_only)
    full = scenarios.get("either_or")
    t2, goal = full.regions["T2"], full.regions["goal"]
    start = time.perf_counter()
    tube = reach.feasible_set(sc, stl.parse(convergence.crop_spec(time_left), sc.regions), grid_points=points,
                              accuracy="very_high", time_step=time_step, progress=False, use_cache=False,
                              dwell_pad_cells=pad)
    seconds = time.perf_counter() - start
    states = convergence.crop_lattice()
    values = tube.value(states, t=convergence.CROP_READ_AT)
    arrival = closed_form.dwell_then_touch_time(states[:, 1], t2.lo[1], t2.hi[1], 5.0, goal.lo[1], 0.5, 1.0)
    truth = arrival <= time_left + 1e-9
    x = states[:, 0]
    error = values + convergence.lattice_truth(time_left)  # the closed form's margin at the same lattice
    print(f"{n}x{m}{' y-only' if y_only else ''}, {time_left:g} s to the goal (grid {tube.values.shape[1:]}, "
          f"time step {time_step:g} s, dwell pad "
          f"{pad}): {int((values < 0).sum())}/100 feasible, closed form {int(truth.sum())}; "
          f"values on the lattice {values.min():+.3f} to {values.max():+.3f}, minus the truth "
          + (f"{np.nanmin(error):+.3f} to {np.nanmax(error):+.3f}" if truth.any() else "- (none feasible)")
          + f"; {seconds:.0f} s", flush=True)
    column = np.isclose(x, 7.45)
    if truth.any():
        print("  at x = 7.45, value minus truth by height:", " ".join(f"{e:+.3f}" for e in error[column]))
    wrongly = int(((values < 0) & ~truth).sum())
    if node_at is None and not y_only and pad == DWELL_PAD_CELLS:  # the crop as the test asks it
        report.add_row("bench_dwell_crop", "Fig. 1 centre, convergence",
                       f"crop around T2, {time_left:g} s to the goal, grid {n}x{m} (very_high): lattice rest states "
                       "feasible / of them infeasible by the closed form", f"- (closed form: {int(truth.sum())})",
                       f"{int((values < 0).sum())}/100 / {wrongly}",
                       f"values {values.min():+.3f} to {values.max():+.3f}; {seconds:.0f} s on 2 cores; "
                       "benchmarks/bench_dwell_crop.py")
        report.write_report()
    lost = states[(values >= 0) & truth]
    if len(lost):
        print(f"  lost: y in {sorted(set(np.round(lost[:, 1], 2).tolist()))}, "
              f"x in {sorted(set(np.round(lost[:, 0], 2).tolist()))}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--grids", default="41x21,61x31", help="NxM levels, comma-separated")
    parser.add_argument("--time-step", type=float, default=0.5)
    parser.add_argument("--pad", default=str(DWELL_PAD_CELLS))
    parser.add_argument("--node-at", type=float, default=None)
    parser.add_argument("--y-only", action="store_true", help="T2 and the goal as intervals of p_y")
    parser.add_argument("--time-left", type=float, default=8.0, help="seconds to the goal from t = 2 s")
    args = parser.parse_args()
    pad = None if args.pad == "none" else int(args.pad)
    for level in args.grids.split(","):
        n, m = (int(k) for k in level.split("x"))
        run(n, m, args.time_step, args.node_at, args.y_only, pad, args.time_left)


if __name__ == "__main__":
    main()
