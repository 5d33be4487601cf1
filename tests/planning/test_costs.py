import math

import numpy as np
import pytest

from costs_reference import path_cost
from parkzero.planning.costs import CostWeights, motion_cost
from parkzero.vehicle import VehicleParams, advance, arc_samples

FAR = lambda poses: np.full(len(poses), 10.0)  # noqa: E731 - clearance far above the threshold


VEHICLE = VehicleParams()


def _drive(pieces, vehicle=VEHICLE):
    """Sample a path [K, 4] from (steer_rad, distance_m) pieces, starting at the origin."""
    pose = np.zeros(3)
    rows = [np.array([0.0, 0.0, 0.0, np.sign(pieces[0][1])])]
    for steer, d in pieces:
        kappa = math.tan(steer) / vehicle.wheelbase_m
        s = arc_samples(pose[None], kappa, d, 0.1)[0]
        rows.extend(np.column_stack([s, np.full(len(s), np.sign(d))]))
        pose = advance(pose, kappa, d)
    return np.array(rows)


def test_straight_forward_costs_its_length():
    w = CostWeights()
    c = path_cost(_drive([(0.0, 5.0)]), FAR, 2.8, w)
    assert c.length_m == pytest.approx(5.0)
    assert c.total == pytest.approx(5.0 * w.forward_per_m)
    assert c.gear_changes == 0 and c.safety == 0.0


def test_reverse_weighted_and_gear_change_counted():
    w = CostWeights()
    c = path_cost(_drive([(0.0, 3.0), (0.0, -2.0)]), FAR, 2.8, w)
    assert c.gear_changes == 1
    assert c.reverse_length_m == pytest.approx(2.0)
    assert c.total == pytest.approx(3.0 * w.forward_per_m + 2.0 * w.reverse_per_m + w.gear_change)


def test_steering_change_counted_once_per_change():
    w = CostWeights()
    c = path_cost(_drive([(0.5, 2.0), (0.5, 1.0), (-0.3, 2.0)]), FAR, 2.8, w)
    assert c.steer_change_rad == pytest.approx(0.5 + 0.8, abs=1e-3)


def test_safety_grows_as_clearance_shrinks():
    w = CostWeights()
    path = _drive([(0.0, 4.0)])
    costs = [
        path_cost(path, lambda p, c=c: np.full(len(p), c), 2.8, w).safety
        for c in (0.5, 0.25, 0.1, 0.0)
    ]
    assert costs[0] == 0.0 and costs[1] < costs[2] < costs[3]
    assert costs[3] == pytest.approx(4.0 * w.safety_per_m)


def test_incremental_motion_costs_sum_to_path_cost():
    w = CostWeights()
    pieces = [(0.0, 2.0), (0.6, 1.5), (0.6, -1.5), (-0.2, -1.0)]
    total, prev_gear, prev_steer = 0.0, 0, 0.0
    for steer, d in pieces:
        k = math.ceil(abs(d) / 0.1)
        total += float(
            motion_cost(
                np.array([d]),
                np.array([steer]),
                np.array([prev_gear]),
                np.array([prev_steer]),
                np.full((1, k), 10.0),
                w,
            )[0]
        )
        prev_gear, prev_steer = int(np.sign(d)), steer
    assert total == pytest.approx(path_cost(_drive(pieces), FAR, 2.8, w).total, rel=1e-3)


def test_weights_validated():
    with pytest.raises(ValueError, match="cost.gear_change"):
        CostWeights(gear_change=-1.0)
