"""The general monitor on the door puzzle (:mod:`stlreach_lite.monitor`): the MPC with barriers executes
the shipped T = 21 s plan, and at every sample (0.1 s) the monitor follows the spec's three obligations
(``!D1 U K1``, ``!D2 U K2``, ``F goal``) and reads the engine's tube of the stage that remains
(``monitor.engine_stages``: 8 stage specs, one per set of pending obligations).

    .venv/bin/python benchmarks/bench_monitor.py            # the fast fidelity (about 2 min on 2 cores)
    .venv/bin/python benchmarks/bench_monitor.py paper

Prints the stage tubes' solve time, the verdict counts and the value at each change of phase, and adds a
row to ``paper_figures/REPORT.md`` (its fidelity column says which).

Measured (fast fidelity, 2 cores): 8 stage tubes in 121 s from an empty cache; 211 samples, 7
certified (after the goal), 204 infeasible. The fast grid's door-puzzle tube excludes the start
(+0.61 at T = 21 s; the T = 20 s BRT of notebook 07 also does), so the monitor cannot certify a run
whose plan the grid does not resolve: the keys are 1 m and the goal 0.8 m wide, against cells of
0.5 m.
"""

from __future__ import annotations

import os
import sys
import time


def run(fidelity: str) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    from stlreach_lite import milp, monitor, mpc, report, scenarios

    sc = scenarios.get("door_key")
    T = milp.REFERENCE_PLANS["door_key"][0]
    execution = mpc.simulate(sc, milp.reference_plan("door_key"), dt=0.1, controller="mpc_cbf", progress=False)
    print(f"{fidelity} fidelity, {os.cpu_count()} cores; {execution}")
    start = time.perf_counter()
    stages = monitor.engine_stages(sc, sc.spec(T))
    seconds = time.perf_counter() - start
    cached = sum(stage.values.tube.provenance.from_cache for stage in stages.values())
    line = monitor.remaining(sc, sc.spec(T), execution.times, execution.states, stages)
    print(f"{len(stages)} stage tubes in {seconds:.0f} s ({cached} from the cache); {line}")
    changes = [0] + [k for k in range(1, len(line.times)) if line.phases[k] != line.phases[k - 1]]
    for k in changes:
        print(f"  t = {line.times[k]:5.1f} s  {line.phases[k]:<62} {line.values[k]:+.3f} {line.verdicts[k]}")
    counts = {v: line.verdicts.count(v) for v in ("certified", "feasible", "infeasible")}
    report.add_row("bench_monitor", "Beyond the paper", "general monitor on the door puzzle's MPC run (T = 21 s): "
                   "samples certified / feasible / infeasible", "-",
                   f"{counts['certified']} / {counts['feasible']} / {counts['infeasible']} of {len(line.times)}",
                   f"{len(stages)} engine stage tubes in {seconds:.0f} s ({cached} from the cache; {os.cpu_count()} "
                   f"cores); value at the start "
                   f"{line.values[0]:+.2f}; run rho {execution.rho:+.3f}; benchmarks/bench_monitor.py")
    report.write_report()


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "fast")
