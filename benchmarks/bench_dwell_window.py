"""The dwell sub-grid against the whole grid: scenario 1 (either-or) at T = 10 s.

The engine solves each dwell sub-problem ("keep psi over [s, s + d], then be in the next tube") on a
box of grid points around the dwell set, :data:`stlreach_lite.grid.DWELL_PAD_CELLS` cells wider
on each side, and takes the dwell set's own value outside it. This runs the whole spec with the
dwell sub-problems on the whole grid (the reference) and with each padding asked for, cache off, and
prints each run's seconds, the dwell sub-problems' seconds and size, and how its tube differs from the
reference: grid states feasible at t = 0 that the reference calls infeasible (+) and the reverse (-),
and the largest value difference where the reference is within 0.5 of zero. The engine's padding
makes a row of ``REPORT.md`` (where ``$STLREACH_FIGURES_DIR`` puts it; ``paper_figures/`` for the
committed report).

    # fast fidelity, paddings 3 (the engine's) and 5, the row into the committed report:
    STLREACH_FIGURES_DIR=paper_figures .venv/bin/python benchmarks/bench_dwell_window.py
    .venv/bin/python benchmarks/bench_dwell_window.py 2 3 4    # other paddings

At the fast fidelity the reference takes about 3 minutes on 2 cores (44 dwell solves on the whole
grid); at the paper fidelity (``STLREACH_FIDELITY=paper``) it is 84 whole-grid dwell solves of 5 s,
some 42 plain solves' worth, batched 21 at a time (about 7 GiB by the memory guard's estimate).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np


def solve(sc, spec, pad_cells):
    from stlreach_lite import reach

    start = time.perf_counter()
    tube = reach.feasible_set(sc, spec, progress=False, use_cache=False, dwell_pad_cells=pad_cells)
    return tube, time.perf_counter() - start


def main(argv: list[str]) -> None:
    os.environ.setdefault("STLREACH_FIDELITY", "fast")
    from stlreach_lite import reach, report, scenarios
    from stlreach_lite.grid import DWELL_PAD_CELLS

    engine_padding = DWELL_PAD_CELLS
    paddings = [int(a) for a in argv[1:]] or [engine_padding, 5]
    sc = scenarios.get("either_or")
    spec = sc.spec(10)
    print(f"{spec}, fidelity {os.environ['STLREACH_FIDELITY']}, grid {reach.default_grid(sc).describe()}, "
          f"{os.cpu_count()} cores; dwell sub-grid padding: the engine's is {engine_padding} cells")
    reference, seconds = solve(sc, spec, None)
    print(f"  whole grid (reference): {seconds:6.1f} s, feasible at t = 0: {int((reference.values[0] < 0).sum()):,} "
          f"of {reference.values[0].size:,} grid states")
    ref, near = reference.values[0], np.abs(reference.values[0]) < 0.5
    inside = sc.in_bounds(reference.provenance.grid.states())
    found = {}
    for pad in paddings:
        tube, seconds = solve(sc, spec, pad)
        dwells = [s for s in tube.provenance.solves if s.name.startswith("dwell ")]
        ours = tube.values[0]
        found[pad] = c = reach.compare_sets(ours < 0, ref < 0, inside)
        print(f"  {pad} cells: {seconds:6.1f} s (dwell sub-problems {sum(s.seconds for s in dwells):5.1f} s on "
              f"{sum(s.points for s in dwells) // max(1, len(dwells)):,} points), at t = 0 "
              f"+{c.false_feasible} / -{c.false_infeasible} states, at most {c.worst_cells} cell(s) from the "
              f"reference's boundary, max |value difference| near zero {np.abs(ours - ref)[near].max():.3f}")
    if engine_padding in found:
        c = found[engine_padding]
        others = "; ".join(f"{p} cells: +{o.false_feasible} / -{o.false_infeasible}"
                           for p, o in found.items() if p != engine_padding)
        report.add_row("bench_dwell_window", "Sec. 3.2.1, engine",
                       "either_or T = 10 s: dwell sub-problems on a sub-grid vs the whole grid, grid states "
                       "feasible at t = 0 only in ours (+) / only in the whole grid's (-)", "-",
                       f"+{c.false_feasible} / -{c.false_infeasible} of {c.true_feasible:,} "
                       f"({(c.false_feasible + c.false_infeasible) / c.true_feasible:.1%}), at most {c.worst_cells} "
                       "cell(s) from the whole grid's boundary",
                       f"the engine's {engine_padding} cells around the dwell set" + (f"; {others}" if others else "")
                       + "; benchmarks/bench_dwell_window.py")
        report.write_report()


if __name__ == "__main__":
    main(sys.argv)
