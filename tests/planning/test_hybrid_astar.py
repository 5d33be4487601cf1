"""Hybrid A*: valid, deterministic paths; honest failure; both directions; one cost; validation."""

from __future__ import annotations

import math
from dataclasses import replace

import hybrid_astar_reference
import numpy as np
import pytest
from hybrid_astar_reference import admit_children

from parkzero import _core
from parkzero.collision import CollisionWorld
from parkzero.planning.common import ActionSet, Direction, Discretisation
from parkzero.planning.costs import CostWeights, motion_cost, safety_rate
from parkzero.planning.heuristics import build_grid_heuristic, rear_axle_clearance_m
from parkzero.planning.hybrid_astar import (
    HybridAStarConfig,
    Primitives,
    plan,
    prepare,
    search_arguments,
)
from parkzero.planning.paths import check_path, cost_of
from parkzero.scenario import Bounds, Obstacle, ObstacleKind, Pose, Scenario
from parkzero.scenario.generator import generate
from parkzero.vehicle import VehicleParams, arc_samples, wrap_angle

V = VehicleParams()
GENEROUS = HybridAStarConfig(time_limit_s=20.0)


def _rect(x0, y0, x1, y1, kind=ObstacleKind.VEHICLE) -> Obstacle:
    return Obstacle(kind, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def open_lot() -> Scenario:
    return Scenario(
        "open-lot", V, Pose(0.0, 0.0, 0.0), Pose(12.0, 4.0, 0.6), Bounds(-10, 30, -10, 12), ()
    )


def perpendicular_bay(yaw_rad: float = -math.pi / 2, axle_y_m: float = -2.0) -> Scenario:
    """A 3.3 m bay between two parked cars, a wall behind; nose-in by default."""
    obstacles = (
        _rect(-4.55, -6.5, -1.65, -1.5),
        _rect(1.65, -6.5, 4.55, -1.5),
        _rect(-15.0, -7.5, 15.0, -7.0, ObstacleKind.WALL),
    )
    return Scenario(
        "perpendicular-bay", V, Pose(-8.0, 3.0, 0.0), Pose(0.0, axle_y_m, yaw_rad),
        Bounds(-15, 15, -8, 8), obstacles,
    )  # fmt: skip


def parallel_slot() -> Scenario:
    """A 7.8 m slot between two parked cars along a curb."""
    obstacles = (
        _rect(-20.0, -3.5, 20.0, -3.0, ObstacleKind.CURB),
        _rect(-9.0, -2.9, -4.3, -1.0),
        _rect(3.5, -2.9, 8.2, -1.0),
    )
    goal = Pose(-0.4 - V.centre_offset_m, -1.9, 0.0)  # footprint centred in the slot
    return Scenario(
        "parallel-slot", V, Pose(-10.0, 2.5, 0.0), goal, Bounds(-20, 20, -4, 6), obstacles
    )


def walled_goal(gap_m: float = 0.0) -> Scenario:
    """The goal inside a wall ring; gap_m > 0 opens the left wall by less than the car's width."""
    gx = 10.0 + V.centre_offset_m
    hx, hy, t = 3.5, 2.5, 0.3
    walls = [
        _rect(gx + hx, -hy - t, gx + hx + t, hy + t, ObstacleKind.WALL),
        _rect(gx - hx - t, -hy - t, gx + hx + t, -hy, ObstacleKind.WALL),
        _rect(gx - hx - t, hy, gx + hx + t, hy + t, ObstacleKind.WALL),
    ]
    if gap_m > 0:
        walls += [
            _rect(gx - hx - t, -hy, gx - hx, -gap_m / 2, ObstacleKind.WALL),
            _rect(gx - hx - t, gap_m / 2, gx - hx, hy, ObstacleKind.WALL),
        ]
    else:
        walls.append(_rect(gx - hx - t, -hy, gx - hx, hy, ObstacleKind.WALL))
    return Scenario(
        "walled-goal", V, Pose(-5.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0), Bounds(-10, 20, -8, 8),
        tuple(walls),
    )  # fmt: skip


def _assert_valid(result, scenario: Scenario, world: CollisionWorld) -> None:
    assert result.found, result.stop_reason
    assert result.planner == "hybrid_astar"
    path = result.path
    assert path.ndim == 2 and path.shape[1] == 4
    start, goal = scenario.start.as_array(), scenario.goal.as_array()
    check = check_path(path, world, scenario.vehicle, start, goal)
    assert check.ok, check.problems
    # Endpoints and curvature once more, directly.
    np.testing.assert_allclose(path[0, :2], start[:2], atol=1e-6)
    np.testing.assert_allclose(path[-1, :2], goal[:2], atol=1e-6)
    assert abs(wrap_angle(path[0, 2] - start[2])) < 1e-6
    assert abs(wrap_angle(path[-1, 2] - goal[2])) < 1e-6
    step = np.hypot(np.diff(path[:, 0]), np.diff(path[:, 1]))
    assert step.max() <= 0.1 + 1e-9
    moving = step > 1e-6
    curvature = np.abs(wrap_angle(np.diff(path[:, 2])))[moving] / step[moving]
    assert curvature.max() <= V.max_curvature_per_m * 1.02
    assert not np.any(world.collides(path[:, :3]))
    # The reported cost is C_path of the returned path, computed independently.
    expected = cost_of(path, world, scenario.vehicle, CostWeights())
    assert result.cost.total == pytest.approx(expected.total, rel=1e-12, abs=1e-12)
    assert result.cost.gear_changes == expected.gear_changes
    assert result.improvements[-1][1] == pytest.approx(result.cost.total)
    assert result.visited_poses.shape == (result.expansions, 3)


@pytest.mark.parametrize(
    "make", [open_lot, perpendicular_bay, parallel_slot], ids=["open", "bay", "parallel"]
)
@pytest.mark.parametrize("direction", list(Direction), ids=lambda d: d.value)
def test_finds_a_valid_path(make, direction):
    if make is perpendicular_bay and direction == Direction.FROM_GOAL:
        scenario = perpendicular_bay(math.pi / 2, -5.0)  # reverse-in: the car can leave nose out
    else:
        scenario = make()
    world = CollisionWorld(scenario)
    result = plan(scenario, world, HybridAStarConfig(direction=direction, time_limit_s=20.0))
    _assert_valid(result, scenario, world)
    assert result.stop_reason == "found"


def test_open_lot_straight_ahead_is_the_straight_line():
    scenario = Scenario(
        "straight", V, Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0), Bounds(-5, 20, -6, 6), ()
    )
    world = CollisionWorld(scenario)
    result = plan(scenario, world, GENEROUS)
    _assert_valid(result, scenario, world)
    assert result.length_m == pytest.approx(10.0, abs=1e-6)
    assert result.cost.total == pytest.approx(10.0, abs=1e-6)
    assert np.all(result.path[:, 3] == 1.0)


