"""The last things placed in a lot: the start on drivable space, then extra obstacles where they
never close the way."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from parkzero.scenario.layouts.draft import Retry
from parkzero.scenario.layouts.lot.levels import (
    ENTRY_START_CHANCE,
    EXTRA_OBSTACLES,
    FAR_START_M,
    NEAR_START_CHANCE,
    NEAR_START_M,
    START_DISTANCE_M,
    START_YAW_JITTER_DEG,
)
from parkzero.scenario.layouts.lot.parking import CAR_GAP_M
from parkzero.scenario.layouts.lot.plan import Lot
from parkzero.scenario.layouts.lot.shapes import irregular_blob
from parkzero.scenario.layouts.shapes import l_shape, octagon, pose_from_centre, rect
from parkzero.scenario.model import Level, ObstacleKind, ParkingKind
from parkzero.vehicle import VehicleParams, advance, footprint_corners, wrap_angle

_START_CLEARANCE_M = 0.25  # the start footprint keeps this far from every obstacle
_START_DRIVABLE_MARGIN_M = 0.15  # ... and this far inside the drivable space
_EXTRA_START_CLEARANCE_M = 1.0  # extras keep this far from the start footprint
_EXTRA_GOAL_CLEARANCE_M = 0.5  # ... and from the goal footprint
_EXTRA_SLOT_CLEARANCE_M = 0.3  # ... and from the goal slot
_OBSTACLE_GAP_M = 0.1  # extras do not touch other obstacles
_DEAD_END_SITE_M = 1.5  # extras in a dead end stand within this of its closing wall


# ----------------------------------------------------------------------------------------------
# sites for extras, the start, the extras


def add_sites(lot: Lot) -> None:
    """Where extras may stand besides empty bays: the closed ends of dead ends (cross-aisle stubs
    past the last junction, aisles ending at a wall) and the far edge of an open area."""
    y_lo, y_hi = lot.drive_y
    first, last = lot.aisles[0], lot.aisles[-1]
    for cx0, cx1 in lot.cross:
        if first.y0 - y_lo >= 4.0:
            lot.dead_end_sites.append(box(cx0, y_lo, cx1, y_lo + _DEAD_END_SITE_M))
        if lot.open_area is None and y_hi - last.y1 >= 4.0:
            lot.dead_end_sites.append(box(cx0, y_hi - _DEAD_END_SITE_M, cx1, y_hi))
    if lot.dead_ends:
        for a in lot.aisles:
            lot.dead_end_sites.append(box(a.x1 - _DEAD_END_SITE_M, a.y0, a.x1, a.y1))
    if lot.open_area is not None:
        x0, y0, x1, y1 = lot.open_area.bounds
        depth = min(2.5, 0.3 * (y1 - y0))
        lot.edge_sites.append(box(x0, y1 - depth, x1, y1))


def _drivable(lot: Lot) -> list[tuple[str, Polygon, float, float]]:
    """(region name, rectangle, axis yaw, weight) of the drivable space, canonical frame."""
    goal_aisle = lot.rows[lot.goal_row].aisle
    others = [a for i, a in enumerate(lot.aisles) if i != goal_aisle]
    regions = [("goal_aisle", lot.aisles[goal_aisle].rect, 0.0, 0.2)]
    regions += [("other_aisle", a.rect, 0.0, 0.45 / len(others)) for a in others]
    y_lo, y_hi = lot.drive_y
    regions += [
        ("cross_aisle", box(cx0, y_lo, cx1, y_hi), math.pi / 2, 0.25 / len(lot.cross))
        for cx0, cx1 in lot.cross
    ]
    if lot.open_area is not None:
        regions.append(("open_area", lot.open_area, 0.0, 0.1))
    return regions


def _start_free(
    pose: np.ndarray, v: VehicleParams, space: Polygon, keep_off: Polygon | None, tree: STRtree
) -> bool:
    """A start footprint inside the drivable space, off the dead ends' closed ends, clear."""
    body = Polygon(footprint_corners(pose, v))
    if not space.contains(body):
        return False
    if keep_off is not None and body.intersects(keep_off):
        return False
    return not tree.query(body, predicate="dwithin", distance=_START_CLEARANCE_M).size


