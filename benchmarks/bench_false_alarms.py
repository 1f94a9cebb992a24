"""False alarms of the online monitor, before and after its threshold covers the engine's error
(:mod:`stlreach_lite.engine_error`): on Fig. 1 right's run, on ``mpc.MONITORED``, on every run of the
runtime-assurance lesson's Monte Carlo (the paper's 100 obstacle motions, the MPC with barriers on the
paper's plan), and the alarm that should come, on ``mpc.ALARMED``.

Each run is watched against scenario 1's 20 s mission with the shipped families (as the monitor lesson
does). A false alarm is a certified-infeasible sample on a run that meets its mission. "Before" is the
family's unsafe margin alone (``cover_engine_error=False``), "after" adds the bound of the family's grid.

    .venv/bin/python benchmarks/bench_false_alarms.py        # about 3 min on 2 cores

Measured (2 cores, allowance 0.772): Fig. 1 right's run 7 alarm samples before (from 3.7 s), 0 after;
``mpc.MONITORED`` 10 before (from 3.9 s), 0 after; of the 98 Monte Carlo runs that meet the mission, 6
raised alarms before (22 samples), none after; ``mpc.ALARMED``'s first alarm moves from 3.7 s to 9.6 s,
5.4 s before the run ignoring it is seen to fail (15 s); the run acting on it still finds no plan at the
next plan sample (10 s) and brakes to rest, clear of O.

Adds a row per question to ``paper_figures/REPORT.md``.
"""

from __future__ import annotations

import os
import time

MOTIONS = 100
DT = 0.1


def main() -> None:
    os.environ.setdefault("STLREACH_FIDELITY", "fast")
    from tqdm.auto import tqdm

    from stlreach_lite import monitor, mpc, report, scenarios, stl

    sc = scenarios.get("either_or")
    watched, fig1, alarmed = mpc.MONITORED, mpc.RUNTIME_ASSURANCE, mpc.ALARMED
    spec = sc.spec(watched.mission_T)
    stages = monitor.notebook_families(sc, watched.mission_T, watched.obstacle)
    bound = next(iter(stages.values())).engine_error
    print(f"{os.cpu_count()} cores; {next(iter(stages.values())).values.engine_error}")
    start = time.perf_counter()

    def lines(run):
        return [monitor.watch(sc, spec, run, stages, "O", cover_engine_error=cover) for cover in (False, True)]

    def alarm_text(line):
        return (f"{int(line.certified_infeasible.sum())} alarm samples" +
                (f" from {line.first_alarm:.1f} s" if line.first_alarm is not None else ""))

    named = {"Fig. 1 right's run": mpc.simulate(sc, fig1.plan(), {"O": fig1.motion}, dt=DT, progress=False),
             "mpc.MONITORED": mpc.simulate(watched.controlled(), watched.plan(), {"O": watched.motion}, dt=DT,
                                           mission=str(spec), progress=False)}
    for name, run in named.items():
        before, after = lines(run)
        said = f"before {alarm_text(before)}; after {alarm_text(after)}"
        print(f"{name} ({'meets' if run.success else 'misses'} its mission): {said}", flush=True)
        report.add_row("bench_false_alarms", "Beyond the paper",
                       f"monitor false alarms on {name} (meets its mission): before and after the engine-error bound",
                       "- (none wanted)", said, f"bound {bound:.3f}; benchmarks/bench_false_alarms.py")

    plan = fig1.plan()
    motions = mpc.random_motions(MOTIONS, seed=0, speed=(0.1, 0.5))
    met = alarmed_before = alarmed_after = samples_before = samples_after = 0
    for motion in tqdm(motions, desc="Monte Carlo runs watched", unit="run"):
        run = mpc.simulate(sc, plan, {"O": motion}, dt=DT, controller="mpc_cbf", progress=False)
        if not run.success:
            continue
        met += 1
        before, after = lines(run)
        alarmed_before += bool(before.certified_infeasible.any())
        alarmed_after += bool(after.certified_infeasible.any())
        samples_before += int(before.certified_infeasible.sum())
        samples_after += int(after.certified_infeasible.sum())
    said = (f"of {met} runs that meet the mission: {alarmed_before} with an alarm before ({samples_before} samples), "
            f"{alarmed_after} after ({samples_after} samples)")
    print(f"Monte Carlo over {MOTIONS} motions: {said} ({time.perf_counter() - start:.0f} s)", flush=True)
    report.add_row("bench_false_alarms", "Beyond the paper",
                   f"monitor false alarms over the Monte Carlo's {MOTIONS} obstacle motions (MPC with barriers, the "
                   "paper's plan): runs that meet the mission and raise an alarm, before and after the engine-error "
                   "bound", "- (none wanted)", said,
                   f"bound {bound:.3f}; {time.perf_counter() - start:.0f} s on {os.cpu_count()} cores; "
                   "benchmarks/bench_false_alarms.py")

    ignoring = mpc.simulate(alarmed.controlled(), alarmed.plan(), {"O": alarmed.motion}, dt=DT, mission=str(spec),
                            progress=False)
    fails = stl.violation_time(stl.parse(str(spec), sc.regions), ignoring.states, DT,
                               {"O": ignoring.obstacle_offsets["O"]})
    before, after = lines(ignoring)
    acting = mpc.simulate(alarmed.controlled(), alarmed.plan(), {"O": alarmed.motion}, dt=DT, mission=str(spec),
                          alarm=monitor.alarm(sc, spec, stages, "O"), progress=False)
    abort = next((f"{t:.1f} s: {text}" for t, text in acting.events if text.startswith("abort")), "no abort")
    def at(t):
        return "never" if t is None else f"{t:.1f} s"

    said = (f"first alarm before {at(before.first_alarm)}, after {at(after.first_alarm)}; seen to fail at {at(fails)}; "
            f"acting on it: {abort}")
    print(f"mpc.ALARMED: {said}")
    report.add_row("bench_false_alarms", "Beyond the paper",
                   "monitor alarm on mpc.ALARMED (O takes T1 away): first alarm before and after the engine-error "
                   "bound, and when the run ignoring it is seen to fail", "- (at least 1 s before the failure)", said,
                   f"bound {bound:.3f}; benchmarks/bench_false_alarms.py")
    report.write_report()


if __name__ == "__main__":
    main()
