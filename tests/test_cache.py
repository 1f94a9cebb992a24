"""The on-disk cache: keys, unreadable entries, concurrent writers, the command that lists it."""

import os
import subprocess
import sys
import threading

import numpy as np
import pytest

from stlreach_lite import cache, meta, reach, scenarios, tube_store


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))


def test_the_key_changes_with_the_inputs_and_a_tube_key_with_the_engine_revision(monkeypatch):
    inputs = {"what": "F[0,1] A", "grid": [[31, 31], 2]}
    before = cache.key(inputs)
    assert cache.key(dict(inputs)) == before
    assert cache.key({**inputs, "what": "F[0,2] A"}) != before
    sc = scenarios.get("conflict")
    tube_before = reach.tube_key(sc, sc.spec(10))
    monkeypatch.setattr(tube_store, "ENGINE_REVISION", meta.ENGINE_REVISION + 1)
    assert reach.tube_key(sc, sc.spec(10)) != tube_before


def test_a_truncated_entry_is_a_miss_and_is_overwritten():
    inputs = {"what": "truncated"}
    path = cache.save("tubes", inputs, {"values": np.arange(1000.0)})
    path.write_bytes(path.read_bytes()[:100])
    with pytest.warns(cache.CacheWarning, match="cannot be read"):
        assert cache.load("tubes", inputs) is None
    cache.save("tubes", inputs, {"values": np.arange(3.0)})
    np.testing.assert_array_equal(cache.load("tubes", inputs)["values"], np.arange(3.0))


def test_writers_of_one_key_never_share_a_temporary_file():
    inputs = {"what": "contended"}
    errors = []

    def write(seed: int) -> None:
        try:
            for _ in range(20):
                cache.save("tubes", inputs, {"values": np.full(20000, float(seed))})
        except Exception as error:  # pragma: no cover - the failure this test looks for
            errors.append(error)

    threads = [threading.Thread(target=write, args=(seed,)) for seed in range(4)]
    [t.start() for t in threads]
    [t.join() for t in threads]
    assert not errors
    values = cache.load("tubes", inputs)["values"]
    assert len(set(values.tolist())) == 1  # one writer's whole entry, never a mix
    assert [p.name for p in cache.cache_dir("tubes").iterdir()] == [f"{cache.key(inputs)}.npz"]


def test_the_cache_command_lists_and_clears_entries():
    cache.save("tubes", {"what": "listed"}, {"values": np.zeros(10)})
    run = lambda *args: subprocess.run([sys.executable, "-m", "stlreach_lite", "cache", *args],  # noqa: E731
                                       capture_output=True, text=True, check=True).stdout
    listing = run()
    assert f"{cache.key({'what': 'listed'})}.npz" in listing and "tubes: 1 entries" in listing
    assert "deleted 1 entry" in run("--clear")
    assert "0 entries" in run()


def test_a_second_process_reads_the_compiled_solver_from_the_cache(tmp_path):
    code = ("import jax\n"
            "hits = []\n"
            "jax.monitoring.register_event_listener("
            "lambda name, **kw: hits.append(name) if name.endswith('cache_hits') else None)\n"
            "from stlreach_lite import reach, scenarios\n"
            "sc = scenarios.get('conflict')\n"
            "reach.feasible_set(sc, 'F[0,2] A', progress=False, use_cache=False)\n"
            "print(len(hits))\n")
    env = {**os.environ, "STLREACH_CACHE_DIR": str(tmp_path / "shared")}
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
            for _ in range(2)]
    assert int(runs[0].stdout.split()[-1]) == 0  # an empty cache: everything compiled
    assert int(runs[1].stdout.split()[-1]) > 0  # the same programs, read instead of compiled
    assert any((tmp_path / "shared" / "jax").iterdir())
