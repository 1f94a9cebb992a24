"""stlpy's benchmarks as scenarios (:func:`stlreach_lite.stlpy_scenarios.from_stlpy`): does the HJ engine's BRT
agree with the MILP on which rest states can meet the spec, and does every plan meet stlpy's own formula?

For ``NarrowPassage`` and a seeded ``RandomMultitarget``, both at T = 10 steps of 1 s (at stlpy's usual
25 and 20 every clear rest state on the map is feasible, so there is nothing to disagree on): the BRT
at rest (t = 0) on the engine's grid, then 12 *clear* rest states (6 with ``h <= -0.5``, 6 with
``h >= 0.5``, spread over the map, more than a grid cell from every region) each planned by the MILP
(dt = 1 s, 20 s time limit a state). A state agrees when the MILP finds a plan exactly where the BRT
says feasible. Every plan found is evaluated with stlpy's ``GetSpecification().robustness`` on stlpy's
signal layout ``[p; v; u]``.

Measured (fast fidelity, 2 cores): NarrowPassage 6 of 7 clear states agree, 7 plans, least stlpy
robustness +0.188. The one disagreement, (4.06, 3.29), is the narrow passage itself: its plan runs
through the 0.5 m gap between O1 and O2 with robustness 0.19, and at the fast grid (0.39 m cells)
the half-cell inflation of both walls closes the gap. RandomMultitarget (seed 1) has no clear state
at all: its targets are 1 m wide, so no value is below -0.5, and no infeasible state lies a cell
clear of its obstacles.

    .venv/bin/python benchmarks/bench_stlpy.py            # the fast fidelity (a few minutes on 2 cores)
    .venv/bin/python benchmarks/bench_stlpy.py paper

It adds one row per benchmark to ``paper_figures/REPORT.md`` (its fidelity column says which).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np


def clear_states(sc, tube, count: int = 6, margin: float = 0.5, seed: int = 0) -> np.ndarray:
    """``count`` rest states with ``h <= -margin`` and ``count`` with ``h >= margin`` at t = 0, drawn from
    the grid's positions inside the map and more than a cell from every region (seeded): next to a
    keep-out region the grid's ``h`` is large because the region is inflated, not because the state is
    far from the boundary."""
    px, py = tube.axes[0], tube.axes[1]
    lo, hi = sc.state_bounds
    points = np.array([(x, y, 0.0, 0.0) for x in px for y in py
                       if lo[0] < x < hi[0] and lo[1] < y < hi[1]])
    cell = max(px[1] - px[0], py[1] - py[0])  # keep-outs are inflated by half a cell and interpolated over one
    outside = np.all([box.value(points[:, :2]) > cell for box in sc.regions.values()], axis=0)
    points = points[outside]
    h = tube.value(points, t=0.0)
    rng = np.random.default_rng(seed)
    pick = []
    for chosen in (h <= -margin, h >= margin):
        index = np.flatnonzero(chosen)
        pick.extend(rng.choice(index, size=min(count, len(index)), replace=False).tolist())
    return points[pick]


def run(fidelity: str) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    from stlpy.benchmarks import NarrowPassage, RandomMultitarget

    from stlreach_lite import milp, reach, report, stlpy_scenarios

    print(f"{fidelity} fidelity, {os.cpu_count()} cores")
    for bench in (NarrowPassage(10), RandomMultitarget(3, 2, 2, 10, seed=1)):
        sc = stlpy_scenarios.from_stlpy(bench)
        start = time.perf_counter()
        tube = reach.feasible_set(sc, sc.spec())
        solve = time.perf_counter() - start
        states = clear_states(sc, tube)
        brt = tube.value(states, t=0.0) < 0
        agree, stlpy_rho, planned, unproven = 0, [], 0, 0
        for x0, feasible in zip(states, brt):
            plan = milp.plan(sc, sc.spec(), x0=x0, dt=1.0, time_limit=20.0)
            agree += plan.feasible == bool(feasible)
            unproven += plan.status == "time_limit" and not plan.feasible  # no plan found, none ruled out
            if plan.feasible:
                planned += 1
                y = np.vstack([plan.states.T, np.hstack([plan.inputs.T, np.zeros((2, 1))])])
                stlpy_rho.append(float(bench.GetSpecification().robustness(y, 0)[0]))
        name = type(bench).__name__
        least = f"{min(stlpy_rho):+.3f}" if stlpy_rho else "-"
        print(f"{name}: BRT solved in {solve:.0f} s ({tube.rest_fraction():.3f} of the map at rest); "
              f"BRT and MILP agree on {agree} of {len(states)} clear states ({int(brt.sum())} BRT-feasible); "
              f"{planned} plans, least stlpy robustness {least}; {unproven} without a plan at the 20 s limit "
              "(counted as infeasible, not proven)", flush=True)
        report.add_row("bench_stlpy", "stlpy benchmarks as scenarios",
                       f"{name}: clear rest states where BRT and MILP agree / least stlpy robustness of a plan",
                       "-", f"{agree}/{len(states)} / {least}",
                       f"{planned} plans at dt = 1 s, {unproven} states unplanned at the 20 s limit (not proven "
                       "infeasible); stlpy_scenarios.from_stlpy; benchmarks/bench_stlpy.py")
    report.write_report()


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "fast")
