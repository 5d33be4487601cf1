import numpy as np
import torch
from learning_helpers import cluttered, make_scenario, square

from parkzero.learning.episodes import run_episodes
from parkzero.learning.features import FeatureConfig
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet
from parkzero.learning.samples import SampleConfig
from parkzero.planning.mcts import MCTSConfig, SearchMode, UniformEvaluator

SMALL_FEATURES = FeatureConfig(grid_size=32)
SMALL_NET = NetConfig(channels=8, blocks=2, downsample=1, hidden=32)


def _mcts(**kw):
    base = dict(mode=SearchMode.TRAINING, max_expansions=40, num_paths=12, time_limit_s=30.0)
    return MCTSConfig(**{**base, **kw})


def test_run_episodes_is_deterministic_and_balanced():
    scenes = [make_scenario(), cluttered()]
    torch.manual_seed(0)
    evaluator = NetworkEvaluator(
        PolicyValueNet(SMALL_FEATURES.num_channels, 14, SMALL_NET), SMALL_FEATURES
    )
    runs = [
        run_episodes(
            scenes,
            evaluator,
            _mcts(),
            SampleConfig(max_per_class=5),
            np.random.default_rng(3),
            lockstep=2,
            weights_version=4,
        )
        for _ in range(2)
    ]
    for a, b in zip(*runs, strict=True):
        assert a.samples.equals(b.samples) and a.num_paths == b.num_paths
    for e in runs[0]:
        k = min(e.num_good, e.num_bad, 5)
        assert len(e.samples) == 2 * k and e.samples.value.sum() == k
        assert e.found == (e.num_paths > 0)
        assert (e.samples.weights_version == 4).all()


def test_uniform_evaluator_fits_run_episodes():
    out = run_episodes(
        [make_scenario()], UniformEvaluator(14), _mcts(), SampleConfig(), np.random.default_rng(0)
    )
    assert len(out) == 1 and out[0].expansions > 0


def test_a_search_that_finds_no_path_is_completed_by_a_demonstration():
    """A budget too small for MCTS to find a path: the episode's good samples are the tuned
    Hybrid A*'s states, each labelled with the action Hybrid A* took next, value 1; replaying
    those actions from each state reaches the next (the labels are moves of the shared set)."""
    from parkzero.planning import hybrid_astar
    from parkzero.planning.hybrid_astar import HybridAStarConfig
    from parkzero.planning.motions import expand
    from parkzero.scenario import Obstacle, ObstacleKind
    from parkzero.vehicle import arc_samples

    wall = Obstacle(ObstacleKind.WALL, ((5.0, -4.0), (5.4, -4.0), (5.4, 4.0), (5.0, 4.0)))
    scene = make_scenario("walled-000", [wall], goal=(12.0, 0.0, 0.0))
    cfg = _mcts(max_expansions=2, direction="from_goal")
    teacher = HybridAStarConfig(direction="from_goal", heuristic_weight=2.0)
    shown = []

    def demonstrator(scenario, world):
        result = hybrid_astar.plan(scenario, world, teacher)
        shown.append(result)
        return result

    kwargs = dict(weights_version=2, demonstrator=demonstrator)
    (episode,) = run_episodes(
        [scene],
        UniformEvaluator(14),
        cfg,
        SampleConfig(max_per_class=50),
        np.random.default_rng(0),
        **kwargs,
    )
    assert not episode.found and episode.demonstrated and shown[0].found
    s = episode.samples
    good, bad = s.value == 1, s.value == 0
    assert good.sum() == bad.sum() > 0
    lineage = shown[0].lineage
    assert lineage[0, 3] == -1 and np.allclose(lineage[0, :3], [12.0, 0.0, 0.0])  # the goal
    actions = cfg.actions
    steer, dist = actions.steer_rad(0.75), actions.distance_m()
    kappa = np.tan(steer) / scene.vehicle.wheelbase_m
    from parkzero.collision import CollisionWorld

    world = CollisionWorld(scene)
    for pose, policy in zip(s.pose[good], s.policy[good], strict=True):
        i = int(np.argmin(np.abs(lineage[:, :3] - pose).sum(axis=1)))
        assert policy.sum() == 1 and policy.max() == 1  # one-hot
        a = int(np.argmax(policy))
        assert a == int(lineage[i + 1, 3])
        moves = expand(
            world,
            lineage[i, :3],
            arc_samples(np.broadcast_to(lineage[i, :3], (14, 3)), kappa, dist),
            kappa,
            dist,
            actions,
        )
        j = int(np.flatnonzero(moves.actions == a)[0])
        assert np.allclose(moves.ends[j], lineage[i + 1, :3], atol=1e-6)
    # Without the option, the same episode gives nothing.
    (plain,) = run_episodes(
        [scene], UniformEvaluator(14), cfg, SampleConfig(max_per_class=50, demonstrations=False),
        np.random.default_rng(0), **kwargs,
    )  # fmt: skip
    assert not plain.demonstrated and len(plain.samples) == 0


def _priced_teacher(total_cost, reversed_share=None, calls=None, one_node=False):
    """The tuned Hybrid A*'s real path on the scene, reported at a chosen C_path (and share of
    its length reversed); calls, if given, counts the plans; one_node: its lineage cut to the
    root, as a shot straight from it would leave it."""
    from dataclasses import replace

    from parkzero.planning import hybrid_astar
    from parkzero.planning.hybrid_astar import HybridAStarConfig

    teacher = HybridAStarConfig(direction="from_goal", heuristic_weight=2.0)

    def demonstrator(scenario, world):
        result = hybrid_astar.plan(scenario, world, teacher)
        assert result.found
        cost = replace(result.cost, efficiency=total_cost, comfort=0.0, safety=0.0)
        if reversed_share is not None:
            cost = replace(cost, reverse_length_m=reversed_share * cost.length_m)
        if calls is not None:
            calls.append(scenario.name)
        lineage = result.lineage[:1] if one_node else result.lineage
        return replace(result, cost=cost, lineage=lineage)

    return demonstrator


