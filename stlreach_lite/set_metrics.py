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
