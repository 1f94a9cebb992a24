"""Where reproduced figures and numbers go: one helper to save a figure, one to add a report row.

At the ``paper`` fidelity outputs land in ``paper_figures/`` at the repository root; at ``fast``
in ``paper_figures/fast/`` (ignored by git), so tests never overwrite the paper's figures.
``$STLREACH_FIGURES_DIR`` overrides both. :func:`write_report` gathers the rows every notebook
added into ``REPORT.md`` beside the figures. Each row records the reachability engine's revision
(:data:`stlreach_lite.meta.ENGINE_REVISION`), and the report names the notebooks whose rows an
older engine made.

A notebook's rows are those of its latest run: the first row a new process adds replaces whatever an
earlier run left (so a row a notebook no longer makes does not linger); re-running cells in one kernel
updates rows in place.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

from .config import fidelity
from .meta import ENGINE_REVISION, project_root

FIGURES_DIR_VARIABLE = "STLREACH_FIGURES_DIR"
RUN = f"{os.getpid()}-{time.time_ns()}"  # this process: one notebook run


def figures_dir() -> Path:
    override = os.environ.get(FIGURES_DIR_VARIABLE)
    base = Path(override) if override else project_root() / "paper_figures"
    folder = base if (override or fidelity() == "paper") else base / "fast"
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def save_figure(fig, name: str, dpi: int = 150) -> Path:
    """Save ``fig`` as ``<figures_dir>/<name>.png`` and return the path."""
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise ValueError(f"figure name {name!r} may use letters, digits, '_', '-' and '.' only")
    path = figures_dir() / f"{name}.png"
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def add_row(notebook: str, item: str, quantity: str, paper: str, ours: str, note: str = "") -> None:
    """Record one reproduced figure or number for ``REPORT.md`` (re-running replaces the row; a new run
    of the notebook replaces all of its rows)."""
    rows_dir = figures_dir() / "rows"
    rows_dir.mkdir(exist_ok=True)
    path = rows_dir / f"{notebook}.json"
    stored = json.loads(path.read_text()) if path.exists() else {}
    rows = stored.get("rows", {}) if stored.get("run") == RUN else {}
    rows[f"{item} | {quantity}"] = {
        "item": item, "quantity": quantity, "paper": str(paper), "ours": str(ours),
        "fidelity": fidelity(), "notebook": notebook, "note": note, "engine": ENGINE_REVISION,
    }
    path.write_text(json.dumps({"run": RUN, "rows": rows}, indent=1, sort_keys=True) + "\n")


def _rows(path: Path) -> list[dict]:
    stored = json.loads(path.read_text())
    return list(stored["rows"].values())


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def write_report() -> Path:
    """Gather every notebook's rows into ``REPORT.md`` and return its path."""
    folder = figures_dir()
    rows = []
    for path in sorted((folder / "rows").glob("*.json")):
        rows.extend(_rows(path))
    lines = [
        "# Reproduction report",
        "",
        "One row per reproduced figure or number: the paper's value, ours, the fidelity it was made at,",
        "the notebook that made it, and why they differ where they do. Regenerate with `make reproduce`.",
        "",
        "| item | quantity | paper | ours | fidelity | notebook | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[k]) for k in
                     ("item", "quantity", "paper", "ours", "fidelity", "notebook", "note")) + " |")
    reported = {path.stem for path in (folder / "rows").glob("*.json")}
    missing = sorted(p.stem for p in (project_root() / "notebooks").glob("[0-9][0-9]_*.py") if p.stem not in reported)
    if missing:
        lines += ["", f"Not yet run into this report: {', '.join(missing)}."]
    older = sorted({row["notebook"] for row in rows if row.get("engine", 1) != ENGINE_REVISION})
    if older:
        lines += ["", f"Made with an older reachability engine than revision {ENGINE_REVISION} (re-run them): "
                      f"{', '.join(older)}."]
    path = folder / "REPORT.md"
    path.write_text("\n".join(lines) + "\n")
    return path


#: an item naming one of the paper's figures, its table, a section, an equation or its appendix
_PAPER_ITEM = re.compile(r"\b(Fig\.|Figs\.|Table|Sec\.|Section|eqs?\.|Appendix)", re.IGNORECASE)


def rows(folder: Path | None = None) -> list[dict]:
    """Every row ``REPORT.md`` gathers from ``folder`` (default :func:`figures_dir`), in its order."""
    folder = folder or figures_dir()
    return [row for path in sorted((folder / "rows").glob("*.json")) for row in _rows(path)]


def beyond_the_paper(row: dict) -> bool:
    """Whether a report row measures something beyond the paper: its item says so ("Beyond the paper",
    "Sec. 3.2.1, beyond the paper"), or a benchmark made it and its item names none of the paper's
    figures, table, sections or equations (stlpy's benchmarks as scenarios). The other rows are the
    paper's figures, its Table 1 and its claims, each reproduced by a lesson or a benchmark."""
    item = row.get("item", "")
    if "beyond the paper" in item.lower():
        return True
    return row.get("notebook", "").startswith("bench_") and not _PAPER_ITEM.search(item)
