from types import SimpleNamespace

import numpy as np
import pytest

from parkzero.learning.samples import (
    SampleConfig,
    SampleSet,
    episode_samples,
    fps,
    label_counts,
    policy_from_counts,
    pose_points,
    samples_of_nodes,
    split_nodes,
)
from parkzero.planning.mcts.tree import EXPLORED, TRIMMED, TRIMMED_CHILD, Tree


# ---------------------------------------------------------------------------- FPS
def test_fps_picks_the_farthest_points_of_a_hand_made_set():
    # 1-D points: from 0 the farthest is 10.05 (index 5), then 5.0 (index 3) is farthest from both.
    points = np.array([[0.0], [0.1], [0.2], [5.0], [10.0], [10.05]])
    assert fps(points, 3, start=0).tolist() == [0, 5, 3]
    # The four corners of a square are picked before any of the points clustered in its middle.
    corners = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    middle = np.random.default_rng(0).normal(5, 0.3, (40, 2))
    picked = fps(np.concatenate([middle, corners]), 4, start=40)
    assert sorted(picked.tolist()) == [40, 41, 42, 43]


def test_fps_is_greedy_farthest_against_a_brute_force_reference():
    rng = np.random.default_rng(3)
    for trial in range(5):
        points = rng.normal(size=(60, 4))
        picked = fps(points, 12, np.random.default_rng(trial))
        for i in range(1, len(picked)):
            d = np.linalg.norm(points[:, None] - points[picked[:i]][None], axis=2).min(axis=1)
            assert d[picked[i]] == pytest.approx(d.max())


def test_fps_returns_k_distinct_indices_even_with_duplicates():
    points = np.zeros((7, 2))
    picked = fps(points, 5, np.random.default_rng(0))
    assert len(picked) == 5 and len(set(picked.tolist())) == 5
    assert sorted(fps(np.arange(6.0)[:, None], 99, start=2).tolist()) == list(range(6))
    assert len(fps(np.zeros((0, 3)), 4)) == 0


def test_pose_points_separate_opposite_headings_by_twice_the_scale():
    p = pose_points(np.array([[1.0, 2.0, 0.0], [1.0, 2.0, np.pi]]), 2.0)
    assert np.linalg.norm(p[0] - p[1]) == pytest.approx(4.0)


# ---------------------------------------------------------------------------- eq. (6)
def test_policy_label_follows_eq6_and_sums_to_one():
    counts = np.array([[0, 1, 3, 6], [2, 2, 0, 0]])
    p1 = policy_from_counts(counts, 1.0)
    np.testing.assert_allclose(p1, counts / counts.sum(axis=1, keepdims=True))
    p_half = policy_from_counts(counts, 0.5)
    sq = counts.astype(float) ** 2
    np.testing.assert_allclose(p_half, sq / sq.sum(axis=1, keepdims=True))
    p0 = policy_from_counts(counts, 0.0)
    np.testing.assert_allclose(p0, [[0, 0, 0, 1], [0.5, 0.5, 0, 0]])
    for p in (p1, p_half, p0, policy_from_counts(counts, 1e-4)):
        np.testing.assert_allclose(p.sum(axis=1), 1.0)
    # tau -> 0 approaches the argmax.
    np.testing.assert_allclose(policy_from_counts(counts[:1], 0.01), [[0, 0, 0, 1]], atol=1e-12)
    # The tree's own edge visits, as episode_samples labels them; an unvisited node has no label.
    tree = Tree(4)
    tree.add_nodes(np.zeros((2, 3)), 0, 0.0, 0.0, -1, -1)
    tree.edge_visits[0] = [1, 3, 0, 4]
    np.testing.assert_allclose(
        policy_from_counts(tree.edge_visits[:1], 1.0), np.array([[1, 3, 0, 4]]) / 8
    )
    np.testing.assert_allclose(
        policy_from_counts(tree.edge_visits[:1], 0.5), np.array([[1, 9, 0, 16]]) / 26
    )
    with pytest.raises(ValueError, match="no visited action"):
        policy_from_counts(tree.edge_visits[:2], 1.0)


# ---------------------------------------------------------------------------- hand-built tree
def _hand_tree():
    """root 0 -> {1, 2, 3}; 1 -> {4, 5}; 2 -> {6}. Node 5 connects (path 0-1-5); 4 is a dead end."""
    a = 4
    tree = Tree(a)
    tree.add_nodes(np.array([[0.0, 0.0, 0.0]]), 0, 0.0, 0.0, -1, -1)
    tree.add_nodes(
        np.array([[1.0, 0, 0], [1.0, 1, 0.5], [-1.0, 0, 0]]), [1, 1, -1], 0.1, 1.0, 0, [0, 1, 2]
    )
    tree.add_nodes(np.array([[2.0, 0, 0], [2.0, -1, -0.5]]), 1, [0.0, -0.3], 2.0, 1, [0, 3])
    tree.add_nodes(np.array([[1.5, 2.0, 1.0]]), 1, 0.2, 2.0, 2, [1])
    tree.children[0, :3] = [1, 2, 3]
    tree.children[1, [0, 3]] = [TRIMMED_CHILD, 5]  # 4 was trimmed (its id overwritten)
    tree.children[2, 1] = 6
    tree.status[[0, 1, 2]] = EXPLORED
    tree.status[4] = TRIMMED
    tree.status[5] = EXPLORED
    tree.edge_visits[0, :3] = [5, 2, 0]
    tree.edge_visits[1, [0, 3]] = [1, 3]
    tree.edge_visits[2, 1] = 1
    tree.connected[5] = True
    search = SimpleNamespace(
        tree=tree,
        scenario=None,
        target=np.array([9.0, 0.0, 0.0]),
        good_nodes=lambda: np.array(tree.path_to(5)),
    )
    return search


