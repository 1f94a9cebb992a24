"""What each extension of the MRA beyond the paper changes, per scenario, in one fidelity.

The paper's algorithm (section 3.2.1) is the time-coupled composition, step 2:
``h_T(t, x) = max(h_T, h_R)(t, x)``, each stage's target meeting the next stage's tube at the same
time. Beyond it, the engine (``reach.MRAOptions``)

- holds an until's constraint in every stage up to its own target (``until_scope="pending"``; the
  paper's ``"own"`` holds it in its own stage only, so a later stage may cross a closed door);
- shares the tube of orderings with the same remaining obligations (``share_suffixes``), solved as
  one stage per subset when the subset's stages share their constraint (the same sets in exact
  arithmetic, fewer stage solves).

For each scenario it prints the feasible share of the map at rest and of the whole grid at t = 0
with the engine's default and with the paper's until scope, and the stage solves of each against
those of full enumeration, and adds one row per scenario to ``paper_figures/REPORT.md`` (its fidelity column
says which fidelity made it). Scenario 1 has no until: its two variants are the same programme.

    .venv/bin/python benchmarks/bench_extensions.py            # fast
    .venv/bin/python benchmarks/bench_extensions.py paper      # the paper fidelity (door puzzle: 20+ min)
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

CASES = {"either_or": 10.0, "intersection": 10.0, "door_key": 20.0}


def main(fidelity: str) -> None:
    os.environ["STLREACH_FIDELITY"] = fidelity
    os.environ.setdefault("STLREACH_FIGURES_DIR", str(Path(__file__).resolve().parents[1] / "paper_figures"))
    from stlreach_lite import reach, report, scenarios
    from stlreach_lite.mra import solves_full_enumeration

    print(f"{fidelity} fidelity, {os.cpu_count()} cores")
    print(f"{'scenario':>13} | {'T':>3} | {'until scope':>15} | {'rest share':>10} | {'t = 0 share':>11} | seconds"
          " | stage solves shared / enumerated")
    for name, T in CASES.items():
        sc = scenarios.get(name)
        spec = sc.spec(T)
        has_until = "U[" in str(spec)
        found, stages = {}, {}
        for scope in ("pending", "own") if has_until else ("pending",):
            options = reach.MRAOptions(until_scope=scope)
            programme = reach.programme(sc, spec, options)
            n, stages[scope] = len(programme.obligations), programme.schedule.stage_solves
            start = time.perf_counter()
            tube = reach.feasible_set(sc, spec, mra_options=options, progress=False)
            seconds = time.perf_counter() - start
            rest, whole = tube.rest_fraction(), tube.feasible_fraction()
            found[scope] = (rest, whole)
            label = scope + (" (ours)" if scope == "pending" else " (paper)")
            print(f"{name:>13} | {T:>3g} | {label:>15} | {rest:>10.4f} | {whole:>11.4f} | {seconds:>7.1f} | "
                  f"{stages[scope]} / {solves_full_enumeration(n)}", flush=True)
        ours = found["pending"]
        paper = found.get("own", ours)
        report.add_row("bench_extensions", "Sec. 3.2.1, beyond the paper",
                       f"{name} T = {T:g} s: feasible share at rest / of the grid, ours vs the paper's until scope",
                       "-", f"{ours[0]:.4f} / {ours[1]:.4f} vs {paper[0]:.4f} / {paper[1]:.4f}",
                       ("until constraints held up to their own target in every stage; " if has_until else
                        "no until: the same programme; ")
                       + f"one stage per subset: {stages['pending']} stage solves instead of "
                       f"{solves_full_enumeration(n)}; benchmarks/bench_extensions.py")
    report.write_report()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "fast")
