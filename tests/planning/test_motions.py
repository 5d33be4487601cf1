"""Shortened motions: a colliding step is cut back to its free prefix, in both planners alike."""

from __future__ import annotations

import numpy as np
import pytest
from motions_reference import expand as reference_expand

from parkzero.collision import CollisionWorld
from parkzero.planning.common import ActionSet, Direction, Discretisation
from parkzero.planning.costs import CostWeights, driven_mean, motion_cost, safety_rate
from parkzero.planning.hybrid_astar import HybridAStarConfig, Primitives
from parkzero.planning.hybrid_astar import plan as hybrid_plan
from parkzero.planning.mcts import MCTSConfig, Search, UniformEvaluator
from parkzero.planning.motions import expand
from parkzero.planning.paths import check_path, cost_of, gears_from_geometry
from parkzero.scenario import Bounds, Obstacle, ObstacleKind, Pose, Scenario
from parkzero.scenario.generator import generate
from parkzero.vehicle import VehicleParams

V = VehicleParams()
# The tight-slot geometry below is built around 0.5 m moves (no whole 0.5 m move leaves the slot).
FIXED = ActionSet(step_m=0.5, min_step_m=0.5)  # every motion is the whole step (the paper's rule)
SHORTENING = ActionSet(step_m=0.5)  # colliding steps cut back to >= 0.1 m, as the default does


