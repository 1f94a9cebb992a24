r"""What a query of a value network costs, against the solve and against the tube (Table 1).

Table 1 of the paper compares the time of a query by the network with an HJ solve
(:func:`hj_baseline_seconds`: the solve's seconds recorded with the tube, else the maintainers').
Here the query times are medians of repeated calls on this machine (:func:`time_queries`), the
machine's matrix rate says what the network's FLOPs should take (:func:`measured_flop_rate`), and
:func:`time_tube_queries` times the same queries answered by the HJ tube the network learned: on an
unchanged map that tube answers every query, so it is the fair baseline of a query.
"""

from __future__ import annotations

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


#: seconds of one solve with nothing cached (every MRA stage) on the maintainers' 2-core machine, by
#: (scenario, fidelity), for Table 1's tubes: the baseline when a tube was read without its own timing
MAINTAINERS_HJ_SECONDS = {("either_or", "fast"): 31.5, ("intersection", "fast"): 98.2,
                          ("either_or", "paper"): 290.2, ("intersection", "paper"): 792.4}


def hj_baseline_seconds(tube, scenario: str, fidelity: str) -> tuple[float, str]:
    """Table 1's baseline: the seconds of ``tube``'s solve from scratch, with where they come from
    (``"recorded with the tube"``, or ``"the maintainers' machine"`` from :data:`MAINTAINERS_HJ_SECONDS`
    when the tube carries no timing; ``nan`` when neither has one)."""
    seconds = tube.provenance.cold_seconds
    if seconds is not None:
        return float(seconds), "recorded with the tube"
    if (scenario, fidelity) in MAINTAINERS_HJ_SECONDS:
        return MAINTAINERS_HJ_SECONDS[scenario, fidelity], "the maintainers' machine"
    return float("nan"), "not timed"


def middle_state(tube) -> np.ndarray:
    """The grid point in the middle of the flattened grid: the one state that query (c) asks about."""
    sizes = [len(axis) for axis in tube.axes]
    index = np.unravel_index(int(np.prod(sizes)) // 2, sizes)
    return np.array([axis[i] for axis, i in zip(tube.axes, index)])


def time_queries(net, slice_points: int = 201, repeats: int = 5, grid_repeats: int = 2) -> dict[str, float]:
    """Median seconds of a :class:`~stlreach_lite.neural.ValueNetwork`'s (a) BRT on a
    ``slice_points^2`` ``(p_x, p_y)`` slice at rest, (b) whole grid at ``t = 0``, (c) one initial state
    (:func:`middle_state`): ``repeats`` calls each after one to warm up, and ``grid_repeats`` for (b),
    whose calls take seconds each (the median of fewer, to keep a lesson's run short)."""
    names = net.tube.state_names
    rest = {n: 0.0 for n in names[2:]}
    grid_points = np.stack(np.meshgrid(*net.tube.axes, indexing="ij"), axis=-1).reshape(-1, len(names))
    x0 = middle_state(net.tube)

    return {
        "slice": median_seconds(lambda: net.slice(0.0, slice_points, **rest), repeats),
        "grid": median_seconds(lambda: net.value(grid_points, 0.0), grid_repeats),
        "state": median_seconds(lambda: net.value(x0, 0.0), repeats),
        "slice_points": float(slice_points**2),
        "grid_points": float(len(grid_points)),
    }


def time_tube_queries(tube, repeats: int = 5) -> dict[str, float]:
    """Median seconds of the same queries answered by the HJ ``tube`` itself: (a) its ``(p_x, p_y)``
    slice at ``t = 0`` at rest (on the tube's own grid, ``slice_points`` of them) and (c) the value of
    one initial state (:func:`middle_state`, interpolated). (b), the whole grid at ``t = 0``, is the
    tube's stored array: nothing to compute."""
    rest = {n: 0.0 for n in tube.state_names[2:]}
    x0 = middle_state(tube)
    return {
        "slice": median_seconds(lambda: tube.slice(0.0, **rest), repeats),
        "state": median_seconds(lambda: tube.value(x0, 0.0), repeats),
        "slice_points": float(len(tube.axes[0]) * len(tube.axes[1])),
    }
