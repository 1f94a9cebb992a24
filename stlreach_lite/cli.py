"""``python -m stlreach_lite reproduce``: run every notebook in order and write ``REPORT.md``;
``python -m stlreach_lite site``: the course as a static website in ``build/site/`` (``make site``);
``python -m stlreach_lite cache [--clear [KIND]]``: list the cache's entries with their sizes, or
delete them; ``python -m stlreach_lite ship-networks``: train (or load) notebook 06's networks at
``$STLREACH_FIDELITY`` and the runtime monitor's obstacle-conditioned families (always at the fast
grid), and store their weights in ``stlreach_lite/pretrained/`` (for maintainers, after a change that
alters a tube or a training setting); ``python -m stlreach_lite ship-plans``:
solve the MILP plans of ``milp.SHIPPED_PLANS`` anew and store them in ``stlreach_lite/pretrained/plans/``
(after a change to the encoding or a reference plan).

The notebooks save their figures and report rows through :mod:`stlreach_lite.report`; this
command only executes them (at ``--fidelity`` or ``$STLREACH_FIDELITY``, ``fast`` by default; ``make
reproduce`` asks for ``paper``) and gathers the rows.
Each notebook is read from its ``.py`` source (jupytext); no file in ``notebooks/`` is modified. The
executed notebooks are kept in ``build/executed/<fidelity>/`` (ignored by git), where ``make site``
reads their outputs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from .config import FIDELITIES, FIDELITY_VARIABLE, fidelity
from .meta import project_root
from .report import figures_dir, write_report


def notebook_paths(folder: Path) -> list[Path]:
    return sorted(p for p in folder.glob("[0-9][0-9]_*.py"))


def run_notebook(path: Path) -> float:
    """Execute one notebook in its own folder with a fresh kernel, keep it executed in
    ``build/executed/<fidelity>/`` (for the website) and return the seconds it took."""
    import jupytext
    from nbclient import NotebookClient

    from . import site

    nb = jupytext.read(path)
    start = time.perf_counter()
    client = NotebookClient(nb, timeout=None, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}})
    try:
        client.execute()
    except BaseException:
        site.forget_executed(path.stem, fidelity())
        raise
    site.save_executed(nb, path.stem, fidelity())
    return time.perf_counter() - start


def reproduce(names: list[str]) -> int:
    from tqdm import tqdm

    folder = project_root() / "notebooks"
    paths = notebook_paths(folder)
    if names:
        paths = [p for p in paths if any(p.stem.startswith(n) for n in names)]
    if not paths:
        print(f"no notebooks matched {names} in {folder}", file=sys.stderr)
        return 2
    print(f"fidelity {fidelity()}: {len(paths)} notebook(s) -> {figures_dir()}")
    failed = []
    for path in (bar := tqdm(paths, unit="notebook")):
        bar.set_description(path.stem)
        try:
            seconds = run_notebook(path)
            tqdm.write(f"  {path.name}: {seconds:.1f} s")
        except Exception as exc:  # report every notebook, then fail
            failed.append(path.name)
            tqdm.write(f"  {path.name}: FAILED\n{exc}")
    report = write_report()
    print(f"wrote {report}")
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def show_cache(clear: str | None) -> int:
    from . import cache

    if clear is not None:
        gone = cache.clear(None if clear == "all" else clear)
        print(f"deleted {gone} entr{'y' if gone == 1 else 'ies'} from {cache.cache_dir('tubes').parent}")
        return 0
    found = cache.entries()
    by_kind: dict[str, list[int]] = {}
    for kind, path, size in found:
        by_kind.setdefault(kind, []).append(size)
        print(f"{size / 2**20:9.1f} MiB  {kind:<9} {path.name}")
    for kind, sizes in sorted(by_kind.items()):
        print(f"{kind}: {len(sizes)} entries, {sum(sizes) / 2**20:.1f} MiB")
    print(f"{len(found)} entries in {cache.cache_dir('tubes').parent}")
    return 0


def ship_networks() -> int:
    from . import families, monitor, mpc, neural, reach, scenarios

    print(f"fidelity {fidelity()}: {len(neural.NOTEBOOK_NETWORKS)} networks -> {neural.PRETRAINED_DIR}")
    for name, T, overrides in neural.NOTEBOOK_NETWORKS:
        sc = scenarios.get(name)
        net = neural.fit(reach.feasible_set(sc, sc.spec(T)), neural.TrainingSettings(**overrides))
        path = neural.ship(net)
        print(f"  {name} T = {T:g} {overrides or ''}: {net.source}, {path.name} ({path.stat().st_size / 1024:.0f} KiB)")
    case = mpc.MONITORED
    stages = monitor.notebook_families(scenarios.get(case.scenario), case.mission_T, case.obstacle)  # the fast grid
    for stage in stages.values():
        net = stage.values
        path = families.ship(net)
        print(f"  family {net.spec} over {net.moving}'s offsets: {net.source}, {path.name}\n{net.report()}")
    return 0


def ship_plans() -> int:
    from . import milp

    print(f"{len(milp.SHIPPED_PLANS)} plans -> {milp.SHIPPED_PLANS_DIR}")
    for p in milp.ship_plans():
        print(f"  {p.spec[:60]}{'...' if len(p.spec) > 60 else ''}: {p}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stlreach_lite")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run the notebooks and write paper_figures/REPORT.md")
    rep.add_argument("notebooks", nargs="*", help="prefixes such as 01 or 05_hj (default: all)")
    cached = sub.add_parser("cache", help="list the cached tubes, networks and plans with their sizes, or clear them")
    cached.add_argument("--clear", nargs="?", const="all", metavar="KIND",
                        help="delete every entry, or those of one kind (tubes, networks, plans)")
    ship = sub.add_parser("ship-networks", help="store notebook 06's networks in stlreach_lite/pretrained/")
    sub.add_parser("ship-plans", help="solve the shipped MILP plans anew into stlreach_lite/pretrained/plans/")
    sub.add_parser("site", help="build the course website into build/site/ from the executed notebooks")
    for command in (rep, ship):
        command.add_argument("--fidelity", choices=FIDELITIES, help=f"overrides ${FIDELITY_VARIABLE}")
    args = parser.parse_args(argv)
    if args.command == "cache":
        return show_cache(args.clear)
    if args.command == "ship-plans":
        return ship_plans()
    if args.command == "site":
        from . import site

        return site.main()
    if args.fidelity:
        os.environ[FIDELITY_VARIABLE] = args.fidelity
    return ship_networks() if args.command == "ship-networks" else reproduce(args.notebooks)
