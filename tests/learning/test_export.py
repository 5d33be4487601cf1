"""The compiled core's forward pass (learning/export.py, core/net_forward.cpp) against torch's.

Every comparison runs with batch-norm statistics away from their init (so a wrong fold shows),
inputs nonzero up to the border (so wrong padding shows) and bins that do and do not divide the
backbone's output (so a wrong pooling rule shows)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from parkzero import _core
from parkzero.collision import CollisionWorld
from parkzero.composition.evaluator import DEFAULT_MODEL
from parkzero.learning.checkpoint import load_evaluator
from parkzero.learning.export import export_model, export_weights, network_arguments
from parkzero.learning.features import FeatureConfig, FeatureRenderer
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet
from parkzero.planning.mcts import MCTSConfig, Search, SearchMode, UniformEvaluator, run_lockstep
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.scenario.generator import generate

TOLERANCE = 1e-5  # max abs difference on logits, priors and values (float32 rounding)


def _randomised(model: PolicyValueNet, seed: int) -> PolicyValueNet:
    """model with batch-norm statistics and affine weights drawn away from their init (a trained
    net's are), in eval mode."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                n = m.num_features
                m.running_mean.copy_(torch.randn(n, generator=g) * 0.3)
                m.running_var.copy_(torch.rand(n, generator=g) * 1.5 + 0.25)
                m.weight.copy_(torch.rand(n, generator=g) + 0.5)
                m.bias.copy_(torch.randn(n, generator=g) * 0.2)
    return model.eval()


def _features(b: int, c: int, h: int, w: int, seed: int) -> np.ndarray:
    """Planes like the renderer's: binary ones and scalar ones, nonzero up to the border."""
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, 1.0, (b, c, h, w))
    x[:, : c // 2] = rng.random((b, c // 2, h, w)) < 0.3
    return x.astype(np.float32)


def _torch_outputs(model, x: np.ndarray):
    with torch.inference_mode():
        logits, value = model(torch.from_numpy(x))
    return logits.numpy(), torch.softmax(logits.double(), -1).numpy(), value.double().numpy()


def _assert_matches(network, model, x: np.ndarray) -> None:
    logits, priors, values = _torch_outputs(model, x)
    core_logits = np.empty_like(logits)
    core_priors, core_values = network.forward(x, logits=core_logits)
    assert core_priors.shape == priors.shape and core_values.shape == values.shape
    assert np.abs(core_logits - logits).max() <= TOLERANCE
    assert np.abs(core_priors - priors).max() <= TOLERANCE
    assert np.abs(core_values - values).max() <= TOLERANCE
    np.testing.assert_allclose(core_priors.sum(axis=1), 1.0, rtol=1e-12)


@pytest.mark.parametrize(
    ("cfg", "h", "w"),
    [
        (
            NetConfig(channels=8, stem_stride=1, blocks=2, downsample=0, pool_size=4, hidden=16),
            16,
            16,
        ),
        (
            NetConfig(channels=8, stem_stride=1, blocks=2, downsample=1, pool_size=3, hidden=24),
            16,
            20,
        ),
        (NetConfig(), 32, 32),  # the shipped size
        (NetConfig(channels=10, stem_stride=2, blocks=3, downsample=3, pool_size=3), 32, 32),
        (NetConfig(channels=8, stem_stride=4, blocks=1, downsample=1, pool_size=5), 24, 24),
        (NetConfig(channels=16, stem_stride=2, blocks=2, downsample=2, pool_size=2), 18, 18),
    ],
)
@pytest.mark.parametrize("batch", [1, 13])
def test_core_forward_equals_torch_on_random_inputs(cfg, h, w, batch):
    torch.manual_seed(cfg.channels + cfg.blocks)
    model = _randomised(PolicyValueNet(19, 14, cfg), seed=batch)
    x = _features(batch, 19, h, w, seed=h + batch)
    _assert_matches(export_model(model), model, x)


def test_the_comparison_sees_a_wrong_fold_or_padding():
    # The same check, on a net whose export got the batch norm or the padding wrong, fails: the
    # tolerance is far below what either mistake costs.
    model = _randomised(PolicyValueNet(19, 14, NetConfig()), seed=3)
    x = _features(4, 19, 32, 32, seed=4)
    _, priors, values = _torch_outputs(model, x)
    state = model.state_dict()
    unit_var = {k: torch.ones_like(v) if k.endswith("running_var") else v for k, v in state.items()}
    args = network_arguments(state, model.cfg, 19)
    unpadded = {**args, "stem": (*args["stem"][:3], 0)}
    for wrong in (network_arguments(unit_var, model.cfg, 19), unpadded, args):
        got_priors, got_values = _core.PolicyValueNetwork(**wrong).forward(x)
        error = max(np.abs(got_priors - priors).max(), np.abs(got_values - values).max())
        assert error <= TOLERANCE if wrong is args else error > 100 * TOLERANCE


def _search_batch(scenario, b: int) -> NodeBatch:
    """b nodes of a short search over scenario: real poses, parents, gears and steering."""
    cfg = MCTSConfig(mode=SearchMode.TRAINING, max_expansions=30, num_paths=50, time_limit_s=30)
    search = Search(scenario, CollisionWorld(scenario), cfg, np.random.default_rng(0))
    run_lockstep([search], UniformEvaluator(cfg.actions.num_actions))
    assert search.tree.size >= b
    return search.node_batch(list(range(search.tree.size - b, search.tree.size)))


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.parametrize("kind", ["perpendicular", "parallel", "diagonal"])
def test_shipped_model_in_the_core_equals_torch_on_rendered_scenarios(kind):
    evaluator = load_evaluator(DEFAULT_MODEL)
    script = torch.jit.load(str(DEFAULT_MODEL)).eval()
    scenario = generate(kind, "complex", "train", 3)
    batch = _search_batch(scenario, 13)
    x = FeatureRenderer(evaluator.feature_config).render(batch)
    _assert_matches(evaluator.network, script, x)
    ev = evaluator.evaluate(batch)  # the evaluator: rendered into its own buffer, same numbers
    _, priors, values = _torch_outputs(script, x)
    assert np.abs(ev.priors - priors).max() <= TOLERANCE
    assert np.abs(ev.values - values).max() <= TOLERANCE


def _conv(o, i, k, stride=1, padding=1):
    return (np.zeros((o, i, k, k), np.float32), np.zeros(o, np.float32), stride, padding)


def _linear(o, i):
    return (np.zeros((o, i), np.float32), np.zeros(o, np.float32))


def _layers(**change):
    """A small valid network's constructor arguments, with `change` replacing some."""
    args = {
        "in_channels": 3,
        "stem": _conv(4, 3, 3),
        "blocks": [(_conv(4, 4, 3, 2), _conv(4, 4, 3), _conv(4, 4, 1, 2, 0))],
        "pool_size": 2,
        "feature": _linear(8, 16),
        "policy_hidden": _linear(8, 8),
        "policy_out": _linear(5, 8),
        "value_hidden": _linear(8, 8),
        "value_out": _linear(1, 8),
    }
    return {**args, **change}


def test_a_valid_small_network_is_accepted():
    net = _core.PolicyValueNetwork(**_layers())
    assert (net.in_channels, net.num_actions) == (3, 5)
    priors, values = net.forward(np.ones((2, 3, 8, 8), np.float32))
    np.testing.assert_allclose(priors, 0.2)  # zero weights: uniform priors, value sigmoid(0)
    np.testing.assert_allclose(values, 0.5)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"stem": _conv(4, 2, 3)}, "stem: takes 2 input channels but is fed 3"),
        ({"blocks": [(_conv(4, 5, 3), _conv(4, 4, 3), None)]}, "blocks.0.conv1: takes 5 channels"),
        ({"blocks": [(_conv(6, 4, 3), _conv(6, 6, 3), None)]}, r"blocks.0.conv2 \(its output"),
        ({"blocks": [(_conv(4, 4, 3), _conv(4, 4, 3), _conv(3, 4, 1, 1, 0))]}, "blocks.0.skip"),
        (
            {"feature": _linear(8, 12)},
            r"feature: takes 12 features \(channels x pool x pool\) but is fed 16",
        ),
        ({"policy_out": _linear(5, 7)}, "policy_head.2: takes 7 features"),
        ({"value_out": _linear(2, 8)}, "value_head.2: must give one value, gives 2"),
        (
            {"stem": (np.zeros((4, 3, 3), np.float32), np.zeros(4, np.float32), 1, 1)},
            "stem: weight must have 4 dimensions",
        ),
        (
            {"stem": (np.zeros((4, 3, 3, 3), np.float32), np.zeros(5, np.float32), 1, 1)},
            "stem: bias holds 5 values, not 4",
        ),
        (
            {"stem": (np.zeros((4, 3, 3, 3), np.float32), np.zeros(4, np.float32), 0, 1)},
            "stem: stride must be >= 1",
        ),
        (
            {"feature": (np.full((8, 16), np.nan, np.float32), np.zeros(8, np.float32))},
            "feature: weight element 0 is nan, not finite",
        ),
        ({"pool_size": 0}, "pool: pool_size must be >= 1"),
    ],
)
def test_malformed_weights_are_refused_naming_the_layer(change, message):
    with pytest.raises(ValueError, match=message):
        _core.PolicyValueNetwork(**_layers(**change))


