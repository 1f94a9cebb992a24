"""Notebook 09's exercises: one time bin's margin calibrated from its samples (Build it, against
:func:`stlreach_lite.set_metrics.calibrated_margin`), the violations the scenario approach allows, and whether a
state near the speed limit can be certified."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import set_metrics
from . import close_to, one_of, register, register_function

# Build it: one time bin's margin, calibrated from its samples (09.1) -----------------------------

#: the shipped tail of notebook 09's family calibration (``scripts/ship_calibration_tail.py``)
CALIBRATION_TAIL = Path(__file__).resolve().parent.parent / "pretrained" / "family_calibration_tail.json"


def calibration_tail() -> dict:
    """The whole-mission family's calibration, per time bin: its sample counts ``N`` of each class, the
    network's lowest values ``h_theta`` at the infeasible samples (``"safe"``) and its highest at the
    feasible ones (``"unsafe"``), the largest errors of each, which are all that a margin allowing fewer
    violations than their number depends on, and the family's own margins."""
    saved = json.loads(CALIBRATION_TAIL.read_text())
    bins = [{"bin": tuple(b["bin"]), "N": {"safe": b["safe N"], "unsafe": b["unsafe N"]},
             "h_theta": {"safe": -np.array(b["safe tail"]), "unsafe": np.array(b["unsafe tail"])},
             "margin": {"safe": b["safe margin"], "unsafe": b["unsafe margin"]}} for b in saved["bins"]]
    return {**{k: saved[k] for k in ("spec", "false_safe", "beta", "tail")}, "bins": bins}


def _bin_margin(h_theta, k, side):
    """A teacher's answer to 09.1: the (k+1)-th largest error, at least 0."""
    errors = np.sort(-np.asarray(h_theta) if side == "safe" else np.asarray(h_theta))[::-1]
    return float(max(errors[k], 0.0)) if k < len(errors) else 0.0


def _library_margin(h_theta, k, side):
    """The library's margin (:func:`stlreach_lite.set_metrics.calibrated_margin`) of the side's errors."""
    return set_metrics.calibrated_margin(-np.asarray(h_theta) if side == "safe" else np.asarray(h_theta), k)


def _kth_largest(h_theta, k, side):
    """Wrong: the k-th largest error instead of the (k+1)-th (it discards one sample fewer than allowed)."""
    errors = np.sort(-np.asarray(h_theta) if side == "safe" else np.asarray(h_theta))[::-1]
    return float(max(errors[max(k - 1, 0)], 0.0)) if len(errors) else 0.0


def _no_sign_flip(h_theta, k, side):
    """Wrong: the safe side's errors taken as h_theta, not -h_theta (the unsafe side's rule on both)."""
    errors = np.sort(np.asarray(h_theta))[::-1]
    return float(max(errors[k], 0.0)) if k < len(errors) else 0.0


def _max_ignoring_k(h_theta, k, side):
    """Wrong: the largest error of all, as if no violation were allowed (k ignored)."""
    errors = -np.asarray(h_theta) if side == "safe" else np.asarray(h_theta)
    return float(max(errors.max(), 0.0)) if len(errors) else 0.0


def _negative_allowed(h_theta, k, side):
    """Wrong: no floor at 0, so a bin whose samples are all on the right side gets a negative margin."""
    errors = np.sort(-np.asarray(h_theta) if side == "safe" else np.asarray(h_theta))[::-1]
    return float(errors[k]) if k < len(errors) else 0.0


def _margin_cases() -> list[tuple]:
    """Small arrays with ties, k = 0, every sample already on the right side, fewer samples than k + 1,
    both sides; seeded random arrays rounded to two decimals (ties); and one bin of the shipped tail."""
    rng = np.random.default_rng(901)
    tied = np.array([-0.3, -0.1, -0.1, 0.2, -0.05])
    fixed = [(tied, 0, "safe"), (tied, 1, "safe"), (tied, 2, "safe"), (-tied, 1, "unsafe"), (-tied, 2, "unsafe"),
             (np.array([0.4, 0.2, 0.1]), 0, "safe"), (np.array([-0.4, -0.2, -0.1]), 1, "unsafe"),
             (np.array([-0.2, -0.1]), 3, "safe")]
    drawn = [(np.round(rng.normal(0.0, 0.15, n), 2), int(rng.integers(1, 6)), side)
             for n, side in ((40, "safe"), (40, "unsafe"), (200, "safe"), (200, "unsafe"), (1000, "safe"))]
    first = calibration_tail()["bins"][0]
    return fixed + drawn + [(first["h_theta"]["safe"], 10, "safe")]


