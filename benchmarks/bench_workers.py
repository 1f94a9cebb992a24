"""The family's HJ tubes solved in this process against a dask ``LocalCluster`` (:mod:`stlreach_lite.workers`).

Notebook 09's families are trained on the tubes of scenario 1 (T = 15 s) with O moved to each offset of
a lattice, for two specs (the whole mission and the stage after the dwell). This solves the first
``--offsets`` lattice offsets of both specs (default 4, so 8 tubes; the whole lattice is 16, 32 tubes
plus the held-out ones) from an empty cache: once here, one after another, and once on a
``LocalCluster`` of ``--workers`` worker processes with one thread each, and checks that both give the
same tubes.

    .venv/bin/python benchmarks/bench_workers.py                  # 8 tubes, 2 workers (about 7 min on 2 cores)
    .venv/bin/python benchmarks/bench_workers.py --offsets 16     # the whole lattice

It adds a row to ``paper_figures/REPORT.md``.

Measured (fast grid, 2 cores, nothing else running): 8 tubes in 174 s in this process (21.8 s a tube,
JAX on both cores) and 206 s on a LocalCluster of 2 one-thread workers (1.2 s to start it), the same
tubes bit for bit. On one 2-core machine the cluster gains nothing: each worker solves on one core,
about 2.4 times slower, and compiles the solver for itself. On paper, ``N`` workers of ``C`` cores
each finish ``n`` tubes in about ``ceil(n / N)`` times one tube's solve on ``C`` cores, plus one
compilation per worker: the family's 40 tubes at the fast grid (19.5 min here) take about 2 min on 8
two-core workers, and at the paper grid (about 8 min a tube on 2 cores, 5 h here) about 16 min on
20.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time


def main(offsets: int, n_workers: int) -> None:
    os.environ["STLREACH_CACHE_DIR"] = tempfile.mkdtemp(prefix="bench-workers-")
    os.environ.setdefault("STLREACH_FIDELITY", "fast")
    import numpy as np
    from dask.distributed import Client, LocalCluster

    from stlreach_lite import families, monitor, mpc, report, scenarios, workers

    case = mpc.RUNTIME_ASSURANCE
    sc = scenarios.get(case.scenario)
    prog = monitor.programme_of(sc, sc.spec(case.T))
    specs = [str(monitor.stage_family_spec(prog, pending)[0]) for pending in monitor.notebook_pending_sets(prog)]
    lattice = families.FamilySettings().lattice()[:offsets]
    questions = [families.family_question(sc, spec, case.obstacle, c) for spec in specs for c in lattice]
    print(f"{len(questions)} tubes ({len(lattice)} offsets x {len(specs)} specs), {os.cpu_count()} cores")

    start = time.perf_counter()
    here = workers.solve_all(questions, progress=True, desc="in this process")
    in_process = time.perf_counter() - start
    print(f"in this process: {in_process:.0f} s ({in_process / len(questions):.1f} s a tube)", flush=True)

    os.environ["STLREACH_CACHE_DIR"] = tempfile.mkdtemp(prefix="bench-workers-cluster-")  # the workers solve anew
    start = time.perf_counter()
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        up = time.perf_counter() - start
        there = workers.solve_all(questions, client, progress=True, desc=f"{n_workers} workers")
    on_cluster = time.perf_counter() - start
    same = all(np.array_equal(a.values, b.values) for a, b in zip(here, there))
    print(f"LocalCluster of {n_workers} workers: {on_cluster:.0f} s ({up:.1f} s to start it); the same tubes: {same}")
    report.add_row("bench_workers", "Beyond the paper",
                   f"the family's HJ tubes ({len(questions)}), in this process / on a LocalCluster of {n_workers} "
                   "workers", "-", f"{in_process:.0f} s / {on_cluster:.0f} s",
                   f"{os.cpu_count()} cores, fast grid, from an empty cache; the same tubes: {same}; "
                   "benchmarks/bench_workers.py")
    report.write_report()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--offsets", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    main(args.offsets, args.workers)
