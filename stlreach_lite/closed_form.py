r"""Ground truth the HJ engine is tested against: closed forms nobody had to solve a PDE for.

**Double integrator, one axis** (``p' = v``, ``v' = u``, ``|u| <= a``, ``|v| <= v_max``). The set of
positions reachable at exactly time ``t`` is an interval (linear dynamics, convex constraints)
``[p_min(t), p_max(t)]``, whose ends are bang-bang with saturation: full acceleration until
``|v| = v_max``, then cruise. With ``t_1 = (v_max - v) / a``,

.. math::

    p_{max}(t) = p + v \tau + a \tau^2 / 2 + v_{max} (t - \tau),\quad \tau = \min(t, t_1),

and ``p_min`` is the mirror image. So the axis can be inside ``[lo, hi]`` at time ``t`` iff
``p_max(t) >= lo`` and ``p_min(t) <= hi``. The minimum time to *touch* the interval from below is the
first root of ``p_max(t) = lo``: ``t = (-v + \sqrt{v^2 + 2 a d}) / a`` if that comes before ``t_1``,
else ``t_1 + (d - s_1) / v_max`` (``d = lo - p``, ``s_1`` the distance covered by ``t_1``).

**A box.** The axes are decoupled (box input set), so the joint reachable set at time ``t`` is the
product of the axes' intervals: a box can be occupied at ``t`` iff every axis can be in its interval
at ``t``. The first such ``t`` is the maximum of the axes' touching times *unless* an axis that
arrives early would overshoot (``p + v|v| / (2a)`` beyond the far face): then that axis cannot be in
the interval for a while, and we evaluate the exact condition on a fine time grid instead of
taking the maximum.

**Staying in an interval over ``[0, t]``**: the worst excursion under full braking,
``p + v \sigma - a \sigma^2 / 2`` with ``\sigma = \min(t, |v| / a)`` (mirror for ``v < 0``), must stay
inside; for ``t >= |v| / a`` this is the stopping distance ``v^2 / (2a)`` against the face ahead.

**Single integrator** (``p' = u``, ``|u_i| <= 1``): the time to reach a box is the L-infinity
distance to it; visiting ``A`` then ``B`` takes ``min_{y in A} d(x, y) + d(y, B)``, minimised by brute
force over a fine sample of ``A`` (and the same for ``B`` then ``A``).
"""

from __future__ import annotations

import itertools

import numpy as np

from .regions import Box


def axis_position_range(p, v, t, a_max: float, v_max: float):
    """``(p_min(t), p_max(t))`` for arrays ``p, v`` (any broadcastable shapes) and times ``t``."""
    p, v, t = np.asarray(p, float), np.asarray(v, float), np.asarray(t, float)

    def farthest(p, v):
        t1 = np.maximum((v_max - v) / a_max, 0.0)
        tau = np.minimum(t, t1)
        return p + v * tau + 0.5 * a_max * tau**2 + v_max * (t - tau)

    return -farthest(-p, -v), farthest(p, v)


def axis_can_be_in(p, v, lo: float, hi: float, t, a_max: float, v_max: float):
    p_min, p_max = axis_position_range(p, v, t, a_max, v_max)
    return (p_max >= lo) & (p_min <= hi)


def axis_reach_within(p, v, lo: float, hi: float, horizon: float, a_max: float, v_max: float,
                      steps: int = 400):
    """Whether the axis can be in ``[lo, hi]`` at some time in ``[0, horizon]`` (a time grid of ``steps``)."""
    return np.any([axis_can_be_in(p, v, lo, hi, t, a_max, v_max) for t in np.linspace(0, horizon, steps + 1)], axis=0)


def axis_reach_margin(p, v, lo: float, hi: float, horizon: float, a_max: float, v_max: float,
                      steps: int = 400):
    """A continuous margin (m) of :func:`axis_reach_within`: ``min_t max(lo - p_max(t), p_min(t) - hi)``
    over the same time grid, ``<= 0`` exactly where the axis can be in ``[lo, hi]`` by ``horizon``. Its
    zero contour draws the true boundary between grid nodes, where a contour of the boolean set
    would draw a staircase."""
    best = np.inf
    for t in np.linspace(0, horizon, steps + 1):
        p_min, p_max = axis_position_range(p, v, t, a_max, v_max)
        best = np.minimum(best, np.maximum(lo - p_max, p_min - hi))
    return best


