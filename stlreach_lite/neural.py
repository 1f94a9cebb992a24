r"""DeepSTLReach's network: a penalised fit of the value tube (section 3.2.2, eq. (loss_function)).

The HJ tube ``h(t, x)`` of :mod:`stlreach_lite.reach` gives the dataset
``D = {(t_j, x_k, h(t_j, x_k))}`` over every grid point inside the state bounds at every stored time.
An MLP ``h_theta(t, x)`` (four hidden layers of 128 ReLU units, inputs scaled to ``[-1, 1]`` over the
grid's box and ``[0, T]``) minimises

.. math::

    \mathcal L(\theta) = \mathbb E_D\big[(h_\theta - h)^2\big]
      + \lambda\, \mathbb E_D\big[\mathbf 1_{\{h > 0\}} \max(0, \varepsilon - h_\theta)\big],

``eps = 0.1``, ``lambda = 0.05``, with Adam on uniform mini-batches (cosine-decayed learning rate).
The penalty acts where the spec is infeasible and pushes ``h_theta >= eps`` there, shrinking the
learned feasible set ``{h_theta < 0}``: a *false-safe* point has ``h >= 0`` but ``h_theta < 0``.
(This sign is right for this paper, where the BRT is the good set.)

Beyond the paper, the regression targets are clipped from above at ``target_clip`` (1 by default;
the solver's ``+1e4`` "unreachable" marker included). Clipping keeps every sign, so the BRT to learn
is unchanged, while the network no longer spends its capacity on values far from the boundary: on
scenario 1's thin feasible set (0.09 % of the dataset) this raised the learned set's IoU at the
`fast` budget from about 0.05 to 0.1-0.2. ``target_clip=None`` is the paper's unclipped loss. The
MSE is reported against the clipped targets.

**A margin that makes the learned set safe to use** (beyond the paper). On ``N`` i.i.d. states and
times drawn uniformly from the state box and ``[0, T]`` (held out, truth from the tube's
interpolation), ``delta`` is the smallest margin with no false-safe sample:
``delta = max(0, max_{h_i >= 0} -h_theta_i)``. The certified set is ``{h_theta < -delta}``. By the
scenario approach, with no violation among ``N`` samples the probability that a fresh uniform
sample is false-safe under the margin exceeds ``eps_cal`` with probability at most
``beta = (1 - eps_cal)^N <= exp(-eps_cal N)``: ``N >= ln(1/beta) / eps_cal`` suffices. The truth here
is the grid tube, not the exact value function.

Weights are cached under a hash of the tube's inputs and every training setting
(:func:`network_key`), saved with ``torch.save`` and read with ``torch.load(..., weights_only=True)``.
The networks notebook 05 trains (:data:`NOTEBOOK_NETWORKS`) ship with the package at both fidelities
(``stlreach_lite/pretrained/``), so a reader loads them instead of waiting; ``use_cache=False``
trains anew, and a network whose tube or settings changed is trained, since its key is not shipped.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import cache
from .config import by_fidelity
from .tube import BIG, free_pair, slice_of

#: weights trained by the maintainers (``python -m stlreach_lite ship-networks``, at each fidelity)
PRETRAINED_DIR = Path(__file__).parent / "pretrained"
#: the networks of notebook 05: (scenario, mission time T, TrainingSettings fields that differ)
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


def _torch():
    """PyTorch on half the cores (``$OMP_NUM_THREADS`` wins): a network this small gains little from
    more threads (1.3x from 1 to 2 on 2 cores) and loses much when another job holds a core (2 threads
    beside a busy loop on 2 cores: 4x slower than alone; 1 thread: 1.1x)."""
    import torch

    if "OMP_NUM_THREADS" not in os.environ:
        torch.set_num_threads(max(1, (os.cpu_count() or 1) // 2))
    return torch


def device():
    """Where the network trains and runs: the first CUDA device when PyTorch sees one, else the CPU
    (where training is seeded and deterministic)."""
    torch = _torch()
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def _mlp(torch, inputs: int, hidden: int, layers: int):
    modules = [torch.nn.Linear(inputs, hidden), torch.nn.ReLU()]
    for _ in range(layers - 1):
        modules += [torch.nn.Linear(hidden, hidden), torch.nn.ReLU()]
    modules.append(torch.nn.Linear(hidden, 1))
    return torch.nn.Sequential(*modules)


def network_key(tube_key: str, settings: TrainingSettings) -> str:
    """What a network is cached (and shipped) under: the key of its tube's inputs
    (:func:`stlreach_lite.reach.tube_key`), every training setting and the PyTorch version."""
    from importlib.metadata import version

    training = dataclasses.asdict(settings.resolved())
    if not training["focus"]:  # uniform batches: the key such networks had before focusing existed
        del training["focus"], training["focus_band"]
    return cache.key({"tube": tube_key, "training": training, "torch": version("torch")})


@dataclass
class Report:
    """What :meth:`ValueNetwork.report` measures; ``str()`` prints it as a table."""

    metrics: dict[str, dict[str, float]]  # "grid" / "off-grid" / "near feasible" -> metric -> value
    delta: float
    calibration: dict[str, float]
    timings: dict[str, float]

    def __str__(self) -> str:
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


@dataclass
class ValueNetwork:
    """``h_theta(t, x)`` fitted to a tube; ``< 0`` means feasible, ``< -delta`` certified feasible."""

    tube: object = field(repr=False)
    settings: TrainingSettings
    model: object = field(repr=False)
    history: dict[str, list[float]]
    train_seconds: float
    source: str  # "trained" here, read from the "cache", or "shipped" with the package
    clip: float
    delta: float = 0.0
    calibration: dict[str, float] = field(default_factory=dict)
    _report: Report | None = field(default=None, repr=False)
    _on_grid: np.ndarray | None = field(default=None, repr=False)

    @property
    def from_cache(self) -> bool:
        return self.source != "trained"

    # ---- inference -------------------------------------------------------------------------
    @property
    def flops_per_point(self) -> int:
        """Multiply-adds counted twice, over every linear layer (ReLUs and scaling not counted)."""
        total = 0
        for module in self.model:
            if hasattr(module, "weight"):
                total += 2 * module.weight.numel()
        return total

    def value(self, x, t=0.0, chunk: int = 65536) -> np.ndarray:
        """``h_theta(t, x)`` for states of shape ``(n,)`` or ``(m, n)`` (``t`` one time or one per state);
        ``+inf`` outside the state bounds, as for the tube. No autograd, float32, in chunks."""
        x = np.asarray(x, dtype=np.float32)
        single = x.ndim == 1
        x = np.atleast_2d(x)
        t = np.broadcast_to(np.asarray(t, dtype=np.float32), (len(x),))
        result = _evaluate(self.model, _scaled_inputs(self.tube, x, t), x, self.tube.state_bounds, chunk)
        return result[0] if single else result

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
    def report(self, fresh: bool = False) -> Report:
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
        self._report = Report({"grid": grid, "off-grid": off, "near feasible": near}, self.delta,
                              self.calibration,
                              {"training": self.train_seconds, "measuring": time.perf_counter() - start})
        return self._report

    def _grid_predictions(self) -> np.ndarray:
        """``h_theta`` on every dataset point (times x inside points, flattened like the tube's values)."""
        if self._on_grid is None:
            points = _inside_points(self.tube)
            self._on_grid = np.concatenate([self.value(points, float(t)) for t in self.tube.times])
        return self._on_grid


def _evaluate(model, inputs: np.ndarray, x: np.ndarray, state_bounds, chunk: int,
              unknown: np.ndarray | None = None) -> np.ndarray:
    """The network's output on ``inputs`` (float32, in chunks, no autograd), ``+inf`` where the state
    ``x`` is outside ``state_bounds`` or ``unknown`` is true."""
    torch = _torch()
    z = torch.from_numpy(inputs)
    where = next(model.parameters()).device
    out = np.empty(len(x), dtype=np.float32)
    with torch.inference_mode():
        for start in range(0, len(x), chunk):
            out[start : start + chunk] = model(z[start : start + chunk].to(where))[:, 0].cpu().numpy()
    lo, hi = state_bounds
    outside = np.any((x < np.asarray(lo) - 1e-6) | (x > np.asarray(hi) + 1e-6), axis=1)
    if unknown is not None:
        outside |= unknown
    return np.where(outside, np.inf, out.astype(float))


def _scaled_inputs(tube, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(t, x)`` scaled to ``[-1, 1]`` over ``[0, T]`` and the state bounds: the network's input."""
    lo, hi = (np.asarray(b, dtype=np.float32) for b in tube.state_bounds)
    z = np.empty((len(x), 1 + x.shape[1]), dtype=np.float32)
    z[:, 0] = 2 * np.asarray(t, dtype=np.float32) / np.float32(tube.times[-1]) - 1
    z[:, 1:] = 2 * (np.asarray(x, dtype=np.float32) - lo) / (hi - lo) - 1
    return z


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


def _inside_points(tube) -> np.ndarray:
    grids = np.meshgrid(*tube.axes, indexing="ij")
    mask = tube.inside_bounds()
    return np.stack([g[mask] for g in grids], axis=-1)


def _load_weights(torch, path, where) -> dict | None:
    """Cached weights, or ``None`` (with a warning if the entry is there but cannot be read)."""
    if not path.exists():
        return None
    try:
        return torch.load(path, weights_only=True, map_location=where)
    except Exception as error:  # a truncated or foreign file: recompute and overwrite it
        warnings.warn(f"cache entry {path} cannot be read ({type(error).__name__}); retraining",
                      cache.CacheWarning, stacklevel=3)
        return None


def penalised_loss(predicted, target, epsilon: float, penalty: float):
    """Eq. (loss_function) on a batch: ``(loss, mse, penalty_term)`` with
    ``mse = mean((h_theta - h)^2)``, ``penalty_term = mean(1{h > 0} max(0, epsilon - h_theta))`` and
    ``loss = mse + lambda penalty_term``. The penalty acts only where the truth is infeasible and the
    prediction is below ``epsilon``: it pushes a false-safe (or nearly false-safe) prediction up."""
    torch = _torch()
    mse = torch.mean((predicted - target) ** 2)
    term = torch.mean((target > 0) * torch.clamp(epsilon - predicted, min=0))
    return mse + penalty * term, mse, term


def _train(model, batch, settings: TrainingSettings, desc: str, progress: bool) -> tuple[dict[str, list], float]:
    """Minimise eq. (loss_function) over ``settings.steps`` batches ``(z, h) = batch()`` with Adam and a
    cosine learning-rate schedule: the loss history (about 100 rows) and the seconds."""
    from tqdm.auto import tqdm

    torch = _torch()
    optimiser = torch.optim.Adam(model.parameters(), lr=settings.learning_rate)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, settings.steps,
                                                          eta_min=settings.learning_rate / 100)
    history = {"step": [], "loss": [], "mse": [], "penalty": []}
    log_every = max(1, settings.steps // 100)
    start = time.perf_counter()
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
    return history, time.perf_counter() - start


def fit(tube, settings: TrainingSettings | None = None, *, progress: bool = True,
        use_cache: bool = True) -> ValueNetwork:
    """Train ``h_theta`` on ``tube`` (eq. (loss_function)), or load the cached weights for it; then
    calibrate the margin ``delta``. Seeded and deterministic on the CPU."""
    torch = _torch()
    settings = (settings or TrainingSettings()).resolved()
    inside = tube.inside_bounds()
    values = tube.values[:, inside]  # (times, points)
    finite = values[values < BIG / 2]  # the solver's "unreachable" marker is BIG
    clip = float(finite.max()) if finite.size else 1.0
    if settings.target_clip is not None:
        clip = min(clip, float(settings.target_clip))
    if not tube.provenance.inputs_key:
        raise ValueError("this tube has no inputs key (tube.provenance.inputs_key): make it with reach.feasible_set")
    shipped = shipped_path(tube.provenance.inputs_key, settings)
    path = cache.cache_dir("networks") / shipped.name

    torch.manual_seed(settings.seed)
    where = device()
    model = _mlp(torch, 1 + len(tube.axes), settings.hidden, settings.layers).to(where)
    saved, source = None, "trained"
    for place, candidate in (("cache", path), ("shipped", shipped)) if use_cache else ():
        saved = _load_weights(torch, candidate, where)
        if saved is not None:
            source = place
            break
    from_cache = saved is not None
    if from_cache:
        model.load_state_dict(saved["state_dict"])
        history = {k: list(v) for k, v in saved["history"].items()}
        train_seconds = float(saved["train_seconds"])
    else:
        points = _inside_points(tube)
        zx = torch.from_numpy(_scaled_inputs(tube, points, np.zeros(len(points)))[:, 1:].copy()).to(where)
        zt = torch.from_numpy((2 * tube.times / tube.times[-1] - 1).astype(np.float32)).to(where)
        target = torch.from_numpy(np.minimum(values, clip).astype(np.float32)).to(where)
        K, P = target.shape
        generator = torch.Generator().manual_seed(settings.seed)
        focused = 0
        if settings.focus:  # the points near the feasible set, and how many of a batch come from them
            near_k, near_p = (torch.from_numpy(i).to(where) for i in np.nonzero(values < settings.focus_band))
            focused = int(round(settings.focus * settings.batch_size)) if len(near_k) else 0

        def batch():
            k = torch.randint(K, (settings.batch_size - focused,), generator=generator).to(where)
            p = torch.randint(P, (settings.batch_size - focused,), generator=generator).to(where)
            if focused:
                pick = torch.randint(len(near_k), (focused,), generator=generator).to(where)
                k, p = torch.cat([k, near_k[pick]]), torch.cat([p, near_p[pick]])
            return torch.cat([zt[k, None], zx[p]], dim=1), target[k, p]

        history, train_seconds = _train(model, batch, settings, f"training h_theta on {tube.scenario}", progress)
    model.eval()
    net = ValueNetwork(tube, settings, model, history, train_seconds, source, clip)
    if from_cache and "calibration" in saved:  # the margin (and report) measured when the weights were stored
        net.delta, net.calibration, net._report = _stored_measurements(saved)
    else:
        _calibrate(net)
    if use_cache and source == "trained":  # after calibrating: the entry records the margin
        _save_weights(net, path)
    return net


def _save_weights(net: ValueNetwork, path: Path) -> Path:
    """The weights, the training history, and what :func:`pretrained` needs without the tube: the
    tube's outline (scenario, spec, fidelity, state names and bounds, times, axes, inputs key), the
    settings, the clip and the calibrated margin."""
    from .config import fidelity

    torch = _torch()
    weights = {name: value.cpu() for name, value in net.model.state_dict().items()}
    tube = net.tube
    outline = {"scenario": tube.scenario, "spec": tube.spec, "fidelity": fidelity(),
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

    scenario: str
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
    :class:`TubeOutline` instead): ``pretrained("either_or")`` is notebook 05's paper-fidelity network
    of scenario 1 (T = 10 s), ``penalty=0.0`` its ablation. Queries, slices and the calibrated margin
    work, and :meth:`ValueNetwork.report` gives the report shipped with them (measuring anew needs the
    tube: ``fit(tube)`` loads the same weights with it)."""
    torch = _torch()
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
    tube = TubeOutline(outline["scenario"], outline["spec"], outline["fidelity"], tuple(outline["state_names"]),
                       tuple(tuple(b) for b in outline["state_bounds"]), np.array(outline["times"]),
                       tuple(np.array(a) for a in outline["axes"]), outline["inputs_key"])
    settings = TrainingSettings(**saved["settings"])
    model = _mlp(torch, 1 + len(tube.axes), settings.hidden, settings.layers).to(device())
    model.load_state_dict(saved["state_dict"])
    model.eval()
    history = {k: list(v) for k, v in saved["history"].items()}
    return ValueNetwork(tube, settings, model, history, float(saved["train_seconds"]), "shipped",
                        float(saved["clip"]), *_stored_measurements(saved))


def _stored_measurements(saved: dict) -> tuple[float, dict[str, float], Report | None]:
    """The margin, its calibration and the report (``None`` if none was stored) of a weights file."""
    report = Report(**saved["report"]) if saved.get("report") else None
    return float(saved["delta"]), dict(saved["calibration"]), report


def shipped_path(tube_key: str, settings: TrainingSettings | None = None) -> Path:
    """Where the pretrained weights for a tube (by its :func:`~stlreach_lite.reach.tube_key`) ship."""
    return PRETRAINED_DIR / f"{network_key(tube_key, settings or TrainingSettings())}.pt"


def ship(net: ValueNetwork) -> Path:
    """Store ``net``'s weights with the package (a maintainer's step; see :data:`NOTEBOOK_NETWORKS`),
    replacing the network it ships for (same scenario, fidelity and penalty)."""
    from .config import fidelity

    torch = _torch()
    PRETRAINED_DIR.mkdir(exist_ok=True)
    net.report()  # shipped with the weights, so that loading them measures nothing
    path = _save_weights(net, shipped_path(net.tube.provenance.inputs_key, net.settings))
    same = (net.tube.scenario, fidelity(), net.settings.penalty)
    for other in set(PRETRAINED_DIR.glob("*.pt")) - {path}:
        if _ships_for(torch.load(other, weights_only=True)) == same:
            other.unlink()
    return path


def _calibrate(net: ValueNetwork) -> None:
    s = net.settings
    t, x, truth = uniform_samples(net.tube, s.calibration_samples, seed=s.seed + 1)
    pred = net.value(x, t)
    unsafe = truth >= 0
    net.delta = float(max(0.0, np.max(-pred[unsafe], initial=0.0)))
    kept = float("nan")
    values = net.tube.values[:, net.tube.inside_bounds()].reshape(-1)
    feasible = values < 0
    if feasible.any():
        kept = float(np.mean(net._grid_predictions()[feasible] < -net.delta))
    n = s.calibration_samples
    net.calibration = {"N": float(n), "beta": s.beta, "epsilon": math.log(1 / s.beta) / n,
                       "violations_at_zero": float(np.sum(unsafe & (pred < 0))), "feasible_kept": kept}


# --------------------------------------------------------------------------------------------
# Timing the queries of Table 1


def measured_flop_rate(size: int = 1024, repeats: int = 10) -> float:
    """This machine's float32 matrix-multiply rate in FLOP/s (torch, all cores)."""
    torch = _torch()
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


def time_queries(net: ValueNetwork, slice_points: int = 201, repeats: int = 5) -> dict[str, float]:
    """Median seconds of (a) the BRT on a ``slice_points^2`` ``(p_x, p_y)`` slice at rest, (b) the whole
    grid at ``t = 0``, (c) one initial state."""
    names = net.tube.state_names
    rest = {n: 0.0 for n in names[2:]}
    grid_points = np.stack(np.meshgrid(*net.tube.axes, indexing="ij"), axis=-1).reshape(-1, len(names))
    x0 = np.array(grid_points[len(grid_points) // 2])

    return {
        "slice": median_seconds(lambda: net.slice(0.0, slice_points, **rest), repeats),
        "grid": median_seconds(lambda: net.value(grid_points, 0.0), repeats),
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

    Returns ``{"whole": c_HJ + c_train, "break_even": n^*}``.
    """
    whole = float(hj_seconds) + float(train_seconds)
    saved = float(hj_seconds) - float(query_seconds)  # what each query saves against a fresh solve
    if saved <= 0:
        return {"whole": whole, "break_even": math.inf}
    return {"whole": whole, "break_even": float(math.ceil(whole / saved - 1e-12))}


# --------------------------------------------------------------------------------------------
# Beyond the paper: a value network conditioned on where a region is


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
    samples_per_offset: int = 20000  # calibration and report: as many uniform and as many near the set
    #: the margin's target: a false-safe probability of at most ``false_safe`` with confidence ``1 - beta``
    #: (over uniform times and states at the calibration offsets); not part of the weights' key
    false_safe: float = 1e-3
    beta: float = 1e-6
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
    ``$STLREACH_FIDELITY`` says (the paper grid costs 8 min a tube; a family needs about 20)."""
    from . import reach
    from .grid import RESOLUTION

    return {"grid_points": RESOLUTION.get(sc.name, RESOLUTION[sc.dynamics])["fast"],
            "accuracy": reach.ACCURACY[sc.dynamics]["fast"], "time_step": reach.TIME_STEP[sc.dynamics]["fast"]}


def family_tube(sc, spec: str, moving: str, offset, *, progress: bool = False):
    """The HJ tube of ``spec`` on ``sc`` with ``moving`` translated by ``offset`` (cached)."""
    from . import reach

    offset = tuple(float(v) for v in np.asarray(offset, dtype=float).reshape(-1))
    return reach.feasible_set(sc.moved({moving: offset}), spec, progress=progress, **family_tube_options(sc))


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

    def value(self, x, t=0.0, offset=(0.0, 0.0)) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        x = np.atleast_2d(x)
        t = np.broadcast_to(np.asarray(t, dtype=float), (len(x),))
        c = np.broadcast_to(np.asarray(offset, dtype=float), (len(x), 2))
        out = np.empty(len(x))
        unique, which = np.unique(np.round(c, 9), axis=0, return_inverse=True)
        for index, offset_here in enumerate(unique):
            rows = np.flatnonzero(which.reshape(-1) == index)
            out[rows] = self.tube(offset_here).value(x[rows], t[rows])
        return out[0] if single else out


@dataclass
class FamilyReport:
    """:meth:`FamilyNetwork.report`: per held-out offset, the learned set against a fresh HJ tube on
    off-grid samples (uniform in time and state, and near the feasible set), before and after the margin."""

    rows: list[dict[str, float]]
    delta: float
    summary: dict[str, float]
    measured: str  # when and on what machine

    def __str__(self) -> str:
        head = (f"{'offset':>14} {'IoU':>6} {'IoU near':>8} {'false-safe|inf':>14} {'certified':>10} "
                f"{'false-unsafe|feas':>17} {'certified':>10}")
        lines = [head]
        for r in self.rows:
            lines.append(f"({r['dx']:+.2f}, {r['dy']:+.2f}) {r['IoU']:6.3f} {r['IoU near']:8.3f} "
                         f"{r['false-safe']:14.2e} {r['certified false-safe']:10.2e} "
                         f"{r['false-unsafe']:17.3f} {r['certified false-unsafe']:10.3f}")
        s = self.summary
        lines.append(f"IoU (uniform off-grid samples) min {s['IoU min']:.3f}, mean {s['IoU mean']:.3f}; certified set "
                     f"(margin delta = {self.delta:.4f}): false-safe | infeasible {s['certified false-safe']:.2e} of "
                     f"{s['infeasible samples']:.0f} samples (near the set: {s['certified false-safe near']:.2e}), "
                     f"false-unsafe | feasible {s['certified false-unsafe']:.3f}")
        lines.append(f"measured {self.measured}")
        return "\n".join(lines)


@dataclass
class FamilyNetwork:
    r"""``h_theta(t, x, c)``: the value of ``spec`` with region ``moving`` translated by ``c``; ``< 0``
    feasible, ``< -delta`` certified feasible. ``value(x, t, offset)``: one offset for all states or
    one per state."""

    scenario: str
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
    source: str  # "trained", "cache" or "shipped"
    clip: float
    key: str
    delta: float = 0.0
    calibration: dict[str, float] = field(default_factory=dict)
    stored_report: FamilyReport | None = field(default=None, repr=False)

    @property
    def settings(self) -> TrainingSettings:
        return self.family.training

    def _inputs(self, x: np.ndarray, t, offset) -> np.ndarray:
        lo, hi = (np.asarray(b, dtype=np.float32) for b in self.state_bounds)
        c = np.broadcast_to(np.asarray(offset, dtype=np.float32), (len(x), 2))
        t = np.broadcast_to(np.asarray(t, dtype=np.float32), (len(x),))
        return np.column_stack([2 * t / np.float32(self.horizon) - 1, 2 * (x.astype(np.float32) - lo) / (hi - lo) - 1,
                                c / np.float32(self.family.span)]).astype(np.float32)

    def value(self, x, t=0.0, offset=(0.0, 0.0), chunk: int = 65536) -> np.ndarray:
        """``h_theta(t, x, c)`` for states ``(n,)`` or ``(m, n)``; ``+inf`` outside the state bounds or
        for an offset outside ``[-span, span]^2`` (the network knows nothing there)."""
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        x = np.atleast_2d(x)
        c = np.asarray(offset, dtype=float)
        if c.shape[-1:] != (2,):
            raise ValueError(f"an offset is two numbers (dx, dy) in metres, got {offset!r}")
        unknown = np.broadcast_to(np.any(np.abs(c) > self.family.span + 1e-9, axis=-1), (len(x),))
        result = _evaluate(self.model, self._inputs(x, t, c), x, self.state_bounds, chunk, unknown)
        return result[0] if single else result

    def contains(self, x, t=0.0, offset=(0.0, 0.0)) -> np.ndarray:
        return self.value(x, t, offset) < 0

    def certified_contains(self, x, t=0.0, offset=(0.0, 0.0)) -> np.ndarray:
        """``h_theta < -delta``: feasible with the margin calibrated on held-out offsets."""
        return self.value(x, t, offset) < -self.delta

    def slice(self, t: float = 0.0, offset=(0.0, 0.0), points: int = 121, **fixed: float):
        """The learned value on a ``points x points`` plane (a :class:`~stlreach_lite.tube.TubeSlice`)."""
        i, j = free_pair(self.state_names, fixed)
        lo, hi = self.state_bounds
        xs, ys = np.linspace(lo[i], hi[i], points), np.linspace(lo[j], hi[j], points)
        return slice_of(lambda x, s: self.value(x, s, offset), t, self.state_names, xs, ys, fixed)

    def report(self, fresh: bool = False, progress: bool = True) -> FamilyReport:
        """The learned set against fresh HJ solves at the held-out test offsets (10 by default). A shipped
        or cached network carries the report measured when it was trained; ``fresh=True`` measures anew
        (one HJ solve per test offset, cached)."""
        if self.stored_report is None or fresh:
            from tqdm.auto import tqdm

            from . import scenarios

            sc = scenarios.get(self.scenario)
            rows, far, near = [], [], []
            for c in tqdm(self.family.held_out("test"), desc="report: HJ tubes at held-out offsets",
                          disable=not progress, leave=False):
                tube = family_tube(sc, self.spec, self.moving, c)
                n, seed = self.family.samples_per_offset, self.family.seed
                samples = {"uniform": uniform_samples(tube, n, seed=seed + 5),
                           "near": near_feasible_samples(tube, n, seed=seed + 6)}
                row = {"dx": float(c[0]), "dy": float(c[1])}
                for kind, (t, x, truth) in samples.items():
                    pred = self.value(x, t, c)
                    plain, margin = classification(truth, pred, self.clip), classification(truth, pred + self.delta)
                    suffix = "" if kind == "uniform" else " near"
                    row.update({f"IoU{suffix}": plain["IoU"], f"false-safe{suffix}": plain["false-safe | infeasible"],
                                f"false-unsafe{suffix}": plain["false-unsafe | feasible"],
                                f"certified IoU{suffix}": margin["IoU"],
                                f"certified false-safe{suffix}": margin["false-safe | infeasible"],
                                f"certified false-unsafe{suffix}": margin["false-unsafe | feasible"]})
                    (far if kind == "uniform" else near).append((truth, pred))
                rows.append(row)
            summary = {"IoU min": min(r["IoU"] for r in rows), "IoU mean": float(np.mean([r["IoU"] for r in rows]))}
            for name, pairs in (("", far), (" near", near)):
                truth = np.concatenate([p[0] for p in pairs])
                pred = np.concatenate([p[1] for p in pairs])
                certified = classification(truth, pred + self.delta)
                summary[f"certified false-safe{name}"] = certified["false-safe | infeasible"]
                summary[f"certified false-unsafe{name}"] = certified["false-unsafe | feasible"]
                summary[f"infeasible samples{name}"] = float(np.sum(truth >= 0))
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
    del settings["false_safe"], settings["beta"]  # they set the margin, not the weights
    return cache.key({"family": settings, "moving": moving, "tubes": keys(offsets),
                      "calibration tubes": keys(family.held_out("calibration")), "torch": version("torch")})


def fit_family(sc, T: float, moving: str = "O", offsets=None, *, spec: str | None = None,
               family: FamilySettings | None = None, progress: bool = True, use_cache: bool = True) -> FamilyNetwork:
    r"""Train ``h_theta(t, x, c)`` on the HJ tubes of ``spec`` (default ``sc.spec_text(T)``) with region
    ``moving`` translated by each offset ``c`` of a lattice (``offsets``, default
    ``family.lattice()``: 4 x 4 over ``[-2, 2]^2`` m), with the paper's penalised loss (eq.
    (loss_function)) over ``(t, x, c)``; then calibrate the margin on held-out offsets. Loads the
    shipped or cached weights when their key matches (no HJ solve then).

    The margin (:func:`_calibrate_family`): on uniform samples of ``(t, x)`` at each of
    ``family.calibration_offsets`` offsets drawn uniformly in the box (not in the lattice; truth: that
    offset's tube), the smallest ``delta`` that leaves at most ``k`` of the ``N`` samples false-safe,
    ``k`` allowed by the scenario approach for a false-safe probability ``family.false_safe`` (1e-3)
    at confidence ``1 - family.beta``. Unlike :func:`fit`'s zero-violation margin (the worst error,
    here at the time window's edges, would keep 2 % of the feasible set), it discards the few worst
    samples. The samples are i.i.d. per offset but the offsets are few, so the bound does not carry
    over in ``c``: :meth:`FamilyNetwork.report` measures the rate on further held-out offsets."""
    from tqdm.auto import tqdm

    torch = _torch()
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
    shipped = PRETRAINED_DIR / "family" / f"{key}.pt"
    path = cache.cache_dir("networks") / f"family-{key}.pt"
    where = device()
    torch.manual_seed(settings.seed)
    model = _mlp(torch, 1 + sc.state_dim + 2, settings.hidden, settings.layers).to(where)
    saved, source = None, "trained"
    for place, candidate in (("cache", path), ("shipped", shipped)) if use_cache else ():
        saved = _load_weights(torch, candidate, where)
        if saved is not None:
            source = place
            break
    lo, hi = (tuple(map(float, b)) for b in sc.state_bounds)
    names = tuple(("px", "py", "vx", "vy")[: sc.state_dim])
    if saved is not None:
        model.load_state_dict(saved["state_dict"])
        model.eval()
        report = saved.get("report")
        net = FamilyNetwork(sc.name, spec, moving, float(saved["horizon"]), names, (lo, hi),
                            tuple(np.array(a) for a in saved["axes"]), family, np.array(saved["offsets"]), model,
                            {k: list(v) for k, v in saved["history"].items()}, float(saved["train_seconds"]), source,
                            float(saved["clip"]), key, float(saved["delta"]), dict(saved["calibration"]),
                            FamilyReport(**report) if report else None)
        c = net.calibration
        if (c.get("false_safe"), c.get("beta")) != (family.false_safe, family.beta):  # another target: recalibrate
            _calibrate_family(net, sc, progress)
            net.stored_report = None
            if use_cache:
                _save_family(net, path)
        return net

    bar = tqdm(lattice, desc=f"HJ tubes, {moving} at {len(lattice)} offsets", disable=not progress)
    tubes = [family_tube(sc, spec, moving, c) for c in bar]
    first = tubes[0]
    inside = first.inside_bounds()
    values = np.stack([tube.values[:, inside] for tube in tubes]).astype(np.float32)  # (offsets, times, points)
    finite = values[values < BIG / 2]
    clip = min(float(finite.max()) if finite.size else 1.0, settings.target_clip or np.inf)
    points = _inside_points(first)
    scale = FamilyNetwork(sc.name, spec, moving, float(first.times[-1]), names, (lo, hi), first.axes, family,
                          lattice, model, {}, 0.0, source, clip, key)
    zx = torch.from_numpy(scale._inputs(points, 0.0, (0.0, 0.0))[:, 1:-2].copy()).to(where)
    zt = torch.from_numpy((2 * first.times / first.times[-1] - 1).astype(np.float32)).to(where)
    zc = torch.from_numpy((lattice / family.span).astype(np.float32)).to(where)
    clipped = np.minimum(values, clip)
    del values, tubes
    near = [torch.from_numpy(i.astype(np.int64)).to(where) for i in np.nonzero(clipped < settings.focus_band)]
    target = torch.from_numpy(clipped).to(where)
    L, K, P = target.shape
    focused = int(round(settings.focus * settings.batch_size)) if settings.focus and len(near[0]) else 0
    generator = torch.Generator().manual_seed(settings.seed)

    def batch(target=target):  # bound now, so that the data can be freed before calibration
        uniform = settings.batch_size - focused
        o, k, p = (torch.randint(n, (uniform,), generator=generator).to(where) for n in (L, K, P))
        if focused:
            pick = torch.randint(len(near[0]), (focused,), generator=generator).to(where)
            o, k, p = (torch.cat([a, b[pick]]) for a, b in zip((o, k, p), near))
        return torch.cat([zt[k, None], zx[p], zc[o]], dim=1), target[o, k, p]

    history, train_seconds = _train(model, batch, settings, f"training h_theta(t, x, c) on {sc.name}", progress)
    model.eval()
    net = dataclasses.replace(scale, history=history, train_seconds=train_seconds)
    del batch, target, clipped  # the training data, before calibration solves its tubes
    _calibrate_family(net, sc, progress)
    if use_cache:
        _save_family(net, path)
    return net


def allowed_violations(samples: int, false_safe: float, beta: float) -> int:
    """The most calibration samples that may stay false-safe under the margin: the largest ``k`` with
    ``P(Binomial(samples, false_safe) <= k) <= beta`` (-1 when even none is too many)."""
    from scipy.stats import binom

    k = int(binom.ppf(beta, samples, false_safe))
    while k >= 0 and binom.cdf(k, samples, false_safe) > beta:
        k -= 1
    return k


def _calibrate_family(net: FamilyNetwork, sc, progress: bool) -> None:
    r"""The margin by the scenario approach with discarded samples: on ``N`` uniform samples of
    ``(t, x)`` at each calibration offset, ``delta`` is the smallest margin that leaves at most ``k``
    of them false-safe, ``k`` the largest count with ``P(Bin(N, eps) <= k) <= beta``: were the
    false-safe probability under ``delta`` above ``eps``, so few violations would happen with
    probability at most ``beta``. (The near-set samples are counted, not used.)"""
    from tqdm.auto import tqdm

    f = net.family
    errors, total, near_errors, near_total, at_zero = [], 0, [], 0, 0
    for index, c in enumerate(tqdm(f.held_out("calibration"), desc="calibrating the margin on held-out offsets",
                                   disable=not progress, leave=False)):
        tube = family_tube(sc, net.spec, net.moving, c)
        t, x, truth = uniform_samples(tube, f.samples_per_offset, seed=f.seed + 10 + index)
        pred = net.value(x, t, c)
        errors.append(-pred[truth >= 0])
        total += len(truth)
        at_zero += int(np.sum((truth >= 0) & (pred < 0)))
        t, x, truth = near_feasible_samples(tube, f.samples_per_offset, seed=f.seed + 20 + index)
        pred = net.value(x, t, c)
        near_errors.append(-pred[truth >= 0])
        near_total += len(truth)
    errors = np.sort(np.concatenate(errors))[::-1]
    k = allowed_violations(total, f.false_safe, f.beta)
    net.delta = float(max(0.0, errors[k] if 0 <= k < len(errors) else errors[0] if k < 0 and len(errors) else 0.0))
    near = np.concatenate(near_errors)
    net.calibration = {"N": float(total), "offsets": float(f.calibration_offsets), "false_safe": f.false_safe,
                       "beta": f.beta, "allowed": float(max(k, 0)), "violations": float(np.sum(errors > net.delta)),
                       "violations_at_zero": float(at_zero),
                       "near-set violations": float(np.sum(near > net.delta)), "near-set N": float(near_total)}


def _save_family(net: FamilyNetwork, path: Path) -> Path:
    torch = _torch()
    report = dataclasses.asdict(net.stored_report) if net.stored_report else None
    saved = {"state_dict": {k: v.cpu() for k, v in net.model.state_dict().items()}, "history": net.history,
             "train_seconds": net.train_seconds, "clip": net.clip, "delta": net.delta,
             "calibration": dict(net.calibration), "horizon": net.horizon,
             "axes": [[float(a) for a in axis] for axis in net.axes], "scenario": net.scenario, "spec": net.spec,
             "moving": net.moving, "offsets": net.offsets.tolist(), "report": report}
    path.parent.mkdir(parents=True, exist_ok=True)
    return cache.write_atomically(path, lambda f: torch.save(saved, f))


def ship_family(net: FamilyNetwork) -> Path:
    """Store a family's weights, margin and report with the package (``stlreach_lite/pretrained/family/``),
    replacing the one shipped for the same scenario, spec and moving region."""
    torch = _torch()
    net.report()
    folder = PRETRAINED_DIR / "family"
    path = _save_family(net, folder / f"{net.key}.pt")
    for other in set(folder.glob("*.pt")) - {path}:
        saved = torch.load(other, weights_only=True)
        if (saved["scenario"], saved["spec"], saved["moving"]) == (net.scenario, net.spec, net.moving):
            other.unlink()
    _save_family(net, cache.cache_dir("networks") / f"family-{net.key}.pt")
    return path
