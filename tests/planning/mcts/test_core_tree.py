"""The compiled MCTS tree (parkzero._core.MctsTree) against its numpy oracle (mcts_reference.py):
the same operations on random trees give bit-identical arrays, whole searches the same decisions;
and the core refuses malformed input with errors naming the argument."""

import math

import numpy as np
import pytest
from mcts_reference import ARRAYS, LoopSearch, ReferenceSearch, ReferenceTree

from parkzero import _core
from parkzero.collision import CollisionWorld
from parkzero.planning.common import Direction
from parkzero.planning.mcts import (
    Evaluation,
    MCTSConfig,
    NodeBatch,
    Search,
    SearchMode,
    UniformEvaluator,
    run_lockstep,
)
from parkzero.planning.mcts.tree import EXPLORED, ROOT, TRIMMED, UNEXPLORED, Tree
from parkzero.scenario.generator import generate
from parkzero.scenario.sets import LAYOUTS

A = 6


def _same_arrays(core, ref) -> None:
    assert core.size == ref.size
    for name in ARRAYS:
        np.testing.assert_array_equal(
            getattr(core, name)[: core.size], getattr(ref, name)[: ref.size], err_msg=name
        )


def _random_operations(seed: int, steps: int = 300):
    """Random expansions, priors, backups, trims and virtual losses applied to both trees."""
    rng = np.random.default_rng(seed)
    trees = (Tree(A, capacity=2), ReferenceTree(A, capacity=2))  # small: growth is exercised
    for t in trees:
        t.add_nodes(np.zeros((1, 3)), 0, 0.0, 0.0, -1, -1)
    for _ in range(steps):
        params = (float(rng.uniform(0.5, 3.0)), bool(rng.integers(2)), float(rng.uniform(-1, 0)))
        leaves = {t.select(*params) for t in trees}
        assert len(leaves) == 1
        leaf = leaves.pop()
        core, ref = trees
        if core.status[leaf] != UNEXPLORED or core.in_flight[leaf]:
            for t in trees:
                t.add_virtual_loss(leaf, -1)
            continue
        living = np.flatnonzero(rng.random(A) < 0.6) if leaf != ROOT else np.arange(A)
        if leaf != ROOT and (rng.random() < 0.1 or len(living) == 0):
            for t in trees:
                t.children[leaf] = -2
                t.trim(leaf)
            if core.status[ROOT] == TRIMMED:
                break
            continue
        poses = rng.normal(size=(len(living), 3))
        cost = float(rng.random())
        value = float(rng.uniform(-1, 1))
        priors = rng.dirichlet(np.full(A, 0.5))
        connected = rng.random() < 0.2
        in_flight = rng.random() < 0.3
        for t in trees:
            ids = t.add_nodes(poses, 1, 0.1, cost, leaf, living, 10.0)
            t.children[leaf] = -2
            t.children[leaf, living] = ids
            t.status[leaf] = EXPLORED
            t.connected[leaf] = connected
            t.set_priors(leaf, priors)
            if in_flight:
                t.add_virtual_loss(leaf, 1)
            else:
                t.backpropagate(leaf, value)
        _same_arrays(core, ref)
    return trees


@pytest.mark.parametrize("seed", range(6))
def test_random_operations_match_the_oracle_bit_for_bit(seed):
    core, ref = _random_operations(seed)
    _same_arrays(core, ref)
    assert core.size > 10


def _scenarios():
    out = []
    for layout in LAYOUTS:
        for kind, level in (("parallel", "normal"), ("perpendicular", "complex"),
                            ("diagonal", "extreme")):  # fmt: skip
            out.append(generate(kind, level, "val", 0, layout=layout))
    return out


class _PoseEvaluator:
    """Priors and values that depend on every NodeBatch array: a wrong batch changes decisions."""

    def __init__(self, num_actions: int) -> None:
        self.num_actions = num_actions

    def evaluate(self, batch: NodeBatch) -> Evaluation:
        features = np.column_stack(
            [batch.pose, batch.parent_pose, batch.target_pose, batch.gear, batch.steer_rad,
             batch.parent_gear, batch.parent_steer_rad, batch.scene_index]
        )  # fmt: skip
        w = np.sin(np.arange(1, features.shape[1] * self.num_actions + 1)).reshape(
            -1, self.num_actions
        )
        logits = np.sin(features @ w)
        priors = np.exp(logits) / np.exp(logits).sum(axis=1, keepdims=True)
        return Evaluation(priors, 0.5 + 0.5 * np.tanh(features.sum(axis=1)))


