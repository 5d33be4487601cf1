"""The vehicle's rectangular footprint in world coordinates."""

from __future__ import annotations

import numpy as np
from shapely.geometry import Polygon

from parkzero.vehicle.params import VehicleParams


def body_corners(vehicle: VehicleParams) -> np.ndarray:
    """Footprint corners [4, 2] in the rear-axle frame, counter-clockwise from rear-right."""
    rear = -vehicle.rear_overhang_m
    front = vehicle.wheelbase_m + vehicle.front_overhang_m
    half_w = vehicle.width_m / 2.0
    return np.array([[rear, -half_w], [front, -half_w], [front, half_w], [rear, half_w]])


def footprint_corners(poses: np.ndarray, vehicle: VehicleParams) -> np.ndarray:
    """World corners [N, 4, 2] of the footprint at poses [N, 3] (or [3] -> [4, 2])."""
    poses = np.asarray(poses, dtype=float)
    local = body_corners(vehicle)
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    x = poses[..., 0, None] + c[..., None] * local[:, 0] - s[..., None] * local[:, 1]
    y = poses[..., 1, None] + s[..., None] * local[:, 0] + c[..., None] * local[:, 1]
    return np.stack([x, y], axis=-1)


def footprint_polygon(pose, vehicle: VehicleParams):
    """The footprint at one pose as a shapely Polygon."""
    return Polygon(footprint_corners(np.asarray(pose, dtype=float), vehicle))
