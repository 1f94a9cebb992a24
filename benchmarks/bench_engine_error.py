"""How far the family grid's value lies above the truth near the moving region: the MILP's check of the
bound the monitor's alarm adds to its unsafe margin (:mod:`stlreach_lite.engine_error`).

States are drawn near O (within 1.5 m of its box, moved to one of six of the family's training offsets),
at whole seconds ``t`` of scenario 1's 20 s mission, with velocities in
``[-0.8, 0.8]``; a state is kept where the grid's value of the whole mission lies in ``[-0.1, 0.8]``, the band
where an alarm is decided. From each, the MILP plans what remains (``sc.spec(20 - t)`` from the state, O
held at its offset: the mission is end-anchored, so that is the stage the tube holds at ``t``), and the
plan's continuous path is checked between its samples (0.1 s), with the state bounds as one more
constraint (the engine's value holds them: a path at 0.95 m/s keeps ``|v| <= 1`` by only 0.05). A path that
keeps both with robustness ``rho`` is a trajectory, so the true value there is at most ``-rho``, and
``value - (-rho)`` is a lower bound on the grid's error at that state. None of these states lies on a
run the monitor is tested on.

    .venv/bin/python benchmarks/bench_engine_error.py 400      # what ships: about 2 min on 2 cores once the
                                                               # six tubes are cached (about 2 min each cold)

Measured (2 cores, the family grid 31 x 31 x 11 x 11, ENO2): of 400 states, 216 have a MILP plan; the
grid's error there is at least 0.055 at the median, 0.375 at the 95th percentile and 0.772 at worst, at a
state moving at 0.5 m/s beside O, where the grid reads +0.77 and a plan keeps the spec with margin 0. The
closed-form parts sum to 0.443 (keep-out inflation 0.242, the axis's scheme 0.202), exceeded at 8 states:
the 4-D scheme dissipates more beside an obstacle at speed than the axis does at rest.

Writes the measured errors per state to ``stlreach_lite/data/engine_error_milp.json`` as it goes (the
monitor reads the worst one, for the family's grid, beside the closed-form bound) and adds a row to
``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import json
import os
import sys
import time

STATES = 400
MISSION_T = 20.0
NEAR = 1.5  # m around O's box
BAND = (-0.1, 0.8)  # the grid values kept: where an alarm is decided
OFFSETS = 6  # of the family's 16 training offsets, drawn: each needs its HJ tube (about 2 min cold)


def main(count: int) -> None:
    os.environ.setdefault("STLREACH_FIDELITY", "fast")
    import numpy as np

    from stlreach_lite import engine_error, families, milp, report, scenarios, stl

    sc = scenarios.get("either_or")
    spec = str(sc.spec(MISSION_T))
    options = families.family_tube_options(sc)
    rng = np.random.default_rng(0)
    lattice = families.FamilySettings().lattice()
    offsets = lattice[rng.choice(len(lattice), OFFSETS, replace=False)]
    out_path = engine_error.MILP_MEASUREMENTS
    rows, start = [], time.perf_counter()
    print(f"{os.cpu_count()} cores; family grid {options}; {count} states near O, HJ value in {BAND}")
    tubes = {}
    while len(rows) < count:
        c = offsets[rng.integers(len(offsets))]
        t = float(rng.integers(0, 13))
        o = sc.regions["O"].shifted(c)
        lo = np.maximum(np.subtract(o.lo, NEAR), [0.0, 0.0])
        hi = np.minimum(np.add(o.hi, NEAR), [15.0, 15.0])
        p = rng.uniform(lo, hi)
        if o.contains(p):
            continue
        x = np.concatenate([p, rng.uniform(-0.8, 0.8, 2)])
        key = tuple(c)
        if key not in tubes:
            tubes[key] = families.family_tube(sc, spec, "O", c)
        value = float(np.ravel(tubes[key].value(x[None], t))[0])
        if not BAND[0] <= value <= BAND[1]:
            continue
        moved = sc.moved({"O": tuple(c)})
        remaining = str(sc.spec(MISSION_T - t))
        plan = milp.plan(moved, remaining, x0=x, dt=1.0, time_limit=30.0)
        path_rho = None
        if plan.feasible:
            times = np.arange(0.0, MISSION_T - t + 1e-9, 0.1)
            path = plan.path(times)
            lo, hi = moved.state_bounds  # the value keeps the state bounds as a constraint: so does the witness
            inside = float(np.min(np.minimum(path - lo, hi - path)))
            path_rho = min(float(stl.robustness(stl.parse(remaining, moved.regions), path, 0.1)), inside)
        row = {"offset": [float(v) for v in c], "t": t, "state": [round(float(v), 4) for v in x], "value": value,
               "milp": plan.status, "plan_rho": None if plan.rho is None else float(plan.rho), "path_rho": path_rho,
               "error_at_least": None if path_rho is None else value + path_rho}
        rows.append(row)
        print(f"{len(rows):3d} t={t:4.1f} O at {tuple(np.round(c, 2))} x={np.round(x, 2)} HJ {value:+.3f} "
              f"MILP {plan.status} path rho {path_rho if path_rho is None else round(path_rho, 3)} "
              f"({time.perf_counter() - start:.0f} s)", flush=True)
        out_path.write_text(json.dumps({"grid": engine_error.grid_key(sc, **options), "near_m": NEAR, "band": BAND,
                                        "rows": rows}, indent=1) + "\n")
    witnessed = [r["error_at_least"] for r in rows if r["error_at_least"] is not None]
    bound = engine_error.closed_form_bound(sc, **options)
    worst = max(witnessed) if witnessed else float("nan")
    over = sum(e > bound.bound for e in witnessed)
    print(f"{len(witnessed)} of {len(rows)} states with a MILP plan; the grid's error there is at least "
          f"{worst:+.3f} at worst; the closed-form bound {bound.bound:.3f} is exceeded at {over}")
    report.add_row("bench_engine_error", "Beyond the paper",
                   "the family grid's value above the truth near O (lower bound from MILP plans, worst of the states "
                   "with a plan) against the engine-error bound from the closed forms",
                   "- (the bound covers every state)",
                   f"{worst:+.3f} at worst over {len(witnessed)} of {len(rows)} states; bound {bound.bound:.3f} "
                   f"exceeded at {over}",
                   f"{bound.describe()}; {time.perf_counter() - start:.0f} s on {os.cpu_count()} cores; "
                   "benchmarks/bench_engine_error.py")
    report.write_report()


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else STATES)