def test_a_demonstration_cheaper_than_the_trees_path_replaces_its_good_nodes():
    """A search that found a path is taught by the demonstration only when the demonstration
    costs less than (1 - demonstrate_cheaper_by) x the tree's best; the labels then are its
    moves (one-hot), otherwise the tree's visit distributions."""
    from parkzero.scenario import Obstacle, ObstacleKind

    # A pillar on the straight line from start to goal: neither planner connects from its
    # root, so the demonstration has moves to teach, and a detour is short.
    pillar = Obstacle(ObstacleKind.PILLAR, square(6.0, 0.0, 0.5))
    scene = make_scenario("pillar-000", [pillar], goal=(12.0, 0.0, 0.0))
    cfg = _mcts(max_expansions=200, direction="from_goal")

    def episode(total_cost, by):
        (e,) = run_episodes(
            [scene],
            UniformEvaluator(14),
            cfg,
            SampleConfig(max_per_class=50, demonstrate_cheaper_by=by),
            np.random.default_rng(0),
            demonstrator=_priced_teacher(total_cost),
        )
        assert e.found and e.best_cost is not None
        return e

    own = episode(1e9, 0.05)  # a costlier demonstration: the tree's labels stay
    assert not own.demonstrated
    best = own.best_cost
    taught = episode(0.9 * best, 0.05)
    assert taught.demonstrated
    good = taught.samples.value == 1
    assert good.any() and (taught.samples.policy[good].max(axis=1) == 1).all()
    # Within the margin, or with the option off, the tree keeps its own labels.
    assert not episode(0.97 * best, 0.05).demonstrated
    assert not episode(0.5 * best, None).demonstrated
    assert own.samples.equals(episode(0.5 * best, None).samples)


def test_a_demonstration_that_backs_down_is_shown_the_forward_demonstrator():
    """The forward demonstrator is asked only where the cheapest path so far reverses for more
    than forward_demonstration_above of its length, and teaches only when cheaper still by
    demonstrate_cheaper_by; its lineage then gives the good samples."""
    from parkzero.scenario import Obstacle, ObstacleKind

    pillar = Obstacle(ObstacleKind.PILLAR, square(6.0, 0.0, 0.5))
    scene = make_scenario("pillar-000", [pillar], goal=(12.0, 0.0, 0.0))
    cfg = _mcts(max_expansions=200, direction="from_goal")
    best = run_episodes(
        [scene], UniformEvaluator(14), cfg, SampleConfig(demonstrations=False),
        np.random.default_rng(0),
    )[0].best_cost  # fmt: skip
    assert best is not None

    def episode(share, forward_cost, above=0.5, one_node=False):
        calls: list[str] = []
        (e,) = run_episodes(
            [scene],
            UniformEvaluator(14),
            cfg,
            SampleConfig(max_per_class=50, forward_demonstration_above=above),
            np.random.default_rng(0),
            demonstrator=_priced_teacher(0.9 * best, reversed_share=share),
            forward_demonstrator=_priced_teacher(
                forward_cost * best, calls=calls, one_node=one_node
            ),
        )
        assert e.demonstrated  # the first demonstration (0.9 x) teaches in every case
        return e, len(calls)

    e, asked = episode(share=1.0, forward_cost=0.8)
    assert asked == 1 and e.forward_demonstrated
    good = e.samples.value == 1
    assert good.any() and (e.samples.policy[good].max(axis=1) == 1).all()
    # Within the margin of the demonstration it would replace: asked, not taught.
    e, asked = episode(share=1.0, forward_cost=0.88)
    assert asked == 1 and not e.forward_demonstrated
    # A forward plan with no move to teach (its lineage the root alone) leaves the first one.
    e, asked = episode(share=1.0, forward_cost=0.5, one_node=True)
    assert asked == 1 and e.demonstrated and not e.forward_demonstrated
    # A demonstration that drives mostly forward, or the option off: never asked.
    for share, above in ((0.3, 0.5), (1.0, None)):
        e, asked = episode(share=share, forward_cost=0.5, above=above)
        assert asked == 0 and not e.forward_demonstrated


def test_forward_demonstration_above_is_checked():
    import pytest

    for bad in (-0.1, 1.0, True, "half"):
        with pytest.raises(ValueError, match="forward_demonstration_above"):
            SampleConfig(forward_demonstration_above=bad)
    assert SampleConfig().asks_forward_demonstration(0.6)
    assert not SampleConfig().asks_forward_demonstration(0.5)
    assert not SampleConfig().asks_forward_demonstration(None)
    assert not SampleConfig(demonstrate_cheaper_by=None).asks_forward_demonstration(1.0)
    assert not SampleConfig(demonstrations=False).asks_forward_demonstration(1.0)


def test_demonstrate_cheaper_by_is_checked():
    import pytest

    for bad in (-0.1, 1.0, True, "half"):
        with pytest.raises(ValueError, match="demonstrate_cheaper_by"):
            SampleConfig(demonstrate_cheaper_by=bad)
    assert SampleConfig(demonstrate_cheaper_by=None).teaches(1.0, None)
    assert not SampleConfig(demonstrate_cheaper_by=None).teaches(1.0, 100.0)
