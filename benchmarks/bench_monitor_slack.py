"""What a run must leave the monitor before a family can certify it: time before the deadline, and
room from the speed limit (#32 item 1's measurement, beyond the paper).

Notebook 08's runtime-assurance run succeeds, but with a robustness of only +0.16 and at the end of
its 15 s, and ``benchmarks/bench_family_grid.py`` shows that no grid up to 0.25 m cells certifies it.
Two things stand in the way besides the grid:

- **time**: the MILP maximises robustness, not slack, so a plan uses all of its horizon; a run that
  finishes at its deadline has a value near 0 at its end, on any grid;
- **the speed limit**: the state bounds are a constraint of every stage, so a state at
  ``|v_i| = v_max`` has a value of at least 0, and is never certified; a time-tight plan rides the
  limit.

Each row runs the case's MPC with barriers on a plan of horizon ``plan_T``, planned and tracked with
``|v_i| <= v_limit``, as a run of the mission with deadline ``deadline`` (``mpc.simulate(mission=)``:
it lasts the mission, replans toward its deadline and brakes to rest after the plan), and monitors
that mission, reading the HJ truth on the family's grid (fast, 31 x 31 x 11 x 11) with O where it
stopped, at the samples after O stops. It prints the share of those samples at the speed limit,
feasible (value < 0) and below -0.07 (about the families' safe margins once the dwell is under way).

    .venv/bin/python benchmarks/bench_monitor_slack.py      # about 5 min on 2 cores, 2 min cached

It adds one row per configuration to ``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import os

from bench_family_grid import truth_of_run

#: (plan horizon, mission deadline, speed limit of planner and MPC); the first is Fig. 1 right's case,
#: the last ``mpc.MONITORED``
CONFIGS = ((15.0, 15.0, 1.0), (20.0, 20.0, 1.0), (15.0, 20.0, 1.0), (16.0, 20.0, 1.0), (18.0, 20.0, 1.0),
           (15.0, 20.0, 0.9), (16.0, 20.0, 0.9), (17.0, 20.0, 0.9), (17.0, 20.0, 0.8))
GRID = (31, 31, 11, 11)
MARGIN = 0.07


def monitored(plan_T: float, deadline: float, v_limit: float):
    """``(run, timeline after O stops, share of those samples at the speed limit)``."""
    import dataclasses

    import numpy as np

    from stlreach_lite import mpc, scenarios

    case = dataclasses.replace(mpc.RUNTIME_ASSURANCE, T=plan_T, deadline=deadline, speed_limit=v_limit)
    sc = scenarios.get(case.scenario)
    run = mpc.simulate(case.controlled(), case.plan(), {case.obstacle: case.motion}, dt=0.1, controller="mpc_cbf",
                       mission=str(sc.spec(deadline)), progress=False)
    line, _ = truth_of_run(case, run, GRID, 0.5)
    after = np.flatnonzero(run.times >= case.motion.start + case.motion.duration)
    at_limit = float(np.mean(np.max(np.abs(run.states[after, 2:]), axis=1) > v_limit - 0.01))
    return run, line, at_limit


def main() -> None:
    os.environ.setdefault("STLREACH_FIDELITY", "fast")
    import numpy as np

    from stlreach_lite import report

    print(f"{os.cpu_count()} cores; HJ truth on {'x'.join(map(str, GRID))}")
    for plan_T, deadline, v_limit in CONFIGS:
        run, line, at_limit = monitored(plan_T, deadline, v_limit)
        feasible, below = float(np.mean(line.values < 0)), float(np.mean(line.values < -MARGIN))
        print(f"plan {plan_T:g} s, deadline {deadline:g} s, |v| <= {v_limit:g}: mission rho {run.rho:+.3f} "
              f"({'success' if run.success else 'fails'}); after O stops {len(line.times)} samples, "
              f"{at_limit:.0%} at the speed limit, feasible {feasible:.0%}, below -{MARGIN:g} {below:.0%}", flush=True)
        report.add_row("bench_monitor_slack", "Beyond the paper",
                       f"HJ truth on notebook 09's case after O stops: plan {plan_T:g} s, deadline {deadline:g} s, "
                       f"|v| <= {v_limit:g}: samples below -{MARGIN:g} (feasible)",
                       "- (80 % wanted of a family)", f"{below:.0%} ({feasible:.0%}) of {len(line.times)}",
                       f"run rho {run.rho:+.3f} ({'success' if run.success else 'fails'}) on the mission's spec; "
                       f"{at_limit:.0%} of the samples at the speed limit; grid {'x'.join(map(str, GRID))}, ENO2; "
                       "benchmarks/bench_monitor_slack.py")
    report.write_report()


if __name__ == "__main__":
    main()
