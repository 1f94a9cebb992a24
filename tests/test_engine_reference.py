"""The engine's tubes pinned against a stored reference: the three scenarios and the conflict toy at
their default mission times on the fast fidelity's grids.

The reference holds each tube's values at 4,000 seeded (time, grid node) pairs and its feasible
count at t = 0 (``tests/data/engine_reference.npz``). It was written by engine revision 2, before the
engine was split into a programme and an executor; the restructured engine reproduced it exactly
(max abs difference 0, sentinels included), and still does with each stage solved only over the
times it is read and active. Batching the dwell sub-problems with ``jax.vmap`` changes float32
rounding (XLA fuses the batched program differently): up to 9.1e-5 on scenario 1, hence
``TOLERANCE``. Values of magnitude above ``SENTINEL`` stand for an inactive target (``+BIG``) and
are compared only as "beyond the sentinel, same sign".

Rewrite it (after a deliberate change of results, with the engine revision bumped):

    STLREACH_FIDELITY=fast .venv/bin/python tests/test_engine_reference.py --write
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parent / "data" / "engine_reference.npz"
CASES = ("either_or", "intersection", "door_key", "conflict")
SAMPLES = 4000
SENTINEL = 100.0
TOLERANCE = 2e-4


def solve(name: str):
    from stlreach_lite import reach, scenarios

    sc = scenarios.get(name)
    return reach.feasible_set(sc, sc.spec(), progress=False, use_cache=False)


def sample(name: str, values: np.ndarray) -> np.ndarray:
    rng = np.random.default_rng(sum(map(ord, name)))
    flat = values.reshape(len(values), -1)
    k = rng.integers(0, flat.shape[0], SAMPLES)
    p = rng.integers(0, flat.shape[1], SAMPLES)
    return flat[k, p]


def write() -> None:
    arrays = {}
    for name in CASES:
        tube = solve(name)
        arrays[f"{name}:samples"] = sample(name, tube.values)
        arrays[f"{name}:shape"] = np.array(tube.values.shape)
        arrays[f"{name}:feasible_t0"] = np.array(int((tube.values[0] < 0).sum()))
        print(name, tube.values.shape, int((tube.values[0] < 0).sum()), flush=True)
    REFERENCE.parent.mkdir(exist_ok=True)
    np.savez_compressed(REFERENCE, **arrays)


@pytest.mark.skipif(os.environ.get("STLREACH_FIDELITY", "fast") != "fast", reason="the reference is on the fast grids")
@pytest.mark.parametrize("name", CASES)
def test_engine_reproduces_the_reference_tubes(name, tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))
    reference = np.load(REFERENCE)
    tube = solve(name)
    assert tube.values.shape == tuple(reference[f"{name}:shape"])
    assert int((tube.values[0] < 0).sum()) == int(reference[f"{name}:feasible_t0"])
    ours, ref = sample(name, tube.values), reference[f"{name}:samples"]
    both_sentinel = (np.abs(ours) > SENTINEL) & (np.abs(ref) > SENTINEL) & (np.sign(ours) == np.sign(ref))
    difference = np.where(both_sentinel, 0.0, np.abs(ours.astype(float) - ref))
    print(f"\n{name}: max abs difference {difference.max():.2e} over {SAMPLES} samples "
          f"({int(both_sentinel.sum())} sentinel values)")
    assert difference.max() <= TOLERANCE


if __name__ == "__main__":
    if "--write" not in sys.argv:
        sys.exit(__doc__)
    write()
