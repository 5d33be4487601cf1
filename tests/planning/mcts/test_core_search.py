"""The core's search loop (_core.MctsSearch behind mcts.Search) against the Python loop it replaced
(mcts_reference.LoopSearch, over the same core pieces): on fixed seeds, over scenarios of both
layouts, in planning and training mode, the two make the same decisions."""

import gc
import math
from dataclasses import replace

import numpy as np
import pytest
from mcts_reference import LoopSearch

from parkzero.collision import CollisionWorld
from parkzero.planning.common import Direction
from parkzero.planning.heuristics import route_grid
from parkzero.planning.mcts import MCTSConfig, Search, SearchMode, UniformEvaluator, run_lockstep
from parkzero.planning.mcts import search as search_module
from parkzero.planning.mcts.evaluators import Evaluation, NodeBatch
from parkzero.planning.mcts.tree import ROOT
from parkzero.scenario.generator import generate
from parkzero.scenario.sets import LAYOUTS


def _scenarios():
    return [
        generate(kind, level, "val", index, layout=layout)
        for layout in LAYOUTS
        for kind, level, index in (("parallel", "normal", 1), ("perpendicular", "complex", 0),
                                   ("diagonal", "normal", 2))
    ]  # fmt: skip


class _PoseEvaluator:
    """Priors and values that vary with the node, so that selections differ from node to node."""

    def __init__(self, num_actions: int) -> None:
        self.num_actions = num_actions

    def evaluate(self, batch: NodeBatch) -> Evaluation:
        w = np.sin(np.arange(1, 3 * self.num_actions + 1)).reshape(3, self.num_actions)
        logits = np.sin(batch.pose @ w)
        priors = np.exp(logits) / np.exp(logits).sum(axis=1, keepdims=True)
        return Evaluation(priors.astype(np.float32), np.tanh(batch.pose.sum(axis=1)))


def _same_decisions(core: Search, loop: LoopSearch) -> None:
    assert (core.expansions, core.simulations, core.pruned, core.stop_reason) == (
        loop.expansions,
        loop.simulations,
        loop.pruned,
        loop.stop_reason,
    )
    assert (core.best is None) == (loop.best is None)
    assert [c.node for c in core.candidates] == [c.node for c in loop.candidates]
    for a, b in zip(core.candidates, loop.candidates, strict=True):
        assert math.isclose(a.cost, b.cost, rel_tol=0, abs_tol=1e-9)
        np.testing.assert_array_equal(a.path, b.path)
    assert [(c, e) for _, c, e in core.improvements] == [(c, e) for _, c, e in loop.improvements]
    size = core.tree.size
    assert size == loop.tree.size
    for name in ("status", "visits", "value", "connected", "children", "prior", "q"):
        np.testing.assert_array_equal(
            getattr(core.tree, name)[:size], getattr(loop.tree, name)[:size]
        )
    if core.best is not None:
        np.testing.assert_array_equal(core.result().path, loop.best.path)


@pytest.mark.parametrize(
    ("direction", "leaf_batch", "connect_children", "cost_to_go_weight", "prune"),
    [
        (Direction.FROM_GOAL, 1, 0, 1.0, True),
        (Direction.FROM_GOAL, 4, 3, 1.0, True),
        (Direction.FORWARD, 8, 2, 1.0, True),
        (Direction.FORWARD, 1, 2, 1.0, False),
        (Direction.FROM_GOAL, 4, 3, 0.0, False),  # the paper's eq. (5) and loop (mcts_paper)
    ],
)
def test_planning_searches_decide_as_the_python_loop(
    direction, leaf_batch, connect_children, cost_to_go_weight, prune
):
    found = pruned = 0
    for scenario in _scenarios():
        # Three paths: the search goes on after its first, where pruning can act.
        cfg = MCTSConfig(
            direction=direction, leaf_batch=leaf_batch, connect_children=connect_children,
            max_expansions=150, num_paths=3, time_limit_s=1e6,
            cost_to_go_weight=cost_to_go_weight, prune_dominated=prune,
        )  # fmt: skip
        evaluator = _PoseEvaluator(cfg.actions.num_actions)
        world = CollisionWorld(scenario)
        core = Search(scenario, world, cfg, np.random.default_rng(0))
        loop = LoopSearch(scenario, world, cfg, np.random.default_rng(0))
        for s in (core, loop):
            while not s.done():
                s.step(evaluator)
        _same_decisions(core, loop)
        found += core.best is not None
        pruned += core.pruned
    assert found >= 2  # the comparison covers found paths, not only empty searches
    assert (pruned > 0) == prune  # and pruned nodes where pruning is on


def test_training_lockstep_decides_as_the_python_loop():
    # Dirichlet noise at each root, drawn from each search's own generator: the same draws.
    cfg = MCTSConfig(
        mode=SearchMode.TRAINING, max_expansions=120, num_paths=4, connect_children=3,
        time_limit_s=1e6,
    )  # fmt: skip
    scenarios = _scenarios()
    evaluator = _PoseEvaluator(cfg.actions.num_actions)
    pairs = []
    for i, scenario in enumerate(scenarios):
        world = CollisionWorld(scenario)
        pairs.append(
            (
                Search(scenario, world, cfg, np.random.default_rng(i)),
                LoopSearch(scenario, world, cfg, np.random.default_rng(i)),
            )
        )
    run_lockstep([c for c, _ in pairs], evaluator)
    run_lockstep([loop for _, loop in pairs], evaluator)  # type: ignore[misc]
    for core, loop in pairs:
        _same_decisions(core, loop)
        # the noise was drawn once, at the root, from the same stream
        assert core.rng.bit_generator.state == loop.rng.bit_generator.state
    assert sum(core.best is not None for core, _ in pairs) >= 2


