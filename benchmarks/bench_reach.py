"""HJ solve cost of scenario 1 (either-or) at T = 10 s in each fidelity.

Prints the grid, its points, the solver's CFL steps, seconds (median of 3 runs after a JIT warm-up
run, cache off) and the peak resident memory of the process. Each fidelity runs in its own
process so that peaks do not mix. Until the MRA issue, this spec (two reach obligations) is solved
naively: a warning says so.

    .venv/bin/python benchmarks/bench_reach.py            # both fidelities
    .venv/bin/python benchmarks/bench_reach.py fast       # one
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time
import warnings


def run_one(fidelity: str, repeats: int = 3) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    from stlreach_lite import reach, scenarios

    sc = scenarios.get("either_or")
    spec = sc.spec(10)
    warnings.simplefilter("ignore", reach.NaiveConjunctionWarning)
    reach.feasible_set(sc, spec, progress=False, use_cache=False)  # JIT warm-up
    seconds, tube = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        tube = reach.feasible_set(sc, spec, progress=False, use_cache=False)
        seconds.append(time.perf_counter() - start)
    s = tube.settings
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB -> GiB
    print(f"{fidelity:>5}: grid {s['grid']} ({tube.values[0].size:,} points), accuracy {s['accuracy']}, "
          f"{len(tube.times)} stored times, {len(s['solves'])} solves, {s['solver_steps']} solver steps, "
          f"{statistics.median(seconds):.1f} s (median of {repeats}; {min(seconds):.1f}-{max(seconds):.1f}), "
          f"peak RSS {peak:.2f} GiB, feasible at rest-slice fraction "
          f"{float((tube.slice(vx=0, vy=0).values < 0).mean()):.3f}")
    for name, sec, steps in s["solves"]:
        print(f"       {name}: {sec:.1f} s, {steps} steps")


def main(argv: list[str]) -> None:
    if len(argv) == 2 and argv[1] in ("fast", "paper"):
        run_one(argv[1])
        return
    print(f"scenario 1 (either_or), T = 10 s, {os.cpu_count()} cores")
    for fidelity in ("fast", "paper"):
        subprocess.run([sys.executable, __file__, fidelity], check=True)


if __name__ == "__main__":
    main(sys.argv)
