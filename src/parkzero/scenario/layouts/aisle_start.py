"""The aisle layout's last draws: the start in the aisle, then extra obstacles where they never
close the way (see `aisle` for the rules by level)."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from parkzero.scenario.io import pose_problem
from parkzero.scenario.layouts.aisle_bays import place_in_bay
from parkzero.scenario.layouts.draft import Draft, Retry, uniform
from parkzero.scenario.layouts.shapes import half_extent_y, l_shape, octagon, pose_from_centre, rect
from parkzero.scenario.model import Level, Obstacle, ObstacleKind, Pose
from parkzero.vehicle import VehicleParams, footprint_corners

EXTRA_OBSTACLES = {Level.NORMAL: 3, Level.COMPLEX: 5, Level.EXTREME: 8}
# Start heading: travel direction +- this much.
START_YAW_MAX_DEG = {Level.NORMAL: 10.0, Level.COMPLEX: 15.0, Level.EXTREME: 20.0}
# Start centre's distance along the aisle from the slot centre, on the side the manoeuvre naturally
# starts from (positive): past the slot for the reversing kinds (parallel, perpendicular), before
# it for diagonal's forward-in. Normal starts there; complex and extreme may start on the wrong
# side: driving on past the slot, or backing up along the aisle, before the manoeuvre can begin.
START_APPROACH_M = {
    Level.NORMAL: (2.0, 10.0),
    Level.COMPLEX: (-3.0, 11.0),
    Level.EXTREME: (-10.0, 12.0),
}

_AISLE_MARGIN_M = 0.2  # the start footprint keeps this far from both sides of the aisle
_BOUNDS_MARGIN_M = 1.0  # ... and from the ends of the bounds
_START_CLEARANCE_M = 1.0  # extras keep this far from the start footprint
_GOAL_CLEARANCE_M = 0.5  # ... and from the goal footprint
_SLOT_CLEARANCE_M = 0.3  # ... and from the goal slot
_OBSTACLE_GAP_M = 0.1  # extras do not touch other obstacles


# ----------------------------------------------------------------------------------------------
# start pose and extra obstacles


def sample_start(
    d: Draft, rng: np.random.Generator, v: VehicleParams, level: Level
) -> tuple[np.ndarray, float]:
    """Start pose in the aisle, heading +x within the level's yaw range; also returns its offset."""
    obstacles = [Obstacle(k, tuple(map(tuple, p))) for k, p in d.obstacles]
    goal_cx = d.goal[0] + v.centre_offset_m * math.cos(d.goal[2])
    for _ in range(50):
        yaw = float(rng.uniform(-1.0, 1.0)) * math.radians(START_YAW_MAX_DEG[level])
        approach = uniform(rng, START_APPROACH_M[level])
        offset = -approach if d.goal_direction == "forward-in" else approach
        y_span = (_AISLE_MARGIN_M, d.aisle_m - _AISLE_MARGIN_M)
        for _halve in range(8):
            hy = half_extent_y(v.length_m, v.width_m, yaw)
            if y_span[1] - y_span[0] >= 2 * hy:
                break
            yaw *= 0.5  # too steep to fit the aisle: straighten up
        else:
            continue
        cy = float(rng.uniform(y_span[0] + hy, y_span[1] - hy))
        pose = pose_from_centre(goal_cx + offset, cy, yaw, v)
        corners = footprint_corners(pose, v)
        if corners[:, 0].min() < d.bounds.x_min_m + _BOUNDS_MARGIN_M:
            continue
        if corners[:, 0].max() > d.bounds.x_max_m - _BOUNDS_MARGIN_M:
            continue
        if pose_problem(d.bounds, obstacles, v, Pose(*pose)) is None:
            return pose, offset
    raise Retry("no free start pose")


def _extra_shape(
    rng: np.random.Generator, site: str, d: Draft
) -> tuple[ObstacleKind, np.ndarray] | None:
    """One candidate extra obstacle for a site; its position is drawn inside the site's box."""
    zone = _site_zone(site, d)
    if zone is None or zone.is_empty:
        return None
    x0, y0, x1, y1 = zone.bounds
    cx, cy = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
    if site == "row":
        options, p = ["pillar", "box", "l", "vehicle"], [0.3, 0.35, 0.15, 0.2]
    elif site == "back":
        options, p = ["pillar", "box"], [0.5, 0.5]
    elif site == "far":
        options, p = ["pillar", "box", "l", "barrier"], [0.3, 0.3, 0.2, 0.2]
    else:  # aisle ends
        options, p = ["box", "l", "barrier", "pillar"], [0.3, 0.2, 0.3, 0.2]
    shape = str(rng.choice(options, p=p))
    yaw = float(rng.uniform(-math.pi, math.pi))
    if shape == "pillar":
        size = float(rng.uniform(0.4, 0.8))
        if rng.random() < 0.5:
            return ObstacleKind.PILLAR, rect(
                cx, cy, size, size, float(rng.choice([0.0, math.pi / 4]))
            )
        return ObstacleKind.PILLAR, octagon(cx, cy, size / 2, 0.0)
    if shape == "box":
        a, b = float(rng.uniform(0.4, 1.6)), float(rng.uniform(0.4, 1.2))
        return ObstacleKind.GENERIC, rect(cx, cy, a, b, yaw)
    if shape == "l":
        a, b = float(rng.uniform(1.0, 2.0)), float(rng.uniform(0.8, 1.6))
        t = float(rng.uniform(0.3, 0.6))
        return ObstacleKind.GENERIC, l_shape(cx, cy, a, b, t, yaw)
    if shape == "barrier":
        length = float(rng.uniform(1.0, 3.0))
        yaw = float(rng.choice([0.0, math.pi / 2])) + math.radians(float(rng.uniform(-10, 10)))
        return ObstacleKind.WALL, rect(cx, cy, length, float(rng.uniform(0.2, 0.3)), yaw)
    # an extra parked car in an empty bay well away from the goal
    if not d.empty_bays:
        return None
    i = int(rng.integers(len(d.empty_bays)))
    x_ref, y_mid, axis, bay = d.empty_bays[i]
    car = place_in_bay(rng, bay, axis, x_ref, y_mid, d.row_depth_m, d.bay_width_m or 2.5, -1.0)
    return None if car is None else (ObstacleKind.VEHICLE, car)


