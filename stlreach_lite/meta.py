"""Facts every module may read: where the project lives and which engine revision made a result.

A leaf module (it imports nothing from the package), so that ``cache``, ``report`` and the engine
can all read it without an import cycle.
"""

from __future__ import annotations

from pathlib import Path

#: Bumped when a change to the reachability engine changes tubes (what each revision changed: the
#: CHANGELOG). It enters every tube's cache key (so a changed engine never returns a stale tube, nor a
#: network trained on one) and every report row.
ENGINE_REVISION = 4


def project_root() -> Path:
    """The repository root when the package runs from a checkout, else the working directory."""
    here = Path(__file__).resolve().parent.parent
    if (here / "pyproject.toml").exists() and (here / "notebooks").is_dir():
        return here
    return Path.cwd()
