"""``python -m stlreach_lite reproduce``: run every notebook in order and write ``REPORT.md``.

The notebooks save their figures and report rows through :mod:`stlreach_lite.report`; this
command only executes them (at ``$STLREACH_FIDELITY``, ``paper`` by default) and gathers the rows.
The committed ``.ipynb`` files are not modified.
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
    return sorted(p for p in folder.glob("[0-9][0-9]_*.ipynb"))


def run_notebook(path: Path) -> float:
    """Execute one notebook in its own folder with a fresh kernel; return the seconds it took."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    start = time.perf_counter()
    client = NotebookClient(nb, timeout=None, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}})
    client.execute()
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stlreach_lite")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run the notebooks and write paper_figures/REPORT.md")
    rep.add_argument("notebooks", nargs="*", help="prefixes such as 01 or 04_hj (default: all)")
    rep.add_argument("--fidelity", choices=FIDELITIES, help=f"overrides ${FIDELITY_VARIABLE}")
    args = parser.parse_args(argv)
    if args.fidelity:
        os.environ[FIDELITY_VARIABLE] = args.fidelity
    return reproduce(args.notebooks)
