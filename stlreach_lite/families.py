r"""Beyond the paper: a value network conditioned on where a region is, ``h_theta(t, x, c)``.

The paper trains one network per map. When a region (scenario 1's obstacle ``O``) may be anywhere in
a box of offsets ``c``, the same penalised loss (eq. (loss_function)) is minimised over ``(t, x, c)``
on the HJ tubes of a lattice of offsets (:func:`fit`), and two margins per bin of time (certified
feasible, certified infeasible) are calibrated on held-out offsets by the scenario approach with
discarded samples, on continuous states drawn from the whole state box
(:class:`stlreach_lite.set_metrics.TimeMargins`).
:class:`TubeFamily` is the HJ truth in the same shape. The tubes are solved on the ``fast`` grid
(:func:`family_tube_options`) at every fidelity.
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import cache
from .neural import (
    PRETRAINED_DIR,
    TrainingSettings,
    device,
    evaluate,
    focused_batches,
    inside_points,
    load_stored,
    mlp,
    replace_shipped,
    scaled_inputs,
    target_clip,
    train,
)
from .scenarios import Scenario
from .set_metrics import (
    TimeMargins,
    calibrated_time_margins,
    class_samples,
    classification,
    near_feasible_samples,
    time_bins,
    uniform_samples,
)
from .tube import accepts_one_state, free_pair, slice_of

#: how far (metres per axis) a family's region may be moved: offsets in ``[-span, span]^2``
FAMILY_SPAN = 2.0


@dataclass(frozen=True)
class FamilySettings:
    """How a family is made: the training lattice (``per_axis^2`` offsets over ``[-span, span]^2``),
    the held-out offsets (uniform in the box, seeded) for the margin and for the report, and the
    network's training (:class:`TrainingSettings`; ``steps`` and ``focus`` default for a family)."""

    span: float = FAMILY_SPAN
    per_axis: int = 4
    calibration_offsets: int = 4
    test_offsets: int = 10
    samples_per_offset: int = 20000  # the report: as many uniform and as many near the set
    #: the margins' target (:class:`~stlreach_lite.set_metrics.TimeMargins`): per time bin, a false-safe
    #: and a false-infeasible probability of at most ``false_safe`` each, all with confidence ``1 - beta``;
    #: these three and ``per_bin`` set the margins, not the weights, and are not part of the key
    false_safe: float = 1e-3
    beta: float = 1e-6
    time_bins: int = 8  # t = 0, then this many equal intervals of (0, T]
    per_bin: int = 10000  # calibration samples of each class per bin and calibration offset
    #: every field that would default by fidelity is set: a family is the same at both fidelities
    training: TrainingSettings = field(default_factory=lambda: TrainingSettings(steps=8000, focus=0.5,
                                                                                calibration_samples=20000))
    seed: int = 0

    def lattice(self) -> np.ndarray:
        axis = np.linspace(-self.span, self.span, self.per_axis)
        return np.array([(dx, dy) for dx in axis for dy in axis])

    def held_out(self, which: str) -> np.ndarray:
        count, stream = {"calibration": (self.calibration_offsets, 1), "test": (self.test_offsets, 2)}[which]
        return np.random.default_rng([self.seed, stream]).uniform(-self.span, self.span, size=(count, 2))


def family_tube_options(sc) -> dict:
    """The grid, scheme and time step of a family's HJ tubes: the ``fast`` fidelity's, whatever
    ``$STLREACH_FIDELITY`` says: a family needs about twenty tubes, and the paper grid's cost many times
    as much each."""
    from . import reach
    from .grid import RESOLUTION

    return {"grid_points": RESOLUTION.get(sc.name, RESOLUTION[sc.dynamics])["fast"],
            "accuracy": reach.ACCURACY[sc.dynamics]["fast"], "time_step": reach.TIME_STEP[sc.dynamics]["fast"]}


