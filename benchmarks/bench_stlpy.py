"""stlpy's benchmarks as scenarios (:func:`stlreach_lite.stlpy_scenarios.from_stlpy`): does the HJ engine's BRT
agree with the MILP on which rest states can meet the spec, and does every plan meet stlpy's own formula?

For ``NarrowPassage`` at T = 7 steps of 1 s and a seeded ``RandomMultitarget`` at T = 10 (at stlpy's
usual 25 and 20, and for the narrow passage already at 10, every clear rest state on the map is
feasible, so there is nothing to disagree on): the BRT at rest (t = 0) on the engine's grid, then 12
*clear* rest states (6 with ``h <= -0.25``, 6 with ``h >= 0.25``, spread over the map, more than a grid
cell from every region: :data:`CLEAR` says why 0.25) each planned by the MILP (dt = 1 s, 20 s time
limit a state). A state agrees when the MILP finds a plan exactly where the BRT says feasible. Every
plan found is evaluated with stlpy's ``GetSpecification().robustness`` on stlpy's signal layout
``[p; v; u]``.

Measured (fast fidelity, 2 cores): NarrowPassage 10 of 12 agree, least stlpy robustness +0.107;
RandomMultitarget (seed 1) 11 of 12, +0.044. Each disagreement is a start the BRT calls infeasible
and the MILP plans, through a passage about as narrow as the fast grid's cells (0.39 m on the
12 m map): the narrow passage's two 0.5 m gaps (between O1 and O2, and under O3 along the map's edge)
close when both walls are inflated by half a cell. At the paper fidelity (0.3 m cells) the narrow
passage agrees on 12 of 12 (least stlpy robustness +0.500); its T = 10 s BRT agrees on all 6 of its
clear states and has no clear infeasible state left (the fast grid's were the grid's), which is why
this benchmark asks T = 7.

    .venv/bin/python benchmarks/bench_stlpy.py            # the fast fidelity (a few minutes on 2 cores)
    .venv/bin/python benchmarks/bench_stlpy.py paper
    .venv/bin/python benchmarks/bench_stlpy.py fast NarrowPassage   # one of them

It adds one row per benchmark to ``paper_figures/REPORT.md`` (its fidelity column says which).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

#: How far from the BRT's boundary a state must be to count as clear. Every target of these two
#: benchmarks is 1 m wide, so no value is below -0.5 (the centre of a target, at rest), and a margin
#: of 0.5 would leave one feasible state at most. Half of that, a quarter of a target, on both sides.
CLEAR = 0.25


def clear_states(sc, tube, count: int = 6, margin: float = CLEAR, seed: int = 0) -> np.ndarray:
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


def run(fidelity: str, only: list[str]) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    from stlpy.benchmarks import NarrowPassage, RandomMultitarget

    from stlreach_lite import milp, reach, report, stlpy_scenarios

    print(f"{fidelity} fidelity, {os.cpu_count()} cores")
    for bench in (NarrowPassage(7), RandomMultitarget(3, 2, 2, 10, seed=1)):
        if only and type(bench).__name__ not in only:
            continue
        sc = stlpy_scenarios.from_stlpy(bench)
        print(reach.resolution(sc, sc.spec()).summary())  # the grid from the map's geometry, before solving
        start = time.perf_counter()
        tube = reach.feasible_set(sc, sc.spec())
        solve = time.perf_counter() - start
        solve = tube.provenance.cold_seconds or solve  # a tube from the cache: the seconds of its cold solve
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
        grid = "x".join(map(str, tube.provenance.grid.points))
        print(f"{name}: BRT on {grid} cells solved in {solve:.0f} s ({tube.rest_fraction():.3f} of the map at rest); "
              f"BRT and MILP agree on {agree} of {len(states)} clear states ({int(brt.sum())} BRT-feasible); "
              f"{planned} plans, least stlpy robustness {least}; {unproven} without a plan at the 20 s limit "
              "(counted as infeasible, not proven)", flush=True)
        report.add_row("bench_stlpy", "stlpy benchmarks as scenarios",
                       f"{name}: clear rest states where BRT and MILP agree / least stlpy robustness of a plan",
                       "-", f"{agree}/{len(states)} / {least}",
                       f"grid {grid} cells from the map's geometry ({solve:.0f} s, {os.cpu_count()} cores); "
                       f"{planned} plans at dt = 1 s, {unproven} states unplanned at the 20 s limit (not proven "
                       "infeasible); stlpy_scenarios.from_stlpy; benchmarks/bench_stlpy.py")
    report.write_report()


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "fast", sys.argv[2:])
