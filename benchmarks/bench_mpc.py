"""MPC solve time per step against the sample period, with and without barrier constraints.

Runs the runtime-assurance case (scenario 1, obstacle moving downward) and the three reference
plans, and prints the median / 95th percentile / max ipopt time per step, the worst-case ratio to
``dt``, the problem size, and the fallback steps.

    .venv/bin/python benchmarks/bench_mpc.py              # dt = 0.1 s, horizon 20
    .venv/bin/python benchmarks/bench_mpc.py --dt 0.05 --horizon 40
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from stlreach_lite import milp, mpc, scenarios


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--dt", type=float, default=0.1)
    parser.add_argument("--horizon", type=int, default=20)
    args = parser.parse_args()
    settings = mpc.Settings(horizon_steps=args.horizon)
    case = mpc.RUNTIME_ASSURANCE
    runs = [(f"{case.scenario} T = {case.T:g}, O moving", case.scenario, case.T, 1.0, case.x0,
             {case.obstacle: case.motion})]
    runs += [(f"{name} T = {T:g}", name, T, dt, x0, None) for name, (T, dt, x0) in milp.REFERENCE_PLANS.items()]
    print(f"{os.cpu_count()} cores; dt = {args.dt:g} s, horizon N = {args.horizon} steps; ipopt, warm-started")
    for label, name, T, plan_dt, x0, obstacles in runs:
        sc = scenarios.get(name)
        plan = milp.plan(sc, sc.spec(T), x0=x0, dt=plan_dt)
        for controller in ("mpc", "mpc_cbf"):
            run = mpc.simulate(sc, plan, obstacles, dt=args.dt, controller=controller, settings=settings,
                               progress=False)
            ms = 1e3 * run.step_seconds
            print(f"{label:>28} {controller:>8}: median {np.median(ms):6.1f} ms, p95 {np.percentile(ms, 95):6.1f}, "
                  f"max {ms.max():6.1f} ms; max / dt = {ms.max() / (1e3 * args.dt):.2f}; "
                  f"{len(run.events)} fallback steps; rho {run.rho:+.3f}, clearance {run.min_clearance:+.3f} m")


if __name__ == "__main__":
    main()