def test_heading_wrap_around():
    """Start and goal headings either side of +-pi: the path must not turn the long way."""
    scenario = Scenario(
        "wrap", V, Pose(0.0, 0.0, math.pi - 0.02), Pose(-12.0, -0.5, -math.pi + 0.05),
        Bounds(-20, 5, -6, 6), (_rect(-7.0, 1.5, -5.0, 3.5, ObstacleKind.PILLAR),),
    )  # fmt: skip
    world = CollisionWorld(scenario)
    result = plan(scenario, world, GENEROUS)
    _assert_valid(result, scenario, world)
    assert result.length_m < 13.0  # a U-turn loop would be far longer
    turned = np.abs(np.diff(np.unwrap(result.path[:, 2]))).sum()
    assert turned < 1.0


def test_same_input_same_path():
    scenario = parallel_slot()
    world = CollisionWorld(scenario)
    first = plan(scenario, world, GENEROUS)
    second = plan(scenario, CollisionWorld(scenario), GENEROUS)
    assert first.found and second.found
    assert first.expansions == second.expansions
    np.testing.assert_array_equal(first.path, second.path)
    assert first.cost.total == second.cost.total


def test_enclosed_goal_is_not_found_at_once():
    scenario = walled_goal()
    world = CollisionWorld(scenario)
    assert not world.collides(scenario.goal.as_array()[None])[0]
    result = plan(scenario, world, HybridAStarConfig(max_expansions=500, time_limit_s=5.0))
    assert not result.found
    assert result.stop_reason == "exhausted"  # the grid heuristic proves it unreachable
    assert result.path.shape == (0, 4) and result.cost is None
    assert result.planning_time_s < 5.0


@pytest.mark.parametrize(
    ("config", "reason"),
    [
        (HybridAStarConfig(max_expansions=200, time_limit_s=30.0), "max_expansions"),
        (HybridAStarConfig(time_limit_s=0.3), "time_limit"),
    ],
    ids=["expansions", "time"],
)
def test_goal_behind_a_too_narrow_gap_stops_at_the_budget(config, reason):
    """A 1.8 m gap lets the rear axle's grid through but not the 1.94 m wide car."""
    scenario = walled_goal(gap_m=1.8)
    world = CollisionWorld(scenario)
    result = plan(scenario, world, config)
    assert not result.found
    assert result.stop_reason == reason
    if reason == "max_expansions":
        assert result.expansions == 200
    else:
        assert result.planning_time_s < 0.3 + 0.5  # one expansion past the deadline at most


