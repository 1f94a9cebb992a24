"""Was the monitor's alarm on ``mpc.ALARMED`` right? The MILP and the HJ tube under refinement, at the
state from which the runtime assurance found no plan (beyond the paper).

In notebook 09 the monitor raises its alarm at 3.7 s and the run acting on it aborts at 4 s. At the
agent's own ``|v_i| <= 0.8`` the MILP finds no plan from the 4 s state, with O held where it stopped;
at the map's ``|v_i| <= 1``, the model the families learned, it does. This asks the MILP from that
state at several speed limits, checks the ``|v_i| <= 1`` plan's own path between its samples (the
spec's robustness at 0.1 s, O moving as it did), and reads the HJ value of the whole mission there on
the family's grid and on finer ones, each with O where it stopped.

Measured (2 cores): the MILP finds a plan at 0.9, 0.95 and 1 m/s (robustness +0.12 at 1 m/s, and its
path keeps the spec at +0.06 between samples); the HJ value is +0.37 on the family's grid (31 x 31 x
11 x 11, ENO2, 0.5 s), +0.34 with 21 velocity cells, +0.38 with 51 x 51 positions, and +0.24 with the
paper's scheme (very high accuracy, 0.25 s). Every grid calls a feasible state infeasible by a wide
margin: the family learned its teacher's error, which its unsafe margin does not bound.

    .venv/bin/python benchmarks/bench_alarm_truth.py      # about 20 min on 2 cores, seconds cached

It adds one row per question to ``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import os
import time

#: (grid, accuracy, stored-time spacing): the family's, its velocities doubled, its positions refined,
#: the paper's scheme on the family's grid
GRIDS = (((31, 31, 11, 11), "medium", 0.5), ((31, 31, 21, 21), "medium", 0.5), ((51, 51, 11, 11), "medium", 0.5),
         ((31, 31, 11, 11), "very_high", 0.25))
SPEEDS = (0.8, 0.9, 0.95, 1.0)
AT = 4.0  # the plan sample at which the runtime assurance found no plan


def main() -> None:
    os.environ.setdefault("STLREACH_FIDELITY", "fast")
    import dataclasses

    import numpy as np

    from stlreach_lite import monitor, mpc, reach, report, scenarios, stl

    case = mpc.ALARMED
    sc = scenarios.get(case.scenario)
    spec = sc.spec(case.mission_T)
    stages = monitor.notebook_families(sc, case.mission_T, case.obstacle, progress=False)
    run = mpc.simulate(case.controlled(), case.plan(), {case.obstacle: case.motion}, mission=str(spec), progress=False,
                       alarm=monitor.alarm(sc, spec, stages, case.obstacle))
    k = int(round(AT / run.dt))
    state, held = run.states[k], tuple(float(v) for v in run.obstacle_offsets[case.obstacle][k])
    print(f"{os.cpu_count()} cores; mpc.ALARMED acting on its alarm, state at {AT:g} s {np.round(state, 3)}, "
          f"O held at {held}; events {run.events}")
    for speed in SPEEDS:
        bounds = dataclasses.replace(case, speed_limit=speed).controlled()  # 1.0: the map's own bounds
        plan = mpc.plan_from(bounds, spec, run, AT)
        between = ""
        if plan.feasible:
            t = np.arange(0.0, case.mission_T + 1e-9, run.dt)
            rho = stl.robustness(spec, plan.path(t), run.dt, region_offsets={case.obstacle: case.motion.offset(t)})
            between = f"; its path between samples keeps the spec at {rho:+.3f}"
        said = f"a plan, rho {plan.rho:+.3f}{between}" if plan.feasible else "no plan"
        print(f"MILP from the {AT:g} s state, |v_i| <= {speed:g}: {said}", flush=True)
        report.add_row("bench_alarm_truth", "Beyond the paper",
                       f"mpc.ALARMED: the MILP from the state where the runtime assurance aborted ({AT:g} s), "
                       f"O held, |v_i| <= {speed:g}", "-", said, "mpc.plan_from; benchmarks/bench_alarm_truth.py")
    moved = sc.moved({case.obstacle: held})
    for grid, accuracy, step in GRIDS:
        start = time.perf_counter()
        tube = reach.feasible_set(moved, str(spec), grid_points=grid, accuracy=accuracy, time_step=step,
                                  progress=False)  # the spec as text: its regions are the moved map's
        value = float(np.ravel(tube.value(state, AT))[0])
        seconds = tube.provenance.cold_seconds or time.perf_counter() - start
        label = f"{'x'.join(map(str, grid))}, {accuracy}, {step:g} s"
        print(f"HJ value of the mission at the {AT:g} s state on {label}: {value:+.3f} ({seconds:.0f} s to solve)",
              flush=True)
        report.add_row("bench_alarm_truth", "Beyond the paper",
                       f"mpc.ALARMED: HJ value of the mission at the state where the runtime assurance aborted "
                       f"({AT:g} s), O held; grid {label}", "- (a feasible state: below 0)", f"{value:+.3f}",
                       f"solve {seconds:.0f} s on {os.cpu_count()} cores; benchmarks/bench_alarm_truth.py")
    report.write_report()


if __name__ == "__main__":
    main()
