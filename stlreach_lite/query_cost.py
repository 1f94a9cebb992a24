r"""What a query of a value network costs, and when the network pays for itself (Table 1).

Table 1 of the paper compares the time of a query by the network with an HJ solve. Here the query
times are medians of repeated calls on this machine (:func:`time_queries`), the machine's matrix rate
says what the network's FLOPs should take (:func:`measured_flop_rate`), and :func:`whole_cost` counts
the HJ solve and the training a network needs before its first query.
"""

from __future__ import annotations

import math
import time

import numpy as np


def measured_flop_rate(size: int = 1024, repeats: int = 10) -> float:
    """This machine's float32 matrix-multiply rate in FLOP/s, on the threads the networks run on
    (:func:`stlreach_lite.neural.torch_threads`)."""
    from .neural import torch_threads

    with torch_threads() as torch:
        a, b = torch.randn(size, size), torch.randn(size, size)
        a @ b
        start = time.perf_counter()
        for _ in range(repeats):
            a @ b
        return 2 * size**3 * repeats / (time.perf_counter() - start)


def median_seconds(fn, repeats: int = 5) -> float:
    """Median wall seconds of ``repeats`` calls of ``fn()``, after one call to warm up."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def time_queries(net, slice_points: int = 201, repeats: int = 5, grid_repeats: int = 2) -> dict[str, float]:
    """Median seconds of a :class:`~stlreach_lite.neural.ValueNetwork`'s (a) BRT on a
    ``slice_points^2`` ``(p_x, p_y)`` slice at rest, (b) whole grid at ``t = 0``, (c) one initial state:
    ``repeats`` calls each after one to warm up, and ``grid_repeats`` for (b), whose calls take seconds
    each (the median of fewer, to keep a lesson's run short)."""
    names = net.tube.state_names
    rest = {n: 0.0 for n in names[2:]}
    grid_points = np.stack(np.meshgrid(*net.tube.axes, indexing="ij"), axis=-1).reshape(-1, len(names))
    x0 = np.array(grid_points[len(grid_points) // 2])

    return {
        "slice": median_seconds(lambda: net.slice(0.0, slice_points, **rest), repeats),
        "grid": median_seconds(lambda: net.value(grid_points, 0.0), grid_repeats),
        "state": median_seconds(lambda: net.value(x0, 0.0), repeats),
        "slice_points": float(slice_points**2),
        "grid_points": float(len(grid_points)),
    }


def whole_cost(hj_seconds: float, train_seconds: float, query_seconds: float) -> dict[str, float]:
    r"""What a network costs in all, and after how many queries it has paid for itself.

    The network exists only after its dataset's HJ solve (``hj_seconds``, ``c_HJ``) and its training
    (``train_seconds``, ``c_train``): its whole cost is ``c_HJ + c_train``. Against a baseline that
    solves HJ anew for every query (what Table 1's ratio compares), ``n`` queries cost ``n c_HJ`` by HJ
    and ``c_HJ + c_train + n c_q`` by the network (``c_q = query_seconds``), so the network is no dearer
    from

    .. math::  n^* = \Big\lceil \frac{c_{HJ} + c_{train}}{c_{HJ} - c_q} \Big\rceil

    queries on (``inf`` when ``c_q >= c_HJ``: it never pays). One query never pays (``n^* >= 2``
    whenever training costs anything), and against the tube it was trained on (an unchanged map) it never
    does: that tube already answers every state at every time, and the network's cost includes its solve.

    Returns ``{"whole": c_HJ + c_train, "break_even": n^*}`` (both ``nan`` when ``hj_seconds`` is: a
    solve that was not timed).
    """
    whole = float(hj_seconds) + float(train_seconds)
    saved = float(hj_seconds) - float(query_seconds)  # what each query saves against a fresh solve
    if math.isnan(saved):  # a solve that was not timed: neither is known
        return {"whole": whole, "break_even": math.nan}
    if saved <= 0:
        return {"whole": whole, "break_even": math.inf}
    return {"whole": whole, "break_even": float(math.ceil(whole / saved - 1e-12))}
