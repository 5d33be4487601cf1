"""MCTS unit properties on hand-built trees, and whole searches on small scenarios."""

import math
import time

import numpy as np
import pytest
from mcts_reference import LoopSearch

from parkzero.collision import CollisionWorld
from parkzero.planning.common import ActionSet, Direction
from parkzero.planning.mcts import (
    EXPLORED,
    ROOT,
    TRIMMED,
    UNEXPLORED,
    MCTSConfig,
    NodeBatch,
    Search,
    UniformEvaluator,
    plan,
    run_lockstep,
)
from parkzero.planning.mcts.config import FirstPlayUrgency
from parkzero.planning.mcts.search import batch_of
from parkzero.planning.mcts.tree import TRIMMED_CHILD, Tree
from parkzero.planning.paths import check_path
from parkzero.scenario import scenario_from_dict

VEHICLE = {
    "wheelbase_m": 2.8,
    "front_overhang_m": 0.96,
    "rear_overhang_m": 0.929,
    "width_m": 1.942,
    "max_steer_rad": 0.75,
}


def _scenario(obstacles=(), start=(-6.0, 4.0, 0.0), goal=(0.0, -3.5, math.pi / 2), name="bay"):
    return scenario_from_dict(
        {
            "format": "parkzero.scenario/1",
            "name": name,
            "vehicle": VEHICLE,
            "start": dict(zip(("x_m", "y_m", "yaw_rad"), start, strict=True)),
            "goal": dict(zip(("x_m", "y_m", "yaw_rad"), goal, strict=True)),
            "bounds": {"x_min_m": -15.0, "x_max_m": 15.0, "y_min_m": -9.0, "y_max_m": 10.0},
            "obstacles": list(obstacles),
        }
    )


BAY = [
    {"kind": "vehicle", "polygon": [[-3.6, -6], [-1.6, -6], [-1.6, -1.3], [-3.6, -1.3]]},
    {"kind": "vehicle", "polygon": [[1.6, -6], [3.6, -6], [3.6, -1.3], [1.6, -1.3]]},
    {"kind": "wall", "polygon": [[-15, 8], [15, 8], [15, 8.3], [-15, 8.3]]},
]


@pytest.fixture(scope="module")
def bay():
    s = _scenario(BAY)
    return s, CollisionWorld(s)


def _search(bay, **kw):
    scenario, world = bay
    cfg = MCTSConfig(actions=ActionSet(num_steer=3, step_m=1.0), **kw)
    return Search(scenario, world, cfg, np.random.default_rng(0))


def _select(search):
    """The leaf the search's next selection reaches (the core's PUCT with the search's settings)."""
    cfg = search.config
    return search.tree.select(
        cfg.c_puct, cfg.fpu == FirstPlayUrgency.PARENT, cfg.virtual_loss_value
    )


def _hand_tree(search, num_children=3):
    """Root EXPLORED with `num_children` UNEXPLORED children on actions 0..n-1, others trimmed."""
    tree = search.tree
    a = tree.num_actions
    ids = tree.add_nodes(np.zeros((num_children, 3)), 1, 0.0, 0.0, ROOT, np.arange(num_children))
    tree.children[ROOT] = TRIMMED_CHILD
    tree.children[ROOT, :num_children] = ids
    tree.status[ROOT] = EXPLORED
    tree.prior[ROOT] = 0.0
    tree.prior[ROOT, :num_children] = 1.0 / num_children
    assert a > num_children
    return ids


def test_puct_prefers_high_q_then_explores_unvisited(bay):
    s = _search(bay, fpu="zero")
    ids = _hand_tree(s)
    t = s.tree
    t.visits[ROOT] = 10
    t.edge_visits[ROOT, :3] = [5, 5, 0]
    t.q[ROOT, :3] = [0.9, 0.1, 0.0]
    # eq. (4): Q + c P sqrt((N+1)/(n+1)): 0.9+1.25/3*sqrt(11/6) = 1.464 vs unvisited 0+1.25/3*sqrt(11) = 1.382
    assert _select(s) == ids[0]
    t.q[ROOT, 0] = 0.5  # now 1.064 < 1.382: the unvisited action wins
    assert _select(s) == ids[2]


