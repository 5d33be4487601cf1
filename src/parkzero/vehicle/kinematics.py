"""Bicycle model of the paper's eq. (1), integrated exactly along arcs of constant steering.

Eq. (1) is the Euler form; with steering held over a step the rear axle follows a circular arc of
radius L / tan(delta), so we integrate that arc exactly: repeated small steps then agree with one big
step, and the planners' children land where the car would really be.
"""

from __future__ import annotations

import math

import numpy as np

# Below this |curvature| (1/m) the arc formula loses precision; use its series limit (a straight line).
_STRAIGHT_CURVATURE = 1e-9


def wrap_angle(angle_rad):
    """Wrap to (-pi, pi]; works on scalars and arrays."""
    wrapped = np.mod(np.asarray(angle_rad, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    wrapped = np.where(wrapped <= -np.pi, wrapped + 2.0 * np.pi, wrapped)
    return wrapped if np.ndim(wrapped) else float(wrapped)


def advance(poses: np.ndarray, curvature_per_m: np.ndarray, distance_m: np.ndarray) -> np.ndarray:
    """Advance poses [..., 3] by signed distances along arcs of the given curvature (broadcasts).

    distance_m < 0 drives in reverse. Curvature = tan(steer) / wheelbase.
    """
    poses = np.asarray(poses, dtype=float)
    kappa = np.asarray(curvature_per_m, dtype=float)
    d = np.asarray(distance_m, dtype=float)
    x, y, yaw = poses[..., 0], poses[..., 1], poses[..., 2]
    dyaw = d * kappa
    yaw_new = yaw + dyaw
    # sin(a+b)-sin(a) = 2 cos(a + b/2) sin(b/2): stable form, no division by a tiny kappa.
    half = 0.5 * dyaw
    straight = np.abs(kappa) < _STRAIGHT_CURVATURE
    safe_kappa = np.where(straight, 1.0, kappa)
    chord = np.where(straight, d, 2.0 * np.sin(half) / safe_kappa)
    mid = yaw + half
    out = np.empty(np.broadcast_shapes(x.shape, kappa.shape, d.shape) + (3,), dtype=float)
    out[..., 0] = x + chord * np.cos(mid)
    out[..., 1] = y + chord * np.sin(mid)
    out[..., 2] = wrap_angle(yaw_new)
    return out


def advance_scalar(pose, curvature_per_m: float, distance_m: float) -> tuple[float, float, float]:
    """Plain scalar reference of `advance`, for tests."""
    x, y, yaw = (float(v) for v in pose)
    if abs(curvature_per_m) < _STRAIGHT_CURVATURE:
        return x + distance_m * math.cos(yaw), y + distance_m * math.sin(yaw), wrap_angle(yaw)
    radius = 1.0 / curvature_per_m
    yaw_new = yaw + distance_m * curvature_per_m
    return (
        x + radius * (math.sin(yaw_new) - math.sin(yaw)),
        y - radius * (math.cos(yaw_new) - math.cos(yaw)),
        wrap_angle(yaw_new),
    )


def arc_samples(
    poses: np.ndarray,
    curvature_per_m: np.ndarray,
    distance_m: np.ndarray,
    max_spacing_m: float = 0.1,
) -> np.ndarray:
    """Intermediate poses along each motion, [N, K, 3], end pose included, start excluded.

    K = ceil(max|d| / spacing), the same for all N motions so the result is one array; each motion is
    cut into K equal pieces, so consecutive poses are at most max_spacing_m apart.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    n = poses.shape[0]
    kappa = np.broadcast_to(np.asarray(curvature_per_m, dtype=float), (n,))
    d = np.broadcast_to(np.asarray(distance_m, dtype=float), (n,))
    k = max(1, math.ceil(float(np.max(np.abs(d))) / max_spacing_m - 1e-9)) if n else 1
    fractions = np.arange(1, k + 1, dtype=float) / k
    return advance(poses[:, None, :], kappa[:, None], d[:, None] * fractions[None, :])
