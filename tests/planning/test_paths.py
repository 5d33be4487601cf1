"""paths.cost_of (the core's path_cost) against costs.path_cost, the numpy expression it ports."""

import numpy as np
import pytest

from costs_reference import path_cost
from parkzero.collision import CollisionWorld
from parkzero.planning.costs import CostWeights
from parkzero.planning.paths import cost_of, gears_from_geometry
from parkzero.scenario.generator import generate
from parkzero.vehicle import arc_samples


def _drive(start, pieces):
    """Poses [K, 3] of consecutive arcs (curvature, signed distance) from start, 0.1 m apart."""
    poses = [np.asarray(start, dtype=float)[None]]
    for kappa, d in pieces:
        poses.append(arc_samples(poses[-1][-1:], kappa, d)[0])
    return np.concatenate(poses)


@pytest.mark.parametrize("layout", ["aisle", "lot"])
def test_cost_of_equals_the_numpy_path_cost_term_by_term(layout):
    scenario = generate("perpendicular", "complex", "val", 0, layout=layout)
    world = CollisionWorld(scenario)
    weights = CostWeights(gear_change=3.0, safety_threshold_m=0.8)
    rng = np.random.default_rng(1)
    safe = 0
    for _ in range(12):
        pieces = [(rng.uniform(-0.2, 0.2), rng.choice([-1, 1]) * rng.uniform(0.3, 3.0))
                  for _ in range(rng.integers(1, 6))]  # fmt: skip
        # Start at the spot: the neighbours are close, so the safety term is not zero.
        path = gears_from_geometry(_drive(scenario.goal.as_array(), pieces))
        core = cost_of(path, world, scenario.vehicle, weights).to_dict()
        ref = path_cost(path, world.clearance_lower_bound, scenario.vehicle.wheelbase_m, weights)
        assert core == pytest.approx(ref.to_dict(), rel=0, abs=1e-9)
        safe += ref.safety > 0 and ref.gear_changes > 0
    assert safe > 0


def test_cost_of_a_single_pose_is_zero_and_a_malformed_path_is_refused():
    scenario = generate("parallel", "normal", "val", 0, layout="aisle")
    world = CollisionWorld(scenario)
    one = np.array([[0.0, 0.0, 0.0, 1.0]])
    assert cost_of(one, world, scenario.vehicle, CostWeights()).total == 0.0
    with pytest.raises(ValueError, match=r"path must be \[K, 4\]"):
        cost_of(np.zeros((3, 3)), world, scenario.vehicle, CostWeights())