def test_puct_follows_priors_when_nothing_visited(bay):
    s = _search(bay, fpu="zero")
    ids = _hand_tree(s)
    s.tree.prior[ROOT, :3] = [0.2, 0.7, 0.1]
    assert _select(s) == ids[1]


def test_trimmed_child_shares_its_prior_evenly_and_is_never_selected(bay):
    s = _search(bay)
    ids = _hand_tree(s)
    s.tree.prior[ROOT, :3] = [0.6, 0.3, 0.1]
    s.tree.trim(int(ids[0]))
    assert s.tree.status[ids[0]] == TRIMMED
    assert s.tree.prior[ROOT, 0] == 0.0
    assert s.tree.prior[ROOT, 1] == pytest.approx(0.3 + 0.3)
    assert s.tree.prior[ROOT, 2] == pytest.approx(0.1 + 0.3)
    assert s.tree.prior[ROOT].sum() == pytest.approx(1.0)
    for _ in range(5):
        assert _select(s) != ids[0]


def test_set_priors_redistributes_trimmed_actions(bay):
    s = _search(bay)
    _hand_tree(s, num_children=2)
    a = s.tree.num_actions
    network = np.full(a, 1.0 / a)
    s.tree.set_priors(ROOT, network)
    living = s.tree.prior[ROOT, :2]
    assert np.allclose(living, 0.5) and s.tree.prior[ROOT, 2:].sum() == 0.0


def test_all_children_trimmed_propagates_to_ancestors(bay):
    s = _search(bay)
    ids = _hand_tree(s, num_children=1)
    t = s.tree
    grand = t.add_nodes(np.zeros((2, 3)), 1, 0.0, 0.0, int(ids[0]), np.array([0, 1]))
    t.children[ids[0]] = TRIMMED_CHILD
    t.children[ids[0], :2] = grand
    t.status[ids[0]] = EXPLORED
    t.prior[ids[0], :2] = 0.5
    s.tree.trim(int(grand[0]))
    assert t.status[ids[0]] == EXPLORED and t.prior[ids[0], 1] == pytest.approx(1.0)
    s.tree.trim(int(grand[1]))
    # The only child's children are all gone: it dies, and the root with it.
    assert t.status[ids[0]] == TRIMMED and t.status[ROOT] == TRIMMED
    assert s.done() and s.stop_reason == "exhausted"


def test_backpropagation_alg1_chain_and_max_rule(bay):
    s = _search(bay)
    t = s.tree
    # root -> a (action 0) -> b (action 1) -> c (action 2)
    a = t.add_nodes(np.zeros((1, 3)), 1, 0.0, 0.0, ROOT, np.array([0]))[0]
    b = t.add_nodes(np.zeros((1, 3)), 1, 0.0, 0.0, a, np.array([1]))[0]
    c = t.add_nodes(np.zeros((1, 3)), 1, 0.0, 0.0, b, np.array([2]))[0]
    s.tree.backpropagate(int(c), 0.2)
    assert t.value[c] == 0.2
    assert t.q[b, 2] == 0.2 and t.q[a, 1] == 0.2 and t.q[ROOT, 0] == 0.2
    assert t.edge_visits[b, 2] == t.edge_visits[a, 1] == t.edge_visits[ROOT, 0] == 1
    assert t.visits[b] == t.visits[a] == t.visits[ROOT] == 1
    # b is connected with a stored value 0.8: values passing through b are lifted to 0.8 above it.
    t.connected[b] = True
    t.value[b] = 0.8
    s.tree.backpropagate(int(c), -0.4)
    assert t.q[b, 2] == pytest.approx((0.2 - 0.4) / 2)  # below b: the plain value
    assert t.q[a, 1] == pytest.approx((0.2 + 0.8) / 2)  # at and above b: max(V, V(b))
    assert t.q[ROOT, 0] == pytest.approx((0.2 + 0.8) / 2)
    # A better value than b's passes unchanged.
    s.tree.backpropagate(int(c), 0.95)
    assert t.q[a, 1] == pytest.approx((0.2 + 0.8 + 0.95) / 3)