def family_tube(sc, spec: str, moving: str, offset, *, progress: bool = False):
    """The HJ tube of ``spec`` on ``sc`` with ``moving`` translated by ``offset`` (cached)."""
    from . import reach

    moved, spec, options = family_question(sc, spec, moving, offset)
    return reach.feasible_set(moved, spec, progress=progress, **options)


def family_question(sc, spec: str, moving: str, offset) -> tuple:
    """``(scenario, spec, options)`` of :func:`family_tube`, as :func:`stlreach_lite.workers.solve_all` takes it."""
    offset = tuple(float(v) for v in np.asarray(offset, dtype=float).reshape(-1))
    return sc.moved({moving: offset}), spec, family_tube_options(sc)


def family_tubes(sc, spec: str, moving: str, offsets, executor=None, *, progress: bool = False, desc: str = ""):
    """The tubes of :func:`family_tube` at every offset: here one after another, or on ``executor``'s
    workers (:func:`stlreach_lite.workers.solve_all`)."""
    from .workers import solve_all

    return solve_all([family_question(sc, spec, moving, c) for c in offsets], executor, progress=progress,
                     desc=desc or f"HJ tubes, {moving} at {len(offsets)} offsets")


class TubeFamily:
    """The HJ truth in a :class:`FamilyNetwork`'s shape: ``value(x, t, offset)`` reads the tube of ``spec``
    with ``moving`` at that offset (solved on first use at the family grid, then cached); ``delta`` 0."""

    delta = 0.0

    def __init__(self, sc, spec: str, moving: str = "O", progress: bool = True):
        self.scenario, self.spec, self.moving, self.progress = sc, spec, moving, progress
        self._tubes: dict[tuple[float, float], object] = {}

    def tube(self, offset):
        c = tuple(round(float(v), 9) for v in np.asarray(offset, dtype=float).reshape(-1))
        if c not in self._tubes:
            self._tubes[c] = family_tube(self.scenario, self.spec, self.moving, c, progress=self.progress)
        return self._tubes[c]

    @accepts_one_state
    def value(self, x, t=0.0, offset=(0.0, 0.0)) -> np.ndarray:
        t = np.broadcast_to(np.asarray(t, dtype=float), (len(x),))
        c = np.broadcast_to(np.asarray(offset, dtype=float), (len(x), 2))
        out = np.empty(len(x))
        unique, which = np.unique(np.round(c, 9), axis=0, return_inverse=True)
        for index, offset_here in enumerate(unique):
            rows = np.flatnonzero(which.reshape(-1) == index)
            out[rows] = self.tube(offset_here).value(x[rows], t[rows])
        return out


