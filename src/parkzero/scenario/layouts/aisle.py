"""The ``aisle`` layout: one slot row beside a clear aisle, the car waiting a few metres away.

`aisle_parallel` and `aisle_bays` draw the slot row, the goal and the far side; this module adds
the start, the extra obstacles, the mirroring and the rounding (``build_aisle``, which
`parkzero.scenario.generator` dispatches to for ``layout="aisle"``).

Every scenario is laid out in a canonical frame and then, half of the time, mirrored in x:

    y < 0          the slot row: a parallel parking lane with a curb behind it, or a row of bays
                   (perpendicular, or diagonal at 45-60 degrees) with a wall or curb behind it;
                   the goal slot is near x = 0
    0 <= y <= A    the aisle (A = aisle width); no obstacle ever enters it between the start and the
                   goal, so A is the width the car really has
    y > A          the far side: a wall, a curb, or an opposite row of parked cars

Goal conventions (one per kind):
    parallel        reversed in, heading along the curb in the direction of travel (yaw 0 canonical)
    perpendicular   backed in: the car faces out of the bay, towards the aisle
    diagonal        driven in forwards, as angled bays off a one-way aisle are meant to be used

The start is in the aisle, its footprint 0.2 m clear of both sides, heading along the direction of
travel (+x canonical; -x once mirrored, with the slot on the car's left).

Difficulty: the slot length (parallel), the bay width (perpendicular, diagonal) and the aisle width
are each drawn from a sub-range of the span below, normal taking the widest third, complex the
middle third, extreme the narrowest, so the levels are monotone:

    parallel slot length   L + 0.6 .. 1.25 L + 0.5 m    (L = vehicle length; 5.29 .. 6.36 m)
    bay width              W + 0.4 .. W + 1.2 m         (W = vehicle width; 2.34 .. 3.14 m)
    aisle width            A_min .. 7.0 m, A_min = 3.5 m for parallel, 4.0 m for perpendicular,
                           3.5 m (45 deg) .. 4.0 m (60 deg) for diagonal

The aisle's lower end is not 3.5 m for bays: a 4.7 m car cannot turn square to a 3.5 m aisle with a
wall opposite and the bays beside it taken, so the lower end is about the narrowest aisle in which
the manoeuvre still works with several back-and-forth moves (design guides give 3.6 m for one-way
45-degree aisles and about 6 m for one-move perpendicular parking). The start also gets harder with
the level: its heading is within 10 / 15 / 20 degrees of the travel direction, and normal starts on
the side the manoeuvre naturally begins from (2..10 m past the slot for the reversing kinds, before
it for diagonal), complex up to 3 m and extreme up to 10 m on the wrong side. Neighbour occupancy
rises with the level, and each level adds 3 / 5 / 8 extra obstacles (pillars, boxes, L-shapes,
barriers, extra parked cars) beside the neighbours, on the far side, behind the row or at the ends
of the aisle -- never in the goal slot, in a corridor in front of it, within 1 m of the start or in
the aisle between start and goal.

Determinism: scenario `index` of a split draws from
``np.random.default_rng([seed, split_id, kind_id, level_id, index])`` (`cell.Cell.rng`) and nothing
else; a layout
that fails its checks is redrawn from the same stream. All coordinates are rounded to 1e-4 m and
angles to 1e-6 rad, so the JSON text is identical on every machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from parkzero.scenario.config import GeneratorConfig
from parkzero.scenario.io import pose_problem
from parkzero.scenario.layouts.aisle_bays import layout_bays, place_in_bay
from parkzero.scenario.layouts.aisle_parallel import layout_parallel
from parkzero.scenario.layouts.cell import Cell, redraw
from parkzero.scenario.layouts.draft import Draft, Retry, uniform
from parkzero.scenario.layouts.shapes import (
    ccw,
    footprint,
    half_extent_y,
    l_shape,
    octagon,
    pose_from_centre,
    rect,
    round_pose,
    round_xy,
)
from parkzero.scenario.model import (
    Bounds,
    Level,
    Obstacle,
    ObstacleKind,
    ParkingKind,
    Pose,
    Scenario,
)
from parkzero.vehicle import VehicleParams, footprint_corners, wrap_angle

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


@dataclass(frozen=True, slots=True)
class AisleLayout:
    """The sampled numbers behind one scenario (what `describe` returns, as a dict)."""

    layout: str  # "aisle"
    name: str
    parking_kind: str
    level: str
    split: str
    index: int
    aisle_width_m: float
    aisle_y_min_m: float  # the aisle is the strip aisle_y_min_m <= y <= aisle_y_max_m
    aisle_y_max_m: float
    row_depth_m: float  # depth of the slot row, perpendicular to the aisle
    slot_length_m: float | None  # parallel: gap between the bumpers of the two neighbours
    bay_width_m: float | None  # perpendicular, diagonal: bay width across the bay's axis
    bay_angle_deg: float | None  # perpendicular 90, diagonal 45..60
    goal_direction: str  # "reverse-in" (parallel), "backed-in", "forward-in"
    far_side: str  # wall | curb | parked | bays
    back_side: str  # curb | wall
    mirrored: bool
    start_offset_m: float  # start centre - slot centre along the travel direction
    start_yaw_offset_rad: float  # start heading - travel direction
    num_neighbours: int  # parked cars in the slot row
    num_layout_obstacles: int  # obstacles[:num_layout_obstacles] are the layout, the rest extras
    num_extra_obstacles: int
    attempts: int  # layouts drawn until one passed its checks

    def as_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


# ----------------------------------------------------------------------------------------------
# start pose and extra obstacles


def _sample_start(
    d: Draft, rng: np.random.Generator, v: VehicleParams, level: Level
) -> tuple[np.ndarray, float]:
    """Start pose in the aisle, heading +x within the level's yaw range; also returns its offset."""
    obstacles = [Obstacle(k, tuple(map(tuple, p))) for k, p in d.obstacles]
    bounds = Bounds(d.x_lo, d.x_hi, d.y_lo, d.y_hi)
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
        if corners[:, 0].min() < d.x_lo + _BOUNDS_MARGIN_M:
            continue
        if corners[:, 0].max() > d.x_hi - _BOUNDS_MARGIN_M:
            continue
        if pose_problem(bounds, obstacles, v, Pose(*pose)) is None:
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
        return box(d.x_lo, -d.row_depth_m, d.x_hi, 0.0)
    if site == "back":
        return d.back_zone
    if site == "far":
        return box(d.x_lo, d.aisle_m, d.x_hi, d.y_hi)
    return d.aisle_ends