def test_tree_grows_by_doubling_and_keeps_data():
    t = Tree(num_actions=2, capacity=2)
    t.add_nodes(np.zeros((1, 3)), 0, 0.0, 0.0, -1, -1)
    for i in range(20):
        t.add_nodes(np.full((1, 3), float(i)), 1, 0.1, float(i), i, np.array([0]))
    assert t.size == 21 and t.capacity >= 21
    assert t.cost[20] == 19.0 and t.parent[20] == 19 and t.path_to(20) == list(range(21))


@pytest.mark.parametrize("direction", [Direction.FORWARD, Direction.FROM_GOAL])
def test_found_paths_are_valid_in_driving_order(bay, direction):
    scenario, world = bay
    # 1 m steps: untrained forward search needs fewer expansions; validity is what is tested here.
    cfg = MCTSConfig(
        actions=ActionSet(step_m=1.0), direction=direction, max_expansions=6000, time_limit_s=60
    )
    result = plan(scenario, world, cfg, UniformEvaluator(cfg.actions.num_actions))
    assert result.found, result.stop_reason
    check = check_path(
        result.path, world, scenario.vehicle, scenario.start.as_array(), scenario.goal.as_array()
    )
    assert check.ok, check.problems
    assert result.cost.total == pytest.approx(result.improvements[-1][1])
    assert result.time_to_first_s <= result.planning_time_s


def test_same_seed_same_path_in_training_mode(bay):
    scenario, world = bay
    cfg = MCTSConfig(
        mode="training", direction=Direction.FROM_GOAL, max_expansions=300, num_paths=3
    )
    paths = [
        plan(
            scenario,
            world,
            cfg,
            UniformEvaluator(cfg.actions.num_actions),
            np.random.default_rng(7),
        ).path
        for _ in range(2)
    ]
    assert paths[0].shape == paths[1].shape and np.array_equal(paths[0], paths[1])


def test_enclosed_goal_is_not_found_within_budget():
    ring = [
        {
            "kind": "wall",
            "polygon": [
                [-4, -8],
                [4, -8],
                [4, 1],
                [3.7, 1],
                [3.7, -7.7],
                [-3.7, -7.7],
                [-3.7, 1],
                [-4, 1],
            ],
        },
        {"kind": "wall", "polygon": [[-4, 1], [4, 1], [4, 1.3], [-4, 1.3]]},
    ]
    scenario = _scenario(ring, start=(-8.0, 5.0, 0.0), goal=(0.0, -5.0, math.pi / 2), name="ring")
    world = CollisionWorld(scenario)
    cfg = MCTSConfig(max_expansions=300)
    result = plan(scenario, world, cfg, UniformEvaluator(cfg.actions.num_actions))
    assert not result.found and result.stop_reason in ("max_expansions", "exhausted")
    assert result.expansions <= 300


class _CountingEvaluator(UniformEvaluator):
    def __init__(self, num_actions):
        super().__init__(num_actions)
        self.batch_sizes = []

    def evaluate(self, batch: NodeBatch):
        self.batch_sizes.append(len(batch))
        assert len(batch.scenes) >= 1 and batch.pose.shape == (len(batch), 3)
        return super().evaluate(batch)


def test_lockstep_batches_leaves_of_many_searches(bay):
    scenario, world = bay
    cfg = MCTSConfig(
        mode="training", direction=Direction.FROM_GOAL, max_expansions=40, num_paths=1000
    )
    searches = [Search(scenario, world, cfg, np.random.default_rng(i)) for i in range(4)]
    ev = _CountingEvaluator(cfg.actions.num_actions)
    run_lockstep(searches, ev)
    assert max(ev.batch_sizes) == 4
    assert all(s.done() for s in searches)
    assert all(s.tree.status[ROOT] in (EXPLORED, TRIMMED) for s in searches)
    assert sum(ev.batch_sizes) == sum(s.simulations for s in searches)


