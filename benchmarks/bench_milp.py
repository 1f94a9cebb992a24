"""MILP solve times over random initial states (seeded, at rest), per scenario and solver.

Prints model sizes and the median, min and max solve seconds with HiGHS, and with Gurobi where its
size-limited pip licence takes the model (2000 variables / 2000 constraints).

    .venv/bin/python benchmarks/bench_milp.py                 # 100 states per scenario
    .venv/bin/python benchmarks/bench_milp.py --samples 20 door_key
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from stlreach_lite import milp, scenarios

CASES = {"either_or": (8, 1.0), "intersection": (10, 1.0), "door_key": (20, 1.0)}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scenarios", nargs="*", default=list(CASES))
    parser.add_argument("--samples", type=int, default=100)
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; {args.samples} initial states per scenario, at rest, seed 0")
    for name in args.scenarios:
        sc = scenarios.get(name)
        T, dt = CASES[name]
        rng = np.random.default_rng(0)
        xmin, xmax, ymin, ymax = sc.position_bounds
        starts = np.column_stack([rng.uniform(xmin, xmax, args.samples), rng.uniform(ymin, ymax, args.samples),
                                  np.zeros(args.samples), np.zeros(args.samples)])
        for solver in milp.SOLVERS:
            seconds, feasible, size = [], 0, None
            try:
                for x0 in starts:
                    plan = milp.plan(sc, sc.spec(T), x0=x0, dt=dt, solver=solver)
                    seconds.append(plan.solve_seconds)
                    feasible += plan.feasible
                    size = plan.model_size
            except milp.SolverUnavailable as exc:
                print(f"{name:>12} {solver:>6}: {exc}")
                continue
            t = np.array(seconds)
            print(f"{name:>12} {solver:>6}: T = {T} s, dt = {dt} s, model {size}; {feasible}/{len(t)} feasible; "
                  f"solve s median {np.median(t):.3f}, min {t.min():.3f}, max {t.max():.3f}")


if __name__ == "__main__":
    main()