def _pair(scenario, world, cfg, seed):
    return (
        Search(scenario, world, cfg, np.random.default_rng(seed)),
        ReferenceSearch(scenario, world, cfg, np.random.default_rng(seed)),
    )


def _same_search(core: Search, ref: Search) -> None:
    _same_arrays(core.tree, ref.tree)
    assert (core.expansions, core.simulations, core.stop_reason) == (
        ref.expansions,
        ref.simulations,
        ref.stop_reason,
    )
    assert [c.node for c in core.candidates] == [c.node for c in ref.candidates]
    for a, b in zip(core.candidates, ref.candidates, strict=True):
        assert math.isclose(a.cost, b.cost, rel_tol=0, abs_tol=1e-9)


@pytest.mark.parametrize("leaf_batch", [1, 8])
@pytest.mark.parametrize("direction", [Direction.FROM_GOAL, Direction.FORWARD])
def test_planning_searches_match_the_oracle(leaf_batch, direction):
    for scenario in _scenarios():
        world = CollisionWorld(scenario)
        cfg = MCTSConfig(
            direction=direction, leaf_batch=leaf_batch, max_expansions=60, num_paths=3,
            time_limit_s=1e6,
        )  # fmt: skip
        core, ref = _pair(scenario, world, cfg, 0)
        evaluator = _PoseEvaluator(cfg.actions.num_actions)
        for s in (core, ref):
            while not s.done():
                s.step(evaluator)
        _same_search(core, ref)


def test_training_lockstep_matches_the_oracle():
    scenarios = _scenarios()[:3]
    cfg = MCTSConfig(mode=SearchMode.TRAINING, max_expansions=50, num_paths=4, time_limit_s=1e6)
    pairs = [_pair(s, CollisionWorld(s), cfg, i) for i, s in enumerate(scenarios)]
    evaluator = _PoseEvaluator(cfg.actions.num_actions)
    run_lockstep([c for c, _ in pairs], evaluator)
    run_lockstep([r for _, r in pairs], evaluator)
    for core, ref in pairs:
        _same_search(core, ref)
    # Every node of every tree, as one batch across trees: the same network input.
    items = [(i, n) for i, (core, _) in enumerate(pairs) for n in range(core.tree.size)]
    index, nodes = np.array(items).T
    core_batch = Tree.node_batch([c.tree for c, _ in pairs], index, nodes)
    ref_batch = ReferenceTree.node_batch([r.tree for _, r in pairs], index, nodes)
    for a, b in zip(core_batch, ref_batch, strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_evaluators_answer_must_have_the_batchs_shape():
    scenario = _scenarios()[0]
    search = Search(scenario, CollisionWorld(scenario), MCTSConfig(leaf_batch=1))
    short = UniformEvaluator(search.num_actions - 1)
    with pytest.raises(ValueError, match=r"UniformEvaluator.evaluate returned priors of shape"):
        search.step(short)


@pytest.fixture
def tree():
    t = Tree(3)
    t.add_nodes(np.zeros((1, 3)), 0, 0.0, 0.0, -1, -1)
    ids = t.add_nodes(np.zeros((2, 3)), 1, 0.0, 0.0, ROOT, [0, 1])
    t.children[ROOT, :2] = ids
    t.status[ROOT] = EXPLORED
    return t


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda t: t.backpropagate(7, 0.0), "leaf must be a node id in \\[0, 3\\), got 7"),
        (lambda t: t.backpropagate(1, math.nan), "value must be finite"),
        (lambda t: t.set_priors(ROOT, [0.5, 0.5]), "priors must be a float array of shape \\[3\\]"),
        (lambda t: t.set_priors(ROOT, [0.5, -0.1, 0.6]), "priors\\[1\\] must be finite and >= 0"),
        (lambda t: t.set_priors(ROOT, [0.0, 0.0, 0.0]), "priors must not all be 0"),
        (lambda t: t.set_priors(1, [1.0, 0.0, 0.0]), "leaf 1 has no living child"),
        (lambda t: t.trim(-1), "node must be a node id"),
        (lambda t: t.add_nodes(np.zeros((2, 2)), 1, 0.0, 0.0, ROOT, 0), "pose must be an array"),
        (lambda t: t.add_nodes(np.zeros((2, 3)), [1, 1, 1], 0.0, 0.0, ROOT, 0), "gear must be one"),
        (lambda t: t.add_nodes(np.zeros((1, 3)), 1, 0.0, 0.0, ROOT, 3), "action\\[0\\] must be in"),
        (lambda t: t.add_nodes(np.zeros((1, 3)), 1, 0.0, 0.0, 9, 0), "parent must be a node id"),
        (lambda t: t.select(0.0, True, -1.0), "c_puct must be > 0"),
        (lambda t: Tree.node_batch([t], [0, 1], [0]), "tree_index and nodes must be"),
        (lambda t: Tree.node_batch([t], [1], [0]), "tree_index\\[0\\] must be in \\[0, 1\\)"),
        (lambda t: Tree.node_batch([t], [0, 0], [0, 5]), "nodes\\[1\\] must be a node id"),
    ],
)
def test_malformed_input_is_refused_naming_the_argument(tree, call, message):
    with pytest.raises((ValueError, IndexError), match=message):
        call(tree)


