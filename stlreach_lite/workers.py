"""Independent HJ solves, in this process or on workers (beyond the paper).

The family's training and calibration tubes, its held-out truths and a spec's stage tubes are
independent solves of :func:`stlreach_lite.reach.feasible_set`. :func:`solve_all` runs them here, one
after another (the default), or hands them to an ``executor``: a ``dask.distributed.Client`` (a
``LocalCluster`` on this machine, or a scheduler's address for a cluster) or any
:class:`concurrent.futures.Executor` (a ``ProcessPoolExecutor`` with the ``spawn`` context: JAX does
not survive a fork)::

    from dask.distributed import Client, LocalCluster
    client = Client(LocalCluster(n_workers=2, threads_per_worker=1))   # or Client("tcp://scheduler:8786")
    families.fit(sc, 20.0, "O", executor=client)

How results travel: **by value**. A worker solves with the cache it sees (its own, or this one on a
shared file system) and sends the tube back; this process stores it in its own cache
(:func:`stlreach_lite.reach.keep`), so that the next ask of the same question is a cache hit here and
is never sent. A question whose own key this cache holds is read here, not sent (one that this cache
could only read from a longer horizon's tube goes out; a worker may read it so). Every question goes out
with this process's defaults written out (:func:`stlreach_lite.reach.settled_options`), and a tube
that comes back under another key is refused, so a worker with another fidelity or another version
cannot answer silently. Two workers that solve the same key each send their tube; a shared cache
takes whichever write lands last, whole (each write goes to a private file renamed into place), and
both are answers to the same question.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from . import cache, reach
from .scenarios import Scenario
from .tube import Tube


def _solve(sc: Scenario, spec: str, options: dict) -> Tube:
    """One solve on a worker (module level, so that it pickles by name)."""
    return reach.feasible_set(sc, spec, progress=False, **options)


def _submit(executor, sc: Scenario, spec: str, options: dict):
    """``executor.submit`` of one solve, a new task each time: for the same function and arguments a
    dask ``Client`` would otherwise hand back a result it still holds from an earlier ask (its
    ``pure=True`` default), answering from memory instead of the worker's solve or cache, and a
    ``use_cache="refresh"`` ask would not be solved anew."""
    if type(executor).__module__.split(".")[0] == "distributed":
        return executor.submit(_solve, sc, spec, options, pure=False)
    return executor.submit(_solve, sc, spec, options)


def solve_all(questions: Sequence[tuple[Scenario, str, dict]], executor=None, *, progress: bool = True,
              desc: str = "HJ tubes") -> list[Tube]:
    """The tube of each ``(scenario, spec, feasible_set options)``, in order: solved here one after
    another (``executor=None``), or the ones this cache lacks on ``executor``'s workers, stored here as
    they come back (``use_cache="refresh"`` in the options: solved there anew and stored over the old)."""
    from tqdm.auto import tqdm

    for _, spec, options in questions:
        if "progress" in options:
            raise TypeError(f"the options of {spec!r} say progress=: solve_all draws one bar for all (its progress=)")
    settled = [(sc, str(spec), reach.settled_options(sc, **options)) for sc, spec, options in questions]
    if executor is None:
        return [reach.feasible_set(sc, spec, progress=False, **options)
                for sc, spec, options in tqdm(settled, desc=desc, disable=not progress, leave=False)]
    policies = [cache.policy(options.get("use_cache", True)) for _, _, options in settled]
    keys = [reach.tube_key(sc, spec, **{k: v for k, v in options.items() if k != "use_cache"})
            for sc, spec, options in settled]
    local = [read and cache.contains_key("tubes", key) for (read, _), key in zip(policies, keys)]
    # a worker needs no spec template (the spec goes as text), and a template may be a closure that
    # does not pickle
    futures = [None if here else _submit(executor, dataclasses.replace(sc, spec_template=None), spec, options)
               for (sc, spec, options), here in zip(settled, local)]
    out = []
    try:
        for (sc, spec, options), (read, write), key, future in tqdm(
                list(zip(settled, policies, keys, futures)), desc=f"{desc} (workers)", disable=not progress,
                leave=False):
            if future is None:
                out.append(reach.feasible_set(sc, spec, progress=False, **options))
                continue
            tube = future.result()
            if tube.provenance.inputs_key != key:
                raise RuntimeError(f"a worker's tube for {spec!r} has key {tube.provenance.inputs_key}, not {key}: "
                                   "it answered another spec or settings, or runs another version")
            tube.scenario = sc
            if write:
                reach.keep(tube, sc, spec, replace=not read, **options)
            out.append(tube)
    except BaseException:
        for future in futures:
            if future is not None:
                future.cancel()
        raise
    return out