def _place_extras(
    d: Draft, rng: np.random.Generator, v: VehicleParams, start: np.ndarray, count: int
) -> list[tuple[ObstacleKind, np.ndarray]]:
    """Extra obstacles that make the scene busier without closing the way to the goal."""
    start_fp, goal_fp = footprint(start, v), footprint(d.goal, v)
    goal_cx = d.goal[0] + v.centre_offset_m * math.cos(d.goal[2])
    corridor = box(goal_cx - d.corridor_half_m, 0.0, goal_cx + d.corridor_half_m, d.y_hi)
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
        box(d.x_lo, 0.0, float(xs.min()) - 6.0, d.aisle_m),
        box(float(xs.max()) + 6.0, 0.0, d.x_hi, d.aisle_m),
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


# ----------------------------------------------------------------------------------------------
# assembling, mirroring, rounding


def _mirror_pose(pose: np.ndarray) -> np.ndarray:
    return np.array([-pose[0], pose[1], float(wrap_angle(math.pi - pose[2]))])


def _assemble(
    cell: Cell,
    d: Draft,
    start: np.ndarray,
    extras: list[tuple[ObstacleKind, np.ndarray]],
    mirrored: bool,
    v: VehicleParams,
) -> Scenario:
    """4) mirroring, rounding to the file's grid, counter-clockwise polygons, and the loader's
    checks (`io.pose_problem`)."""
    goal = d.goal
    x_lo, x_hi = d.x_lo, d.x_hi
    polys = list(d.obstacles) + list(extras)
    if mirrored:
        start, goal = _mirror_pose(start), _mirror_pose(goal)
        x_lo, x_hi = -d.x_hi, -d.x_lo
        polys = [(k, p * [-1.0, 1.0]) for k, p in polys]
    bounds = Bounds(
        round(x_lo, 4) + 0.0, round(x_hi, 4) + 0.0, round(d.y_lo, 4) + 0.0, round(d.y_hi, 4) + 0.0
    )
    obstacles = []
    for k, p in polys:
        verts = round_xy(ccw(p))
        shape = Polygon(verts)
        if not shape.is_valid or shape.area <= 1e-6:
            raise Retry("degenerate polygon")
        if not bool(np.all(bounds.contains(np.asarray(verts)))):
            raise Retry("obstacle outside the bounds")
        obstacles.append(Obstacle(k, verts))
    start_pose, goal_pose = round_pose(start), round_pose(goal)
    for pose in (start_pose, goal_pose):
        if pose_problem(bounds, obstacles, v, pose) is not None:
            raise Retry("start or goal not free")
    meta = cell.meta("aisle")
    return Scenario(cell.name("aisle"), v, start_pose, goal_pose, bounds, tuple(obstacles), meta)