def _braking_excursion(p, v, t, a_max: float):
    """The farthest point along ``v`` over ``[0, t]`` under full braking from ``(p, v)``."""
    sigma = np.minimum(t, np.abs(v) / a_max)
    return p + v * sigma - np.sign(v) * 0.5 * a_max * sigma**2


def axis_can_stay(p, v, lo: float, hi: float, t, a_max: float):
    """Whether the axis can stay in ``[lo, hi]`` over all of ``[0, t]`` (brake as hard as possible)."""
    p, v, t = np.asarray(p, float), np.asarray(v, float), np.asarray(t, float)
    excursion = _braking_excursion(p, v, t, a_max)
    return (p >= lo) & (p <= hi) & (excursion >= lo) & (excursion <= hi)


def axis_stay_margin(p, v, lo: float, hi: float, t, a_max: float):
    """A continuous margin (m) of :func:`axis_can_stay`, ``<= 0`` exactly where it is true: how far the
    start or the braking excursion lies past ``[lo, hi]``'s nearer face (for a smooth zero contour)."""
    p, v, t = np.asarray(p, float), np.asarray(v, float), np.asarray(t, float)
    excursion = _braking_excursion(p, v, t, a_max)
    return np.maximum.reduce([lo - p, p - hi, lo - excursion, excursion - hi])


def box_reachable_times(states, box: Box, times, a_max: float, v_max: float) -> np.ndarray:
    """``out[i, k]``: the double integrator from ``states[i] = (p_x, p_y, v_x, v_y)`` can be in the box
    at exactly ``times[k]``."""
    states = np.asarray(states, float)
    times = np.asarray(times, float)[None, :]
    axes = len(box.dims)
    ok = np.ones((len(states), times.shape[1]), bool)
    for d, lo, hi in zip(box.dims, box.lo, box.hi):
        ok &= axis_can_be_in(states[:, d, None], states[:, axes + d, None], lo, hi, times, a_max, v_max)
    return ok


def box_first_reach_time(states, box: Box, a_max: float, v_max: float, horizon: float,
                         step: float = 1e-3) -> np.ndarray:
    """The minimum time to be in ``box`` (``inf`` if not within ``horizon``), exact up to ``step``."""
    times = np.arange(0.0, horizon + step / 2, step)
    out = np.full(len(states), np.inf)
    for start in range(0, len(states), 4096):  # bounded memory
        ok = box_reachable_times(states[start:start + 4096], box, times, a_max, v_max)
        first = np.argmax(ok, axis=1)
        out[start:start + 4096] = np.where(ok.any(axis=1), times[first], np.inf)
    return out


def axis_rest_to_rest_time(distance, a_max: float, v_max: float):
    """Minimum time to move ``distance`` (>= 0) along one axis from rest to rest: bang-bang, with a
    cruise at ``v_max`` when the distance is longer than the two ramps (``v_max^2 / a``)."""
    d = np.asarray(distance, float)
    ramps = v_max**2 / a_max
    return np.where(d <= ramps, 2 * np.sqrt(d / a_max), 2 * v_max / a_max + (d - ramps) / v_max)


def axis_touch_time(distance, v, a_max: float, v_max: float):
    """Minimum time to cover ``distance`` (>= 0) ahead from speed ``v`` (0 <= v <= v_max) toward it:
    full acceleration to ``v_max``, then cruise."""
    d, v = np.asarray(distance, float), np.asarray(v, float)
    t1 = (v_max - v) / a_max
    s1 = v * t1 + 0.5 * a_max * t1**2
    ramp = (-v + np.sqrt(v**2 + 2 * a_max * d)) / a_max
    return np.where(d <= s1, ramp, t1 + (d - s1) / v_max)


