"""On-disk cache of expensive arrays, keyed by a hash of everything that produced them.

A key is the SHA-256 of a canonical JSON rendering of the inputs (scenario geometry and bounds,
spec text, grid, times, solver settings) plus the library's version and the storage format, so a
changed input never returns a stale result. What depends on the reachability engine says so in its
inputs: a tube's inputs carry :data:`stlreach_lite.meta.ENGINE_REVISION`, a network's key holds its
tube's; a MILP plan does not change with the engine. An entry that cannot be read (a truncated file, say) is
a miss: a warning, then the caller recomputes and overwrites it. Each writer writes its own
temporary file and renames it into place. Arrays are stored with ``np.savez`` and read back with
``np.load(..., allow_pickle=False)``; the inputs travel with them as JSON text for inspection.

The cache lives in ``$STLREACH_CACHE_DIR`` or, by default, ``.stlreach_cache/`` at the project root.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import tempfile
import warnings
import zipfile
from pathlib import Path

import numpy as np

from . import __version__
from .meta import project_root

CACHE_DIR_VARIABLE = "STLREACH_CACHE_DIR"
#: Bumped whenever what is stored under a key changes, so that old entries are never misread.
FORMAT = 2


class CacheWarning(UserWarning):
    """A cache entry could not be read and is recomputed."""


def cache_root() -> Path:
    """Where every kind of entry lives (``$STLREACH_CACHE_DIR`` or ``.stlreach_cache/``); not created."""
    return Path(os.environ.get(CACHE_DIR_VARIABLE) or project_root() / ".stlreach_cache")


def cache_dir(kind: str) -> Path:
    folder = cache_root() / kind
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
    """The hash of ``inputs``, the library version and the storage format (hex, 24 characters)."""
    payload = json.dumps({"inputs": _canonical(inputs), "stlreach_lite": __version__, "format": FORMAT},
                         sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:24]


def entry_path(kind: str, inputs: dict, folder: Path | None = None) -> Path:
    """Where the entry of ``inputs`` lives (whether or not it exists): in the cache, or in ``folder``
    (results that ship with the package, under the same keys)."""
    return (cache_dir(kind) if folder is None else folder) / f"{key(inputs)}.npz"


def contains(kind: str, inputs: dict) -> bool:
    return contains_key(kind, key(inputs))


def contains_key(kind: str, entry_key: str) -> bool:
    """Whether the cache holds the entry of this key (:func:`key` of its inputs)."""
    return (cache_dir(kind) / f"{entry_key}.npz").exists()


def load(kind: str, inputs: dict, folder: Path | None = None) -> dict[str, np.ndarray] | None:
    """The arrays stored for ``inputs`` in the cache (or in ``folder``), or ``None``."""
    return first_stored([("cache", entry_path(kind, inputs, folder))], read_arrays)[0]


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def first_stored(places: list[tuple[str, Path]], read) -> tuple[object | None, str | None]:
    """The first entry of ``places`` (``(source, path)``: the cache, then what ships with the package)
    that ``read(path)`` reads, and its source; ``(None, None)`` if there is none. The one lookup of
    tubes, plans and networks. An entry that cannot be read (truncated, foreign) is passed over with a
    :class:`CacheWarning`: the caller recomputes it and overwrites the cache's."""
    for source, path in places:
        if not path.exists():
            continue
        try:
            return read(path), source
        except (OSError, ValueError, EOFError, KeyError, RuntimeError, pickle.UnpicklingError,
                zipfile.BadZipFile) as error:
            warnings.warn(f"cache entry {path} cannot be read ({type(error).__name__}: {error}); recomputing it",
                          CacheWarning, stacklevel=3)
    return None, None


#: Where a tube, plan or network came from: made by this call, read from the cache, or shipped with the
#: package (``.source``).
SOURCES = ("computed", "cache", "shipped")

#: What ``use_cache`` means for tubes, plans and networks alike: ``True`` reads and writes,
#: ``"refresh"`` computes anew and writes, ``False`` neither reads nor writes.
USE_CACHE = (True, "refresh", False)


def policy(use_cache) -> tuple[bool, bool]:
    """``(read, write)`` for a ``use_cache`` argument (:data:`USE_CACHE`)."""
    if use_cache is True or use_cache is False:
        return use_cache, use_cache
    if use_cache == "refresh":
        return False, True
    raise ValueError(f"use_cache must be True (read and write), 'refresh' (compute anew and write) or False "
                     f"(neither), got {use_cache!r}")


def write_atomically(path: Path, write) -> Path:
    """``write(file)`` into a temporary file of this writer's own beside ``path``, then rename it into
    place: a reader never sees a half-written entry, and two writers of one key never share a file."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o644)  # mkstemp makes it private; an entry is as readable as any other file
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def save(kind: str, inputs: dict, arrays: dict[str, np.ndarray], folder: Path | None = None) -> Path:
    path = entry_path(kind, inputs, folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = json.dumps(_canonical(inputs), sort_keys=True)
    return write_atomically(path, lambda f: np.savez(f, **arrays, inputs_json=np.array(meta)))


def entries() -> list[tuple[str, Path, int]]:
    """Every cache entry: ``(kind, path, bytes)``, largest first."""
    base = cache_root()
    if not base.is_dir():
        return []
    found = [(folder.name, path, path.stat().st_size) for folder in base.iterdir() if folder.is_dir()
             for path in folder.iterdir() if path.is_file()]
    return sorted(found, key=lambda e: -e[2])


def clear(kind: str | None = None) -> int:
    """Delete the entries of one kind (``tubes``, ``networks``, ...) or all; return how many went."""
    gone = 0
    for entry_kind, path, _ in entries():
        if kind is None or entry_kind == kind:
            path.unlink(missing_ok=True)
            gone += 1
    return gone
