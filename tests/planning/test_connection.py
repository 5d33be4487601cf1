"""The shared goal connector: its shortcuts return what checking every candidate word would."""

from __future__ import annotations

import math

import numpy as np
import pytest
from connection_reference import GoalConnectorReference

from costs_reference import path_cost
from parkzero.collision import CollisionWorld
from parkzero.planning.common import ActionSet, Connector, Direction
from parkzero.planning.connection import ROOT_ACTION, GoalConnector
from parkzero.planning.costs import CostWeights
from parkzero.planning.reeds_shepp import all_words, sample_path, word_path
from parkzero.scenario.generator import generate


def _connector(world, direction, max_words=6, max_length_m=math.inf, cls=GoalConnector):
    vehicle = world.scenario.vehicle
    actions = ActionSet()
    gear = np.sign(actions.distance_m()).astype(int)
    return cls(
        world=world,
        vehicle=vehicle,
        cost=CostWeights(),
        direction=direction,
        connector=Connector.REEDS_SHEPP,
        drive_gear=gear if direction == Direction.FORWARD else -gear,
        steer_rad=actions.steer_rad(vehicle.max_steer_rad),
        max_words=max_words,
        max_length_m=max_length_m,
    )


def _free_poses(world, rng, n):
    b = world.scenario.bounds
    out = []
    while len(out) < n:
        p = np.array([rng.uniform(b.x_min_m, b.x_max_m), rng.uniform(b.y_min_m, b.y_max_m),
                      rng.uniform(-math.pi, math.pi)])  # fmt: skip
        if not world.collides(p[None])[0]:
            out.append(p)
    return out


@pytest.mark.parametrize("direction", [Direction.FORWARD, Direction.FROM_GOAL])
def test_connect_equals_the_cheapest_of_every_candidate_checked_alone(direction):
    scenario = generate("perpendicular", "complex", "val", 3)
    world = CollisionWorld(scenario)
    conn = _connector(world, direction)
    ref = _connector(world, direction, cls=GoalConnectorReference)  # its internals, word by word
    rng = np.random.default_rng(5)
    found = 0
    poses = _free_poses(world, rng, 120)
    for pose, target in zip(poses[::2], poses[1::2], strict=True):
        action = int(rng.integers(-1, 14))  # ROOT_ACTION or an arriving action
        shot = conn.connect(pose, action, target)
        start, goal = (pose, target) if direction == Direction.FORWARD else (target, pose)
        words = ref.words(start, goal, ref.radius_m)
        ranked = sorted((conn.base_cost(w, action), i) for i, w in enumerate(words))[:6]
        alone = [ref._check([(0, start, word_path(words[i], ref.radius_m), c)]) for c, i in ranked]
        alone = [a[0][1] if a else None for a in alone]
        costs = [s.cost for s in alone if s is not None]
        if shot is None:
            assert not costs
            continue
        found += 1
        assert shot.cost == pytest.approx(min(costs))
        # Driving order from the start to the goal of the shot; collision-free by fcl itself.
        np.testing.assert_allclose(shot.path[0, :3], start, atol=1e-9)
        np.testing.assert_allclose(shot.path[-1, :2], goal[:2], atol=1e-6)
        assert not world.collides_fcl(shot.path[:, :3]).any()
        assert set(np.unique(shot.path[:, 3])) <= {-1.0, 1.0}
    assert found >= 10  # the property was exercised on real shots, not only on misses


def test_budget_and_length_limit_exclude_words():
    scenario = generate("diagonal", "normal", "val", 0)
    world = CollisionWorld(scenario)
    pose, target = scenario.goal.as_array(), scenario.start.as_array()
    free = _connector(world, Direction.FROM_GOAL).connect(pose, ROOT_ACTION, target)
    assert free is not None
    assert _connector(world, Direction.FROM_GOAL).connect(pose, ROOT_ACTION, target, 1e-3) is None
    short = _connector(world, Direction.FROM_GOAL, max_length_m=0.5)
    assert short.connect(pose, ROOT_ACTION, target) is None


@pytest.mark.parametrize("direction", [Direction.FORWARD, Direction.FROM_GOAL])
def test_nodes_beyond_the_length_limit_skip_the_words_and_lose_no_shot(direction):
    """No word is shorter than the straight line: from farther than max_length_m none qualifies,
    so the connector does not enumerate them; with the limit, every shot is the one an unlimited
    connector finds among the words within it."""
    scenario = generate("perpendicular", "complex", "val", 3)
    world = CollisionWorld(scenario)
    rng = np.random.default_rng(3)
    poses = np.array(_free_poses(world, rng, 81))
    target, poses = poses[0], poses[1:]
    distance = np.hypot(*(poses[:, :2] - target[:2]).T)
    limit = float(np.median(distance))  # half the nodes beyond it
    limited = _connector(world, direction, max_words=3, max_length_m=limit)
    reference = _connector(
        world, direction, max_words=3, max_length_m=limit, cls=GoalConnectorReference
    )
    actions = rng.integers(-1, 14, size=len(poses)).tolist()
    shots = limited.connect_many(poses, actions, target)
    assert all(s is None for s, d in zip(shots, distance, strict=True) if d > limit)
    # what the skipped nodes would have had: not one word within the limit
    for pose in poses[distance > limit]:
        start, goal = (pose, target) if direction == Direction.FORWARD else (target, pose)
        assert min(w[2] for w in all_words(start, goal, reference.radius_m)) > limit
    for shot, expected in zip(shots, reference.connect_many(poses, actions, target), strict=True):
        assert (shot is None) == (expected is None)
        if shot is not None:
            assert shot.cost == expected.cost and np.array_equal(shot.path, expected.path)
    assert any(s is not None for s in shots)