def _entry_start(
    lot: Lot, rng: np.random.Generator, v: VehicleParams, tree: STRtree
) -> np.ndarray | None:
    """A start from which the bay's own entry is one Reeds-Shepp word: an arc, then straight in.

    Built backwards from the goal: out of the bay along the car's axis (forwards when it was
    backed in, in reverse when it was driven in), then one arc at 1.0-1.3 times the minimum
    radius onto the aisle's heading. Every pose of that path, 0.1 m apart, keeps CAR_GAP_M from
    every obstacle; None where the aisle has no room for it.
    """
    assert lot.goal is not None
    row = lot.rows[lot.goal_row]
    out_gear = 1.0 if row.kind == ParkingKind.PERPENDICULAR else -1.0
    if row.kind == ParkingKind.PERPENDICULAR:
        heading = 0.0 if rng.random() < 0.5 else math.pi
    else:  # a diagonal bay is left the way its aisle runs
        heading = 0.0 if row.lean > 0 else math.pi
    turn = float(wrap_angle(heading - lot.goal[2]))
    radius = v.min_turning_radius_m * float(rng.uniform(1.0, 1.3))
    straight = float(rng.uniform(0.5, 3.0))
    line = advance(
        np.repeat(lot.goal[None], 2, axis=0), np.zeros(2), out_gear * np.array([0.0, straight])
    )
    arc_m = abs(turn) * radius
    s = np.linspace(0.0, arc_m, max(2, math.ceil(arc_m / 0.1) + 1))
    arc = advance(
        np.repeat(line[-1][None], len(s), axis=0),
        np.full(len(s), math.copysign(1.0 / radius, turn) * out_gear),
        out_gear * s,
    )
    d = np.arange(0.0, straight, 0.1)
    path = np.concatenate([advance(np.repeat(lot.goal[None], len(d), axis=0), np.zeros(len(d)),
                                   out_gear * d), arc])  # fmt: skip
    bodies = shapely.polygons(footprint_corners(path, v))
    if tree.query(bodies, predicate="dwithin", distance=CAR_GAP_M).size:
        return None
    start = arc[-1].copy()
    start[2] = heading
    return start


def sample_start(
    lot: Lot, rng: np.random.Generator, v: VehicleParams, level: Level, tree: STRtree
) -> tuple[np.ndarray, str, str]:
    """4) the start: on drivable space, clear of obstacles, 5-45 m from the goal, any heading.

    Returns the pose, its region and how it was drawn: "entry" (`_entry_start`), "near" (in
    the goal's aisle, centres 5-12 m apart) or "anywhere".
    """
    assert lot.goal is not None
    regions = _drivable(lot)
    space = unary_union([r[1] for r in regions])
    if lot.blocked:
        space = space.difference(unary_union(lot.blocked))
    space = space.buffer(-_START_DRIVABLE_MARGIN_M, join_style=2)
    keep_off = unary_union(lot.dead_end_sites) if lot.dead_end_sites else None
    goal_c = lot.goal[:2] + v.centre_offset_m * np.array(
        [math.cos(lot.goal[2]), math.sin(lot.goal[2])]
    )

    def centre_distance(pose: np.ndarray) -> float:
        c = pose[:2] + v.centre_offset_m * np.array([math.cos(pose[2]), math.sin(pose[2])])
        return float(np.hypot(*(c - goal_c)))

    row = lot.rows[lot.goal_row]
    if row.is_bays and rng.random() < ENTRY_START_CHANCE[level]:
        for _ in range(2):  # another radius, straight (and way out, perpendicular) if no room
            pose = _entry_start(lot, rng, v, tree)
            if (
                pose is not None
                and centre_distance(pose) >= START_DISTANCE_M[0]
                and _start_free(pose, v, space, keep_off, tree)
            ):
                return pose, "goal_aisle", "entry"
    weights = np.array([r[3] for r in regions])
    weights /= weights.sum()
    jitter = math.radians(START_YAW_JITTER_DEG[level])
    near = bool(rng.random() < NEAR_START_CHANCE[level])
    # entry and near starts are the close ones; the rest start at least FAR_START_M away
    min_distance = START_DISTANCE_M[0] if near else FAR_START_M
    max_distance = NEAR_START_M if near else START_DISTANCE_M[1]
    for _ in range(400):
        if near:
            name, region, axis, _w = regions[0]  # the goal's aisle, within reach of the slot
            region = region.intersection(
                box(goal_c[0] - NEAR_START_M, region.bounds[1], goal_c[0] + NEAR_START_M,
                    region.bounds[3])
            )  # fmt: skip
        else:
            name, region, axis, _w = regions[int(rng.choice(len(regions), p=weights))]
        x0, y0, x1, y1 = region.bounds
        cx, cy = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
        if rng.random() < 0.2:
            yaw = float(rng.uniform(-math.pi, math.pi))
        else:
            flip = math.pi if rng.random() < 0.5 else 0.0
            yaw = axis + flip + float(rng.uniform(-jitter, jitter))
        pose = pose_from_centre(cx, cy, float(wrap_angle(yaw)), v)
        if not min_distance <= centre_distance(pose) <= max_distance:
            continue
        if _start_free(pose, v, space, keep_off, tree):
            return pose, name, "near" if near else "anywhere"
    raise Retry("no free start pose")


