"""Facts every module may read: where the project lives and which engine revision made a result.

A leaf module (it imports nothing from the package), so that ``cache``, ``report`` and the engine
can all read it without an import cycle.
"""

from __future__ import annotations

from pathlib import Path

#: Bumped when a change to the reachability engine changes tubes. It enters every tube's cache key
#: (so a changed engine never returns a stale tube, nor a network trained on one) and every report
#: row. 2: walls along the map's edge extended through the padding, a floor inside keep-out
#: regions, WENO5 at the paper fidelity.
#: 3: a stage is solved from the last time its target can be active (before it the tube is +BIG).
#: 4: one MRA stage per subset of pending obligations (the ``min`` of its reaches' targets).
ENGINE_REVISION = 4


def project_root() -> Path:
    """The repository root when the package runs from a checkout, else the working directory."""
    here = Path(__file__).resolve().parent.parent
    if (here / "pyproject.toml").exists() and (here / "notebooks").is_dir():
        return here
    return Path.cwd()
