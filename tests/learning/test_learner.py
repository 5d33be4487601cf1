import random

import numpy as np
import pytest
import torch
from learning_helpers import random_samples

from parkzero.learning.checkpoint import (
    CheckpointError,
    list_checkpoints,
    load_evaluator,
    read_checkpoint,
)
from parkzero.learning.features import FeatureConfig
from parkzero.learning.learner import Learner, LearnerConfig, policy_value_loss
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet
from parkzero.learning.replay import ReplayCursor

FEATURES = FeatureConfig(grid_size=32)
NET = NetConfig(channels=8, blocks=2, downsample=1, hidden=32)


def _learner(seed=0, **cfg) -> Learner:
    torch.manual_seed(seed)
    model = PolicyValueNet(FEATURES.num_channels, 14, NET)
    return Learner(model, FEATURES, LearnerConfig(**cfg), "cpu", np.random.default_rng(seed))


def _assert_state_equal(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], torch.Tensor):
            assert torch.equal(a[k], b[k]), k
        elif isinstance(a[k], dict):
            _assert_state_equal(a[k], b[k])
        elif isinstance(a[k], list) and a[k] and isinstance(a[k][0], dict):
            for x, y in zip(a[k], b[k], strict=True):
                _assert_state_equal(x, y)
        else:
            assert a[k] == b[k], k


def test_config_is_validated():
    with pytest.raises(ValueError, match="learner.lr"):
        LearnerConfig(lr=0.0)
    with pytest.raises(ValueError, match="learner.batch_size must be an integer >= 2"):
        LearnerConfig(batch_size=1)


def test_eq7_loss_is_cross_entropy_plus_mse():
    logits = torch.tensor([[0.0, 1.0, 2.0]])
    target = torch.tensor([[0.2, 0.3, 0.5]])
    terms = policy_value_loss(logits, torch.tensor([0.7]), target, torch.tensor([1.0]))
    log_p = torch.log_softmax(logits, -1)
    ce = -(target * log_p).sum()
    assert terms["policy_ce"].item() == pytest.approx(ce.item())
    assert terms["value_mse"].item() == pytest.approx(0.09)
    assert terms["loss"].item() == pytest.approx(ce.item() + 0.09)
    entropy = -(target * target.log()).sum()
    assert terms["policy_kl"].item() == pytest.approx((ce - entropy).item())
    # A model that outputs the target exactly has zero KL.
    same = policy_value_loss(target.log(), torch.tensor([1.0]), target, torch.tensor([1.0]))
    assert same["policy_kl"].item() == pytest.approx(0.0, abs=1e-6)


def test_loss_falls_on_a_fixed_small_dataset(open_scenario, cluttered_scenario):
    samples = random_samples([open_scenario, cluttered_scenario], 64, seed=0).relabel(0.25)
    learner = _learner(lr=3e-3, weight_decay=0.0, batch_size=32)
    before = learner.evaluate_loss(samples)
    learner.train_steps(samples, 200)
    after = learner.evaluate_loss(samples)
    # The policy CE has a floor (the targets' entropy); KL + MSE is what can go to zero.
    fit_before = before["policy_kl"] + before["value_mse"]
    fit_after = after["policy_kl"] + after["value_mse"]
    assert fit_after < 0.5 * fit_before, (before, after)
    assert after["loss"] < 0.5 * before["loss"]
    assert learner.step == 200