def test_a_batch_of_many_searches_gives_each_item_its_own_search_scene_and_node(bay):
    # Items interleaved from three searches on two scenes (two searches share one scene): each
    # row is its own search's node, scene and target, whatever the order of the items.
    scenario, world = bay
    other = _scenario(BAY[:1], start=(-5.0, 3.0, 0.2), name="other")
    forward = MCTSConfig(mode="training", direction=Direction.FORWARD, max_expansions=6)
    from_goal = MCTSConfig(mode="training", direction=Direction.FROM_GOAL, max_expansions=6)
    searches = [
        Search(scenario, world, forward, np.random.default_rng(0)),
        Search(other, CollisionWorld(other), from_goal, np.random.default_rng(1)),
        Search(scenario, world, from_goal, np.random.default_rng(2)),
    ]
    run_lockstep(searches, UniformEvaluator(forward.actions.num_actions))
    assert all(s.tree.size > 3 for s in searches)
    items = [(searches[i], node) for i, node in [(2, 1), (0, 3), (1, 2), (2, 0), (0, 1), (1, 3)]]
    batch = batch_of(items)
    assert len(batch) == len(items) and len(batch.scenes) == 2
    for b, (search, node) in enumerate(items):
        assert batch.scenes[batch.scene_index[b]] is search.scenario
        np.testing.assert_array_equal(batch.target_pose[b], search.target)
        np.testing.assert_array_equal(batch.pose[b], search.tree.pose[node])
        parent = node if node == ROOT else search.tree.parent[node]  # a root is its own parent
        np.testing.assert_array_equal(batch.parent_pose[b], search.tree.pose[parent])


class _PreferringEvaluator(UniformEvaluator):
    """Priors that rank the actions in a fixed order (action a gets weight num_actions - a)."""

    def evaluate(self, batch: NodeBatch):
        ev = super().evaluate(batch)
        w = np.arange(self.num_actions, 0, -1, dtype=float)
        ev.priors[:] = w / w.sum()
        return ev


class _RecordingEvaluator(_PreferringEvaluator):
    """Ranked priors; keeps every batch's poses."""

    def __init__(self, num_actions):
        super().__init__(num_actions)
        self.batches = []

    def evaluate(self, batch: NodeBatch):
        self.batches.append(np.array(batch.pose))
        return super().evaluate(batch)


def _counting_shots(search):
    """Wrap the connector of a LoopSearch (the Python loop the core's equals decision for decision,
    test_core_search.py): returns the list of (pose, action) each shot was asked for."""
    calls = []
    inner = search.connector.connect_many

    def connect_many(poses, actions, target, *args):
        calls.extend((tuple(np.round(p, 9)), a) for p, a in zip(poses, actions, strict=True))
        return inner(poses, actions, target, *args)

    search.connector.connect_many = connect_many
    return calls


def _loop_search(bay, **kw):
    scenario, world = bay
    cfg = MCTSConfig(actions=ActionSet(num_steer=3, step_m=1.0), **kw)
    return LoopSearch(scenario, world, cfg, np.random.default_rng(0))


def test_child_connections_test_the_most_probable_children_once(bay):
    search = _loop_search(
        bay,
        direction=Direction.FROM_GOAL,
        connect_children=2,
        num_paths=10**6,
        max_expansions=30,
    )
    calls = _counting_shots(search)
    evaluator = _PreferringEvaluator(search.num_actions)
    search.step(evaluator)  # the root: its own shot, then its two most probable living children
    tree = search.tree
    living = tree.living_actions(ROOT)
    assert len(calls) == 1 + min(2, len(living))
    assert [a for _, a in calls[1:]] == sorted(living.tolist())[:2]  # low action = probable here
    while not search.done():
        search.step(evaluator)
    # No node's connection is tested twice, whether as a child or when selected.
    assert len(calls) == len(set(calls))
    scenario, world = bay
    for c in search.candidates:
        assert tree.connected[c.node]
        check = check_path(
            c.path, world, scenario.vehicle, scenario.start.as_array(), scenario.goal.as_array()
        )
        assert check.ok, check.problems


