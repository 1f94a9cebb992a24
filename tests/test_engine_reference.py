"""The engine's tubes pinned against a stored reference: the three scenarios and the conflict toy at
their default mission times on the fast fidelity's grids.

The reference holds each tube's values at 4,000 seeded (time, grid node) pairs and its feasible
count at t = 0 (``tests/data/engine_reference.npz``). Revision 2's reference was reproduced exactly
(max abs difference 0 at every sample) by the engine split into a programme and an executor, and
with each stage solved only over the times it is read and active; two changes then altered float32
rounding only: the dwell sub-problems batched with ``jax.vmap`` (XLA fuses the batched program
differently; up to 9e-5) and the closed-form Hamiltonian (up to 2e-4 near the zero level).
Revision 4 (one MRA stage per subset) changes results on purpose, at the boundary (one merged stage
rounds differently from a union of stages); its reference was written anew. Rounding grows where the value is far
from zero (far from every target, and inside walls, where the keep-out floor, 1.0 on the door map,
puts a jump: up to 0.4 over the door puzzle's 20 s), and those values decide nothing. So: no
sample changes sign, the feasible count at t = 0 is the same, and within ``NEAR`` of the zero level
the values agree to ``TOLERANCE``.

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
NEAR = 0.5
TOLERANCE = 1e-3


def solve(name: str, use_cache: bool | str = False):
    from stlreach_lite import reach, scenarios

    sc = scenarios.get(name)
    return reach.feasible_set(sc, sc.spec(), progress=False, use_cache=use_cache)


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
def test_engine_reproduces_the_reference_tubes(name):
    reference = np.load(REFERENCE)
    tube = solve(name, use_cache="refresh")  # solved anew; stored, so notebook 05 loads rather than repeats it
    assert tube.values.shape == tuple(reference[f"{name}:shape"])
    assert int((tube.values[0] < 0).sum()) == int(reference[f"{name}:feasible_t0"])
    ours, ref = sample(name, tube.values).astype(float), reference[f"{name}:samples"].astype(float)
    near = np.abs(ref) < NEAR
    difference = np.abs(ours - ref)
    print(f"\n{name}: max abs difference {difference[near].max():.2e} within {NEAR} of the zero level "
          f"({int(near.sum())} of {SAMPLES} samples), {difference.max():.2e} over all")
    assert np.array_equal(ours < 0, ref < 0), "a sample changed sign"
    assert difference[near].max() <= TOLERANCE

if __name__ == "__main__":
    if "--write" not in sys.argv:
        sys.exit(__doc__)
    write()