# ----------------------------------------------------------------------------------------------
# entry point (dispatched to by generator.generate(..., layout="aisle"))


def build_aisle(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    index: int,
    config: GeneratorConfig,
) -> tuple[Scenario, AisleLayout]:
    """Aisle scenario `index` of the (kind, level) cell of a split, and the numbers behind it."""
    cell = Cell.checked(kind, level, split, index, config)
    v = VehicleParams()
    rng = cell.rng()

    def draw(attempt: int) -> tuple[Scenario, AisleLayout]:
        # 1) layout: slot row, goal, aisle, far side
        if cell.kind == ParkingKind.PARALLEL:
            d = layout_parallel(rng, cell.level, v)
        else:
            d = layout_bays(rng, cell.kind, cell.level, v)
        # 2) start in the aisle
        start, offset = _sample_start(d, rng, v, cell.level)
        # 3) extra obstacles
        extras = _place_extras(d, rng, v, start, EXTRA_OBSTACLES[cell.level])
        # 4) mirror half of the scenes, round, check
        mirrored = bool(rng.random() < 0.5)
        scenario = _assemble(cell, d, start, extras, mirrored, v)
        layout = AisleLayout(
            layout="aisle",
            name=scenario.name,
            parking_kind=cell.kind.value,
            level=cell.level.value,
            split=cell.split,
            index=cell.index,
            aisle_width_m=round(d.aisle_m, 4),
            aisle_y_min_m=0.0,
            aisle_y_max_m=round(d.aisle_m, 4),
            row_depth_m=round(d.row_depth_m, 4),
            slot_length_m=None if d.slot_length_m is None else round(d.slot_length_m, 4),
            bay_width_m=None if d.bay_width_m is None else round(d.bay_width_m, 4),
            bay_angle_deg=None if d.bay_angle_deg is None else round(d.bay_angle_deg, 4),
            goal_direction=d.goal_direction,
            far_side=d.far_side,
            back_side=d.back_side,
            mirrored=mirrored,
            start_offset_m=round(offset, 4),
            start_yaw_offset_rad=round(float(start[2]), 6),
            num_neighbours=d.num_neighbours,
            num_layout_obstacles=len(d.obstacles),
            num_extra_obstacles=len(extras),
            attempts=attempt,
        )
        return scenario, layout

    return redraw(cell.name("aisle"), draw)


__all__ = ["EXTRA_OBSTACLES", "AisleLayout", "build_aisle"]