def test_checkpoint_round_trip_is_bit_identical(tmp_path, open_scenario):
    samples = random_samples([open_scenario], 40, seed=1)
    a = _learner(seed=0, batch_size=8)
    a.train_steps(samples, 3)
    a.cursor = ReplayCursor(40, ("shard-w0-00000000.parquet",))
    path = a.save_checkpoint(tmp_path)
    saved = {k: v.clone() for k, v in a.model.state_dict().items()}
    # What A does after the save ...
    random.seed(123)  # python's RNG is part of the state too
    _ = a.save_checkpoint(tmp_path)  # same step: overwrites with the seeded python state
    path = list_checkpoints(tmp_path)[-1]
    next_numpy = a.rng.random(4)
    next_torch = torch.rand(4)
    next_python = random.random()
    # ... B, built differently, does the same after loading.
    b = _learner(seed=99, batch_size=8)
    assert not torch.equal(b.model.state_dict()["stem.0.weight"], saved["stem.0.weight"])
    cursor = b.load_checkpoint(path)
    _assert_state_equal(b.model.state_dict(), saved)
    _assert_state_equal(b.optimizer.state_dict(), a.optimizer.state_dict())
    assert b.step == a.step == 3 and cursor == a.cursor
    np.testing.assert_array_equal(b.rng.random(4), next_numpy)
    assert torch.equal(torch.rand(4), next_torch)
    assert random.random() == next_python
    # Training on from the checkpoint gives bit-identical losses and weights.
    a2 = _learner(seed=7, batch_size=8)
    a2.load_checkpoint(path)
    a2.rng, b.rng = np.random.default_rng(5), np.random.default_rng(5)  # same minibatches
    la, lb = a2.train_steps(samples, 2), b.train_steps(samples, 2)
    assert la == lb
    _assert_state_equal(a2.model.state_dict(), b.model.state_dict())


def test_checkpoint_loads_with_weights_only_and_old_ones_are_pruned(tmp_path, open_scenario):
    samples = random_samples([open_scenario], 20, seed=1)
    learner = _learner(batch_size=4, keep_checkpoints=2)
    for _ in range(4):
        learner.train_steps(samples, 1)
        learner.save_checkpoint(tmp_path)
    assert [p.name for p in list_checkpoints(tmp_path)] == [
        "ckpt-000000003.pt",
        "ckpt-000000004.pt",
    ]
    state = torch.load(list_checkpoints(tmp_path)[-1], weights_only=True)
    assert state["step"] == 4 and state["config"]["net"]["channels"] == 8
    assert isinstance(state["rng"]["numpy"]["state"]["state"], int)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp")]


def test_corrupt_checkpoint_raises_checkpoint_error(tmp_path, open_scenario):
    learner = _learner()
    path = learner.save_checkpoint(tmp_path)
    data = path.read_bytes()
    truncated = tmp_path / "ckpt-000000007.pt"
    truncated.write_bytes(data[: len(data) // 3])
    with pytest.raises(CheckpointError, match="ckpt-000000007.pt"):
        learner.load_checkpoint(truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00" * 100)
    with pytest.raises(CheckpointError, match="garbage.pt"):
        read_checkpoint(garbage)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(CheckpointError, match="not a parkzero.checkpoint/1"):
        read_checkpoint(foreign)


def test_exported_weights_are_cpu_copies():
    learner = _learner()
    weights = learner.export_weights()
    weights["stem.0.weight"].zero_()
    assert learner.model.state_dict()["stem.0.weight"].abs().sum() > 0
    assert all(v.device.type == "cpu" for v in weights.values())


@pytest.mark.filterwarnings("ignore:`torch.jit.load` is deprecated:DeprecationWarning")
def test_torchscript_export_matches_the_eager_model(tmp_path, open_scenario, cluttered_scenario):
    samples = random_samples([open_scenario, cluttered_scenario], 24, seed=2)
    learner = _learner(batch_size=8)
    learner.train_steps(samples, 3)  # batch-norm running stats away from their init
    ts_path = learner.export_torchscript(tmp_path / "model.ts")
    ckpt_path = learner.save_checkpoint(tmp_path)
    x = torch.from_numpy(learner.renderer.render(samples.node_batch()))
    learner.model.eval()
    with torch.inference_mode():
        logits, value = learner.model(x)
        ts_logits, ts_value = torch.jit.load(str(ts_path))(x)
    torch.testing.assert_close(ts_logits, logits, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(ts_value, value, rtol=1e-5, atol=1e-6)
    # Evaluators from the TorchScript file, the checkpoint and the live model agree.
    batch = samples.node_batch()
    live = NetworkEvaluator(learner.model, FEATURES).evaluate(batch)
    for path in (ts_path, ckpt_path):
        ev = load_evaluator(path).evaluate(batch)
        np.testing.assert_allclose(ev.priors, live.priors, rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(ev.values, live.values, rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(ev.priors.sum(axis=1), 1.0)