def dwell_then_touch_time(p, lo: float, hi: float, dwell: float, goal_lo: float, a_max: float, v_max: float):
    r"""One axis from rest at ``p`` in ``[lo, hi]``: the earliest time it can be at ``goal_lo >= hi``
    after staying in ``[lo, hi]`` over ``[0, dwell]`` (``G[0,dwell]`` of the interval, then ``F`` of a
    face above it).

    After the dwell the time to go is smallest for the highest speed ``w`` at ``hi`` at ``t = dwell``.
    The axis gets it by diving from ``p`` to a turning point ``q`` (at rest there: ``2 \sqrt{(p-q)/a}``
    up to the speed limit, :func:`axis_rest_to_rest_time`), waiting, and accelerating up to arrive at
    ``hi`` at ``t = dwell`` with ``w(q) = \min(v_{max}, \sqrt{2 a (hi - q)})``, which needs
    ``t_{dive}(p - q) + t_{up}(q) <= dwell``. The lowest ``q`` in
    ``[lo, p]`` that fits is found by bisection (both sides are monotone in ``q``); a run-up longer than
    ``v_max^2 / 2a`` gains nothing. So the time is ``dwell + t_{touch}(goal_lo - hi, w)``. No path does
    better when ``w`` reaches ``\min(v_{max}, \sqrt{2 a (hi - lo)})`` (inside the interval the speed
    at ``hi`` cannot exceed it, and the dwell cannot end before ``dwell``); otherwise this is the time of
    one admissible path, an upper bound. If the axis cannot reach ``hi`` within the dwell even from
    ``p`` (``t_{up}(p) > dwell``), it accelerates from ``t = 0`` and the dwell holds by itself."""
    p = np.asarray(p, float)
    if not (lo < hi <= goal_lo) or np.any((p < lo) | (p > hi)):
        raise ValueError("need lo < hi <= goal_lo and every p in [lo, hi]")

    def up_time(q):  # from rest at q to hi, full acceleration, v_max cap
        return axis_touch_time(hi - q, np.zeros_like(q), a_max, v_max)

    def fits(q):  # the dive from p to rest at q, then the run-up, within the dwell
        return axis_rest_to_rest_time(np.maximum(p - q, 0.0), a_max, v_max) + up_time(q) <= dwell

    deepest = np.minimum(np.maximum(lo, hi - v_max**2 / (2 * a_max)), p)  # more run-up meets v_max sooner
    low, high = deepest.copy(), p.copy()  # the lowest fitting q lies in [low, high]: high fits, if any does
    for _ in range(60):
        mid = 0.5 * (low + high)
        fit = fits(mid)
        low, high = np.where(fit, low, mid), np.where(fit, mid, high)
    q = np.where(fits(deepest), deepest, high)
    w = np.minimum(v_max, np.sqrt(2 * a_max * (hi - q)))
    after_dwell = dwell + axis_touch_time(goal_lo - hi, w, a_max, v_max)
    straight = axis_touch_time(goal_lo - p, np.zeros_like(p), a_max, v_max)  # reaches hi only after the dwell
    return np.where(up_time(p) >= dwell, straight, after_dwell)


def dwell_then_touch_margin(p, lo: float, hi: float, dwell: float, goal_lo: float, goal_hi: float,
                            horizon: float, a_max: float, v_max: float):
    r"""The robustness with which one axis at rest at ``p`` meets ``G[0,dwell] [lo, hi] & F[0,horizon]
    [goal_lo, goal_hi]`` (the case of :func:`dwell_then_touch_time`) under ``|v| <= v_max``: the largest
    ``r >= 0`` for which the problem with every constraint tightened by ``r`` is feasible, i.e. the
    interval ``[lo + r, hi - r]``, the speed limit ``v_max - r`` and the goal face ``goal_lo + r``,
    with ``r <= (goal_hi - goal_lo) / 2``. It is ``-V`` for the engine's value ``V`` of such a state
    (a state bound counts as a constraint of the value). ``NaN`` where the problem is infeasible.

    Feasibility is monotone in ``r``, so ``r`` is found by bisection on :func:`dwell_then_touch_time`.
    Exact where that time is (the dive reaches ``lo + r``); otherwise a lower bound."""
    def meets(p0: float, T: float, r: float) -> bool:
        if not (lo + r <= p0 <= hi - r and lo + r < hi - r and r < v_max):
            return False
        return float(dwell_then_touch_time(p0, lo + r, hi - r, dwell, goal_lo + r, a_max, v_max - r)) <= T + 1e-12

    def margin(p0: float, T: float) -> float:
        if not meets(p0, T, 0.0):
            return np.nan
        low, high = 0.0, min(p0 - lo, hi - p0, (goal_hi - goal_lo) / 2, (hi - lo) / 2)
        if meets(p0, T, high):
            return high
        for _ in range(50):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if meets(p0, T, mid) else (low, mid)
        return low

    return np.vectorize(margin, otypes=[float])(np.asarray(p, float), np.asarray(horizon, float))