def _selections(k, max_expansions):
    """The leaves a search evaluates (one a round: a selected leaf that lives), and its first
    path's expansion count, with connect_children=k."""
    scenario = _scenario(BAY, start=(-9.0, 6.0, math.pi), name="bay-far")
    world = CollisionWorld(scenario)
    cfg = MCTSConfig(
        actions=ActionSet(num_steer=3, step_m=1.0),
        direction=Direction.FROM_GOAL,
        connect_children=k,
        max_expansions=max_expansions,
        num_paths=10**6,
        # Pruning bounds by the paths found, so a path found sooner changes what it prunes.
        prune_dominated=False,
    )
    search = Search(scenario, world, cfg, np.random.default_rng(0))
    evaluator = _RecordingEvaluator(search.num_actions)
    first = None
    while not search.done():
        search.step(evaluator)
        if first is None and search.best is not None:
            first = search.expansions
    return [b.tolist() for b in evaluator.batches], first, search


def test_child_connections_change_no_selection_and_only_find_paths_sooner():
    # Testing a child does not touch the tree's statistics (it is backed up only once selected),
    # so the search makes the same selections and a path can only turn up earlier.
    plain, first_plain, _ = _selections(0, 200)
    eager, first_eager, search = _selections(3, 200)
    assert eager == plain
    assert first_plain is not None and first_eager <= first_plain
    # Some paths were found through children that were never expanded.
    assert any(search.tree.status[c.node] == UNEXPLORED for c in search.candidates)


def test_connect_children_must_be_a_non_negative_integer():
    with pytest.raises(ValueError, match="connect_children"):
        MCTSConfig(connect_children=-1)
    with pytest.raises(ValueError, match="connect_children"):
        MCTSConfig(connect_children=1.5)


def test_the_last_iteration_of_the_budget_still_tests_the_children(bay):
    search = _loop_search(bay, direction=Direction.FROM_GOAL, connect_children=2, max_expansions=1)
    calls = _counting_shots(search)
    search.step(_PreferringEvaluator(search.num_actions))
    # The root's own shot finds nothing here, so the budget is what stops the search.
    assert search.done() and search.stop_reason == "max_expansions"
    assert len(calls) == 1 + min(2, len(search.tree.living_actions(ROOT)))


# ---------------------------------------------------------------------------- batched leaves


def test_virtual_loss_sends_the_next_selection_elsewhere(bay):
    search = _search(bay)
    ids = _hand_tree(search)
    assert _select(search) == ids[0]  # equal priors, nothing visited: the first
    search.tree.add_virtual_loss(int(ids[0]), 1)
    assert search.tree.virtual_visits[ROOT, 0] == 1 and search.tree.in_flight[ids[0]]
    assert _select(search) in ids[1:]
    search.tree.add_virtual_loss(int(ids[0]), -1)
    assert not search.tree.in_flight[ids[0]]
    assert not search.tree.virtual_visits.any() and _select(search) == ids[0]


def test_batched_search_evaluates_distinct_leaves_and_keeps_the_statistics_whole(bay):
    scenario, world = bay
    cfg = MCTSConfig(
        actions=ActionSet(num_steer=3, step_m=1.0),
        direction=Direction.FROM_GOAL,
        leaf_batch=4,
        num_paths=10**6,
        max_expansions=80,
    )
    search = Search(scenario, world, cfg, np.random.default_rng(0))
    evaluator = _RecordingEvaluator(search.num_actions)
    while not search.done():
        search.step(evaluator)
        tree = search.tree
        assert not tree.virtual_visits.any() and not tree.in_flight.any()
        explored = np.flatnonzero(tree.status[: tree.size] == EXPLORED)
        # every leaf that was expanded got its priors: no waiting leaf is left behind
        assert np.allclose(tree.prior[explored].sum(axis=1), 1.0)
    sizes = [len(b) for b in evaluator.batches]
    assert max(sizes) > 1 and all(s <= 4 for s in sizes)
    assert len(evaluator.batches) < search.expansions  # fewer calls than iterations
    assert sum(sizes) == search.simulations
    for poses in evaluator.batches:  # a batch never holds one leaf twice
        assert len(np.unique(np.round(poses, 9), axis=0)) == len(poses)
    tree = search.tree
    # One visit per evaluated leaf but the root, and per pruned one (valued without the network).
    backups = search.simulations + search.pruned - 1
    assert tree.visits[ROOT] == tree.edge_visits[ROOT].sum() == backups
    assert search.candidates
    for c in search.candidates:
        check = check_path(
            c.path, world, scenario.vehicle, scenario.start.as_array(), scenario.goal.as_array()
        )
        assert check.ok, check.problems


