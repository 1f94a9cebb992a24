r"""A learned feasible set against its truth: the counts, the samplers they are counted on, and the
margin that makes the learned set safe to use (beyond the paper).

The sets are ``{h < 0}`` (the truth, an HJ tube) and ``{h_theta < 0}`` (a network). A *false-safe*
point has ``h >= 0`` but ``h_theta < 0``: the network calls an infeasible state feasible.

**The margin.** On ``N`` i.i.d. samples of time and state (held out; the truth is the tube's
interpolation), the margin ``delta`` is the smallest one that leaves at most ``k`` samples false-safe
under ``h_theta < -delta`` (:func:`calibrated_margin`). By the scenario approach, were the false-safe
probability under ``delta`` above ``eps``, at most ``k`` violations would happen with probability at most
``P(Bin(N, eps) <= k)``: with ``k = 0`` that is ``(1 - eps)^N <= exp(-eps N)``, so
``N >= ln(1/beta) / eps`` samples bound it by ``eps`` at confidence ``1 - beta``;
:func:`allowed_violations` gives the largest ``k`` for a given ``eps`` and ``beta``. The truth is the
grid tube, not the exact value function.

**Margins per time, on both sides** (:class:`TimeMargins`). A monitor queries continuous states at the
time of its sample, and a slider at ``t = 0``; a margin calibrated over uniform times can hold on
average and fail at the times asked most (the early ones, where the sets are widest). So the horizon
is cut into time bins, ``t = 0`` a bin of its own, and two margins are calibrated per bin on states
drawn uniformly from the state box *conditioned on their class* (:func:`class_samples`):

- ``safe[b]``: ``h_theta < -safe[b]`` certifies feasible; ``P(h_theta < -safe[b] | h >= 0) <= eps``;
- ``unsafe[b]``: ``h_theta > unsafe[b]`` certifies infeasible; ``P(h_theta > unsafe[b] | h < 0) <= eps``;

each probability over ``t`` uniform in bin ``b`` and ``x`` uniform in the box. Each of the ``2 B``
margins is the scenario approach's at confidence ``1 - beta / (2 B)``, so all hold together with
confidence ``1 - beta`` (a union bound).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SetReport:
    """What :meth:`stlreach_lite.neural.ValueNetwork.report` measures; ``str()`` prints it as a table."""

    metrics: dict[str, dict[str, float]]  # "grid" / "off-grid" / "near feasible" -> metric -> value
    delta: float
    calibration: dict[str, float]
    timings: dict[str, float]

    def describe(self) -> str:
        columns = list(self.metrics)
        lines = [f"{'':>26} " + " ".join(f"{c:>14}" for c in columns)]
        for name in self.metrics["grid"]:
            lines.append(f"{name:>26} " + " ".join(f"{self.metrics[c][name]:14.4g}" for c in columns))
        c = self.calibration
        lines.append(f"margin delta = {self.delta:.4f} from N = {c['N']:.0f} calibration samples "
                     f"({c['violations_at_zero']:.0f} false-safe at delta = 0): false-safe probability <= "
                     f"{c['epsilon']:.2e} with confidence 1 - {c['beta']:.0e}; the certified set keeps "
                     f"{c['feasible_kept']:.1%} of the grid's feasible points")
        lines.append(", ".join(f"{k} {v:.2f} s" for k, v in self.timings.items()))
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.describe()


def classification(truth: np.ndarray, predicted: np.ndarray, clip: float = np.inf) -> dict[str, float]:
    """MSE (against ``min(truth, clip)``), false-safe / false-unsafe rates (per class and of all points)
    and the IoU of the ``{h < 0}`` sets."""
    truth = np.asarray(truth, dtype=float)
    predicted = np.asarray(predicted, dtype=float)
    feasible, learned = truth < 0, predicted < 0
    finite = np.isfinite(truth)
    false_safe, false_unsafe = ~feasible & learned, feasible & ~learned
    union = np.sum(feasible | learned)
    return {
        "MSE (clipped targets)": float(np.mean((predicted[finite] - np.minimum(truth[finite], clip)) ** 2)),
        "false-safe | infeasible": float(false_safe.sum() / max(1, (~feasible).sum())),
        "false-unsafe | feasible": float(false_unsafe.sum() / max(1, feasible.sum())),
        "false-safe, all": float(false_safe.mean()),
        "false-unsafe, all": float(false_unsafe.mean()),
        "IoU": float(np.sum(feasible & learned) / union) if union else 1.0,
        "feasible share (truth)": float(feasible.mean()),
    }


def uniform_samples(tube, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` i.i.d. uniform times in ``[0, T]`` and states in the state box, with the tube's value."""
    rng = np.random.default_rng(seed)
    lo, hi = (np.asarray(b, dtype=float) for b in tube.state_bounds)
    x = rng.uniform(lo, hi, size=(count, len(lo)))
    t = rng.uniform(tube.times[0], tube.times[-1], size=count)
    return t, x, tube.value(x, t)


