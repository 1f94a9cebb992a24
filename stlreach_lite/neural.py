r"""DeepSTLReach's network: a penalised fit of the value tube (section 3.2.2, eq. (loss_function)).

The HJ tube ``h(t, x)`` of :mod:`stlreach_lite.reach` gives the dataset
``D = {(t_j, x_k, h(t_j, x_k))}`` over every grid point inside the state bounds at every stored time.
An MLP ``h_theta(t, x)`` (four hidden layers of 128 ReLU units, inputs scaled to ``[-1, 1]`` over the
grid's box and ``[0, T]``) minimises

.. math::

    \mathcal L(\theta) = \mathbb E_D\big[(h_\theta - h)^2\big]
      + \lambda\, \mathbb E_D\big[\mathbf 1_{\{h > 0\}} \max(0, \varepsilon - h_\theta)\big],

``eps = 0.1``, ``lambda = 0.05``, with Adam on uniform mini-batches (cosine-decayed learning rate).
The penalty acts where the spec is infeasible and pushes guesses below ``eps`` upward there: with
room enough a fit settles at ``max(h, min(h + lambda/2, eps))`` (:func:`settled_guess`; ``lambda/2 =
0.025`` above ``h`` at the paper's ``lambda``, ``eps`` only caps the lift), shrinking the learned
feasible set ``{h_theta < 0}``: a *false-safe* point has ``h >= 0`` but ``h_theta < 0``.
(This sign is right for this paper, where the BRT is the good set.)

Beyond the paper, the regression targets are clipped from above at ``target_clip`` (1 by default;
the solver's ``+1e4`` "unreachable" marker included). Clipping keeps every sign, so the BRT to learn
is unchanged, while the network no longer spends its capacity on values far from the boundary, which
matters on a thin feasible set such as scenario 1's. ``target_clip=None`` is the paper's unclipped
loss. The MSE is reported against the clipped targets.

**A margin that makes the learned set safe to use** (beyond the paper): on ``N`` held-out uniform
samples of time and state, ``delta`` is the smallest margin with no false-safe sample, and the
certified set is ``{h_theta < -delta}`` (:mod:`stlreach_lite.set_metrics` says what it guarantees).

Weights are cached under a hash of the tube's inputs and every training setting (:func:`network_key`,
``torch.load(..., weights_only=True)``); notebook 06's networks (:data:`NOTEBOOK_NETWORKS`) ship with
the package at both fidelities, so a reader loads them instead of waiting. The pieces of every
network here (the MLP, scaled inputs, focused batches, training loop, stored weights) are this
module's; :mod:`stlreach_lite.families` builds the obstacle-conditioned family from them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import cache, scenarios
from .config import by_fidelity
from .scenarios import Scenario
from .set_metrics import SetReport, calibrated_margin, classification, near_feasible_samples, uniform_samples
from .tube import BIG, accepts_one_state, free_pair, slice_of

#: weights trained by the maintainers (``python -m stlreach_lite ship-networks``, at each fidelity)
PRETRAINED_DIR = Path(__file__).parent / "pretrained"
#: the networks of notebook 06: (scenario, mission time T, TrainingSettings fields that differ)
NOTEBOOK_NETWORKS = (("either_or", 10.0, {}), ("intersection", 15.0, {}), ("either_or", 10.0, {"penalty": 0.0}))


@dataclass(frozen=True)
class TrainingSettings:
    """The paper's network and loss (section 4.1); ``steps`` and ``calibration_samples`` default by fidelity."""

    hidden: int = 128
    layers: int = 4
    epsilon: float = 0.1
    penalty: float = 0.05  # lambda
    batch_size: int = 4096
    steps: int | None = None
    learning_rate: float = 3e-3
    seed: int = 0
    calibration_samples: int | None = None
    beta: float = 1e-6
    #: regression targets are clipped at this value (signs kept, so the BRT is unchanged); None: at the
    #: tube's largest value below the solver's unreachable marker
    target_clip: float | None = 1.0
    #: share of each batch drawn from the dataset points whose value is below ``focus_band`` (the
    #: feasible set and a band around it) instead of uniformly; None: by fidelity. A thin set (scenario
    #: 1's is 0.09 % of the fast grid's points) is otherwise hardly ever in a batch.
    focus: float | None = None
    focus_band: float = 0.25

    def resolved(self) -> TrainingSettings:
        return dataclasses.replace(
            self,
            steps=self.steps or by_fidelity(fast=1500, paper=30000),
            focus=by_fidelity(fast=0.5, paper=0.0) if self.focus is None else self.focus,
            calibration_samples=self.calibration_samples or by_fidelity(fast=20000, paper=100000),
        )