def test_a_batched_search_stops_at_the_target_without_evaluating_what_it_no_longer_needs(bay):
    scenario, world = bay
    base = dict(actions=ActionSet(num_steer=3, step_m=1.0), direction=Direction.FROM_GOAL)
    first = plan(scenario, world, MCTSConfig(**base), UniformEvaluator(6))
    assert first.found
    cfg = MCTSConfig(**base, leaf_batch=8, target_cost=first.cost.total * 1.5)
    evaluator = _RecordingEvaluator(cfg.actions.num_actions)
    result = plan(scenario, world, cfg, evaluator)
    assert result.found and result.cost.total <= cfg.target_cost
    assert result.stop_reason == "target_cost"
    assert sum(len(b) for b in evaluator.batches) <= result.expansions


def test_leaf_batch_must_be_a_positive_integer():
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ValueError, match="leaf_batch"):
            MCTSConfig(leaf_batch=bad)
    with pytest.raises(ValueError, match="virtual_loss_value"):
        MCTSConfig(virtual_loss_value=-3.0)


def _same_search(a, b):
    """Two searches made the same decisions: the same tree, statistics, paths and stop."""
    assert (a.expansions, a.simulations, a.stop_reason) == (
        b.expansions,
        b.simulations,
        b.stop_reason,
    )
    assert a.tree.size == b.tree.size
    n = a.tree.size
    for name in ("pose", "status", "visits", "value", "prior", "edge_visits", "q", "children"):
        np.testing.assert_array_equal(getattr(a.tree, name)[:n], getattr(b.tree, name)[:n], name)
    assert [(c.node, c.cost) for c in a.candidates] == [(c.node, c.cost) for c in b.candidates]
    assert [(c, e) for _, c, e in a.improvements] == [(c, e) for _, c, e in b.improvements]


@pytest.mark.parametrize("leaf_batch", [1, 8])
def test_a_planning_search_runs_in_the_core_as_round_by_round(bay, leaf_batch):
    """Search.run with a core evaluator loops in the core: the same rounds as run_lockstep's."""
    scenario, world = bay
    cfg = MCTSConfig(
        direction=Direction.FROM_GOAL, max_expansions=400, num_paths=10**6, leaf_batch=leaf_batch
    )
    ev = UniformEvaluator(cfg.actions.num_actions, value=0.3)
    assert ev.core_leaves(scenario, np.zeros(3)) is not None
    in_core, by_rounds = Search(scenario, world, cfg), Search(scenario, world, cfg)
    in_core.run(ev)
    run_lockstep([by_rounds], ev)
    assert len(in_core.candidates) >= 3 and in_core.expansions >= 20, in_core.stop_reason
    _same_search(in_core, by_rounds)


def test_an_evaluator_of_its_own_and_self_play_run_round_by_round(bay):
    scenario, world = bay
    cfg = MCTSConfig(direction=Direction.FROM_GOAL, max_expansions=30, num_paths=50)
    ev = _CountingEvaluator(cfg.actions.num_actions)  # its own evaluate: no core form
    assert ev.core_leaves(scenario, np.zeros(3)) is None
    search = Search(scenario, world, cfg)
    search.run(ev)
    assert sum(ev.batch_sizes) == search.simulations >= 10
    training = MCTSConfig(mode="training", max_expansions=20, num_paths=50)
    ev = _CountingEvaluator(training.actions.num_actions)
    search = Search(scenario, world, training)
    search.run(ev)
    assert sum(ev.batch_sizes) == search.simulations >= 20


def test_the_core_loop_refuses_self_play_and_another_action_set_by_name(bay):
    from parkzero import _core

    scenario, world = bay
    training = Search(scenario, world, MCTSConfig(mode="training", max_expansions=5))
    leaves = _core.LeafEvaluator.uniform(training.num_actions, 0.5)
    with pytest.raises(ValueError, match="planning mode"):
        training.core.run(world.core, leaves)
    planning = Search(scenario, world, MCTSConfig(max_expansions=5))
    with pytest.raises(ValueError, match="over 3 actions, the tree has 14"):
        planning.core.run(world.core, _core.LeafEvaluator.uniform(3, 0.5))
    with pytest.raises(ValueError, match="num_actions must be >= 1"):
        _core.LeafEvaluator.uniform(0, 0.5)
    with pytest.raises(ValueError, match="value must be finite"):
        _core.LeafEvaluator.uniform(14, float("nan"))