def _site_zone(site: str, d: Draft) -> Polygon | None:
    if site == "row":
        return box(d.bounds.x_min_m, -d.row_depth_m, d.bounds.x_max_m, 0.0)
    if site == "back":
        return d.back_zone
    if site == "far":
        return box(d.bounds.x_min_m, d.aisle_m, d.bounds.x_max_m, d.bounds.y_max_m)
    return d.aisle_ends


def place_extras(
    d: Draft, rng: np.random.Generator, v: VehicleParams, start: np.ndarray, level: Level
) -> list[tuple[ObstacleKind, np.ndarray]]:
    """The level's count of extra obstacles, which make the scene busier without closing the way
    to the goal."""
    count = EXTRA_OBSTACLES[level]
    start_fp = Polygon(footprint_corners(start, v))
    goal_fp = Polygon(footprint_corners(d.goal, v))
    goal_cx = d.goal[0] + v.centre_offset_m * math.cos(d.goal[2])
    corridor = box(goal_cx - d.corridor_half_m, 0.0, goal_cx + d.corridor_half_m, d.bounds.y_max_m)
    forbidden = unary_union(
        [
            start_fp.buffer(_START_CLEARANCE_M),
            goal_fp.buffer(_GOAL_CLEARANCE_M),
            d.slot.buffer(_SLOT_CLEARANCE_M),
            corridor,
        ]
    )
    # The aisle itself is open only beyond both the start and the goal (6 m of room for manoeuvres).
    xs = np.concatenate([footprint_corners(start, v)[:, 0], footprint_corners(d.goal, v)[:, 0]])
    ends = [
        box(d.bounds.x_min_m, 0.0, float(xs.min()) - 6.0, d.aisle_m),
        box(float(xs.max()) + 6.0, 0.0, d.bounds.x_max_m, d.aisle_m),
    ]
    d.aisle_ends = unary_union([e for e in ends if e.bounds[2] - e.bounds[0] > 1.0])
    inner_bounds = d.bounds_box.buffer(-0.05)
    sites = ["row", "far", "back"] + ([] if d.aisle_ends.is_empty else ["ends"])
    weights = np.array([{"row": 0.4, "far": 0.3, "back": 0.15, "ends": 0.15}[s] for s in sites])
    weights /= weights.sum()
    placed_shapes = [Polygon(p).buffer(_OBSTACLE_GAP_M) for _, p in d.obstacles]
    extras: list[tuple[ObstacleKind, np.ndarray]] = []
    for _n in range(count):
        for attempt in range(400):
            # after many misses fall back to small pillars behind the row: there is always room
            site = "back" if attempt >= 300 else str(rng.choice(sites, p=weights))
            cand = _extra_shape(rng, site, d) if attempt < 300 else _fallback_pillar(rng, d)
            if cand is None:
                continue
            kind, verts = cand
            shape = Polygon(verts)
            zone = _site_zone(site, d)
            if zone is None or not zone.contains(shape) or not inner_bounds.contains(shape):
                continue
            if shape.intersects(forbidden) or any(shape.intersects(o) for o in placed_shapes):
                continue
            extras.append((kind, verts))
            placed_shapes.append(shape.buffer(_OBSTACLE_GAP_M))
            break
        else:
            raise Retry("no room for the extra obstacles")
    return extras


def _fallback_pillar(rng: np.random.Generator, d: Draft) -> tuple[ObstacleKind, np.ndarray]:
    x0, y0, x1, y1 = d.back_zone.bounds
    size = float(rng.uniform(0.3, 0.4))
    cx = float(rng.uniform(x0 + size, x1 - size))
    cy = float(rng.uniform(y0 + size, max(y0 + size, y1 - size)))
    return ObstacleKind.PILLAR, rect(cx, cy, size, size, 0.0)


__all__ = [
    "EXTRA_OBSTACLES",
    "START_APPROACH_M",
    "START_YAW_MAX_DEG",
    "place_extras",
    "sample_start",
]