@pytest.mark.parametrize("direction", [Direction.FORWARD, Direction.FROM_GOAL])
def test_connect_many_equals_connect_node_by_node(direction):
    scenario = generate("perpendicular", "complex", "val", 3)
    world = CollisionWorld(scenario)
    conn = _connector(world, direction, max_words=3)
    rng = np.random.default_rng(11)
    poses = np.array(_free_poses(world, rng, 61))
    target, poses = poses[0], poses[1:]
    actions = rng.integers(-1, 14, size=len(poses)).tolist()
    together = conn.connect_many(poses, actions, target)
    alone = [conn.connect(p, a, target) for p, a in zip(poses, actions, strict=True)]
    assert sum(s is not None for s in alone) >= 3  # real shots, not only misses
    for a, b in zip(alone, together, strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            assert a.cost == b.cost and np.array_equal(a.path, b.path)


def test_base_cost_is_the_cost_of_the_sampled_word_at_full_clearance():
    """The ranking key, computed from a word's segment tuple, equals C_path of the word's driven
    poses (no safety term), including the start's straight wheels and every gear/steer change."""
    scenario = generate("perpendicular", "normal", "val", 0)
    conn = _connector(CollisionWorld(scenario), Direction.FROM_GOAL)
    vehicle, weights = scenario.vehicle, CostWeights()
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(25):
        start = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        goal = np.array([rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-math.pi, math.pi)])
        radius = vehicle.min_turning_radius_m
        for word in all_words(start, goal, radius):
            sampled = sample_path(start, word_path(word, radius), 0.05)
            path = np.column_stack([sampled.poses, sampled.gears.astype(float)])
            ref = path_cost(path, lambda p: np.full(len(p), 10.0), vehicle.wheelbase_m, weights)
            # Chords of the 5 cm samples make the reference a hair short on arcs.
            assert conn.base_cost(word, ROOT_ACTION) == pytest.approx(
                ref.efficiency + ref.comfort, rel=1e-4
            )
            checked += 1
    assert checked > 100


@pytest.mark.parametrize("direction", [Direction.FORWARD, Direction.FROM_GOAL])
def test_core_shots_and_ranking_equal_the_numpy_reference_bit_for_bit(direction):
    scenario = generate("parallel", "extreme", "val", 1, layout="lot")
    world = CollisionWorld(scenario)
    conn = _connector(world, direction)
    ref = _connector(world, direction, cls=GoalConnectorReference)
    rng = np.random.default_rng(8)
    poses = _free_poses(world, rng, 60)
    found = 0
    for pose, target in zip(poses[::2], poses[1::2], strict=True):
        action = int(rng.integers(-1, 14))
        for word in all_words(pose, target, ref.radius_m):
            assert conn.base_cost(word, action) == ref.base_cost(word, action)
        shot, expected = conn.connect(pose, action, target), ref.connect(pose, action, target)
        assert (shot is None) == (expected is None)
        if shot is not None:
            found += 1
            assert shot.cost == expected.cost and np.array_equal(shot.path, expected.path)
    assert found >= 3


def test_malformed_input_is_refused_with_the_argument_named():
    scenario = generate("perpendicular", "normal", "val", 0)
    world = CollisionWorld(scenario)
    conn = _connector(world, Direction.FROM_GOAL)
    goal, start = scenario.goal.as_array(), scenario.start.as_array()
    with pytest.raises(ValueError, match="pose"):
        conn.connect(np.array([0.0, np.nan, 0.0]), ROOT_ACTION, start)
    with pytest.raises(ValueError, match="target"):
        conn.connect(goal, ROOT_ACTION, np.zeros(2))
    with pytest.raises(ValueError, match="node_action"):
        conn.connect(goal, 14, start)
    with pytest.raises(ValueError, match="drive_gear"):
        _connector(world, Direction.FROM_GOAL).__class__(
            world=world, vehicle=scenario.vehicle, cost=CostWeights(),
            direction=Direction.FROM_GOAL, connector=Connector.REEDS_SHEPP,
            drive_gear=np.zeros(14), steer_rad=np.zeros(14), max_words=6,
        )  # fmt: skip