def test_the_clock_counts_the_set_up_before_the_core_search(monkeypatch):
    # Hybrid A*'s time includes its grid heuristic; MCTS's includes its route grid, connector
    # and expander, built before the core's search starts: a set-up made 50 ms slower shows in
    # the search's elapsed time and in its path's time, and counts against its limit.
    import parkzero.planning.mcts.search as search_module

    scenario = _scenario(BAY)
    world = CollisionWorld(scenario)
    real = search_module.route_grid

    def slow_route_grid(*args, **kwargs):
        time.sleep(0.05)
        return real(*args, **kwargs)

    monkeypatch.setattr(search_module, "route_grid", slow_route_grid)
    search = Search(scenario, world, MCTSConfig())
    assert search.elapsed_s() >= 0.05
    result = plan(scenario, world, MCTSConfig(), UniformEvaluator(MCTSConfig().actions.num_actions))
    assert result.found and result.time_to_first_s >= 0.05 and result.planning_time_s >= 0.05
    late = plan(
        scenario,
        world,
        MCTSConfig(time_limit_s=0.04),
        UniformEvaluator(MCTSConfig().actions.num_actions),
    )
    assert late.stop_reason == "time_limit" and late.expansions <= 1


def test_a_negative_set_up_time_is_refused():
    from parkzero import _core
    from parkzero.planning.mcts.search import SearchParts

    scenario, cfg = _scenario(BAY), MCTSConfig()
    world = CollisionWorld(scenario)
    parts = SearchParts.of(scenario, world, cfg)
    with pytest.raises(ValueError, match="setup_s"):
        _core.MctsSearch(
            expander=parts.expander(cfg, world),
            connector=parts.connector.core,
            root_pose=tuple(parts.root_pose),
            target=tuple(parts.target),
            planning=True,
            c_puct=1.0,
            fpu_parent=True,
            virtual_loss_value=-1.0,
            leaf_batch=1,
            connect_children=0,
            num_paths=1,
            target_cost=None,
            max_expansions=10,
            time_limit_s=1.0,
            value_weight=1.0,
            cost_scale=150.0,
            forward=parts.connector.forward,
            wheelbase_m=2.8,
            weights=(1.0, 1.5, 4.0, 1.0, 4.0, 0.3),
            steer_change_eps_rad=1e-3,
            setup_s=-1.0,
        )


def test_the_scene_free_parts_are_built_once_per_config_and_read_only():
    # The action arrays and the goal connector depend on the config and the vehicle alone: every
    # search on them shares one copy (its set-up counts in its planning time), which no search
    # can change; another config gets its own, and plans on either are unchanged by the sharing.
    from dataclasses import replace

    from parkzero.planning.mcts.search import SearchParts

    cfg = MCTSConfig()
    one, other = _scenario(BAY), _scenario(BAY[:2], name="other bay")
    a = SearchParts.of(one, CollisionWorld(one), cfg)
    b = SearchParts.of(other, CollisionWorld(other), cfg)
    assert a.action_steer is b.action_steer and a.action_curvature is b.action_curvature
    assert a.connector.core is b.connector.core and a.connector.world is not b.connector.world
    for arr in (a.action_steer, a.action_distance, a.action_curvature, a.action_gear):
        assert not arr.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        a.action_steer[0] = 0.0
    fewer_words = replace(cfg, max_connect_words=cfg.max_connect_words - 1)
    c = SearchParts.of(one, CollisionWorld(one), fewer_words)
    assert c.connector.core is not a.connector.core and c.action_steer is a.action_steer
    evaluator = UniformEvaluator(cfg.actions.num_actions)
    first = plan(one, CollisionWorld(one), cfg, evaluator)
    again = plan(one, CollisionWorld(one), cfg, evaluator)
    assert first.found and again.found
    assert first.expansions == again.expansions and np.array_equal(first.path, again.path)
