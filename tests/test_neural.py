"""The value network: the loss's sign, determinism, the weight cache, the margin's guarantee on its
calibration sample, and the metrics against hand-counted cases. A 2D single-integrator tube keeps
each training to a second or two."""

from types import SimpleNamespace

import numpy as np
import pytest
import torch

from stlreach_lite import neural, query_cost, reach, scenarios, set_metrics

SMALL = neural.TrainingSettings(steps=300, batch_size=1024, calibration_samples=4000)


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("STLREACH_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def tube():
    sc = scenarios.get("conflict")
    return reach.feasible_set(sc, "F[0,2] A", progress=False, use_cache=False)


def test_tube_value_takes_one_time_per_state(tube):
    rng = np.random.default_rng(0)
    x = rng.uniform(-4, 4, size=(50, 2))
    t = rng.uniform(0, 2, size=50)
    together = tube.value(x, t)
    one_by_one = np.array([tube.value(xi, float(ti)) for xi, ti in zip(x, t)])
    assert np.allclose(together, one_by_one, atol=1e-6)
    with pytest.raises(ValueError, match="one time per state"):
        tube.value(x, t[:3])


def test_training_is_deterministic_and_cached(tube):
    first = neural.fit(tube, SMALL, progress=False)
    again = neural.fit(tube, SMALL, progress=False, use_cache=False)
    x = np.random.default_rng(1).uniform(-4, 4, size=(200, 2))
    assert not first.from_cache
    assert np.array_equal(first.value(x, 0.5), again.value(x, 0.5))
    loaded = neural.fit(tube, SMALL, progress=False)
    assert loaded.from_cache and np.array_equal(loaded.value(x, 0.5), first.value(x, 0.5))
    other = neural.fit(tube, neural.TrainingSettings(steps=300, batch_size=1024, calibration_samples=4000, seed=1),
                       progress=False)
    assert not other.from_cache  # a changed setting is a different key


def test_shipped_weights_are_read_when_the_cache_has_none(tube, tmp_path, monkeypatch):
    monkeypatch.setattr(neural, "PRETRAINED_DIR", tmp_path / "pretrained")
    trained = neural.fit(tube, SMALL, progress=False, use_cache=False)
    path = neural.ship(trained)
    assert path == neural.shipped_path(reach.tube_key(scenarios.get("conflict"), "F[0,2] A"), SMALL)
    shipped = neural.fit(tube, SMALL, progress=False)  # the private cache is empty
    x = np.random.default_rng(2).uniform(-4, 4, size=(200, 2))
    assert shipped.source == "shipped" and np.array_equal(shipped.value(x, 0.5), trained.value(x, 0.5))
    assert shipped.history == trained.history
    # the margin and the report ship with the weights, and measuring them anew gives the same numbers
    assert (shipped.delta, shipped.calibration) == (trained.delta, trained.calibration)
    assert shipped.report().metrics == trained.report().metrics == shipped.report(fresh=True).metrics
    assert neural.fit(tube, SMALL, progress=False, use_cache=False).source == "computed"


@pytest.mark.parametrize("fidelity", ["fast", "paper"])
def test_notebook_networks_ship_for_the_current_engine_and_settings(fidelity, monkeypatch):
    # notebook 06 loads these instead of training; a change to a tube's inputs, the engine revision
    # or a training default changes the key, and this names the command that ships them anew
    monkeypatch.setenv("STLREACH_FIDELITY", fidelity)
    missing = []
    for name, T, overrides in neural.NOTEBOOK_NETWORKS:
        sc = scenarios.get(name)
        path = neural.shipped_path(reach.tube_key(sc, sc.spec(T)), neural.TrainingSettings(**overrides))
        if not path.is_file():
            missing.append(f"{name} T = {T:g} {overrides}")
    assert not missing, (f"not shipped at {fidelity}: {'; '.join(missing)}; run "
                         f"`.venv/bin/python -m stlreach_lite ship-networks --fidelity {fidelity}`")


def test_penalty_shrinks_the_learned_set(tube):
    # the paper's sign: the penalty acts where h > 0 and pushes h_theta above eps, so it removes
    # false-safe points (and never adds any); a strong lambda makes the effect unmistakable
    plain = neural.fit(tube, neural.TrainingSettings(steps=300, batch_size=1024, calibration_samples=4000,
                                                     penalty=0.0), progress=False).report()
    strong = neural.fit(tube, neural.TrainingSettings(steps=300, batch_size=1024, calibration_samples=4000,
                                                      penalty=5.0), progress=False).report()
    assert strong.metrics["grid"]["false-safe, all"] < plain.metrics["grid"]["false-safe, all"]
    assert strong.metrics["grid"]["false-unsafe, all"] >= plain.metrics["grid"]["false-unsafe, all"]


def test_margin_leaves_no_false_safe_calibration_sample(tube):
    net = neural.fit(tube, SMALL, progress=False)
    t, x, truth = set_metrics.uniform_samples(tube, SMALL.calibration_samples, SMALL.seed + 1)
    assert not np.any(net.certified_contains(x, t) & (truth >= 0))
    if net.delta > 0:  # the margin is the smallest that works: a little less lets one through
        shrunk = net.value(x, t) < -(net.delta * (1 - 1e-6))
        assert np.any(shrunk & (truth >= 0))
    c = net.calibration
    assert c["epsilon"] == pytest.approx(np.log(1 / c["beta"]) / c["N"])
    r = net.report()
    assert 0.0 < r.metrics["grid"]["IoU"] <= 1.0 and r.metrics["grid"]["MSE (clipped targets)"] < 0.05


def test_outside_the_bounds_is_infeasible_and_queries_are_timed(tube):
    net = neural.fit(tube, SMALL, progress=False)
    assert net.value(np.array([100.0, 0.0])) == np.inf
    q = query_cost.time_queries(net, slice_points=21, repeats=1)
    assert q["slice_points"] == 441 and q["slice"] > 0 and q["state"] > 0
    assert net.flops_per_point == 2 * (3 * 128 + 3 * 128 * 128 + 128)


def test_classification_counts():
    truth = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, 2e4])
    pred = np.array([-0.5, 0.5, -0.5, 0.5, 0.5, 0.5])
    m = set_metrics.classification(truth, pred, clip=1.0)
    assert m["false-safe | infeasible"] == pytest.approx(1 / 4)
    assert m["false-unsafe | feasible"] == pytest.approx(1 / 2)
    assert m["IoU"] == pytest.approx(1 / 3)  # {0} of {0, 1, 2}
    assert m["MSE (clipped targets)"] == pytest.approx(np.mean([0.25, 2.25, 2.25, 0.25, 0.25, 0.25]))