@dataclass
class FamilyReport:
    """:meth:`FamilyNetwork.report`: per held-out offset, the learned set against a fresh HJ tube on
    off-grid samples (uniform in time and state, and near the feasible set), before and after the margin."""

    rows: list[dict[str, float]]
    delta: float
    summary: dict[str, float]
    measured: str  # when and on what machine

    def describe(self) -> str:
        head = (f"{'offset':>14} {'IoU':>6} {'IoU near':>8} {'false-safe|inf':>14} {'certified':>10} "
                f"{'false-unsafe|feas':>17} {'certified':>10}")
        lines = [head]
        for r in self.rows:
            lines.append(f"({r['dx']:+.2f}, {r['dy']:+.2f}) {r['IoU']:6.3f} {r['IoU near']:8.3f} "
                         f"{r['false-safe']:14.2e} {r['certified false-safe']:10.2e} "
                         f"{r['false-unsafe']:17.3f} {r['certified false-unsafe']:10.3f}")
        s = self.summary
        lines.append(f"IoU (uniform off-grid samples) min {s['IoU min']:.3f}, mean {s['IoU mean']:.3f}; certified set "
                     f"(margins per time, at most {self.delta:.4f}): false-safe | infeasible "
                     f"{s['certified false-safe']:.2e} of {s['infeasible samples']:.0f} samples (near the set: "
                     f"{s['certified false-safe near']:.2e}), false-unsafe | feasible "
                     f"{s['certified false-unsafe']:.3f}")
        if "certified false-safe, worst bin" in s:
            lines.append(f"per time bin ({s['class samples per bin']:.0f}+ samples of each class present): certified "
                         f"false-safe | infeasible at most {s['certified false-safe, worst bin']:.2e} (t = 0: "
                         f"{s['certified false-safe at t = 0']:.2e}); certified infeasible | feasible at most "
                         f"{s['certified false-infeasible, worst bin']:.2e} (t = 0: "
                         f"{s['certified false-infeasible at t = 0']:.2e})")
        lines.append(f"measured {self.measured}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.describe()


@dataclass
class FamilyNetwork:
    r"""``h_theta(t, x, c)``: the value of ``spec`` with region ``moving`` translated by ``c``; ``< 0``
    feasible, ``< -delta`` certified feasible. ``value(x, t, offset)``: one offset for all states or
    one per state."""

    scenario: Scenario  # the map it was trained for
    spec: str
    moving: str
    horizon: float
    state_names: tuple[str, ...]
    state_bounds: tuple[tuple[float, ...], tuple[float, ...]]
    axes: tuple[np.ndarray, ...]
    family: FamilySettings
    offsets: np.ndarray  # the training offsets
    model: object = field(repr=False)
    history: dict[str, list[float]] = field(repr=False)
    train_seconds: float
    source: str  # cache.SOURCES: "computed" (trained) here, read from the "cache", or "shipped"
    clip: float
    key: str
    margins: TimeMargins | None = None  # per time bin, both sides (:func:`_calibrate_family`)
    calibration: dict = field(default_factory=dict)
    stored_report: FamilyReport | None = field(default=None, repr=False)

    @property
    def settings(self) -> TrainingSettings:
        return self.family.training

    @property
    def delta(self) -> float:
        """The largest safe margin over the time bins: ``h_theta < -delta`` certifies at every time."""
        return float(max(self.margins.safe)) if self.margins else 0.0

    def margin_at(self, t) -> np.ndarray:
        """The safe margin at time ``t`` (one per time): certified feasible below ``-margin_at(t)``."""
        return self.margins.safe_at(t)

    def unsafe_margin_at(self, t) -> np.ndarray:
        """The unsafe margin at time ``t``: certified infeasible above ``unsafe_margin_at(t)`` *on the grid
        of its teacher* (the network against the HJ tube; :attr:`engine_error` is the grid's against the truth)."""
        return self.margins.unsafe_at(t)

    @property
    def engine_error(self):
        """How far the teacher's grid can lie above the truth (:func:`stlreach_lite.engine_error.bound`): what
        the monitor's alarm adds to :meth:`unsafe_margin_at`."""
        from .engine_error import bound

        return bound(self.scenario, **family_tube_options(self.scenario))

    @accepts_one_state
    def value(self, x, t=0.0, offset=(0.0, 0.0), chunk: int = 65536) -> np.ndarray:
        """``h_theta(t, x, c)`` for states ``(n,)`` or ``(m, n)``; ``+inf`` outside the state bounds or
        for an offset outside ``[-span, span]^2`` (the network knows nothing there)."""
        c = np.asarray(offset, dtype=float)
        if c.shape[-1:] != (2,):
            raise ValueError(f"an offset is two numbers (dx, dy) in metres, got {offset!r}")
        unknown = np.broadcast_to(np.any(np.abs(c) > self.family.span + 1e-9, axis=-1), (len(x),))
        inputs = scaled_inputs(x, t, self.state_bounds, self.horizon, c, self.family.span)
        return evaluate(self.model, inputs, x, self.state_bounds, chunk, unknown)

    def contains(self, x, t=0.0, offset=(0.0, 0.0)) -> np.ndarray:
        return self.value(x, t, offset) < 0

    @accepts_one_state
    def certified_contains(self, x, t=0.0, offset=(0.0, 0.0)) -> np.ndarray:
        """``h_theta < -margin_at(t)``: feasible with the margin calibrated on held-out offsets."""
        return self.value(x, t, offset) < -np.broadcast_to(self.margin_at(t), (len(x),))

    @accepts_one_state
    def certified_infeasible(self, x, t=0.0, offset=(0.0, 0.0)) -> np.ndarray:
        """``h_theta > unsafe_margin_at(t)``: infeasible with the margin calibrated on held-out offsets."""
        return self.value(x, t, offset) > np.broadcast_to(self.unsafe_margin_at(t), (len(x),))

    def slice(self, t: float = 0.0, offset=(0.0, 0.0), points: int = 121, **fixed: float):
        """The learned value on a ``points x points`` plane (a :class:`~stlreach_lite.tube.TubeSlice`)."""
        i, j = free_pair(self.state_names, fixed)
        lo, hi = self.state_bounds
        xs, ys = np.linspace(lo[i], hi[i], points), np.linspace(lo[j], hi[j], points)
        return slice_of(lambda x, s: self.value(x, s, offset), t, self.state_names, xs, ys, fixed)

    def report(self, fresh: bool = False, progress: bool = True, executor=None) -> FamilyReport:
        """The learned set against fresh HJ solves at the held-out test offsets (10 by default). A shipped
        or cached network carries the report measured when it was trained; ``fresh=True`` measures anew
        (one HJ solve per test offset, cached; on ``executor``'s workers if one is given).

        Per offset: IoU and false-safe / false-unsafe rates on uniform ``(t, x)`` and near the set, before
        and after the margin of each sample's time. Pooled over the offsets, per time bin: the rates the
        margins promise, on states uniform in the box conditioned on their class
        (:func:`~stlreach_lite.set_metrics.class_samples`): certified false-safe among infeasible states
        and certified false-infeasible among feasible ones."""
        if self.stored_report is None or fresh:
            sc, f = self.scenario, self.family
            rows, far, near = [], [], []
            held_out = f.held_out("test")
            tubes = family_tubes(sc, self.spec, self.moving, held_out, executor, progress=progress,
                                 desc="report: HJ tubes at held-out offsets")
            per_bin = [[0, 0, 0, 0] for _ in self.margins.bins]  # false-safe, infeasible, false-infeasible, feasible
            for index, (c, tube) in enumerate(zip(held_out, tubes)):
                n, seed = f.samples_per_offset, f.seed
                samples = {"uniform": uniform_samples(tube, n, seed=seed + 5),
                           "near": near_feasible_samples(tube, n, seed=seed + 6)}
                row = {"dx": float(c[0]), "dy": float(c[1])}
                for kind, (t, x, truth) in samples.items():
                    pred = self.value(x, t, c)
                    plain = classification(truth, pred, self.clip)
                    margin = classification(truth, pred + self.margin_at(t))
                    suffix = "" if kind == "uniform" else " near"
                    row.update({f"IoU{suffix}": plain["IoU"], f"false-safe{suffix}": plain["false-safe | infeasible"],
                                f"false-unsafe{suffix}": plain["false-unsafe | feasible"],
                                f"certified IoU{suffix}": margin["IoU"],
                                f"certified false-safe{suffix}": margin["false-safe | infeasible"],
                                f"certified false-unsafe{suffix}": margin["false-unsafe | feasible"]})
                    (far if kind == "uniform" else near).append((truth, pred + self.margin_at(t)))
                for b, times in enumerate(self.margins.bins):
                    count = max(f.per_bin // 4, 1)
                    t, x, _ = class_samples(tube, count, seed + 1000 * index + 2 * b, feasible=False, times=times)
                    per_bin[b][0] += int(np.sum(self.value(x, t, c) < -self.margin_at(t)))
                    per_bin[b][1] += len(t)
                    t, x, _ = class_samples(tube, count, seed + 1000 * index + 2 * b + 1, feasible=True, times=times)
                    per_bin[b][2] += int(np.sum(self.value(x, t, c) > self.unsafe_margin_at(t)))
                    per_bin[b][3] += len(t)
                rows.append(row)
            summary = {"IoU min": min(r["IoU"] for r in rows), "IoU mean": float(np.mean([r["IoU"] for r in rows]))}
            for name, pairs in (("", far), (" near", near)):
                truth = np.concatenate([p[0] for p in pairs])
                certified = classification(truth, np.concatenate([p[1] for p in pairs]))
                summary[f"certified false-safe{name}"] = certified["false-safe | infeasible"]
                summary[f"certified false-unsafe{name}"] = certified["false-unsafe | feasible"]
                summary[f"infeasible samples{name}"] = float(np.sum(truth >= 0))
            safe_rates = [fs / max(ni, 1) for fs, ni, _, _ in per_bin]
            unsafe_rates = [fi / max(nf, 1) for _, _, fi, nf in per_bin]
            summary.update({"certified false-safe at t = 0": safe_rates[0],
                            "certified false-safe, worst bin": max(safe_rates),
                            "certified false-infeasible, worst bin": max(unsafe_rates),
                            "certified false-infeasible at t = 0": unsafe_rates[0],
                            "class samples per bin": float(min((n for _, ni, _, nf in per_bin for n in (ni, nf) if n),
                                                               default=0))})
            import platform

            self.stored_report = FamilyReport(rows, self.delta, summary,
                                              f"{time.strftime('%Y-%m-%d')} on {os.cpu_count()} cores "
                                              f"({platform.machine()})")
            _save_family(self, cache.cache_dir("networks") / f"family-{self.key}.pt")
        return self.stored_report


def family_key(sc, spec: str, moving: str, family: FamilySettings, offsets: np.ndarray) -> str:
    """What a family is cached (and shipped) under: its training and calibration tubes' keys, every
    family and training setting and the PyTorch version."""
    from importlib.metadata import version

    from . import reach

    def keys(offsets):
        return [reach.tube_key(sc.moved({moving: tuple(map(float, c))}), spec, **family_tube_options(sc))
                for c in offsets]

    settings = dataclasses.asdict(dataclasses.replace(family, training=family.training.resolved()))
    for name in ("false_safe", "beta", "time_bins", "per_bin"):  # they set the margins, not the weights
        del settings[name]
    return cache.key({"family": settings, "moving": moving, "tubes": keys(offsets),
                      "calibration tubes": keys(family.held_out("calibration")), "torch": version("torch")})


def fit(sc, T: float, moving: str = "O", offsets=None, *, spec: str | None = None,
        family: FamilySettings | None = None, progress: bool = True, use_cache: bool | str = True,
        executor=None) -> FamilyNetwork:
    r"""Train ``h_theta(t, x, c)`` on the HJ tubes of ``spec`` (default ``sc.spec_text(T)``) with region
    ``moving`` translated by each offset ``c`` of a lattice (``offsets``, default
    ``family.lattice()``: 4 x 4 over ``[-2, 2]^2`` m), with the paper's penalised loss (eq.
    (loss_function)) over ``(t, x, c)``; then calibrate the margin on held-out offsets. Loads the
    shipped or cached weights when their key matches (no HJ solve then, unless the margins must be
    calibrated anew for another target).

    The margins (:func:`_calibrate_family`, :class:`~stlreach_lite.set_metrics.TimeMargins`): per bin of
    time (``t = 0`` alone, then ``family.time_bins`` intervals), a safe one (certified feasible below
    ``-safe``) and an unsafe one (certified infeasible above ``unsafe``), each with a false-safe
    (false-infeasible) probability of at most ``family.false_safe`` among the infeasible (feasible)
    states of the box at those times, at the calibration offsets, all with confidence
    ``1 - family.beta``. The scenario approach discards the few worst samples: a zero-violation margin
    (the worst error, at the time window's edges) would keep far less of the set.

    ``executor`` (a ``dask.distributed.Client`` or any ``concurrent.futures.Executor``) solves the
    training and calibration tubes on its workers (:mod:`stlreach_lite.workers`); the default solves
    them here, one after another."""
    import torch

    read, write = cache.policy(use_cache)
    family = family or FamilySettings()
    lattice = family.lattice() if offsets is None else np.asarray(offsets, dtype=float)
    if lattice.ndim != 2 or lattice.shape[1] != 2 or not len(lattice) or np.any(np.abs(lattice) > family.span + 1e-9):
        raise ValueError(f"offsets must be (dx, dy) pairs within +-{family.span:g} m (FamilySettings.span), "
                         f"got an array of shape {lattice.shape}")
    family = dataclasses.replace(family, training=family.training.resolved())
    if moving not in sc.regions:
        raise ValueError(f"scenario {sc.name} has no region {moving!r}; its regions are "
                         f"{', '.join(sorted(sc.regions))}")
    spec = spec or sc.spec_text(T)
    settings = family.training
    key = family_key(sc, spec, moving, family, lattice)
    path = cache.cache_dir("networks") / f"family-{key}.pt"
    model = mlp(1 + sc.state_dim + 2, settings)
    saved, source = load_stored([("cache", path), ("shipped", PRETRAINED_DIR / "family" / f"{key}.pt")]
                                if read else [])
    lo, hi = (tuple(map(float, b)) for b in sc.state_bounds)
    names = tuple(("px", "py", "vx", "vy")[: sc.state_dim])
    if saved is not None:
        model.load_state_dict(saved["state_dict"])
        model.eval()
        report = saved.get("report")
        net = FamilyNetwork(sc, spec, moving, float(saved["horizon"]), names, (lo, hi),
                            tuple(np.array(a) for a in saved["axes"]), family, np.array(saved["offsets"]), model,
                            {k: list(v) for k, v in saved["history"].items()}, float(saved["train_seconds"]), source,
                            float(saved["clip"]), key, _margins(saved.get("margins")), dict(saved["calibration"]),
                            FamilyReport(**report) if report else None)
        c = net.calibration
        wanted = (family.false_safe, family.beta, family.time_bins, family.per_bin)
        if net.margins is None or tuple(c.get(k) for k in ("false_safe", "beta", "time_bins", "per_bin")) != wanted:
            # margins of another target, or of the scheme before margins per time: calibrate anew
            _calibrate_family(net, sc, progress, executor)
            net.stored_report = None
            if write:
                _save_family(net, path)
        return net

    tubes = family_tubes(sc, spec, moving, lattice, executor, progress=progress)
    first = tubes[0]
    inside = first.inside_bounds()
    values = np.stack([tube.values[:, inside] for tube in tubes]).astype(np.float32)  # (offsets, times, points)
    clip = target_clip(values, settings.target_clip)
    clipped = np.minimum(values, clip)
    del values, tubes
    where = device()
    zx = torch.from_numpy(scaled_inputs(inside_points(first), 0.0, (lo, hi), first.times[-1])[:, 1:].copy()).to(where)
    zt = torch.from_numpy((2 * first.times / first.times[-1] - 1).astype(np.float32)).to(where)
    zc = torch.from_numpy((lattice / family.span).astype(np.float32)).to(where)
    batch = focused_batches(clipped, [(1, zt[:, None]), (2, zx), (0, zc)], settings)
    history, train_seconds = train(model, batch, settings, f"training h_theta(t, x, c) on {sc.name}", progress)
    del batch, clipped  # the training data, before calibration solves its tubes
    net = FamilyNetwork(sc, spec, moving, float(first.times[-1]), names, (lo, hi), first.axes, family,
                        lattice, model, history, train_seconds, source, clip, key)
    _calibrate_family(net, sc, progress, executor)
    if write:
        _save_family(net, path)
    return net


def _calibrate_family(net: FamilyNetwork, sc, progress: bool, executor=None) -> None:
    r"""The margins of each time bin (:func:`~stlreach_lite.set_metrics.calibrated_time_margins`): at each
    calibration offset (drawn uniformly in the box of offsets, not in the lattice; truth: that offset's
    tube), ``per_bin`` states uniform in the state box conditioned on being infeasible, and as many
    conditioned on being feasible, per bin of time. ``safe[b]`` is the smallest margin that leaves at
    most ``k`` of the bin's infeasible samples with ``h_theta < -safe[b]``, ``unsafe[b]`` the same for
    feasible samples with ``h_theta > unsafe[b]``, ``k`` allowed by the scenario approach at
    ``beta / (2 B)``. The samples are i.i.d. per offset but the offsets are few, so the bound does not
    carry over in ``c``: :meth:`FamilyNetwork.report` measures the rates at further held-out offsets."""
    f = net.family
    held_out = f.held_out("calibration")
    tubes = family_tubes(sc, net.spec, net.moving, held_out, executor, progress=progress,
                         desc="calibrating the margins on held-out offsets")
    bins = time_bins(net.horizon, f.time_bins)
    safe_errors, unsafe_errors = [[] for _ in bins], [[] for _ in bins]
    for index, (c, tube) in enumerate(zip(held_out, tubes)):
        for b, times in enumerate(bins):
            seed = f.seed + 10 + 1000 * index + 2 * b
            t, x, _ = class_samples(tube, f.per_bin, seed, feasible=False, times=times)
            safe_errors[b].append(-net.value(x, t, c))
            t, x, _ = class_samples(tube, f.per_bin, seed + 1, feasible=True, times=times)
            unsafe_errors[b].append(net.value(x, t, c))
    net.margins, record = calibrated_time_margins(bins, [np.concatenate(e) for e in safe_errors],
                                                  [np.concatenate(e) for e in unsafe_errors], f.false_safe, f.beta)
    net.calibration = {"offsets": float(f.calibration_offsets), "false_safe": f.false_safe, "beta": f.beta,
                       "time_bins": f.time_bins, "per_bin": f.per_bin, **record}


def _margins(saved: dict | None) -> TimeMargins | None:
    if not saved:
        return None
    return TimeMargins(tuple(tuple(map(float, b)) for b in saved["bins"]), tuple(map(float, saved["safe"])),
                       tuple(map(float, saved["unsafe"])))


def _save_family(net: FamilyNetwork, path: Path) -> Path:
    import torch

    report = dataclasses.asdict(net.stored_report) if net.stored_report else None
    saved = {"state_dict": {k: v.cpu() for k, v in net.model.state_dict().items()}, "history": net.history,
             "train_seconds": net.train_seconds, "clip": net.clip,
             "margins": dataclasses.asdict(net.margins) if net.margins else None,
             "calibration": dict(net.calibration), "horizon": net.horizon,
             "axes": [[float(a) for a in axis] for axis in net.axes], "scenario": net.scenario.name, "spec": net.spec,
             "moving": net.moving, "offsets": net.offsets.tolist(), "report": report}
    path.parent.mkdir(parents=True, exist_ok=True)
    return cache.write_atomically(path, lambda f: torch.save(saved, f))


def ship(net: FamilyNetwork) -> Path:
    """Store a family's weights, margin and report with the package (``stlreach_lite/pretrained/family/``),
    replacing the one shipped for the same scenario, spec and moving region."""
    net.report()
    folder = PRETRAINED_DIR / "family"
    path = _save_family(net, folder / f"{net.key}.pt")
    replace_shipped(folder, path, (net.scenario.name, net.spec, net.moving),
                    lambda saved: (saved["scenario"], saved["spec"], saved["moving"]))
    _save_family(net, cache.cache_dir("networks") / f"family-{net.key}.pt")
    return path