def _extra_shape(
    rng: np.random.Generator, site: str, zone: Polygon, axis_yaw: float
) -> tuple[ObstacleKind, np.ndarray]:
    """One candidate extra obstacle for a site, sized for it and turned roughly along axis_yaw
    (the bay's axis, the strip's length), so that most candidates fit."""
    x0, y0, x1, y1 = zone.bounds
    if site == "bay":
        c = zone.centroid
        cx = float(c.x + rng.uniform(-0.3, 0.3))
        cy = float(c.y + rng.uniform(-0.3, 0.3))
        across = 1.0  # half the narrowest bay's width, about
        options, p = ["motorbike", "box", "bin", "blob", "l"], [0.25, 0.25, 0.2, 0.2, 0.1]
    else:
        cx, cy = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
        across = 0.5 * min(x1 - x0, y1 - y0)
        if site == "dead_end":
            options, p = ["box", "l", "blob", "barrier", "pillar"], [0.3, 0.15, 0.25, 0.15, 0.15]
        else:  # the edge of an open area
            options, p = ["blob", "l", "box", "pillar"], [0.45, 0.2, 0.2, 0.15]
    shape = str(rng.choice(options, p=p))
    yaw = axis_yaw + math.radians(float(rng.uniform(-15.0, 15.0)))
    if shape == "motorbike":
        length, width = float(rng.uniform(1.9, 2.2)), float(rng.uniform(0.7, 0.9))
        return ObstacleKind.VEHICLE, rect(cx, cy, length, width, yaw)
    if shape == "box":  # trolley shelter, skip, ticket machine
        a = float(rng.uniform(0.5, 1.8))
        b = float(rng.uniform(0.4, min(1.3, 1.6 * across)))
        return ObstacleKind.GENERIC, rect(cx, cy, a, b, yaw)
    if shape == "bin":
        return ObstacleKind.GENERIC, octagon(cx, cy, float(rng.uniform(0.3, 0.5)), yaw)
    if shape == "pillar":
        size = float(rng.uniform(0.4, min(0.8, 1.6 * across)))
        return ObstacleKind.PILLAR, rect(cx, cy, size, size, float(rng.choice([0, math.pi / 4])))
    if shape == "blob":  # like the hand-drawn obstacles of real-lot parking cases
        top = 1.8 if site == "edge" else 1.0
        radius = float(rng.uniform(0.5, max(0.55, min(top, 0.9 * across))))
        return ObstacleKind.GENERIC, irregular_blob(rng, cx, cy, radius, int(rng.integers(5, 9)))
    if shape == "l":
        a = float(rng.uniform(1.0, 1.8))
        b = float(rng.uniform(0.6, max(0.65, min(1.4, 1.6 * across))))
        return ObstacleKind.GENERIC, l_shape(cx, cy, a, b, float(rng.uniform(0.3, 0.5)), yaw)
    # a barrier along the closing wall
    length = float(rng.uniform(1.0, 2.5))
    return ObstacleKind.WALL, rect(cx, cy, length, float(rng.uniform(0.2, 0.3)), axis_yaw)


def place_extras(
    lot: Lot, rng: np.random.Generator, v: VehicleParams, start: np.ndarray, level: Level
) -> list[tuple[ObstacleKind, np.ndarray]]:
    """5) extra obstacles where they never close the way: empty bays, dead ends' closed ends,
    the edge of an open area."""
    assert lot.goal is not None and lot.slot is not None and lot.approach is not None
    count = int(rng.integers(EXTRA_OBSTACLES[level][0], EXTRA_OBSTACLES[level][1] + 1))
    forbidden = unary_union(
        [
            Polygon(footprint_corners(start, v)).buffer(_EXTRA_START_CLEARANCE_M),
            Polygon(footprint_corners(lot.goal, v)).buffer(_EXTRA_GOAL_CLEARANCE_M),
            lot.slot.buffer(_EXTRA_SLOT_CLEARANCE_M),
            lot.approach,
        ]
    )
    shapely.prepare(forbidden)

    def along(zone: Polygon) -> float:
        x0, y0, x1, y1 = zone.bounds
        return 0.0 if x1 - x0 >= y1 - y0 else math.pi / 2

    sites = [("bay", z, yaw) for z, yaw in lot.empty_bays]
    sites += [("dead_end", z, along(z)) for z in lot.dead_end_sites]
    sites += [("edge", z, along(z)) for z in lot.edge_sites]
    if not sites:
        return []
    kinds = {"bay": 0.5, "dead_end": 0.3, "edge": 0.2}
    weights = np.array([kinds[s[0]] / sum(1 for t in sites if t[0] == s[0]) for s in sites])
    weights /= weights.sum()
    tree = STRtree([Polygon(p) for _, p in lot.obstacles])
    extras: list[tuple[ObstacleKind, np.ndarray]] = []
    extra_shapes: list[Polygon] = []
    for _n in range(count):
        for _attempt in range(30):
            site, zone, axis = sites[int(rng.choice(len(sites), p=weights))]
            kind, verts = _extra_shape(rng, site, zone, axis)
            shape = Polygon(verts)
            if not zone.contains(shape) or forbidden.intersects(shape):
                continue
            if tree.query(shape, predicate="dwithin", distance=_OBSTACLE_GAP_M).size:
                continue
            if extra_shapes and shapely.dwithin(shape, extra_shapes, _OBSTACLE_GAP_M).any():
                continue
            extras.append((kind, verts))
            extra_shapes.append(shape)
            break
    return extras
