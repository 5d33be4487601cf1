"""Geometry helpers of the layouts: canonical frame, numpy [N, 2] vertex arrays, and the rounding
every generated scene gets (1e-4 m, 1e-6 rad) so its JSON text is the same on every machine."""

from __future__ import annotations

import math

import numpy as np

from parkzero.scenario.model import Pose
from parkzero.vehicle import VehicleParams, wrap_angle


def rect(cx: float, cy: float, length: float, width: float, yaw: float) -> np.ndarray:
    """Rectangle [4, 2] centred at (cx, cy), its length along yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * [length / 2, width / 2]
    return np.column_stack(
        [cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]]
    )


def half_extent_y(length: float, width: float, yaw: float) -> float:
    return 0.5 * (length * abs(math.sin(yaw)) + width * abs(math.cos(yaw)))


def octagon(cx: float, cy: float, radius: float, rot: float) -> np.ndarray:
    a = rot + np.arange(8) * (math.pi / 4) + math.pi / 8
    return np.column_stack([cx + radius * np.cos(a), cy + radius * np.sin(a)])


def l_shape(cx: float, cy: float, a: float, b: float, t: float, yaw: float) -> np.ndarray:
    """Non-convex L of outer size a x b and arm thickness t, centred on its bounding box."""
    local = np.array([[0, 0], [a, 0], [a, t], [t, t], [t, b], [0, b]], dtype=float)
    local -= [a / 2, b / 2]
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack(
        [cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]]
    )


def ccw(vertices: np.ndarray) -> np.ndarray:
    x, y = vertices[:, 0], vertices[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    return vertices if area2 > 0 else vertices[::-1]


def pose_from_centre(cx: float, cy: float, yaw: float, v: VehicleParams) -> np.ndarray:
    """Rear-axle pose [3] of the car whose footprint is centred at (cx, cy)."""
    return np.array(
        [cx - v.centre_offset_m * math.cos(yaw), cy - v.centre_offset_m * math.sin(yaw), yaw]
    )


def round_xy(vertices: np.ndarray) -> tuple[tuple[float, float], ...]:
    return tuple((round(float(x), 4) + 0.0, round(float(y), 4) + 0.0) for x, y in vertices)


def round_pose(pose: np.ndarray) -> Pose:
    """Pose rounded to 1e-4 m / 1e-6 rad, yaw snapped to the value `wrap_angle` maps to itself.

    Loading re-wraps the yaw, which moves about half of all rounded angles by one ulp; storing the
    wrapped value makes load(dump(s)) == s exactly.
    """
    yaw = round(float(wrap_angle(float(pose[2]))), 6)
    if abs(yaw) > math.pi:  # rounding pushed it past +-pi
        yaw = math.floor(math.pi * 1e6) / 1e6
    yaw = float(wrap_angle(yaw)) + 0.0
    return Pose(round(float(pose[0]), 4) + 0.0, round(float(pose[1]), 4) + 0.0, yaw)


__all__ = [
    "ccw",
    "half_extent_y",
    "l_shape",
    "octagon",
    "pose_from_centre",
    "rect",
    "round_pose",
    "round_xy",
]