@pytest.mark.parametrize("fidelity", ["fast", "paper"])
def test_pretrained_networks_load_without_their_tubes_and_know_the_map(fidelity, monkeypatch):
    monkeypatch.setenv("STLREACH_FIDELITY", fidelity)
    net = neural.pretrained("either_or", fidelity)
    sc = scenarios.get("either_or")
    assert net.tube.inputs_key == reach.tube_key(sc, sc.spec(10))  # made from today's tube
    assert net.source == "shipped" and net.delta >= 0 and net.settings.penalty == 0.05
    # at rest in T2 the mission is feasible (dwell there, then up to the goal); inside O it is not
    assert net.value(np.array([7.5, 5.0, 0.0, 0.0]), 0.0) < 0 < net.value(np.array([4.0, 5.0, 0.0, 0.0]), 0.0)
    assert neural.pretrained("either_or", fidelity, penalty=0.0).settings.penalty == 0.0
    assert neural.pretrained("intersection", fidelity).tube.times[-1] == pytest.approx(15.0)
    assert net.report().metrics["near feasible"]["IoU"] > 0.5  # the report measured when it was shipped
    with pytest.raises(ValueError, match="carries no tube"):
        net.report(fresh=True)
    with pytest.raises(ValueError, match="no network for 'door_key'"):
        neural.pretrained("door_key", fidelity)


def test_the_tube_answers_the_same_queries_and_an_untimed_solve_falls_back_to_the_maintainers(tube):
    q = query_cost.time_tube_queries(tube, repeats=1)
    assert q["slice"] > 0 and q["state"] > 0 and q["slice_points"] == len(tube.axes[0]) * len(tube.axes[1])
    x0 = query_cost.middle_state(tube)  # the state query (c) asks about, a grid point of the tube
    grid_points = np.stack(np.meshgrid(*tube.axes, indexing="ij"), axis=-1).reshape(-1, len(tube.axes))
    assert np.array_equal(x0, grid_points[len(grid_points) // 2])
    timed = SimpleNamespace(provenance=SimpleNamespace(cold_seconds=12.5))
    assert query_cost.hj_baseline_seconds(timed, "either_or", "fast") == (12.5, "recorded with the tube")
    untimed = SimpleNamespace(provenance=SimpleNamespace(cold_seconds=None))
    seconds, source = query_cost.hj_baseline_seconds(untimed, "intersection", "paper")
    assert seconds == query_cost.MAINTAINERS_HJ_SECONDS["intersection", "paper"] and "maintainers" in source
    seconds, source = query_cost.hj_baseline_seconds(untimed, "door_key", "fast")
    assert np.isnan(seconds) and source == "not timed"


def test_training_minimises_the_loss_function_the_lessons_check_against(monkeypatch):
    # notebook 06's Build it exercise judges the student's loss against neural.penalised_loss: training must
    # call that very function at every step, and its logged loss is that function's value
    calls = []

    def counted(predicted, target, epsilon, penalty):
        calls.append((epsilon, penalty))
        return original(predicted, target, epsilon, penalty)

    original = neural.penalised_loss
    monkeypatch.setattr(neural, "penalised_loss", counted)
    settings = neural.TrainingSettings(steps=40, batch_size=256, calibration_samples=1000, penalty=0.3,
                                       epsilon=0.2).resolved()
    model = neural.mlp(3, settings)
    z = torch.linspace(-1, 1, 256)[:, None].repeat(1, 3)
    h = torch.linspace(-0.5, 0.5, 256)
    history, _ = neural.train(model, lambda: (z, h), settings, "test", progress=False)
    assert calls == [(0.2, 0.3)] * 40
    with torch.no_grad():
        final = original(model(z)[:, 0], h, 0.2, 0.3)
    assert history["step"][-1] == 39 and history["loss"][-1] > 0 and float(final[0]) > 0


def test_each_point_settles_where_its_share_of_the_loss_is_smallest():
    h_theta = torch.linspace(-1, 1, 200001)
    for h, epsilon, penalty in ((-0.3, 0.1, 0.05), (0.02, 0.1, 0.05), (0.08, 0.1, 0.05), (0.4, 0.1, 0.05),
                                (0.02, 0.1, 0.5), (0.0, 0.1, 0.5)):
        loss = (h_theta - h) ** 2 + penalty * (h > 0) * torch.relu(epsilon - h_theta)
        best = float(h_theta[loss.argmin()])
        assert float(neural.settled_guess(h, epsilon, penalty)) == pytest.approx(best, abs=2e-5)
    assert neural.settled_guess([0.02, 0.08], 0.1, 0.05).tolist() == pytest.approx([0.045, 0.1])