def test_a_tree_needs_actions_and_room():
    with pytest.raises(ValueError, match="num_actions must be >= 1"):
        Tree(0)
    with pytest.raises(ValueError, match="capacity must be >= 1"):
        Tree(3, capacity=0)
    with pytest.raises(ValueError, match="the tree has no root"):
        Tree(3).select(1.0, True, -1.0)


def test_a_bandit_root_spends_most_visits_on_its_best_arm():
    """A root whose children are arms of known mean value: PUCT with uniform priors concentrates
    its visits on the best arm, and every arm is tried."""
    means = np.array([0.1, 0.3, 0.8, 0.5, 0.2, 0.4])
    rng = np.random.default_rng(3)
    t = Tree(len(means))
    t.add_nodes(np.zeros((1, 3)), 0, 0.0, 0.0, -1, -1)
    arms = t.add_nodes(np.zeros((len(means), 3)), 1, 0.0, 0.0, ROOT, np.arange(len(means)))
    t.children[ROOT] = arms
    t.status[ROOT] = EXPLORED
    t.set_priors(ROOT, np.full(len(means), 1.0 / len(means)))
    for _ in range(600):
        leaf = t.select(1.25, True, -1.0)
        assert t.status[leaf] == UNEXPLORED and leaf in arms  # an arm is never expanded
        t.backpropagate(leaf, float(np.clip(rng.normal(means[t.action[leaf]], 0.1), -1, 1)))
    visits = t.edge_visits[ROOT]
    assert int(np.argmax(visits)) == 2 and visits[2] > 0.5 * visits.sum()
    assert (visits > 0).all() and visits.sum() == t.visits[ROOT] == 600
    np.testing.assert_allclose(t.q[ROOT], means, atol=0.3)


def _expander_args(**kw):
    args = dict(
        curvature_per_m=[0.0, 0.2],
        distance_m=[0.5, -0.5],
        steer_rad=[0.0, 0.5],
        gear=[1, -1],
        drive_sign=1.0,
        spacing_m=0.1,
        cut=(True, 2, 0.5, 0.1),
        cells=(0.1, 628, 4),
        weights=(1.0, 1.5, 4.0, 1.0, 4.0, 0.3),
        steer_change_eps_rad=1e-3,
        clearance_slack_m=0.0,
        root_pose=(0.0, 0.0, 0.0),
    )
    return {**args, **kw}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"distance_m": [0.5]}, "must all be \\[A\\]"),
        ({"gear": []}, "gear must be a non-empty 1-D array"),
        ({"drive_sign": 0.5}, "drive_sign must be \\+1 or -1"),
        ({"spacing_m": 0.0}, "spacing_m must be > 0"),
        ({"cut": (True, -1, 0.5, 0.1)}, "cut_levels must be >= 0"),
        ({"cells": (0.1, 0, 4)}, "cells must be"),
    ],
)
def test_a_malformed_expander_is_refused_naming_the_setting(change, message):
    with pytest.raises(ValueError, match=message):
        _core.MctsExpander(**_expander_args(**change))


def test_only_an_unexplored_leaf_expands():
    scenario = _scenarios()[0]
    search = LoopSearch(scenario, CollisionWorld(scenario), MCTSConfig(), np.random.default_rng(0))
    assert search._expand(ROOT)
    search.tree.status[ROOT] = EXPLORED
    with pytest.raises(ValueError, match="leaf 0 is not UNEXPLORED"):
        search._expand(ROOT)
    with pytest.raises(IndexError, match="leaf must be a node id"):
        search.expander.expand(search.tree, search.world.core, search.tree.size)