def _rect(x0, y0, x1, y1, kind=ObstacleKind.VEHICLE) -> Obstacle:
    return Obstacle(kind, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def tight_parallel_slot(
    slack_m: float = 0.5, curb_gap_m: float = 0.3, rear_gap_m: float | None = None
) -> Scenario:
    """A parallel slot of L + slack between two parked cars along a curb, the car curb_gap_m from
    the curb and rear_gap_m from the car behind (centred by default: 0.25 m to each bumper at the
    default slack): no 0.5 m move of any steer gets out."""
    slot_m = V.length_m + slack_m
    rear = slack_m / 2 if rear_gap_m is None else rear_gap_m
    behind, ahead = -rear, V.length_m + slack_m - rear  # bumper lines, footprint from 0 to L
    obstacles = (
        _rect(-20.0, -3.4, 20.0, -3.1, ObstacleKind.CURB),
        _rect(behind - 4.7, -3.0, behind, -1.1),
        _rect(ahead, -3.0, ahead + 4.7, -1.1),
    )
    assert abs(ahead - behind - slot_m) < 1e-9
    # The footprint spans x in [0, L] and y from the curb gap up; the rear axle is behind its centre.
    goal = Pose(-V.centre_offset_m + V.length_m / 2, -3.1 + curb_gap_m + V.width_m / 2, 0.0)
    return Scenario(
        "tight-parallel", V, Pose(-9.0, 2.0, 0.0), goal, Bounds(-20, 20, -3.5, 6.0), obstacles
    )


def _segments_m(path: np.ndarray) -> list[float]:
    """Lengths of the runs of one gear along a path [K, 4]."""
    step = np.hypot(np.diff(path[:, 0]), np.diff(path[:, 1]))
    gear = path[1:, 3]
    cuts = np.flatnonzero(np.diff(gear) != 0) + 1
    return [float(s.sum()) for s in np.split(step, cuts)]


def test_action_set_validates_min_step():
    assert not FIXED.shortens and SHORTENING.shortens and ActionSet().shortens
    assert SHORTENING.to_dict() == {
        "num_steer": 7, "step_m": 0.5, "min_step_m": 0.1, "cut_resolution_m": 0.05,
    }  # fmt: skip
    for bad in (0.0, -0.1, 0.6, float("nan")):
        with pytest.raises(ValueError, match=r"actions\.min_step_m"):
            ActionSet(step_m=0.5, min_step_m=bad)
    with pytest.raises(ValueError, match=r"actions\.cut_resolution_m"):
        ActionSet(cut_resolution_m=0.0)
    # 0.1 m sample pieces: one bisection gives 0.05 m, two 0.025 m, none for 0.1 m.
    levels = [
        ActionSet(step_m=0.5, cut_resolution_m=r).cut_levels(5) for r in (0.1, 0.05, 0.03, 0.025)
    ]
    assert levels == [0, 1, 2, 2]


def test_driven_mean_equals_a_scalar_reference(rng):
    values = rng.uniform(0, 1, (300, 5))
    driven = rng.integers(1, 11, 300) / 2.0  # 0.5 .. 5 pieces, halves included
    got = driven_mean(values, driven)
    for i in range(300):
        whole = int(np.floor(driven[i]))
        weights = [1.0] * whole + ([driven[i] - whole] if driven[i] > whole else [])
        ref = np.dot(weights, values[i, : len(weights)]) / driven[i]
        assert got[i] == pytest.approx(ref, rel=1e-12)
    full = np.full(300, 5.0)
    assert np.array_equal(driven_mean(values, full), values.mean(axis=1))  # bit for bit


def test_a_shortened_motion_costs_its_driven_part():
    """motion_cost of the first n of K samples == the cost of a motion of n/K the length."""
    w = CostWeights()
    clear = np.array([[0.05, 0.1, 0.2, 0.0, 0.0]])  # the last two samples collide
    short = motion_cost(np.array([-0.3]), np.array([0.75]), np.array([1]), np.array([0.0]),
                        clear, w, driven=np.array([3.0]))  # fmt: skip
    alone = motion_cost(np.array([-0.3]), np.array([0.75]), np.array([1]), np.array([0.0]),
                        clear[:, :3], w)  # fmt: skip
    np.testing.assert_allclose(short, alone, rtol=1e-12)
    safety = safety_rate(clear[0, :3], w).mean() * 0.3
    assert short[0] == pytest.approx(1.5 * 0.3 + 4.0 + 0.75 + safety)


def test_hybrid_astar_leaves_a_slot_no_whole_step_leaves():
    """Planning from the spot out (the default): L + 0.5 m is left in cut moves."""
    scenario = tight_parallel_slot()
    world = CollisionWorld(scenario)
    fixed = hybrid_plan(scenario, world, HybridAStarConfig(actions=FIXED, direction="from_goal"))
    assert not fixed.found and fixed.stop_reason == "exhausted"
    result = hybrid_plan(
        scenario, world, HybridAStarConfig(direction="from_goal", time_limit_s=120.0)
    )
    assert result.found, result.stop_reason
    check = check_path(result.path, world, V, scenario.start.as_array(), scenario.goal.as_array())
    assert check.ok, check.problems
    # Wiggling out takes moves shorter than a whole step, each one a gear change.
    assert min(_segments_m(result.path)) < 0.45
    assert result.gear_changes >= 2
    assert result.cost.total == pytest.approx(cost_of(result.path, world, V, CostWeights()).total)


def test_tight_states_are_told_apart_on_a_finer_grid():
    """L + 0.5 m with the curb 0.17 m away and 0.2 / 0.3 m to the bumpers (a real lot's case):
    one state per 0.1 m / 0.01 rad cell prunes every way out; cut motions' states on the 4x
    finer grid leave it."""
    scenario = tight_parallel_slot(curb_gap_m=0.17, rear_gap_m=0.2)
    world = CollisionWorld(scenario)
    coarse = HybridAStarConfig(discretisation=Discretisation(tight_factor=1), direction="from_goal")
    assert hybrid_plan(scenario, world, coarse).stop_reason == "exhausted"
    result = hybrid_plan(
        scenario, world, HybridAStarConfig(direction="from_goal", time_limit_s=120.0)
    )
    assert result.found, result.stop_reason
    check = check_path(result.path, world, V, scenario.start.as_array(), scenario.goal.as_array())
    assert check.ok, check.problems


def test_tight_cell_keys_are_finer_and_never_equal_normal_ones(rng):
    disc = Discretisation()
    poses = np.column_stack([rng.uniform(-30, 30, (5000, 2)), rng.uniform(-4, 4, 5000)])
    normal = disc.cell_keys(poses)
    tight = disc.cell_keys(poses, tight=np.ones(5000, dtype=bool))
    assert np.all(normal >= 0) and np.all(tight < 0)
    assert len(np.unique(tight)) >= len(np.unique(normal))
    # Two poses 0.05 m apart in one 0.1 m cell: one normal state, two tight ones.
    a = np.array([[0.01, 0.01, 0.001], [0.06, 0.01, 0.001]])
    assert disc.cell_keys(a)[0] == disc.cell_keys(a)[1]
    assert (
        disc.cell_keys(a, tight=np.ones(2, bool))[0] != disc.cell_keys(a, tight=np.ones(2, bool))[1]
    )
    mixed = disc.cell_keys(poses, tight=np.arange(5000) % 2 == 0)
    assert np.array_equal(mixed[1::2], normal[1::2]) and np.array_equal(mixed[::2], tight[::2])
    with pytest.raises(ValueError, match="discretisation.tight_factor"):
        Discretisation(tight_factor=0)


def test_mcts_nodes_of_shortened_motions_cost_their_poses():
    """Searching forward out of a slot of L + 1 m: every node's accumulated cost is the C_path
    of the poses from the root to it, whole steps and shortened ones alike."""
    scenario = tight_parallel_slot(slack_m=1.0)
    swapped = Scenario(
        scenario.name, V, scenario.goal, scenario.start, scenario.bounds, scenario.obstacles
    )
    world = CollisionWorld(swapped)
    config = MCTSConfig(direction=Direction.FORWARD, max_expansions=300, time_limit_s=120.0)
    search = Search(swapped, world, config, np.random.default_rng(0))
    evaluator = UniformEvaluator(config.actions.num_actions)
    while not search.done():
        search.step(evaluator)
    tree = search.tree
    k = 5
    shortened = np.flatnonzero((tree.driven[: tree.size] > 0) & (tree.driven[: tree.size] < k))
    whole = np.flatnonzero(tree.driven[: tree.size] == k)
    halves = shortened[tree.driven[shortened] % 1 > 0]  # refined below the sample spacing
    assert len(shortened) >= 5 and len(halves) >= 1 and len(whole) >= 1
    for node in [*shortened[:20], *halves[:5], *whole[:5]]:
        poses = search.tree_poses_to(int(node))
        assert np.all(np.hypot(*np.diff(poses[:, :2], axis=0).T) <= 0.1 + 1e-9)
        assert not world.collides(poses).any()
        path = gears_from_geometry(poses)
        expected = cost_of(path, world, V, config.cost).total
        assert tree.cost[node] == pytest.approx(expected, rel=2e-3, abs=2e-3), int(node)


def test_fixed_steps_trim_what_shortening_keeps():
    scenario = tight_parallel_slot()
    world = CollisionWorld(scenario)
    counts = {}
    for actions in (FIXED, SHORTENING):
        config = MCTSConfig(actions=actions, direction=Direction.FROM_GOAL, max_expansions=1)
        search = Search(scenario, world, config, np.random.default_rng(0))
        search.step(UniformEvaluator(actions.num_actions))
        counts[actions.min_step_m] = len(search.tree.living_actions(0))
    assert counts[0.5] == 0  # boxed in: every whole step collides
    assert counts[0.1] >= 4  # forward and back up to the bumpers, at several steers


@pytest.mark.parametrize("actions", [ActionSet(), FIXED, SHORTENING])
@pytest.mark.parametrize("layout", ["aisle", "lot"])
def test_core_expansion_equals_the_numpy_reference_bit_for_bit(actions, layout):
    """The compiled expansion's motions, cut lengths and poses are the numpy oracle's, near the
    goal (cut motions) and anywhere in the scene (mostly whole or dead ones)."""
    scenario = generate("parallel", "complex", "val", 2, layout=layout)
    world = CollisionWorld(scenario)
    prims = Primitives.build(HybridAStarConfig(actions=actions), scenario.vehicle)
    rng = np.random.default_rng(4)
    b = scenario.bounds
    cut = 0
    for i in range(60):
        if i % 2:
            pose = scenario.goal.as_array() + rng.normal(0.0, [0.4, 0.2, 0.1])
        else:
            pose = rng.uniform([b.x_min_m, b.y_min_m, -np.pi], [b.x_max_m, b.y_max_m, np.pi])
        samples = prims.child_samples(pose)
        args = (world, pose, samples, prims.curvature_per_m, prims.dist_m, actions)
        got, want = expand(*args), reference_expand(*args)
        np.testing.assert_array_equal(got.actions, want.actions)
        np.testing.assert_array_equal(got.driven, want.driven)
        np.testing.assert_array_equal(got.num_poses, want.num_poses)
        np.testing.assert_array_equal(got.poses, want.poses)
        cut += int((got.driven < samples.shape[1]).sum())
    assert cut > 0 if actions.shortens else cut == 0


def test_core_expansion_refuses_malformed_samples():
    world = CollisionWorld(tight_parallel_slot())
    pose = np.zeros(3)
    with pytest.raises(ValueError, match="samples"):
        expand(world, pose, np.zeros((14, 5, 2)), np.zeros(14), np.ones(14), SHORTENING)
    with pytest.raises(ValueError, match="curvature_per_m"):
        expand(world, pose, np.zeros((14, 5, 3)), np.zeros(13), np.ones(14), SHORTENING)
    with pytest.raises(ValueError, match="start"):
        expand(world, np.array([np.inf, 0, 0]), np.zeros((14, 5, 3)), np.zeros(14),
               np.ones(14), SHORTENING)  # fmt: skip