@contextlib.contextmanager
def torch_threads():
    """PyTorch, on half the cores (``$OMP_NUM_THREADS`` wins) while the block runs, and the thread count
    it had after: a network this small gains little from more threads and loses much when another job
    holds a core (measured in the CHANGELOG)."""
    import torch

    before = torch.get_num_threads()
    if "OMP_NUM_THREADS" not in os.environ:
        torch.set_num_threads(max(1, (os.cpu_count() or 1) // 2))
    try:
        yield torch
    finally:
        torch.set_num_threads(before)


def device():
    """Where the network trains and runs: the first CUDA device when PyTorch sees one, else the CPU
    (where training is seeded and deterministic)."""
    import torch

    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def mlp(inputs: int, settings: TrainingSettings):
    """The paper's MLP: ``settings.layers`` hidden layers of ``settings.hidden`` ReLU units, one output,
    on :func:`device`, initialised from ``settings.seed``."""
    import torch

    torch.manual_seed(settings.seed)
    modules = [torch.nn.Linear(inputs, settings.hidden), torch.nn.ReLU()]
    for _ in range(settings.layers - 1):
        modules += [torch.nn.Linear(settings.hidden, settings.hidden), torch.nn.ReLU()]
    modules.append(torch.nn.Linear(settings.hidden, 1))
    return torch.nn.Sequential(*modules).to(device())


def scaled_inputs(x, t, state_bounds, horizon: float, offset=None, span: float = 1.0) -> np.ndarray:
    """The network's input (float32): ``t`` scaled to ``[-1, 1]`` over ``[0, horizon]``, the states ``x``
    over the state bounds, and for a family the region's offset ``c / span``."""
    lo, hi = (np.asarray(b, dtype=np.float32) for b in state_bounds)
    x = np.asarray(x, dtype=np.float32)
    t = np.broadcast_to(np.asarray(t, dtype=np.float32), (len(x),))
    columns = [(2 * t / np.float32(horizon) - 1)[:, None], 2 * (x - lo) / (hi - lo) - 1]
    if offset is not None:
        columns.append(np.broadcast_to(np.asarray(offset, dtype=np.float32), (len(x), 2)) / np.float32(span))
    return np.concatenate(columns, axis=1).astype(np.float32)


def target_clip(values: np.ndarray, clip_setting: float | None) -> float:
    """Where the regression targets are clipped: the largest value below the solver's "unreachable"
    marker (``BIG``), and at most ``clip_setting`` (:attr:`TrainingSettings.target_clip`)."""
    finite = values[values < BIG / 2]
    clip = float(finite.max()) if finite.size else 1.0
    return clip if clip_setting is None else min(clip, float(clip_setting))


def focused_batches(target: np.ndarray, features: list[tuple[int, object]], settings: TrainingSettings):
    """``batch() -> (inputs, targets)``: ``settings.batch_size`` entries of ``target`` (clipped values,
    one axis per input factor: time and grid point, and for a family the offset before them), drawn
    uniformly over each axis, except a share ``settings.focus`` drawn from the entries below
    ``settings.focus_band`` (the feasible set and a band around it). The inputs of an entry are the
    ``features`` ``(axis, tensor)`` at its index along ``axis``, side by side in the order given."""
    import torch

    where = device()
    values = torch.from_numpy(target).to(where)
    near = [torch.from_numpy(i.astype(np.int64)).to(where) for i in np.nonzero(target < settings.focus_band)]
    focused = int(round(settings.focus * settings.batch_size)) if settings.focus and len(near[0]) else 0
    generator = torch.Generator().manual_seed(settings.seed)

    def batch():
        index = [torch.randint(n, (settings.batch_size - focused,), generator=generator).to(where)
                 for n in target.shape]
        if focused:
            pick = torch.randint(len(near[0]), (focused,), generator=generator).to(where)
            index = [torch.cat([a, b[pick]]) for a, b in zip(index, near)]
        return torch.cat([f[index[axis]] for axis, f in features], dim=1), values[tuple(index)]

    return batch


def network_key(tube_key: str, settings: TrainingSettings) -> str:
    """What a network is cached (and shipped) under: the key of its tube's inputs
    (:func:`stlreach_lite.reach.tube_key`), every training setting and the PyTorch version."""
    from importlib.metadata import version

    training = dataclasses.asdict(settings.resolved())
    if not training["focus"]:  # uniform batches: no focus fields, so that the shipped networks keep their keys
        del training["focus"], training["focus_band"]
    return cache.key({"tube": tube_key, "training": training, "torch": version("torch")})


@dataclass
class ValueNetwork:
    """``h_theta(t, x)`` fitted to a tube; ``< 0`` means feasible, ``< -delta`` certified feasible."""

    tube: object = field(repr=False)
    settings: TrainingSettings
    model: object = field(repr=False)
    history: dict[str, list[float]]
    train_seconds: float
    source: str  # cache.SOURCES: "computed" (trained) here, read from the "cache", or "shipped"
    clip: float
    delta: float = 0.0
    calibration: dict[str, float] = field(default_factory=dict)
    _report: SetReport | None = field(default=None, repr=False)
    _on_grid: np.ndarray | None = field(default=None, repr=False)

    @property
    def from_cache(self) -> bool:
        return self.source != "computed"

    # ---- inference -------------------------------------------------------------------------
    @property
    def flops_per_point(self) -> int:
        """Multiply-adds counted twice, over every linear layer (ReLUs and scaling not counted)."""
        total = 0
        for module in self.model:
            if hasattr(module, "weight"):
                total += 2 * module.weight.numel()
        return total

    @accepts_one_state
    def value(self, x, t=0.0, chunk: int = 65536) -> np.ndarray:
        """``h_theta(t, x)`` for states of shape ``(n,)`` or ``(m, n)`` (``t`` one time or one per state);
        ``+inf`` outside the state bounds, as for the tube. No autograd, float32, in chunks."""
        x = np.asarray(x, dtype=np.float32)
        inputs = scaled_inputs(x, t, self.tube.state_bounds, self.tube.times[-1])
        return evaluate(self.model, inputs, x, self.tube.state_bounds, chunk)

    def contains(self, x, t=0.0) -> np.ndarray:
        return self.value(x, t) < 0

    def certified_contains(self, x, t=0.0) -> np.ndarray:
        """``h_theta < -delta``: feasible with the calibrated margin."""
        return self.value(x, t) < -self.delta

    def slice(self, t: float = 0.0, points: int = 201, **fixed: float):
        """The network's :class:`~stlreach_lite.reach.TubeSlice` on a ``points x points`` plane."""
        i, j = free_pair(self.tube.state_names, fixed)
        lo, hi = self.tube.state_bounds
        xs, ys = np.linspace(lo[i], hi[i], points), np.linspace(lo[j], hi[j], points)
        return slice_of(self.value, t, self.tube.state_names, xs, ys, fixed)

    # ---- measurement -----------------------------------------------------------------------
    def report(self, fresh: bool = False) -> SetReport:
        """MSE, false-safe / false-unsafe rates (per class and overall) and IoU on and off the grid, the
        margin and its calibration, and the timings. Computed once and kept; weights read from the
        package or the cache carry the report measured when they were stored, and ``fresh=True``
        measures anew (every dataset point through the network: seconds to tens of seconds)."""
        if self._report is not None and not fresh:
            return self._report
        if isinstance(self.tube, TubeOutline):
            raise ValueError("a pretrained network carries no tube to measure against: neural.fit(tube) loads "
                             "the same weights with it")
        start = time.perf_counter()
        grid = classification(self.tube.values[:, self.tube.inside_bounds()].reshape(-1),
                              self._grid_predictions(), self.clip)
        n, seed = self.settings.calibration_samples, self.settings.seed
        t, x, truth = uniform_samples(self.tube, n, seed=seed + 2)
        off = classification(truth, self.value(x, t), self.clip)
        t, x, truth = near_feasible_samples(self.tube, n, seed=seed + 3)
        near = classification(truth, self.value(x, t), self.clip)
        self._report = SetReport({"grid": grid, "off-grid": off, "near feasible": near}, self.delta,
                              self.calibration,
                              {"training": self.train_seconds, "measuring": time.perf_counter() - start})
        return self._report

    def _grid_predictions(self) -> np.ndarray:
        """``h_theta`` on every dataset point (times x inside points, flattened like the tube's values)."""
        if self._on_grid is None:
            points = inside_points(self.tube)
            self._on_grid = np.concatenate([self.value(points, float(t)) for t in self.tube.times])
        return self._on_grid


def evaluate(model, inputs: np.ndarray, x: np.ndarray, state_bounds, chunk: int,
             unknown: np.ndarray | None = None) -> np.ndarray:
    """The network's output on ``inputs`` (float32, in chunks, no autograd), ``+inf`` where the state
    ``x`` is outside ``state_bounds`` or ``unknown`` is true."""
    out = np.empty(len(x), dtype=np.float32)
    with torch_threads() as torch:
        z = torch.from_numpy(inputs)
        where = next(model.parameters()).device
        with torch.inference_mode():
            for start in range(0, len(x), chunk):
                out[start : start + chunk] = model(z[start : start + chunk].to(where))[:, 0].cpu().numpy()
    lo, hi = state_bounds
    outside = np.any((x < np.asarray(lo) - 1e-6) | (x > np.asarray(hi) + 1e-6), axis=1)
    if unknown is not None:
        outside |= unknown
    return np.where(outside, np.inf, out.astype(float))


def inside_points(tube) -> np.ndarray:
    """The grid points inside the state bounds, ``(points, state dim)``: the dataset's states."""
    grids = np.meshgrid(*tube.axes, indexing="ij")
    mask = tube.inside_bounds()
    return np.stack([g[mask] for g in grids], axis=-1)


def load_stored(places: list[tuple[str, Path]]) -> tuple[dict | None, str]:
    """The first stored network of ``places`` (``(source, path)``: the cache, then the package) and its
    source (:func:`stlreach_lite.cache.first_stored`); ``(None, "computed")`` if there is none (it is trained)."""
    import torch

    saved, source = cache.first_stored(places, lambda path: torch.load(path, weights_only=True,
                                                                      map_location=device()))
    return saved, source or "computed"


def replace_shipped(folder: Path, path: Path, identity, of) -> None:
    """Remove every other file in ``folder`` that ships for the same ``identity`` (``of(saved)``) as
    ``path``: the package carries one network per notebook network or family."""
    import torch

    for other in set(folder.glob("*.pt")) - {path}:
        if of(torch.load(other, weights_only=True)) == identity:
            other.unlink()


def penalised_loss(predicted, target, epsilon: float, penalty: float):
    """Eq. (loss_function) on a batch: ``(loss, mse, penalty_term)`` with
    ``mse = mean((h_theta - h)^2)``, ``penalty_term = mean(1{h > 0} max(0, epsilon - h_theta))`` and
    ``loss = mse + lambda penalty_term``. The penalty acts only where the truth is infeasible and the
    prediction is below ``epsilon``: it pushes a false-safe (or nearly false-safe) prediction up."""
    import torch

    mse = torch.mean((predicted - target) ** 2)
    term = torch.mean((target > 0) * torch.clamp(epsilon - predicted, min=0))
    return mse + penalty * term, mse, term


def settled_guess(target, epsilon: float, penalty: float) -> np.ndarray:
    """Where one point's share of eq. (loss_function), ``(h_theta - h)^2 + lambda 1{h > 0} max(0, eps - h_theta)``,
    is smallest: ``h`` on a feasible point (``h <= 0``, the MSE alone), and on an infeasible one
    ``max(h, min(h + lambda / 2, eps))``: below ``eps`` the MSE's pull ``2 (h_theta - h)`` balances the
    penalty's ``lambda`` at ``h + lambda / 2``, the penalty stops at ``eps``, and a point already above
    ``eps`` is left to the MSE. Where a network with room enough settles each point."""
    h = np.asarray(target, dtype=float)
    return np.where(h > 0, np.maximum(h, np.minimum(h + penalty / 2, epsilon)), h)


def train(model, batch, settings: TrainingSettings, desc: str, progress: bool) -> tuple[dict[str, list], float]:
    """Minimise eq. (loss_function) over ``settings.steps`` batches ``(z, h) = batch()`` with Adam and a
    cosine learning-rate schedule: the loss history (about 100 rows) and the seconds."""
    from tqdm.auto import tqdm

    history = {"step": [], "loss": [], "mse": [], "penalty": []}
    log_every = max(1, settings.steps // 100)
    start = time.perf_counter()
    with torch_threads() as torch:
        optimiser = torch.optim.Adam(model.parameters(), lr=settings.learning_rate)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, settings.steps,
                                                              eta_min=settings.learning_rate / 100)
        bar = tqdm(range(settings.steps), desc=desc, disable=not progress, leave=False)
        for step in bar:
            z, h = batch()
            loss, mse, penalty = penalised_loss(model(z)[:, 0], h, settings.epsilon, settings.penalty)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            schedule.step()
            if step % log_every == 0 or step == settings.steps - 1:
                for name, v in (("step", step), ("loss", loss), ("mse", mse), ("penalty", penalty)):
                    history[name].append(v if name == "step" else float(v.detach()))
                bar.set_postfix(loss=f"{history['loss'][-1]:.4f}")
    model.eval()
    return history, time.perf_counter() - start


def fit(tube, settings: TrainingSettings | None = None, *, progress: bool = True,
        use_cache: bool | str = True) -> ValueNetwork:
    """Train ``h_theta`` on ``tube`` (eq. (loss_function)), or load the cached or shipped weights for it
    (``use_cache``: :data:`stlreach_lite.cache.USE_CACHE`); then calibrate the margin ``delta``. Seeded
    and deterministic on the CPU."""
    import torch

    read, write = cache.policy(use_cache)
    settings = (settings or TrainingSettings()).resolved()
    values = tube.values[:, tube.inside_bounds()]  # (times, points)
    clip = target_clip(values, settings.target_clip)
    if not tube.provenance.inputs_key:
        raise ValueError("this tube has no inputs key (tube.provenance.inputs_key): make it with reach.feasible_set")
    shipped = shipped_path(tube.provenance.inputs_key, settings)
    path = cache.cache_dir("networks") / shipped.name

    model = mlp(1 + len(tube.axes), settings)
    saved, source = load_stored([("cache", path), ("shipped", shipped)] if read else [])
    if saved is not None:
        model.load_state_dict(saved["state_dict"])
        model.eval()
        history = {k: list(v) for k, v in saved["history"].items()}
        train_seconds = float(saved["train_seconds"])
    else:
        where = device()
        points = inside_points(tube)
        zx = torch.from_numpy(scaled_inputs(points, 0.0, tube.state_bounds, tube.times[-1])[:, 1:].copy()).to(where)
        zt = torch.from_numpy((2 * tube.times / tube.times[-1] - 1).astype(np.float32)).to(where)
        batch = focused_batches(np.minimum(values, clip).astype(np.float32), [(0, zt[:, None]), (1, zx)], settings)
        history, train_seconds = train(model, batch, settings, f"training h_theta on {tube.scenario.name}", progress)
    net = ValueNetwork(tube, settings, model, history, train_seconds, source, clip)
    if saved is not None and "calibration" in saved:  # the margin (and report) measured when it was stored
        net.delta, net.calibration, net._report = _stored_measurements(saved)
    else:
        _calibrate(net)
    if write and source == "computed":  # after calibrating: the entry records the margin
        _save_weights(net, path)
    return net


def _save_weights(net: ValueNetwork, path: Path) -> Path:
    """The weights, the training history, and what :func:`pretrained` needs without the tube: the
    tube's outline (scenario, spec, fidelity, state names and bounds, times, axes, inputs key), the
    settings, the clip and the calibrated margin."""
    import torch

    from .config import fidelity

    weights = {name: value.cpu() for name, value in net.model.state_dict().items()}
    tube = net.tube
    outline = {"scenario": tube.scenario.name, "spec": tube.spec, "fidelity": fidelity(),
               "state_names": list(tube.state_names), "state_bounds": [list(b) for b in tube.state_bounds],
               "times": [float(t) for t in tube.times], "axes": [[float(a) for a in axis] for axis in tube.axes],
               "inputs_key": tube.provenance.inputs_key}
    saved = {"state_dict": weights, "history": net.history, "train_seconds": net.train_seconds, "tube": outline,
             "settings": dataclasses.asdict(net.settings), "clip": net.clip, "delta": net.delta,
             "calibration": dict(net.calibration), "report": dataclasses.asdict(net._report) if net._report else None}
    return cache.write_atomically(path, lambda f: torch.save(saved, f))


@dataclass(frozen=True)
class TubeOutline:
    """What a network needs of its tube to answer queries (no values): :func:`pretrained` networks
    carry one instead of the tube, so they load in a second without solving anything."""

    scenario: Scenario
    spec: str
    fidelity: str
    state_names: tuple[str, ...]
    state_bounds: tuple[tuple[float, ...], tuple[float, ...]]
    times: np.ndarray
    axes: tuple[np.ndarray, ...]
    inputs_key: str


def _ships_for(saved: dict) -> tuple[str, str, float]:
    """Which notebook network a shipped weights file is: ``(scenario, fidelity, penalty)``."""
    return saved["tube"]["scenario"], saved["tube"]["fidelity"], saved["settings"]["penalty"]


def pretrained(scenario: str, fidelity: str = "paper", penalty: float | None = None) -> ValueNetwork:
    """A network of :data:`NOTEBOOK_NETWORKS` shipped with the package, loaded without its tube (its
    :class:`TubeOutline` instead): ``pretrained("either_or")`` is notebook 06's paper-fidelity network
    of scenario 1 (T = 10 s), ``penalty=0.0`` its ablation. Queries, slices and the calibrated margin
    work, and :meth:`ValueNetwork.report` gives the report shipped with them (measuring anew needs the
    tube: ``fit(tube)`` loads the same weights with it)."""
    import torch

    penalty = TrainingSettings().penalty if penalty is None else penalty
    found = []
    for path in sorted(PRETRAINED_DIR.glob("*.pt")):
        saved = torch.load(path, weights_only=True, map_location=device())
        outline = saved["tube"]
        found.append(f"{outline['scenario']} at {outline['fidelity']} (lambda = {saved['settings']['penalty']:g})")
        if _ships_for(saved) == (scenario, fidelity, penalty):
            break
    else:
        raise ValueError(f"no network for {scenario!r} at {fidelity!r} with lambda = {penalty:g} ships with the "
                         f"package; shipped: {', '.join(found) or 'none'}")
    tube = TubeOutline(scenarios.get(outline["scenario"]), outline["spec"], outline["fidelity"],
                       tuple(outline["state_names"]), tuple(tuple(b) for b in outline["state_bounds"]),
                       np.array(outline["times"]), tuple(np.array(a) for a in outline["axes"]), outline["inputs_key"])
    settings = TrainingSettings(**saved["settings"])
    model = mlp(1 + len(tube.axes), settings)
    model.load_state_dict(saved["state_dict"])
    model.eval()
    history = {k: list(v) for k, v in saved["history"].items()}
    return ValueNetwork(tube, settings, model, history, float(saved["train_seconds"]), "shipped",
                        float(saved["clip"]), *_stored_measurements(saved))


def _stored_measurements(saved: dict) -> tuple[float, dict[str, float], SetReport | None]:
    """The margin, its calibration and the report (``None`` if none was stored) of a weights file."""
    report = SetReport(**saved["report"]) if saved.get("report") else None
    return float(saved["delta"]), dict(saved["calibration"]), report


def shipped_path(tube_key: str, settings: TrainingSettings | None = None) -> Path:
    """Where the pretrained weights for a tube (by its :func:`~stlreach_lite.reach.tube_key`) ship."""
    return PRETRAINED_DIR / f"{network_key(tube_key, settings or TrainingSettings())}.pt"


def ship(net: ValueNetwork) -> Path:
    """Store ``net``'s weights with the package (a maintainer's step; see :data:`NOTEBOOK_NETWORKS`),
    replacing the network it ships for (same scenario, fidelity and penalty)."""
    from .config import fidelity

    PRETRAINED_DIR.mkdir(exist_ok=True)
    net.report()  # shipped with the weights, so that loading them measures nothing
    path = _save_weights(net, shipped_path(net.tube.provenance.inputs_key, net.settings))
    replace_shipped(PRETRAINED_DIR, path, (net.tube.scenario.name, fidelity(), net.settings.penalty), _ships_for)
    return path


def _calibrate(net: ValueNetwork) -> None:
    """The zero-violation margin on uniform held-out samples (:mod:`stlreach_lite.set_metrics`)."""
    s = net.settings
    t, x, truth = uniform_samples(net.tube, s.calibration_samples, seed=s.seed + 1)
    pred = net.value(x, t)
    unsafe = truth >= 0
    net.delta = calibrated_margin(-pred[unsafe])
    kept = float("nan")
    values = net.tube.values[:, net.tube.inside_bounds()].reshape(-1)
    feasible = values < 0
    if feasible.any():
        kept = float(np.mean(net._grid_predictions()[feasible] < -net.delta))
    n = s.calibration_samples
    net.calibration = {"N": float(n), "beta": s.beta, "epsilon": math.log(1 / s.beta) / n,
                       "violations_at_zero": float(np.sum(unsafe & (pred < 0))), "feasible_kept": kept}