def test_bad_inputs_and_outputs_are_refused():
    net = _core.PolicyValueNetwork(**_layers())
    with pytest.raises(
        ValueError, match=r"features must have shape \[B, 3, H, W\], got \(2, 4, 8, 8\)"
    ):
        net.forward(np.zeros((2, 4, 8, 8), np.float32))
    with pytest.raises(TypeError, match="features must be a float32 array"):
        net.forward(np.zeros((2, 3, 8, 8)))
    with pytest.raises(ValueError, match="priors must have shape"):
        net.forward(np.zeros((2, 3, 8, 8), np.float32), priors=np.empty((2, 4)))
    # A skip that comes out at another size than the block's convolutions: said at the call.
    odd = _core.PolicyValueNetwork(
        **_layers(blocks=[(_conv(4, 4, 3, 2), _conv(4, 4, 3), _conv(4, 4, 1, 1, 0))])
    )
    with pytest.raises(
        ValueError, match="blocks.0: its skip gives 8 x 8 cells but its convolutions 4 x 4"
    ):
        odd.forward(np.zeros((1, 3, 8, 8), np.float32))


def test_export_refuses_weights_of_another_net():
    model = PolicyValueNet(19, 14, NetConfig(blocks=2))
    state = model.state_dict()
    with pytest.raises(ValueError, match="does not have: \\['blocks.1.bn1.bias'"):
        export_weights(state, NetConfig(blocks=1, downsample=1), 19)
    del state["blocks.0.bn2.running_var"]
    with pytest.raises(ValueError, match="the weights have no 'blocks.0.bn2.running_var'"):
        export_weights(state, model.cfg, 19)


def test_priors_and_values_are_written_into_given_arrays():
    model = _randomised(PolicyValueNet(19, 14, NetConfig(channels=8)), seed=1)
    x = _features(3, 19, 32, 32, seed=1)
    priors, values = np.empty((3, 14)), np.empty(3)
    got = export_model(model).forward(x, priors, values)
    assert got[0] is priors and got[1] is values
    np.testing.assert_allclose(priors, _torch_outputs(model, x)[1], atol=TOLERANCE)


def test_evaluator_runs_new_weights_only_once_loaded(open_scenario):
    features = FeatureConfig(grid_size=32)
    torch.manual_seed(0)
    model = _randomised(PolicyValueNet(features.num_channels, 14, NetConfig(channels=8)), seed=2)
    evaluator = NetworkEvaluator(model, features)
    batch = _search_batch(open_scenario, 5)
    before = evaluator.evaluate(batch)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.1)
    np.testing.assert_array_equal(evaluator.evaluate(batch).priors, before.priors)  # the export
    evaluator.load(model)
    after = evaluator.evaluate(batch)
    assert np.abs(after.priors - before.priors).max() > 1e-3
    x = FeatureRenderer(features).render(batch)
    assert np.abs(after.priors - _torch_outputs(model, x)[1]).max() <= TOLERANCE


def test_evaluator_refuses_a_model_of_other_input_planes():
    with pytest.raises(ValueError, match="the model takes 17 input planes, the features have 19"):
        NetworkEvaluator(PolicyValueNet(17, 14, NetConfig(channels=8)), FeatureConfig())
