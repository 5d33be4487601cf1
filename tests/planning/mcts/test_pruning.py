"""Branch and bound in a planning search (MCTSConfig.prune_dominated): once a path is found, no
node is expanded whose cost so far plus the least the rest can cost (the shortest Reeds-Shepp
length) could not beat that path's own cost (the tree's, before its shortcut)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from parkzero import _core
from parkzero.collision import CollisionWorld
from parkzero.planning.mcts import EXPLORED, MCTSConfig, Search, SearchMode, UniformEvaluator
from parkzero.planning.mcts.search import SearchParts
from parkzero.scenario.generator import generate


@pytest.fixture(scope="module")
def lot():
    scenario = generate("perpendicular", "complex", "val", 0, layout="lot")
    return scenario, CollisionWorld(scenario)


def _config(**kw) -> MCTSConfig:
    # Many paths asked for: the search goes on after its first, as one held to a quality does.
    return MCTSConfig(**{"num_paths": 10**6, "max_expansions": 600, "time_limit_s": 1e6, **kw})


def _lower_bound(search: Search, node: int, radius_m: float) -> float:
    """C_path so far plus the least the rest can cost: the shortest Reeds-Shepp length at the
    tightest action's radius, at the cheaper gear's cost per metre."""
    cost = search.config.cost
    rest = _core.rs_shortest_length(search.tree.pose[node], search.target, radius_m)
    return float(search.tree.cost[node]) + min(cost.forward_per_m, cost.reverse_per_m) * rest


def _tightest_radius(search: Search) -> float:
    parts = SearchParts.of(search.scenario, search.world, search.config)
    return float(1 / np.abs(parts.action_curvature).max())


def test_the_bound_never_exceeds_the_cost_of_a_path_through_the_node(lot):
    # Admissible: on every path the search finds, each node's bound is at most the path's cost
    # (the tree's own: no shortcut, no pruning, so the paths are the tree's as found).
    scenario, world = lot
    cfg = _config(prune_dominated=False, shortcut_tries=0)
    search = Search(scenario, world, cfg, np.random.default_rng(0))
    search.run(UniformEvaluator(search.num_actions))
    assert len(search.candidates) > 20
    radius = _tightest_radius(search)
    tightest = 0.0
    for c in search.candidates:
        for node in search.tree.path_to(c.node):
            bound = _lower_bound(search, node, radius)
            assert bound <= c.cost + 1e-9
            tightest = max(tightest, bound / c.cost)
    # Near a path's end the bound is nearly its cost: the tree's C_path so far is the path's own.
    assert tightest > 0.9


def test_no_node_is_expanded_that_could_not_beat_the_best_path(lot):
    scenario, world = lot
    search = Search(scenario, world, _config(), np.random.default_rng(0))
    evaluator = UniformEvaluator(search.num_actions)
    radius = _tightest_radius(search)
    explored = np.zeros(0, dtype=bool)
    checked = 0
    while not search.done():
        bound = search.core.best_tree_cost  # the cheapest path's own cost (inf: none yet)
        search.step(evaluator)  # one leaf a round: each round expands at most one node
        now = search.tree.status[: search.tree.size] == EXPLORED
        grown = np.flatnonzero(now & ~np.pad(explored, (0, len(now) - len(explored))))
        explored = now
        if math.isinf(bound):
            continue
        for node in grown.tolist():
            assert _lower_bound(search, node, radius) < bound
            checked += 1
    assert checked > 50 and search.pruned > 0  # the property was tested where pruning acted


def test_pruning_changes_nothing_before_the_first_path(lot):
    scenario, world = lot
    runs = []
    for prune in (True, False):
        search = Search(scenario, world, _config(prune_dominated=prune), np.random.default_rng(0))
        search.run(UniformEvaluator(search.num_actions))
        runs.append(search)
    pruned, plain = runs
    assert plain.pruned == 0 < pruned.pruned
    assert pruned.improvements[0][1:] == plain.improvements[0][1:]
    assert pruned.candidates[0].node == plain.candidates[0].node
    # After it the searches part: the pruned one expands only where a cheaper path can be.
    assert pruned.best.cost <= plain.improvements[0][1]


def test_self_play_does_not_prune(lot):
    scenario, world = lot
    cfg = _config(mode=SearchMode.TRAINING, max_expansions=300)
    search = Search(scenario, world, cfg, np.random.default_rng(0))
    search.run(UniformEvaluator(search.num_actions))
    assert search.candidates and search.pruned == 0


def test_prune_dominated_must_be_a_bool():
    with pytest.raises(ValueError, match="prune_dominated"):
        MCTSConfig(prune_dominated="yes")  # type: ignore[arg-type]
    assert not replace(MCTSConfig(), prune_dominated=False).prune_dominated
