"""What the scenario tests share (tests/ has no packages; pytest puts this folder on sys.path):
the small data set they draw from, and footprint and bounds checks written out here, not taken
from parkzero.vehicle, so that they check the generator independently."""

from __future__ import annotations

import math

import numpy as np

from parkzero.scenario import Level, ParkingKind
from parkzero.scenario.generator import GeneratorConfig
from parkzero.vehicle import VehicleParams

KINDS = [k.value for k in ParkingKind]
LEVELS = [lv.value for lv in Level]
SMALL = GeneratorConfig(size_per_cell=20, seed=7)  # train 14, test 3, val 3 per cell
V = VehicleParams()


def car_corners(pose, vehicle: VehicleParams = V) -> np.ndarray:
    """The footprint's four corners [4, 2] of a car at a rear-axle pose."""
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    front = vehicle.wheelbase_m + vehicle.front_overhang_m
    rear = -vehicle.rear_overhang_m
    half = vehicle.width_m / 2
    local = [(rear, -half), (front, -half), (front, half), (rear, half)]
    return np.array([(pose.x_m + c * u - s * w, pose.y_m + s * u + c * w) for u, w in local])


def car_centre(pose, vehicle: VehicleParams = V) -> np.ndarray:
    return car_corners(pose, vehicle).mean(axis=0)


def inside_bounds(points: np.ndarray, b, margin: float = 0.0) -> bool:
    """Whether points [N, 2] lie in the bounds, at least margin inside them."""
    return bool(
        np.all(points[:, 0] >= b.x_min_m + margin)
        and np.all(points[:, 0] <= b.x_max_m - margin)
        and np.all(points[:, 1] >= b.y_min_m + margin)
        and np.all(points[:, 1] <= b.y_max_m - margin)
    )


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi
