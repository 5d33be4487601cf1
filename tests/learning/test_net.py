import numpy as np
import pytest
import torch

from parkzero.learning.features import FeatureConfig
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet, parameter_count
from parkzero.planning.mcts import MCTSConfig, Search, SearchMode, run_lockstep

FEATURES = FeatureConfig(grid_size=32)


def test_config_is_validated():
    with pytest.raises(ValueError, match="net.channels must be an integer >= 1, got 0"):
        NetConfig(channels=0)
    with pytest.raises(ValueError, match="net.downsample must be <= net.blocks"):
        NetConfig(blocks=2, downsample=3)


@pytest.mark.parametrize("grid", [32, 64])
def test_heads_have_the_right_shapes_and_ranges(grid):
    torch.manual_seed(0)
    model = PolicyValueNet(17, 14, NetConfig(channels=8, blocks=2, hidden=16)).eval()
    x = torch.randn(5, 17, grid, grid) * 3
    logits, value = model(x)
    assert logits.shape == (5, 14) and value.shape == (5,)
    assert torch.all((value >= 0) & (value <= 1))
    assert parameter_count(model) == sum(p.numel() for p in model.parameters()) > 0


def test_evaluator_gives_distributions_and_leaves_the_model_untouched(open_scenario):
    torch.manual_seed(1)
    model = PolicyValueNet(FEATURES.num_channels, 14, NetConfig(channels=8, blocks=2, hidden=16))
    before = {k: v.clone() for k, v in model.state_dict().items()}
    evaluator = NetworkEvaluator(model, FEATURES)
    cfg = MCTSConfig(mode=SearchMode.TRAINING, max_expansions=25, num_paths=50, time_limit_s=30)
    from parkzero.collision import CollisionWorld

    search = Search(open_scenario, CollisionWorld(open_scenario), cfg, np.random.default_rng(0))
    batch = search.node_batch([0] * 13)  # more nodes than the core's chunk of 8 at 32 x 32
    ev = evaluator.evaluate(batch)
    assert ev.priors.shape == (13, 14) and ev.values.shape == (13,)
    np.testing.assert_allclose(ev.priors.sum(axis=1), 1.0)
    np.testing.assert_array_equal(ev.priors, ev.priors[:1].repeat(13, 0))  # chunks agree
    assert evaluator.num_actions == 14
    run_lockstep([search], evaluator)  # the Evaluator protocol, inside a real search
    assert search.expansions >= 1 and evaluator.nodes > 13
    for k, v in model.state_dict().items():  # eval mode: batch-norm statistics unchanged
        assert torch.equal(v, before[k]), k
