"""numpy references of the compiled collision core (parkzero._core, core/collision.cpp and
core/distance_field.cpp): the distance field's build and lookups, stages 1-2 of the prefilter and
the clearance bound, written as plain array code. The core does the same operations in the same
order (no contraction), so the tests hold it to these bit for bit.

The yaws' cosines and sines are libm's, as the core's are (std::cos, std::sin); numpy's own may
differ from libm by an ulp on some builds.
"""

from __future__ import annotations

import math

import numpy as np

from parkzero.collision.distance_field import DistanceField
from parkzero.collision.world import (
    _DECISION_TOL_M,
    _LOWER_BOUND_SLACK_M,
    FREE,
    HIT,
    OUTSIDE,
    SKIPPED,
    UNDECIDED,
    CollisionWorld,
)

_cos = np.frompyfunc(math.cos, 1, 1)
_sin = np.frompyfunc(math.sin, 1, 1)


def libm_cos_sin(yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    yaw = np.asarray(yaw, dtype=float)
    return _cos(yaw).astype(float), _sin(yaw).astype(float)


# ---------------------------------------------------------------------------- the field


def nearest_node_xy(field: DistanceField, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
    """f at the nearest (clamped) node and the distance |p - g|, both [...]."""
    ny, nx = field.shape_yx
    inv = 1.0 / field.resolution_m
    u = (np.asarray(x_m, dtype=float) - field.origin_x_m) * inv
    v = (np.asarray(y_m, dtype=float) - field.origin_y_m) * inv
    iu = np.rint(u)
    np.clip(iu, 0, nx - 1, out=iu)
    iv = np.rint(v)
    np.clip(iv, 0, ny - 1, out=iv)
    u -= iu
    v -= iv
    u *= u
    v *= v
    u += v
    gap_m = np.sqrt(u, out=u)
    gap_m *= field.resolution_m
    iv *= nx
    iv += iu
    value = field.signed_distance_yx_m.ravel().take(iv.astype(np.intp))
    return value, gap_m


def bounds_at(field: DistanceField, points_xy) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds [...] of f at points [..., 2] (1-Lipschitz, nearest node)."""
    p = np.asarray(points_xy, dtype=float)
    value, gap_m = nearest_node_xy(field, p[..., 0], p[..., 1])
    return value - gap_m, value + gap_m


# ---------------------------------------------------------------------------- the prefilter


def prefilter(
    world: CollisionWorld, poses: np.ndarray, poses_per_motion: int = 0, prefix: bool = False
) -> np.ndarray:
    """Verdicts int8 [N] of stages 1-2 for poses [N, 3] (`CollisionWorld.prefilter_verdicts`)."""
    poses = np.asarray(poses, dtype=float)
    motion = None
    if poses_per_motion:
        motion = np.repeat(np.arange(len(poses) // poses_per_motion), poses_per_motion)
    verdict = np.full(len(poses), OUTSIDE, dtype=np.int8)
    c, s = libm_cos_sin(poses[:, 2])
    half_x = 0.5 * (world.length_m * np.abs(c) + world.width_m * np.abs(s))
    half_y = 0.5 * (world.length_m * np.abs(s) + world.width_m * np.abs(c))
    mid_x = poses[:, 0] + world.centre_offset_m * c
    mid_y = poses[:, 1] + world.centre_offset_m * s
    b = world.scenario.bounds
    inside = (
        (mid_x - half_x >= b.x_min_m)
        & (mid_x + half_x <= b.x_max_m)
        & (mid_y - half_y >= b.y_min_m)
        & (mid_y + half_y <= b.y_max_m)
    )
    num_motions = int(motion[-1]) + 1 if motion is not None and len(motion) else 0
    # Per motion, the position of its first known colliding pose; without prefix a hit sets -1.
    cut = np.full(num_motions, len(poses), dtype=np.int64)

    def survivors(idx, hit, keep):
        """keep, less the open poses their motion's known hits make irrelevant (SKIPPED)."""
        if motion is None:
            return keep
        if prefix:
            np.minimum.at(cut, motion[idx[hit]], idx[hit])
            alive = keep & (idx < cut[motion[idx]])
        else:
            cut[motion[idx[hit]]] = -1
            alive = keep & (cut[motion[idx]] >= 0)
        verdict[idx[keep & ~alive]] = SKIPPED
        return alive

    every = np.arange(len(poses))
    idx = every[survivors(every, ~inside, inside)]
    field, tol = world.field, _DECISION_TOL_M
    value, gap = nearest_node_xy(field, mid_x[idx], mid_y[idx])
    free = value - gap > world.bounding_radius_m + tol
    verdict[idx[free]] = FREE
    hit = value + gap < -tol
    verdict[idx[hit]] = HIT
    idx = idx[survivors(idx, hit, ~free & ~hit)]
    if idx.size == 0:
        return verdict
    x, y = poses[idx, 0, None], poses[idx, 1, None]
    c, s = c[idx, None], s[idx, None]
    k_m = world.circle_offsets_m
    value, gap = nearest_node_xy(field, x + c * k_m, y + s * k_m)
    free = np.all(value - gap > world.circle_radius_m + tol, axis=1)
    hit = np.any(value + gap < -tol, axis=1)
    verdict[idx[free]] = FREE
    verdict[idx[hit]] = HIT
    open_ = survivors(idx, hit, ~free & ~hit)
    idx, x, y, c, s = idx[open_], x[open_], y[open_], c[open_], s[open_]
    for local in (world._local_corners, world._edge_points):
        if idx.size == 0:
            break
        lx, ly = local[:, 0], local[:, 1]
        value, gap = nearest_node_xy(field, x + c * lx - s * ly, y + s * lx + c * ly)
        hit = np.any(value + gap < -tol, axis=1)
        verdict[idx[hit]] = HIT
        keep = survivors(idx, hit, ~hit)
        idx, x, y, c, s = idx[keep], x[keep], y[keep], c[keep], s[keep]
    verdict[idx] = UNDECIDED
    return verdict


def clearance_lower_bound(world: CollisionWorld, poses: np.ndarray) -> np.ndarray:
    """`CollisionWorld.clearance_lower_bound` for poses [N, 3]."""
    flat = np.asarray(poses, dtype=float)
    c, s = libm_cos_sin(flat[:, 2])
    k_m = world.circle_offsets_m
    centres = np.stack(
        [flat[:, 0, None] + c[:, None] * k_m, flat[:, 1, None] + s[:, None] * k_m], -1
    )
    lower, _ = bounds_at(world.field, centres)
    bound = lower.min(axis=1) - world.circle_radius_m
    mid_x = flat[:, 0] + world.centre_offset_m * c
    mid_y = flat[:, 1] + world.centre_offset_m * s
    value, gap = nearest_node_xy(world.field, mid_x, mid_y)
    bound = np.maximum(bound, value - gap - world.bounding_radius_m)
    return np.maximum(bound - _LOWER_BOUND_SLACK_M, 0.0)
