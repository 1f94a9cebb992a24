"""The obstacle-conditioned families of the runtime monitor (beyond the paper): what a query costs,
what a slider move costs, and how good the learned sets are on held-out offsets.

Loads (or, when the shipped weights do not match, makes: about 25 minutes on 2 cores) the two
families of ``monitor.notebook_families`` for scenario 1's monitored mission (``mpc.MONITORED``,
``T = 20`` s), then prints per-query times
(median of repeats, one PyTorch thread per the package's default): one state, the monitor over one
execution (151 samples), a 121^2 slice, and notebook 06's slider redraw in the kernel (network and
picture; the browser's side is what ``tests/test_browser.py`` records).
With ``--fresh`` it re-solves the HJ tubes of the held-out test offsets for the report (5-10 min);
without, it prints the report stored with the weights. Adds one row to ``paper_figures/REPORT.md``.

    .venv/bin/python benchmarks/bench_family.py [--fresh]
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

REPEATS = 20  # per query timing


def main(fresh: bool) -> None:
    os.environ.setdefault("STLREACH_FIGURES_DIR", str(Path(__file__).resolve().parents[1] / "paper_figures"))
    import numpy as np
    import torch

    from stlreach_lite import monitor, mpc, report, scenarios, widgets
    from stlreach_lite.query_cost import median_seconds

    case = mpc.MONITORED
    sc = scenarios.get(case.scenario)
    start = time.perf_counter()
    stages = monitor.notebook_families(sc, case.mission_T, case.obstacle)
    mission, goal_stage = (stage.values for stage in stages.values())  # the whole mission, then after the dwell
    print(f"{os.cpu_count()} cores, {torch.get_num_threads()} PyTorch thread(s); families {mission.source} / "
          f"{goal_stage.source} in {time.perf_counter() - start:.1f} s")
    reports = {}
    for name, net in (("mission", mission), ("goal stage", goal_stage)):
        reports[name] = net.report(fresh=fresh)
        print(f"\n{name}: {net.spec}, {len(net.offsets)} training offsets, {net.settings.steps} steps "
              f"({net.train_seconds / 60:.1f} min); margins {net.margins.describe()}\n{reports[name]}")

    rng = np.random.default_rng(0)
    lo, hi = (np.asarray(b) for b in mission.state_bounds)
    state = rng.uniform(lo, hi)
    times = np.arange(0, case.mission_T + 1e-9, 0.1)
    states = rng.uniform(lo, hi, size=(len(times), 4))
    offsets = case.motion.offset(times)
    view = widgets.MovingRegionView(sc, mission, t=0.0)
    moves = iter(rng.uniform(-2, 2, size=(1000, 2)))
    redraw = f"slider redraw ({view.points}^2 + picture)"
    queries = {
        "one state": median_seconds(lambda: mission.value(state, 1.0, (0.5, -0.5)), REPEATS),
        "121^2 slice at rest": median_seconds(lambda: mission.slice(0.0, (0.5, -0.5), points=121, vx=0, vy=0), REPEATS),
        f"monitor over {len(times)} samples": median_seconds(lambda: monitor.remaining(
            sc, sc.spec(case.mission_T), times, states, stages, offsets=offsets, moving=case.obstacle), REPEATS),
        redraw: median_seconds(lambda: view.frame(*next(moves)), REPEATS),
    }
    print()
    for name, seconds in queries.items():
        print(f"{name:>34}: {1e3 * seconds:8.2f} ms")
    m, g = reports["mission"].summary, reports["goal stage"].summary
    report.add_row("bench_family", "Beyond the paper", "obstacle-conditioned network, scenario 1 T = 20 s, O moved "
                   "within +-2 m: IoU min / mean on 10 held-out offsets; certified false-safe | infeasible",
                   "- (the paper's network knows one map)",
                   f"IoU {m['IoU min']:.3f} / {m['IoU mean']:.3f}; certified false-safe "
                   f"{m['certified false-safe']:.1e} "
                   f"(near the set {m['certified false-safe near']:.1e}); goal stage IoU {g['IoU min']:.3f} / "
                   f"{g['IoU mean']:.3f}",
                   f"fast grid, {len(mission.offsets)} training offsets; redraw in the kernel "
                   f"{1e3 * queries[redraw]:.0f} ms ({view.points}^2 states), one state "
                   f"{1e3 * queries['one state']:.2f} ms ({os.cpu_count()} cores); benchmarks/bench_family.py")
    worst = {k: max(m[k], g[k]) for k in ("certified false-safe, worst bin", "certified false-safe at t = 0",
                                          "certified false-infeasible, worst bin")}
    report.add_row("bench_family", "Beyond the paper", "obstacle-conditioned networks, scenario 1 T = 20 s: margins "
                   "per time bin (t = 0 and 8 bins), on class-conditioned uniform states at 10 held-out offsets: "
                   "worst bin's certified false-safe | infeasible and certified infeasible | feasible",
                   "- (1e-3 targeted)",
                   f"false-safe {worst['certified false-safe, worst bin']:.1e} (t = 0: "
                   f"{worst['certified false-safe at t = 0']:.1e}); false-infeasible "
                   f"{worst['certified false-infeasible, worst bin']:.1e}",
                   f"both families; {min(m['class samples per bin'], g['class samples per bin']):.0f}+ samples of "
                   f"each class per bin; t = 0 safe margins {mission.margin_at(0.0)[0]:.3f} / "
                   f"{goal_stage.margin_at(0.0)[0]:.3f}; benchmarks/bench_family.py")
    report.write_report()


if __name__ == "__main__":
    main("--fresh" in sys.argv[1:])
