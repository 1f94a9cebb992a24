"""Which grid would let the monitor's family resolve scenario 1's targets? The HJ truth on notebook 09's
successful run, per grid.

Notebook 08's runtime-assurance run succeeds, yet its monitor certifies almost nothing: the family is
trained on tubes of the fast grid (31 x 31 x 11 x 11: 0.48 m cells against 1 m targets). A network can
at best learn its teacher, so the question for a new family is what the *HJ truth* says on each
candidate grid. For each grid this solves the two stage tubes the monitor reads (the whole mission,
and the stage after the dwell), with O where it stopped, and runs the monitor on the run's samples
after O stops. It prints the two tubes' solve time and the share of those samples the truth calls
feasible (the bar for a new family: 80 %).

Measured (2 cores): on every grid only the 2 or 3 samples after the goal are feasible. The median
value before the goal is +0.160 (31 x 31 x 11 x 11), +0.100 (41 x 41 x 21 x 21) and +0.075
(61 x 61 x 9 x 9, 0.25 m cells), and the stored times hardly move it (+0.154 at 0.25 s, +0.156 at
0.1 s). The run meets the spec by a robustness of only +0.16 (its dwell; it reaches the goal at
14.9 s of 15 and ends 0.2 m inside it), so the truth is about -0.16 along it, and every grid here
errs by 0.23-0.32, more than that margin, shrinking slowly with the cells. No grid of these sizes
certifies this run; a family that must needs far finer cells, or a run with slack: with the same
case at T = 17 s (run rho +0.095, one replan) the fast grid's truth calls 37 % of the samples after O
stops feasible, at T = 20 s (run rho +0.358) 77 %.

    .venv/bin/python benchmarks/bench_family_grid.py      # about 15 min on 2 cores

It adds one row per grid to ``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import os
import time

#: candidate (grid, spacing of stored times): the family's today, finer positions with fewer velocity
#: cells (about its cost in points), the paper's resolution, and finer stored times (the dwell's
#: arrival times are these); each at the fast fidelity's scheme (ENO2, RK2)
CONFIGS = (((31, 31, 11, 11), 0.5), ((61, 61, 9, 9), 0.5), ((41, 41, 21, 21), 0.5),
           ((31, 31, 11, 11), 0.25), ((31, 31, 11, 11), 0.1), ((61, 61, 9, 9), 0.25))


#: the same case with more time: the plan's robustness grows with the slack, and the run's with it
SLACK_TIMES = (17.0, 20.0)


def truth_after_stop(case, grid, step):
    """The monitor on ``case``'s MPC run from the moment O stops, reading HJ stage tubes of ``grid`` with O
    where it stopped: ``(run, timeline, seconds of the two tubes' solves)``."""
    from stlreach_lite import mpc, scenarios

    sc = scenarios.get(case.scenario)
    run = mpc.simulate(sc, case.plan(), {case.obstacle: case.motion}, dt=0.1, controller="mpc_cbf", progress=False)
    return (run, *truth_of_run(case, run, grid, step))


def truth_of_run(case, run, grid, step):
    """The monitor on ``run`` (an execution of ``case``) against the mission ``sc.spec(case.mission_T)``,
    at the samples after O stops, reading HJ stage tubes of ``grid`` (stored every ``step`` s) with O
    where it stopped: ``(timeline, seconds of the two tubes' solves)``."""
    import numpy as np

    from stlreach_lite import monitor, reach, scenarios

    sc = scenarios.get(case.scenario)
    spec = sc.spec(case.mission_T)
    offsets = run.obstacle_offsets[case.obstacle]
    after = np.flatnonzero(run.times >= case.motion.start + case.motion.duration)
    final = tuple(float(v) for v in offsets[-1])
    prog = monitor.programme_of(sc, spec)
    stages, seconds = {}, 0.0
    for pending in monitor.notebook_pending_sets(prog):
        formula, shift = monitor.stage_family_spec(prog, pending)
        start = time.perf_counter()
        tube = reach.feasible_set(sc.moved({case.obstacle: final}), formula, grid_points=grid, accuracy="medium",
                                  time_step=step, progress=False)
        elapsed = time.perf_counter() - start
        seconds += tube.provenance.cold_seconds or elapsed  # a cached tube keeps its solve's seconds
        stages[pending] = monitor.Stage(monitor.FixedMap(tube, offset=final), shift)
    line = monitor.remaining(sc, spec, run.times, run.states, stages, offsets=offsets, moving=case.obstacle,
                             samples=after)
    return line, seconds


def main() -> None:
    os.environ.setdefault("STLREACH_FIDELITY", "fast")
    import dataclasses

    import numpy as np

    from stlreach_lite import mpc, report, scenarios

    base = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(base.scenario)
    cases = [(base, grid, step) for grid, step in CONFIGS]
    cases += [(dataclasses.replace(base, T=T), (31, 31, 11, 11), 0.5) for T in SLACK_TIMES]
    print(f"{os.cpu_count()} cores")
    for case, grid, step in cases:
        run, line, seconds = truth_after_stop(case, grid, step)
        cells = (sc.state_bounds[1] - sc.state_bounds[0]) / np.array(grid)
        share = float(np.mean(line.feasible))
        pending = [k for k, phase in enumerate(line.phases) if phase != "done"]
        median = float(np.median(line.values[pending]))
        print(f"T = {case.T:g} s (run rho {run.rho:+.3f}), grid {grid} (cells {cells[0]:.2f} m, {cells[2]:.2f} m/s), "
              f"stored every {step:g} s: the two tubes in {seconds:.0f} s; after O stops {line}; feasible {share:.0%}; "
              f"median value before the goal {median:+.3f}", flush=True)
        report.add_row("bench_family_grid", "Beyond the paper",
                       f"HJ truth on notebook 09's run after O stops (T = {case.T:g} s), grid "
                       f"{'x'.join(map(str, grid))}, times every {step:g} s: samples feasible",
                       "- (80 % wanted of a family)",
                       f"{share:.0%} of {len(line.times)}",
                       f"run rho {run.rho:+.3f}; median value before the goal {median:+.3f}; cells {cells[0]:.2f} m / "
                       f"{cells[2]:.2f} m/s, ENO2; the two stage tubes in {seconds:.0f} s ({os.cpu_count()} cores); "
                       "benchmarks/bench_family_grid.py")
    report.write_report()


if __name__ == "__main__":
    main()