def _describe_margin_case(case) -> str:
    h_theta, k, side = case
    kind = "infeasible (side 'safe')" if side == "safe" else "feasible (side 'unsafe')"
    return f"{len(h_theta)} values h_theta at {kind} samples, k = {k}"


register_function(
    "09.1", "Write bin_margin(h_theta, k, side): the smallest margin >= 0 that leaves at most k of one bin's "
            "calibration samples on the wrong side: h_theta < -margin among infeasible samples (side 'safe'), "
            "h_theta > margin among feasible ones (side 'unsafe').",
    solution=_bin_margin, reference=_library_margin, cases=_margin_cases, describe=_describe_margin_case,
    hint="turn each value into an error, the amount by which the sample would slip past a margin of 0: -h_theta "
         "for the safe side, h_theta for the unsafe side. Sort the errors from the largest down: a margin below "
         "the (k+1)-th largest leaves k + 1 errors above it, so that one is the smallest margin allowed. A margin "
         "is never negative, and with k samples or fewer, 0 will do.",
    explanation="sort the errors (-h_theta on the safe side, h_theta on the unsafe side) from the largest down and "
                "take the (k+1)-th, errors[k] counting from 0, raised to 0 (set_metrics.calibrated_margin). Exactly "
                "the k largest errors lie above it (fewer with ties): the scenario approach discards k samples, "
                "and k comes from N, the rate and beta (set_metrics.allowed_violations: 10 of 40,000 at 1e-3 and "
                "beta / 18). The k-th largest discards one sample too few; the largest of all discards none and "
                "pays for one unlucky sample in every bin.",
    wrong=(_kth_largest, _no_sign_flip, _max_ignoring_k, _negative_allowed),
)


# The violations allowed (09.2) and a certificate near the speed limit (09.3) ---------------------------

#: the calibration of one bin and side: samples, the rate promised, the confidence and the margins it covers
SAMPLES_092, RATE_092, BETA_092, MARGINS_092 = 40_000, 1e-3, 1e-6, 18


def _allowed_092() -> int:
    return set_metrics.allowed_violations(SAMPLES_092, RATE_092, BETA_092 / MARGINS_092)


register(
    "09.2", "A bin and side calibrated on N = 40,000 samples, promising a rate p = 1e-3 with confidence beta / 18 "
            "(beta = 1e-6): how many violations k may the margin leave?",
    key=_allowed_092, compare=close_to(0.5),
    hint="the largest k with P(Bin(N, p) <= k) <= beta / 18: scipy.stats.binom.cdf(k, 40000, 1e-3) for k = 0, 1, ... "
         "(the mean N p = 40 is far above it: seeing so few violations must be unlikely at rate p).",
    explanation="k = 10: P(Bin(40000, 1e-3) <= 10) is below 1e-6 / 18 and P(<= 11) is not "
                "(set_metrics.allowed_violations). N p = 40 would be the count expected at rate p; the confidence "
                "asks for far fewer, and beta not split over the 18 margins would allow 13.",
    wrong=(40, 0, set_metrics.allowed_violations(SAMPLES_092, RATE_092, BETA_092)),
)


def _certified_near_the_limit() -> str:
    from .. import families, mpc, scenarios

    family = families.fit(scenarios.get("either_or"), mpc.MONITORED.mission_T, moving="O")
    return "no" if float(np.ravel(family.margin_at(0.0))[0]) >= 1.0 - 0.9 else "yes"


register(
    "09.3", "At t = 0 a state of scenario 1 moves at |v_x| = 0.9 m/s. Can the family certify it feasible (below the "
            "t = 0 safe margin's -delta(0)), whatever its position?",
    key=_certified_near_the_limit, compare=one_of("yes", "no"),
    hint="the state bounds are a constraint of every stage: at |v_i| = v the value is at least v - 1. Compare that "
         "floor with -delta(0), the t = 0 bin's safe margin the family printed.",
    explanation="no: the value is at least 0.9 - 1 = -0.1, and the t = 0 safe margin is larger than 0.1, so no value "
                "of such a state lies below -delta(0). A certificate needs 1 - v > delta(t): room from the speed "
                "limit, which is why the watched run keeps |v_i| <= 0.8.",
    wrong=("yes",),
)