def _root_value_after_one_iteration(scenario, cfg: MCTSConfig) -> float:
    search = Search(scenario, CollisionWorld(scenario), cfg)
    search.step(UniformEvaluator(cfg.actions.num_actions, value=0.5))
    assert search.expansions == 1 and not search.tree.connected[ROOT]
    return float(search.tree.value[ROOT])


@pytest.mark.parametrize("weight", [1.0, 2.5])
def test_an_unconnected_node_is_valued_by_its_cost_so_far_plus_the_weighted_route_distance(weight):
    # From the spot out, the root is the goal: no cost so far, h its route distance to the start.
    scenario = generate("perpendicular", "complex", "val", 3, layout="lot")
    cfg = MCTSConfig(max_expansions=1, time_limit_s=1e6, cost_to_go_weight=weight)
    h = float(
        route_grid(scenario, scenario.start.as_array(), 1.0).lookup(scenario.goal.as_array()[:2])
    )
    assert h > 10.0  # a car-park approach: the term matters
    value = _root_value_after_one_iteration(scenario, cfg)
    assert value == pytest.approx(0.5 - weight * h / cfg.cost_scale, abs=1e-12)
    plain = _root_value_after_one_iteration(scenario, replace(cfg, cost_to_go_weight=0.0))
    assert plain == pytest.approx(0.5, abs=1e-12)


def test_a_node_the_route_grid_cannot_reach_is_valued_as_a_dead_end(monkeypatch):
    scenario = generate("parallel", "normal", "val", 1)
    real = route_grid(scenario, scenario.start.as_array(), 1.0)
    walled = replace(real, distance_yx_m=np.full_like(real.distance_yx_m, np.inf))
    monkeypatch.setattr(search_module, "route_grid", lambda *_: walled)
    assert _root_value_after_one_iteration(scenario, MCTSConfig(time_limit_s=1e6)) == -1.0


def test_the_cost_to_go_needs_a_valid_weight_and_route(monkeypatch):
    with pytest.raises(ValueError, match="cost_to_go_weight"):
        MCTSConfig(cost_to_go_weight=-1.0)
    with pytest.raises(ValueError, match="route_resolution_m"):
        MCTSConfig(route_resolution_m=0.0)
    scenario = generate("parallel", "normal", "val", 1)
    real = route_grid(scenario, scenario.start.as_array(), 1.0)
    negative = replace(real, distance_yx_m=-np.ones_like(real.distance_yx_m))
    monkeypatch.setattr(search_module, "route_grid", lambda *_: negative)
    with pytest.raises(ValueError, match="route's distances must be >= 0"):
        Search(scenario, CollisionWorld(scenario), MCTSConfig())


def test_the_noise_changes_a_training_search_and_its_seed_fixes_it():
    scenario = _scenarios()[1]
    cfg = MCTSConfig(mode=SearchMode.TRAINING, max_expansions=40, num_paths=10**6, time_limit_s=1e6)
    evaluator = _PoseEvaluator(cfg.actions.num_actions)
    roots = []
    for seed in (0, 0, 1):
        search = Search(scenario, CollisionWorld(scenario), cfg, np.random.default_rng(seed))
        run_lockstep([search], evaluator)
        roots.append(search.tree.prior[0].copy())
    np.testing.assert_array_equal(roots[0], roots[1])
    assert not np.array_equal(roots[0], roots[2])


def test_a_malformed_evaluation_is_refused_naming_the_argument():
    scenario = _scenarios()[0]
    search = Search(scenario, CollisionWorld(scenario), MCTSConfig(time_limit_s=1e6))
    leaves = search.collect()
    assert leaves == [0]
    a = search.num_actions
    with pytest.raises(ValueError, match=r"priors\[0, 1\] must be finite and >= 0"):
        search.finish(leaves, np.array([[1.0, -1.0] + [1.0] * (a - 2)]), np.zeros(1))
    with pytest.raises(ValueError, match=r"values\[0\] must be finite"):
        search.finish(leaves, np.ones((1, a)), np.array([np.nan]))
    with pytest.raises(ValueError, match=r"leaves\[0\] = 5 is not an expanded node"):
        search.finish([5], np.ones((1, a)), np.zeros(1))
    with pytest.raises(ValueError, match=r"priors must be \[1, "):
        search.finish(leaves, np.ones((1, a + 1)), np.zeros(1))
    search.tree.connected[0] = True  # by hand: no path of the search's closes there
    with pytest.raises(ValueError, match="node 0 is marked connected but closes no path"):
        search.finish(leaves, np.ones((1, a)), np.zeros(1))


def test_the_tree_outlives_the_search_that_holds_it():
    scenario = _scenarios()[0]
    cfg = MCTSConfig(max_expansions=5, time_limit_s=1e6)
    search = Search(scenario, CollisionWorld(scenario), cfg)
    run_lockstep([search], _PoseEvaluator(cfg.actions.num_actions))
    tree, size = search.tree, search.tree.size
    del search
    gc.collect()
    assert tree.size == size > 1
    np.testing.assert_array_equal(tree.pose[0], scenario.goal.as_array())  # FROM_GOAL's root
