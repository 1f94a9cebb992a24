"""Ship the tail of notebook 09's family calibration: for each time bin, the largest errors of each
class on the family's calibration samples, which are all that the margin depends on.

The whole-mission family of ``mpc.MONITORED`` (scenario 1, ``T = 20`` s, ``O`` moving) calibrates its
margins (``families._calibrate_family``) on ``per_bin`` samples of each class per bin at each of its
held-out calibration offsets: safe errors ``-h_theta`` at infeasible samples, unsafe errors ``h_theta``
at feasible ones. A margin that allows ``k`` violations is the ``(k+1)``-th largest error (at least 0),
so the ``TAIL`` largest of each bin and class, with the bin's sample counts, determine both margins
for any ``k < TAIL``. Notebook 09's Build it (exercise 09.1) runs the student's margin on them and
compares with the family's margins. Written to ``stlreach_lite/pretrained/family_calibration_tail.json``.

Run (with the calibration offsets' HJ tubes cached this takes seconds; otherwise it solves them,
about ten minutes on 2 cores): ``.venv/bin/python scripts/ship_calibration_tail.py``
"""

from __future__ import annotations

import json

import numpy as np

from stlreach_lite import families, mpc, scenarios, set_metrics
from stlreach_lite.neural import PRETRAINED_DIR

TAIL = 50  # the largest errors kept per bin and class (the margins allow k = 10)
PATH = PRETRAINED_DIR / "family_calibration_tail.json"


def calibration_tail() -> dict:
    """The tail of each bin's calibration errors, drawn as :func:`families._calibrate_family` draws them."""
    sc = scenarios.get("either_or")
    family = families.fit(sc, mpc.MONITORED.mission_T, moving="O")
    f = family.family
    held_out = f.held_out("calibration")
    tubes = families.family_tubes(sc, family.spec, family.moving, held_out, progress=True)
    bins = set_metrics.time_bins(family.horizon, f.time_bins)
    out = {"spec": family.spec, "false_safe": f.false_safe, "beta": f.beta, "tail": TAIL, "bins": []}
    for b, times in enumerate(bins):
        safe, unsafe = [], []
        for index, (c, tube) in enumerate(zip(held_out, tubes)):
            seed = f.seed + 10 + 1000 * index + 2 * b  # the seeds of families._calibrate_family
            t, x, _ = set_metrics.class_samples(tube, f.per_bin, seed, feasible=False, times=times)
            safe.append(-family.value(x, t, c))
            t, x, _ = set_metrics.class_samples(tube, f.per_bin, seed + 1, feasible=True, times=times)
            unsafe.append(family.value(x, t, c))
        safe, unsafe = np.concatenate(safe), np.concatenate(unsafe)
        out["bins"].append({
            "bin": list(times), "safe N": len(safe), "unsafe N": len(unsafe),
            "safe tail": [round(float(e), 6) for e in np.sort(safe)[::-1][:TAIL]],
            "unsafe tail": [round(float(e), 6) for e in np.sort(unsafe)[::-1][:TAIL]],
            "safe margin": family.margins.safe[b], "unsafe margin": family.margins.unsafe[b]})
    return out


if __name__ == "__main__":
    PATH.write_text(json.dumps(calibration_tail(), indent=1) + "\n")
    print(f"wrote {PATH}")