def test_start_in_collision_is_refused():
    s = parallel_slot()
    blocked = Scenario(s.name, V, Pose(-6.0, -2.0, 0.0), s.goal, s.bounds, s.obstacles)
    result = plan(blocked, CollisionWorld(blocked), GENEROUS)
    assert not result.found and result.stop_reason == "start_in_collision"


def test_grid_heuristic_blocks_only_what_no_free_rear_axle_can_reach():
    scenario = parallel_slot()
    grid = build_grid_heuristic(scenario, scenario.goal.as_array()[:2], 0.2)
    world = CollisionWorld(scenario)
    rng = np.random.default_rng(7)
    b = scenario.bounds
    poses = np.column_stack([
        rng.uniform(b.x_min_m, b.x_max_m, 4000),
        rng.uniform(b.y_min_m, b.y_max_m, 4000),
        rng.uniform(-math.pi, math.pi, 4000),
    ])  # fmt: skip
    free = poses[~world.collides(poses)]
    assert len(free) > 100
    # Every collision-free pose's rear axle sits on an unblocked node connected to the goal.
    assert np.all(np.isfinite(grid.lookup(free[:, :2])))
    assert not np.any(grid.blocked_yx.ravel()[grid.node_index(free[:, :2])])
    assert rear_axle_clearance_m(V) == pytest.approx(0.929)


def test_primitive_costs_are_the_shared_motion_cost(rng):
    for direction in Direction:
        config = HybridAStarConfig(direction=direction)
        prims = Primitives.build(config, V)
        a = config.actions.num_actions
        forward = direction == Direction.FORWARD
        # Body-frame samples moved to a pose equal arc_samples from that pose.
        pose = np.array([1.5, -2.0, 3.0])
        expected = arc_samples(
            np.repeat(pose[None], a, 0), prims.curvature_per_m, prims.dist_m, 0.1
        )
        got = prims.child_samples(pose)
        np.testing.assert_allclose(got[..., :2], expected[..., :2], atol=1e-12)
        np.testing.assert_allclose(wrap_angle(got[..., 2] - expected[..., 2]), 0.0, atol=1e-12)
        # Table + safety == motion_cost of the motion the car drives, for random pairs.
        prev = rng.integers(0, a, 50)
        act = rng.integers(0, a, 50)
        clear = rng.uniform(0.0, 0.5, (50, got.shape[1]))
        drive_d = prims.dist_m[act] * (1 if forward else -1)
        ref = motion_cost(
            drive_d, prims.steer_rad[act], prims.drive_gear[prev], prims.steer_rad[prev], clear,
            config.cost,
        )  # fmt: skip
        safety = safety_rate(clear, config.cost).mean(axis=1) * np.abs(drive_d)
        np.testing.assert_allclose(prims.base_cost[prev + 1, act] + safety, ref, atol=1e-12)


def test_open_list_update_keeps_the_cheapest_state_per_cell():
    # Nodes 0..2 hold cells 10 (open, g 5), 11 (closed, g 9) and 12 (open, g 1).
    cell = {10: 0, 11: 1, 12: 2}
    closed = np.array([False, True, False])
    g_node = np.array([5.0, 9.0, 1.0])
    keys = [10, 11, 12, 13, 13, 14, 10]
    g = np.array([4.0, 1.0, 2.0, 3.0, 2.5, 1.0, 4.5])
    f = g + 1.0
    f[5] = np.inf  # the grid cannot reach the target from child 5
    accept = admit_children(keys, g, f, np.inf, cell, closed, g_node)
    # 0 replaces the worse open holder of 10 (6 is worse than 0); 1 hits a closed cell; 2 is
    # worse than 12's holder; 4 beats its sibling 3 in the new cell 13; 5 is unreachable.
    assert accept == [0, 4]
    assert admit_children(keys, g, f, 4.0, cell, closed, g_node) == [4]  # f must beat the best


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"time_limit_s": -1.0}, "time_limit_s"),
        ({"time_limit_s": float("nan")}, "time_limit_s"),
        ({"max_expansions": 0}, "max_expansions"),
        ({"max_expansions": 1.5}, "max_expansions"),
        ({"heuristic_grid_m": 0.0}, "heuristic_grid_m"),
        ({"heuristic_weight": 0.5}, "heuristic_weight"),
        ({"heuristic_inflation_m": -0.1}, "heuristic_inflation_m"),
        ({"analytic_every": 0}, "analytic_every"),
        ({"analytic_near_goal_m": -1.0}, "analytic_near_goal_m"),
        ({"max_analytic_words": 0}, "max_analytic_words"),
        ({"sample_spacing_m": 0.2}, "sample_spacing_m"),
        ({"heuristic_batch": 0}, "heuristic_batch"),
        ({"direction": "sideways"}, "direction"),
        ({"connector": "bezier"}, "connector"),
        ({"actions": "7x1"}, "actions"),
    ],
)
def test_config_validation_names_field_and_value(kwargs, field):
    value = next(iter(kwargs.values()))
    with pytest.raises(ValueError, match=rf"hybrid_astar\.{field} must be") as err:
        HybridAStarConfig(**kwargs)
    assert repr(value) in str(err.value)