def near_feasible_samples(tube, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Off-grid states and times around the feasible set: a random feasible grid point (time and state),
    moved uniformly by up to one cell and one stored time step. Where the feasible set is a sliver of
    the domain (scenario 1), uniform samples hardly ever land in it; these do, and on its boundary."""
    rng = np.random.default_rng(seed)
    k, *index = np.nonzero(tube.values < 0)
    if len(k) == 0:
        return np.zeros(0), np.zeros((0, len(tube.axes))), np.zeros(0)
    pick = rng.integers(len(k), size=count)
    lo, hi = (np.asarray(b, dtype=float) for b in tube.state_bounds)
    x = np.column_stack([axis[i[pick]] for axis, i in zip(tube.axes, index)])
    spacing = np.array([axis[1] - axis[0] for axis in tube.axes])
    x = np.clip(x + rng.uniform(-1, 1, x.shape) * spacing, lo, hi)
    dt = tube.times[1] - tube.times[0] if len(tube.times) > 1 else 0.0
    t = np.clip(tube.times[k[pick]] + rng.uniform(-1, 1, count) * dt, tube.times[0], tube.times[-1])
    return t, x, tube.value(x, t)


def calibrated_margin(errors: np.ndarray, allowed: int = 0) -> float:
    """The smallest ``delta >= 0`` that leaves at most ``allowed`` of the infeasible samples' errors
    ``-h_theta`` above it (with ``allowed <= 0``, none)."""
    errors = np.sort(np.asarray(errors, dtype=float))[::-1]
    k = max(allowed, 0)
    return float(max(0.0, errors[k])) if k < len(errors) else 0.0


def allowed_violations(samples: int, false_safe: float, beta: float) -> int:
    """The most calibration samples that may stay false-safe under the margin: the largest ``k`` with
    ``P(Binomial(samples, false_safe) <= k) <= beta`` (-1 when even none is too many)."""
    from scipy.stats import binom

    k = int(binom.ppf(beta, samples, false_safe))
    while k >= 0 and binom.cdf(k, samples, false_safe) > beta:
        k -= 1
    return k


def time_bins(horizon: float, count: int) -> tuple[tuple[float, float], ...]:
    """``t = 0`` alone, then ``count`` equal intervals ``(a, b]`` of ``(0, horizon]``."""
    edges = np.linspace(0.0, float(horizon), count + 1)
    return ((0.0, 0.0), *((float(a), float(b)) for a, b in zip(edges[:-1], edges[1:])))


@dataclass(frozen=True)
class TimeMargins:
    """The two margins of each time bin (module docstring): certified feasible below ``-safe``,
    certified infeasible above ``unsafe``. ``bins[0]`` is ``t = 0`` alone; a time past the last bin
    takes the last bin's margins."""

    bins: tuple[tuple[float, float], ...]
    safe: tuple[float, ...]
    unsafe: tuple[float, ...]

    def index(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ends = np.array([b for _, b in self.bins[1:]])
        later = np.minimum(np.searchsorted(ends, t - 1e-9), len(ends) - 1) + 1
        return np.where(np.abs(t) <= 1e-9, 0, later)

    def safe_at(self, t) -> np.ndarray:
        return np.asarray(self.safe)[self.index(t)]

    def unsafe_at(self, t) -> np.ndarray:
        return np.asarray(self.unsafe)[self.index(t)]

    def describe(self) -> str:
        return "; ".join(f"t {'= 0' if a == b else f'in ({a:g}, {b:g}]'}: -{s:.3f} / +{u:.3f}"
                         for (a, b), s, u in zip(self.bins, self.safe, self.unsafe))


def class_samples(tube, count: int, seed: int, *, feasible: bool, times: tuple[float, float]):
    """``count`` i.i.d. samples ``(t, x, h)`` uniform over ``t`` in ``times`` (``(a, a)``: ``t = a``)
    and ``x`` in the state box, *conditioned* on being feasible (``h < 0``) or infeasible; fewer (none)
    if the class is empty there.

    By rejection: infeasible ones from uniform proposals; feasible ones from proposals uniform over
    the grid cells with a feasible corner at a stored time bracketing ``times``. The interpolated value
    is a convex combination of those corners, so every feasible state lies in such a cell, and
    accepting the proposals with ``h < 0`` leaves samples uniform over the feasible set."""
    rng = np.random.default_rng(seed)
    lo, hi = (np.asarray(b, dtype=float) for b in tube.state_bounds)
    t0, t1 = float(times[0]), float(times[1])
    cells = None
    if feasible:
        first = max(int(np.searchsorted(tube.times, t0 - 1e-9)) - 1, 0)
        last = min(int(np.searchsorted(tube.times, t1 + 1e-9)), len(tube.times) - 1)
        negative = np.any(tube.values[first : last + 1] < 0, axis=0)
        d = negative.ndim
        corner = np.zeros(tuple(n - 1 for n in negative.shape), bool)
        for offset in np.ndindex(*(2,) * d):
            corner |= negative[tuple(slice(o, o + n - 1) for o, n in zip(offset, negative.shape))]
        cells = np.argwhere(corner)
        if not len(cells):
            return np.zeros(0), np.zeros((0, len(lo))), np.zeros(0)
    taken_t, taken_x, taken_h, drawn, proposed = [], [], [], 0, 0
    while drawn < count and proposed < 200 * count + 100000:  # a class nearly empty in the box stops early
        n = max(4 * (count - drawn), 1024)
        proposed += n
        if cells is None:
            x = rng.uniform(lo, hi, size=(n, len(lo)))
        else:
            pick = cells[rng.integers(len(cells), size=n)]
            low = np.column_stack([axis[pick[:, i]] for i, axis in enumerate(tube.axes)])
            width = np.column_stack([axis[pick[:, i] + 1] - axis[pick[:, i]] for i, axis in enumerate(tube.axes)])
            x = low + rng.uniform(size=low.shape) * width
        t = rng.uniform(t0, t1, size=n) if t1 > t0 else np.full(n, t0)
        inside = np.all((x >= lo) & (x <= hi), axis=1)
        x, t = x[inside], t[inside]
        h = tube.value(x, t)
        keep = (h < 0) if feasible else (h >= 0)
        taken_t.append(t[keep])
        taken_x.append(x[keep])
        taken_h.append(h[keep])
        drawn += int(keep.sum())
    t, x, h = (np.concatenate(a)[:count] for a in (taken_t, taken_x, taken_h))
    return t, x, h


def calibrated_time_margins(bins, safe_errors, unsafe_errors, eps: float, beta: float) -> tuple[TimeMargins, dict]:
    """The margins of each bin from its calibration errors: ``safe_errors[b]`` is ``-h_theta`` at the
    bin's infeasible samples, ``unsafe_errors[b]`` is ``h_theta`` at its feasible ones. Each margin is
    the scenario approach's (:func:`calibrated_margin`) at ``beta / (2 B)``. A bin with too few samples
    of a class for any count to be allowed gets the largest error seen (a margin with no guarantee,
    said in the record as ``allowed = -1``)."""
    share = beta / (2 * len(bins))
    safe, unsafe, record = [], [], []
    for (a, b), errs_s, errs_u in zip(bins, safe_errors, unsafe_errors):
        row = {"bin": (a, b)}
        for name, errors, out in (("safe", errs_s, safe), ("unsafe", errs_u, unsafe)):
            k = allowed_violations(len(errors), eps, share) if len(errors) else -1
            margin = calibrated_margin(errors, k)
            out.append(margin)
            row.update({f"{name} N": len(errors), f"{name} allowed": k,
                        f"{name} violations": int(np.sum(np.asarray(errors) > margin))})
        record.append(row)
    return TimeMargins(tuple(bins), tuple(safe), tuple(unsafe)), {"bins": record}
