"""Robustness throughput on scenario 1's specification for a 10,000-step signal.

Two cases: (a) one value, rho at t = 0, for a mission long enough that the spec's horizon spans the
whole signal (T = 100 s at dt = 0.01 s: windows of 9,500, 500 and 10,000 samples); (b) the whole
robustness trace, rho at every start time, of the T = 10 s spec at dt = 0.1 s. Prints median
seconds over repeats, samples per second, and the peak memory numpy allocated (tracemalloc).
stlpy's recursive evaluation of case (b) at t = 0 only is timed on a shorter signal for scale.

    .venv/bin/python benchmarks/bench_robustness.py
"""

from __future__ import annotations

import os
import statistics
import time
import tracemalloc

import numpy as np

from stlreach_lite import scenarios, stl


def timed(fn, repeats: int = 5) -> tuple[float, int, object]:
    times, value = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return statistics.median(times), peak, value


def main() -> None:
    sc = scenarios.get("either_or")
    rng = np.random.default_rng(0)
    steps = 10_000
    signal = np.cumsum(rng.normal(scale=0.05, size=(steps + 1, 4)), axis=0) + [5, 5, 0, 0]
    print(f"cores: {os.cpu_count()}, numpy {np.__version__}")

    spec_long = sc.spec(T=100)
    sec, peak, value = timed(lambda: stl.robustness(spec_long, signal, dt=0.01))
    print(f"(a) rho(t=0), T=100 s at dt=0.01 s, {steps + 1} samples: {sec * 1e3:.1f} ms "
          f"({(steps + 1) / sec:,.0f} samples/s), peak {peak / 2**20:.1f} MiB, rho={value:+.3f}")

    spec_short = sc.spec(T=10)
    sec, peak, trace = timed(lambda: stl.robustness_trace(spec_short, signal, dt=0.1))
    print(f"(b) full trace, T=10 s at dt=0.1 s: {len(trace)} start times in {sec * 1e3:.1f} ms "
          f"({len(trace) / sec:,.0f} evaluations/s), peak {peak / 2**20:.1f} MiB")

    short = signal[:201]
    formula = stl.to_stlpy(spec_short, 0.1)
    start = time.perf_counter()
    theirs = float(formula.robustness(short.T, 0)[0])
    stlpy_sec = time.perf_counter() - start
    ours = stl.robustness(spec_short, short, 0.1)
    print(f"    stlpy, one value of the same spec on 201 samples: {stlpy_sec * 1e3:.1f} ms "
          f"(ours {ours:+.6f}, stlpy {theirs:+.6f})")


if __name__ == "__main__":
    main()