def test_config_accepts_enum_values_as_strings():
    config = HybridAStarConfig(direction="from_goal", connector="dubins")
    assert config.direction is Direction.FROM_GOAL
    assert config.connector.value == "dubins"
    assert HybridAStarConfig(discretisation=Discretisation(0.3, 0.05), actions=ActionSet())


generator = pytest.importorskip("parkzero.scenario.generator")


@pytest.mark.parametrize("kind", ["perpendicular", "parallel", "diagonal"])
def test_generated_val_scenarios_are_solved(kind):
    for index in range(2):
        scenario = generator.generate(kind, "normal", "val", index)
        world = CollisionWorld(scenario)
        result = plan(scenario, world, HybridAStarConfig(time_limit_s=10.0))
        _assert_valid(result, scenario, world)


TUNED = HybridAStarConfig(
    discretisation=Discretisation(xy_m=0.5, yaw_rad=0.0873, tight_factor=20), heuristic_weight=2.0
)


@pytest.mark.parametrize(
    "config",
    [
        HybridAStarConfig(max_expansions=150),
        replace(TUNED, max_expansions=150),
        HybridAStarConfig(
            max_expansions=120, direction=Direction.FORWARD, stop_at_first_connection=False
        ),
        HybridAStarConfig(max_expansions=120, actions=ActionSet(min_step_m=2.0), key_by_gear=False),
    ],
    ids=["paper", "tuned", "forward-best", "fixed-steps"],
)
@pytest.mark.parametrize(
    ("layout", "kind", "level"),
    [
        ("aisle", "parallel", "normal"),
        ("lot", "perpendicular", "normal"),
        ("lot", "diagonal", "extreme"),
    ],
)
def test_core_search_reproduces_the_numpy_reference(config, layout, kind, level):
    """Decision for decision: the compiled loop's expansions, stop, path and cost are the numpy
    loop's (an expansion budget, not the clock, ends both)."""
    scenario = generate(kind, level, "val", 1, layout=layout)
    world = CollisionWorld(scenario)
    got = plan(scenario, world, replace(config, time_limit_s=60.0))
    want = hybrid_astar_reference.plan(scenario, world, replace(config, time_limit_s=60.0))
    assert (got.found, got.expansions, got.stop_reason) == (
        want.found, want.expansions, want.stop_reason,
    )  # fmt: skip
    np.testing.assert_array_equal(got.visited_poses, want.visited_poses)
    if want.found:
        assert got.cost.total == want.cost.total
        np.testing.assert_array_equal(got.path, want.path)
        np.testing.assert_array_equal(got.lineage, want.lineage)
        assert [(c, e) for _, c, e in got.improvements] == [(c, e) for _, c, e in want.improvements]


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("base_cost", np.zeros((3, 14)), "base_cost must have shape"),
        ("local_samples", np.zeros((14, 20, 2)), "local_samples must have shape"),
        ("curvature_per_m", np.full(14, np.nan), "curvature_per_m must be finite"),
        ("root", np.zeros(2), "root must have shape"),
        ("target", [0.0, np.inf, 0.0], "target must be finite"),
        ("cells", (0.0, 628, 4, True), "xy_m must be finite and > 0"),
        ("max_expansions", 0, "max_expansions must be >= 1"),
    ],
)
def test_core_search_refuses_malformed_input_naming_it(name, value, message):
    scenario = perpendicular_bay()
    world = CollisionWorld(scenario)
    config = HybridAStarConfig()
    setup = prepare(scenario, world, config, 0.0)
    args = search_arguments(world, config, setup, 1.0)
    _core.hybrid_astar_search(**args)  # the well-formed call runs
    with pytest.raises(ValueError, match=message):
        _core.hybrid_astar_search(**{**args, name: value})
