"""The one switch for how much work the notebooks and tests do.

``STLREACH_FIDELITY=fast`` (the default: a notebook opened with nothing set; the tests and
``pytest --nbmake``): coarse grids, fewer samples, every figure still shows its shape.
``STLREACH_FIDELITY=paper`` (``make reproduce`` sets it): the resolutions the figures in
``paper_figures/`` are made at, at an hour and more of solves.

Nothing else in the package reads the variable: ask :func:`fidelity` or :func:`by_fidelity`.
"""

from __future__ import annotations

import os
from typing import TypeVar

FIDELITY_VARIABLE = "STLREACH_FIDELITY"
FIDELITIES = ("fast", "paper")

T = TypeVar("T")


def fidelity() -> str:
    """Return ``"fast"`` or ``"paper"`` from ``$STLREACH_FIDELITY`` (default ``"fast"``)."""
    value = os.environ.get(FIDELITY_VARIABLE, "fast").strip().lower() or "fast"
    if value not in FIDELITIES:
        raise ValueError(
            f"{FIDELITY_VARIABLE}={value!r} is not a fidelity; use one of {', '.join(FIDELITIES)}"
        )
    return value


def by_fidelity(*, fast: T, paper: T) -> T:
    """Pick the setting for the current fidelity: ``by_fidelity(fast=31, paper=61)``."""
    return fast if fidelity() == "fast" else paper
