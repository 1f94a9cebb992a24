"""Per scenario, in one fidelity: the grid, the reach obligations, the MRA orderings, the stage solves
against those of full enumeration, the seconds (one run, compilation included, the cache not read) and
the peak resident memory. Each scenario runs in its own process so that peaks do not mix. The tube
it solves is stored in the cache (the cases are notebook 05's), so a benchmark run serves the notebook.

    .venv/bin/python benchmarks/bench_scenarios.py fast       # all three scenarios
    .venv/bin/python benchmarks/bench_scenarios.py paper door_key
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time

CASES = {"either_or": 10.0, "intersection": 10.0, "door_key": 20.0}


def run_one(fidelity: str, name: str) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    from stlreach_lite import reach, scenarios

    sc = scenarios.get(name)
    spec = sc.spec(CASES[name])
    start = time.perf_counter()
    tube = reach.feasible_set(sc, spec, progress=False, use_cache="refresh")
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB -> GiB
    grid = tube.provenance.grid.describe()
    print(f"{name} T = {CASES[name]:g} s, {fidelity}: grid {grid} ({tube.values[0].size:,} points), "
          f"{len(tube.times)} stored times, {seconds:.1f} s (compilation included), peak RSS {peak:.2f} GiB")
    for m in tube.provenance.mra:
        print(f"   {len(m.obligations)} obligations ({'; '.join(m.obligations)}): {m.orderings} orderings, "
              f"stage solves {m.stage_solves} / {m.full_enumeration} by full enumeration")
    print(f"   {len(tube.provenance.solves)} HJ solves in all (nested sets and dwell sub-problems included), "
          f"{tube.provenance.solver_steps} solver steps")


def main(argv: list[str]) -> None:
    fidelity = argv[1] if len(argv) > 1 else "fast"
    names = argv[2:] or list(CASES)
    if len(names) == 1:
        run_one(fidelity, names[0])
        return
    print(f"{os.cpu_count()} cores, fidelity {fidelity}")
    for name in names:
        subprocess.run([sys.executable, __file__, fidelity, name], check=True)


if __name__ == "__main__":
    main(sys.argv)