def box_can_stay(states, box: Box, horizon: float, a_max: float) -> np.ndarray:
    """``G[0,horizon] inside box`` is feasible: every axis can stay in its interval."""
    states = np.asarray(states, float)
    axes = len(box.dims)
    ok = np.ones(len(states), bool)
    for d, lo, hi in zip(box.dims, box.lo, box.hi):
        ok &= axis_can_stay(states[:, d], states[:, axes + d], lo, hi, horizon, a_max)
    return ok


def linf_distance_to_box(points, box: Box) -> np.ndarray:
    """L-infinity distance from ``points`` (shape ``(..., 2)``) to the box (0 inside)."""
    p = np.asarray(points, float)
    gap = np.maximum(np.maximum(np.array(box.lo) - p, p - np.array(box.hi)), 0.0)
    return gap.max(axis=-1)


def visit_in_order(points, first: Box, second: Box, samples: int = 101) -> np.ndarray:
    """Single integrator, ``|u_i| <= 1``: the minimum time to visit ``first``, then ``second``.

    Brute force over entry points: ``min over y in sample(first) of d(x, y) + d(y, second)``.
    """
    return visit_sequence_time(points, [first, second], samples)


def visit_both_time(points, first: Box, second: Box, samples: int = 101) -> np.ndarray:
    """Single integrator: the minimum time to visit both boxes, in either order."""
    return np.minimum(visit_in_order(points, first, second, samples), visit_in_order(points, second, first, samples))


def _box_samples(box: Box, samples: int) -> np.ndarray:
    gx, gy = np.meshgrid(np.linspace(box.lo[0], box.hi[0], samples), np.linspace(box.lo[1], box.hi[1], samples))
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def visit_sequence_time(points, boxes: list[Box], samples: int = 41) -> np.ndarray:
    """Single integrator, ``|u_i| <= 1``: the minimum time to visit ``boxes`` in this order.

    Dynamic programming over entry points, backward: the time to go from an entry point ``y`` of box
    ``k`` is ``min over z in sample(box k+1) of d(y, z) + (time to go from z)``, and from the last
    but one box ``d(y, last box)`` exactly (``d`` the L-infinity distance)."""
    points = np.asarray(points, float)
    entries = _box_samples(boxes[-2], samples) if len(boxes) > 1 else None
    to_go = linf_distance_to_box(entries, boxes[-1]) if len(boxes) > 1 else None
    for box in reversed(boxes[:-2]):
        earlier = _box_samples(box, samples)
        to_go = (np.abs(earlier[:, None] - entries[None]).max(axis=-1) + to_go[None]).min(axis=1)
        entries = earlier
    if entries is None:
        return linf_distance_to_box(points[:, :2], boxes[0])
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), 2048):
        leg = np.abs(points[start:start + 2048, None, :2] - entries[None]).max(axis=-1)
        best[start:start + 2048] = (leg + to_go[None]).min(axis=1)
    return best


def visit_all_time(points, boxes: list[Box], samples: int = 41) -> np.ndarray:
    """Single integrator: the minimum time to visit every box, in the best order."""
    return np.min([visit_sequence_time(points, list(order), samples) for order in itertools.permutations(boxes)],
                  axis=0)
