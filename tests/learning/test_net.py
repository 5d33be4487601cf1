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


@pytest.mark.parametrize("route", [True, False])
def test_the_core_leaf_evaluator_plans_as_the_network_evaluator_does_round_by_round(route):
    """A planning search with the network's core form (Search.run) equals the same search fed
    by NetworkEvaluator.evaluate round by round: the same priors, values and so decisions, on
    a car park (from the spot out, the route planes and eq. (5)'s cost-to-go)."""
    from parkzero.collision import CollisionWorld
    from parkzero.planning.common import Direction
    from parkzero.scenario.generator import generate

    torch.manual_seed(3)
    features = FeatureConfig(grid_size=32, route=route)
    model = PolicyValueNet(features.num_channels, 14, NetConfig(channels=8, blocks=2, hidden=16))
    evaluator = NetworkEvaluator(model, features)
    scenario = generate("perpendicular", "complex", "val", 2, layout="lot")
    world = CollisionWorld(scenario)
    cfg = MCTSConfig(direction=Direction.FROM_GOAL, max_expansions=150, num_paths=10**6)
    in_core, by_rounds = Search(scenario, world, cfg), Search(scenario, world, cfg)
    in_core.run(evaluator)
    assert evaluator.nodes == 0  # the core evaluated every leaf
    run_lockstep([by_rounds], evaluator)
    assert evaluator.nodes > 100  # the Python round evaluated them
    assert in_core.expansions == by_rounds.expansions == 150
    n = in_core.tree.size
    assert n == by_rounds.tree.size
    for name in ("prior", "value", "visits", "edge_visits", "q", "pose"):
        np.testing.assert_array_equal(
            getattr(in_core.tree, name)[:n], getattr(by_rounds.tree, name)[:n], name
        )
    # the priors came from the network: not uniform
    assert np.ptp(in_core.tree.prior[:n][in_core.tree.visits[:n] > 0], axis=1).max() > 1e-3
    assert [c.cost for c in in_core.candidates] == [c.cost for c in by_rounds.candidates]


def test_the_core_leaf_evaluator_refuses_a_network_of_other_planes_by_name():
    from parkzero import _core

    torch.manual_seed(0)
    with_route = FeatureConfig(grid_size=32)
    model = PolicyValueNet(with_route.num_channels, 14, NetConfig(channels=8, blocks=2, hidden=16))
    evaluator = NetworkEvaluator(model, with_route)
    from learning_helpers import make_scenario

    scene = evaluator.renderer.scene_tuple(make_scenario())
    with pytest.raises(ValueError, match="the network takes 19 input planes, the features have 17"):
        _core.LeafEvaluator.network(
            evaluator.network, scene, None, 32, 1.0, 1, 20.0, 16.0, (0, 0, 0)
        )
    with pytest.raises(ValueError, match="grid_size must be even and >= 4"):
        _core.LeafEvaluator.network(
            evaluator.network, scene, None, 5, 1.0, 1, 20.0, 16.0, (0, 0, 0)
        )
    with pytest.raises(ValueError, match="target must be a finite pose"):
        route = evaluator.renderer.route_tuple(make_scenario(), np.zeros(2))
        _core.LeafEvaluator.network(
            evaluator.network, scene, route, 32, 1.0, 1, 20.0, 16.0, (0, float("nan"), 0)
        )
