"""Small hand-made scenarios and sample sets for the learning tests (imported by the tests)."""

from __future__ import annotations

import numpy as np

from parkzero.scenario import Bounds, Obstacle, ObstacleKind, Pose, Scenario
from parkzero.vehicle import VehicleParams


def make_scenario(name: str = "open-000", obstacles=(), goal=(8.0, 0.0, 0.0)) -> Scenario:
    return Scenario(
        name=name,
        vehicle=VehicleParams(),
        start=Pose(0.0, 0.0, 0.0),
        goal=Pose(*goal),
        bounds=Bounds(-10.0, 20.0, -8.0, 8.0),
        obstacles=tuple(obstacles),
    )


def square(cx: float, cy: float, half: float) -> tuple[tuple[float, float], ...]:
    return (
        (cx - half, cy - half),
        (cx + half, cy - half),
        (cx + half, cy + half),
        (cx - half, cy + half),
    )


def cluttered() -> Scenario:
    return make_scenario(
        "cluttered-000",
        obstacles=(
            Obstacle(ObstacleKind.PILLAR, square(5.0, 4.0, 0.4)),
            Obstacle(ObstacleKind.VEHICLE, ((2.0, -5.0), (6.7, -5.0), (6.7, -3.0), (2.0, -3.0))),
            Obstacle(
                ObstacleKind.CURB, ((-10.0, -7.9), (20.0, -7.9), (20.0, -7.75), (-10.0, -7.75))
            ),
            Obstacle(ObstacleKind.WALL, ((12.0, 2.0), (14.0, 2.0), (14.0, 6.0), (12.0, 6.0))),
            Obstacle(ObstacleKind.GENERIC, ((-6.0, 3.0), (-4.0, 3.0), (-5.0, 5.0))),
        ),
    )


def random_samples(scenarios, n: int, num_actions: int = 14, seed: int = 0):
    """A SampleSet of n random states over the given scenarios, with random soft labels."""
    from parkzero.learning.samples import SampleSet, policy_from_counts

    rng = np.random.default_rng(seed)
    poses = []
    for _ in range(n):
        poses.append([rng.uniform(-5, 15), rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi)])
    pose = np.array(poses, dtype=np.float32)
    counts = rng.integers(0, 6, (n, num_actions)).astype(np.int32)
    counts[np.arange(n), rng.integers(0, num_actions, n)] += 10  # a clear favourite, > 0 row sum
    scenes = tuple(scenarios)
    return SampleSet(
        scenarios=scenes,
        scene_index=rng.integers(0, len(scenes), n).astype(np.int32),
        pose=pose,
        parent_pose=(pose + rng.normal(0, 0.5, pose.shape)).astype(np.float32),
        target_pose=np.tile(np.array([[8.0, 0.0, 0.0]], np.float32), (n, 1)),
        gear=rng.choice([-1, 1], n).astype(np.int8),
        steer_rad=rng.uniform(-0.75, 0.75, n).astype(np.float32),
        parent_gear=rng.choice([-1, 1], n).astype(np.int8),
        parent_steer_rad=rng.uniform(-0.75, 0.75, n).astype(np.float32),
        visit_counts=counts,
        policy=policy_from_counts(counts, 1.0).astype(np.float32),
        value=rng.integers(0, 2, n).astype(np.float32),
        weights_version=np.full(n, 3, np.int32),
    )
