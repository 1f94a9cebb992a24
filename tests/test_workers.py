"""Independent HJ solves on workers (stlreach_lite.workers): a dask LocalCluster of 2 worker processes
gives the tubes the in-process solves give, bit for bit, and this process keeps them in its cache; any
concurrent.futures executor serves as well; a worker that answers another question is refused."""

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import pytest

from stlreach_lite import reach, scenarios, workers


def questions():
    """The 2D conflict toy with target A at three offsets (a second or two each)."""
    sc = scenarios.get("conflict")
    return [(sc.moved({"A": (dx, 0.0)}), "F[0,3] A & F[0,3] B", {"grid_points": (41, 41)}) for dx in (-0.5, 0.0, 0.5)]


def same(a, b) -> bool:
    return (np.array_equal(a.values, b.values) and np.array_equal(a.times, b.times)
            and a.provenance.inputs_key == b.provenance.inputs_key)


def test_a_local_cluster_gives_the_in_process_tubes_and_this_cache_keeps_them(tmp_path, monkeypatch):
    from dask.distributed import Client, LocalCluster

    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "here"))
    here = workers.solve_all(questions(), progress=False)
    assert not any(t.provenance.from_cache for t in here)
    # a second cache, empty, for this process and the workers (they inherit it): the workers must solve
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cluster"))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        there = workers.solve_all(questions(), client, progress=False)
        assert not any(t.provenance.from_cache for t in there)  # solved on the workers
        assert all(same(a, b) for a, b in zip(here, there))
        assert [t.scenario for t in there] == [q[0] for q in questions()]
        # this process moves to an empty cache; the workers keep theirs, answer from it and send the tubes back
        monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "elsewhere"))
        again = workers.solve_all(questions(), client, progress=False)
        assert all(t.provenance.from_cache for t in again) and all(same(a, b) for a, b in zip(here, again))
    # what came back by value is in this process's cache now: read here, nothing solved
    read = [reach.feasible_set(sc, spec, progress=False, **options) for sc, spec, options in questions()]
    assert all(t.provenance.from_cache and same(a, t) for a, t in zip(here, read))


def test_any_executor_serves_and_a_wrong_answer_is_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))
    reference = [reach.feasible_set(sc, spec, progress=False, use_cache=False, **o) for sc, spec, o in questions()]
    with ThreadPoolExecutor(2) as pool:
        assert all(same(a, b) for a, b in zip(reference, workers.solve_all(questions(), pool, progress=False)))

    class Confused:
        """An executor whose worker answers another spec than the one asked."""

        def submit(self, fn, sc, spec, options):
            future = Future()
            future.set_result(fn(sc, "F[0,3] B", options))
            return future

    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "other"))
    with pytest.raises(RuntimeError, match="answered another spec or settings"):
        workers.solve_all(questions()[:1], Confused(), progress=False)