def test_good_and_bad_nodes_of_a_hand_built_tree():
    search = _hand_tree()
    split = split_nodes(search, mask_trimmed=False)
    assert split.good.tolist() == [0, 1]  # 5 is on the path but has no visited child
    assert split.bad.tolist() == [2]  # 3 was never expanded, 4 has no children, 6 unexplored
    s = samples_of_nodes(search, split.good, split.bad, 1.0, weights_version=7, mask_trimmed=False)
    assert s.value.tolist() == [1.0, 1.0, 0.0]
    np.testing.assert_allclose(s.policy[0], [5 / 7, 2 / 7, 0, 0], rtol=1e-6)
    np.testing.assert_allclose(s.policy[1], [0.25, 0, 0, 0.75], rtol=1e-6)
    np.testing.assert_allclose(s.policy.sum(axis=1), 1.0, rtol=1e-6)
    # State: parent of node 1 is the root; a root is its own parent.
    np.testing.assert_array_equal(s.parent_pose[1], search.tree.pose[0].astype(np.float32))
    np.testing.assert_array_equal(s.parent_pose[0], s.pose[0])
    assert s.gear.tolist() == [0, 1, 1] and s.weights_version.tolist() == [7, 7, 7]
    np.testing.assert_array_equal(s.target_pose, np.tile([9.0, 0, 0], (3, 1)).astype(np.float32))


def test_visits_into_a_trimmed_dead_end_are_masked_but_not_into_a_path():
    search = _hand_tree()
    counts = label_counts(search, mask_trimmed=True)
    assert counts[1].tolist() == [0, 0, 0, 3]  # the dead end 4 (action 0) is dropped
    search.tree.status[5] = TRIMMED  # a connected leaf with no room to move is trimmed too ...
    search.tree.children[1, 3] = TRIMMED_CHILD
    assert label_counts(search, mask_trimmed=True)[1].tolist() == [0, 0, 0, 3]  # ... but kept


def test_fps_balances_good_and_bad_counts_and_caps_them():
    search = _hand_tree()
    s = episode_samples(search, SampleConfig(mask_trimmed=False), np.random.default_rng(0))
    assert s.value.tolist() == [1.0, 0.0]  # min(#good=2, #bad=1) = 1 of each
    rng = np.random.default_rng(0)
    s = episode_samples(search, SampleConfig(max_per_class=1, mask_trimmed=False), rng)
    assert len(s) == 2


def test_real_search_on_an_open_scenario_yields_labelled_path_nodes(open_scenario):
    from parkzero.collision import CollisionWorld
    from parkzero.planning.mcts import (
        MCTSConfig,
        Search,
        SearchMode,
        UniformEvaluator,
        run_lockstep,
    )

    cfg = MCTSConfig(mode=SearchMode.TRAINING, max_expansions=60, num_paths=6, time_limit_s=30)
    search = Search(open_scenario, CollisionWorld(open_scenario), cfg, np.random.default_rng(1))
    run_lockstep([search], UniformEvaluator(cfg.actions.num_actions))
    assert search.candidates
    split = split_nodes(search)
    good = set(search.good_nodes().tolist())
    assert set(split.good.tolist()) <= good and not set(split.bad.tolist()) & good
    s = episode_samples(search, SampleConfig(max_per_class=4), np.random.default_rng(0))
    k = min(len(split.good), len(split.bad), 4)
    assert len(s) == 2 * k and s.value.sum() == k
    np.testing.assert_allclose(s.policy.sum(axis=1), 1.0, rtol=1e-6)
    assert (s.visit_counts.sum(axis=1) > 0).all()


# ---------------------------------------------------------------------------- SampleSet
def test_sampleset_concat_deduplicates_scenarios_and_keeps_rows(open_scenario, cluttered_scenario):
    from learning_helpers import random_samples

    a = random_samples([open_scenario], 5, seed=1)
    b = random_samples([cluttered_scenario, open_scenario], 7, seed=2)
    c = SampleSet.concat([a, b])
    assert [sc.name for sc in c.scenarios] == ["open-000", "cluttered-000"]
    assert len(c) == 12
    names = [c.scenarios[i].name for i in c.scene_index]
    assert names == [a.scenarios[i].name for i in a.scene_index] + [
        b.scenarios[i].name for i in b.scene_index
    ]
    assert c.subset(slice(5, None)).equals(
        SampleSet(c.scenarios, **{n: getattr(c, n)[5:] for n in SampleSet.ARRAYS})
    )
    relabelled = c.relabel(0.0)
    assert np.all(relabelled.policy.max(axis=1) >= 0.5) and relabelled.policy.dtype == np.float32
