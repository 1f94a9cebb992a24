"""On-disk cache of expensive arrays, keyed by a hash of everything that produced them.

A key is the SHA-256 of a canonical JSON rendering of the inputs (scenario geometry and bounds,
spec text, grid, times, solver settings) plus the library's and the solver's versions, so a changed
input never returns a stale result. Arrays are stored with ``np.savez`` and read back with
``np.load(..., allow_pickle=False)``; the inputs travel with them as JSON text for inspection.

The cache lives in ``$STLREACH_CACHE_DIR`` or, by default, ``.stlreach_cache/`` at the project root.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from . import __version__
from .report import project_root

CACHE_DIR_VARIABLE = "STLREACH_CACHE_DIR"
#: Bumped whenever what is stored under a key changes, so that old entries are never misread.
FORMAT = 2


def cache_dir(kind: str) -> Path:
    base = Path(os.environ.get(CACHE_DIR_VARIABLE) or project_root() / ".stlreach_cache")
    folder = base / kind
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _canonical(value):
    if isinstance(value, np.ndarray):
        return {"array": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    return value


def key(inputs: dict) -> str:
    """The hash of ``inputs`` and the library version (hex, 24 characters)."""
    payload = json.dumps({"inputs": _canonical(inputs), "stlreach_lite": __version__, "format": FORMAT},
                         sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:24]


def load(kind: str, inputs: dict) -> dict[str, np.ndarray] | None:
    path = cache_dir(kind) / f"{key(inputs)}.npz"
    if not path.exists():
        return None
    with np.load(path, allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def save(kind: str, inputs: dict, arrays: dict[str, np.ndarray]) -> Path:
    path = cache_dir(kind) / f"{key(inputs)}.npz"
    tmp = path.with_suffix(".tmp.npz")
    meta = json.dumps(_canonical(inputs), sort_keys=True)
    np.savez(tmp, **arrays, inputs_json=np.array(meta))
    tmp.replace(path)  # atomic: a crashed run never leaves a half-written entry
    return path
