"""Procedural parking scenarios: parallel, perpendicular and diagonal, at three difficulty levels.

This module's own scenes are the ``aisle`` layout, described below; ``layout="lot"`` in the public
functions gives the car-park scenes of ``parkzero.scenario.layouts.lot`` instead.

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
``np.random.default_rng([seed, split_id, kind_id, level_id, index])`` and nothing else; a layout
that fails its checks is redrawn from the same stream. All coordinates are rounded to 1e-4 m and
angles to 1e-6 rad, so the JSON text is identical on every machine.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from parkzero.scenario.io import pose_problem
from parkzero.scenario.model import (
    Bounds,
    Level,
    Obstacle,
    ObstacleKind,
    ParkingKind,
    Pose,
    Scenario,
    ScenarioMeta,
)
from parkzero.vehicle import VehicleParams, footprint_corners, wrap_angle

SPLITS = ("train", "test", "val")
SPLIT_FRACTIONS = {"train": 0.70, "test": 0.15, "val": 0.15}

KINDS = tuple(ParkingKind)
LEVELS = tuple(Level)
LAYOUTS = ("aisle", "lot")

EXTRA_OBSTACLES = {Level.NORMAL: 3, Level.COMPLEX: 5, Level.EXTREME: 8}
MAX_AISLE_WIDTH_M = 7.0
# The narrowest aisle each manoeuvre is still possible in (see the module docstring).
MIN_AISLE_WIDTH_M = {ParkingKind.PARALLEL: 3.5, ParkingKind.PERPENDICULAR: 4.0}
MIN_AISLE_DIAGONAL_45_M, MIN_AISLE_DIAGONAL_60_M = 3.5, 4.0
DIAGONAL_ANGLE_DEG = (45.0, 60.0)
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

# Occupancy of the bays next to the goal, of the other bays in its row, and of the far row.
_ADJACENT_OCCUPIED = {Level.NORMAL: 0.75, Level.COMPLEX: 0.9, Level.EXTREME: 1.0}
_ROW_OCCUPIED = {Level.NORMAL: 0.5, Level.COMPLEX: 0.7, Level.EXTREME: 0.85}
# Parallel lanes: chance that the gap to the next parked car is a short one (else an empty stretch).
_PARALLEL_TIGHT_GAP = {Level.NORMAL: 0.5, Level.COMPLEX: 0.7, Level.EXTREME: 0.85}

_CAR_LENGTH_M = (4.6, 5.0)
_CAR_WIDTH_M = (1.8, 2.0)
_MAX_ATTEMPTS = 100
_AISLE_MARGIN_M = 0.2  # the start footprint keeps this far from both sides of the aisle
_BOUNDS_MARGIN_M = 1.0  # ... and from the ends of the bounds
_START_CLEARANCE_M = 1.0  # extras keep this far from the start footprint
_GOAL_CLEARANCE_M = 0.5  # ... and from the goal footprint
_SLOT_CLEARANCE_M = 0.3  # ... and from the goal slot
_OBSTACLE_GAP_M = 0.1  # extras do not touch other obstacles


@dataclass(frozen=True, slots=True)
class GeneratorConfig:
    """How many scenarios each (kind, level) cell holds and the seed of the whole data set."""

    size_per_cell: int = 1000  # over all splits; the splits get 70 / 15 / 15 % of it
    seed: int = 0

    def __post_init__(self) -> None:
        for name, minimum in (("size_per_cell", 20), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"generator.{name} must be an integer, got {value!r}")
            if value < minimum:
                raise ValueError(f"generator.{name} must be >= {minimum}, got {value!r}")

    def split_size(self, split: str) -> int:
        """Scenarios per (kind, level) in this split; the three sizes add up to size_per_cell."""
        split = _split(split)
        test = round(self.size_per_cell * SPLIT_FRACTIONS["test"])
        val = round(self.size_per_cell * SPLIT_FRACTIONS["val"])
        return {"train": self.size_per_cell - test - val, "test": test, "val": val}[split]


@dataclass(frozen=True, slots=True)
class Layout:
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
# argument checking


def _kind(kind: str | ParkingKind) -> ParkingKind:
    try:
        return ParkingKind(kind)
    except ValueError:
        names = [k.value for k in ParkingKind]
        raise ValueError(f"unknown parking kind {kind!r}; one of {names}") from None


def _level(level: str | Level) -> Level:
    try:
        return Level(level)
    except ValueError:
        names = [lv.value for lv in Level]
        raise ValueError(f"unknown level {level!r}; one of {names}") from None


def _split(split: str) -> str:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; one of {list(SPLITS)}")
    return split


def _band(lo: float, hi: float, level: Level) -> tuple[float, float]:
    """The level's third of [lo, hi]: normal the top (easiest) third, extreme the bottom one."""
    third = (hi - lo) / 3.0
    k = {Level.EXTREME: 0, Level.COMPLEX: 1, Level.NORMAL: 2}[level]
    return lo + k * third, lo + (k + 1) * third


def level_ranges(
    kind: str | ParkingKind, level: str | Level, vehicle: VehicleParams | None = None
) -> dict[str, tuple[float, float]]:
    """The sub-ranges a level draws its layout numbers from (metres, degrees)."""
    kind, level = _kind(kind), _level(level)
    v = vehicle or VehicleParams()
    out: dict[str, tuple[float, float]] = {}
    if kind == ParkingKind.PARALLEL:
        out["slot_length_m"] = _band(v.length_m + 0.6, 1.25 * v.length_m + 0.5, level)
    else:
        out["bay_width_m"] = _band(v.width_m + 0.4, v.width_m + 1.2, level)
    if kind == ParkingKind.DIAGONAL:
        out["bay_angle_deg"] = DIAGONAL_ANGLE_DEG
        lo45 = _band(MIN_AISLE_DIAGONAL_45_M, MAX_AISLE_WIDTH_M, level)
        lo60 = _band(MIN_AISLE_DIAGONAL_60_M, MAX_AISLE_WIDTH_M, level)
        out["aisle_width_m"] = (lo45[0], lo60[1])  # the band moves with the angle
    else:
        out["aisle_width_m"] = _band(MIN_AISLE_WIDTH_M[kind], MAX_AISLE_WIDTH_M, level)
    return out


def _diagonal_min_aisle_m(angle_deg: float) -> float:
    t = (angle_deg - DIAGONAL_ANGLE_DEG[0]) / (DIAGONAL_ANGLE_DEG[1] - DIAGONAL_ANGLE_DEG[0])
    return MIN_AISLE_DIAGONAL_45_M + t * (MIN_AISLE_DIAGONAL_60_M - MIN_AISLE_DIAGONAL_45_M)


# ----------------------------------------------------------------------------------------------
# geometry helpers (canonical frame, numpy [N, 2] vertex arrays)


def _rect(cx: float, cy: float, length: float, width: float, yaw: float) -> np.ndarray:
    """Rectangle [4, 2] centred at (cx, cy), its length along yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * [length / 2, width / 2]
    return np.column_stack(
        [cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]]
    )


def _half_extent_y(length: float, width: float, yaw: float) -> float:
    return 0.5 * (length * abs(math.sin(yaw)) + width * abs(math.cos(yaw)))


def _octagon(cx: float, cy: float, radius: float, rot: float) -> np.ndarray:
    a = rot + np.arange(8) * (math.pi / 4) + math.pi / 8
    return np.column_stack([cx + radius * np.cos(a), cy + radius * np.sin(a)])


def _l_shape(cx: float, cy: float, a: float, b: float, t: float, yaw: float) -> np.ndarray:
    """Non-convex L of outer size a x b and arm thickness t, centred on its bounding box."""
    local = np.array([[0, 0], [a, 0], [a, t], [t, t], [t, b], [0, b]], dtype=float)
    local -= [a / 2, b / 2]
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack(
        [cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]]
    )


def _ccw(vertices: np.ndarray) -> np.ndarray:
    x, y = vertices[:, 0], vertices[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    return vertices if area2 > 0 else vertices[::-1]


def _pose_from_centre(cx: float, cy: float, yaw: float, v: VehicleParams) -> np.ndarray:
    """Rear-axle pose [3] of the car whose footprint is centred at (cx, cy)."""
    return np.array(
        [cx - v.centre_offset_m * math.cos(yaw), cy - v.centre_offset_m * math.sin(yaw), yaw]
    )


def _footprint(pose: np.ndarray, v: VehicleParams) -> Polygon:
    return Polygon(footprint_corners(pose, v))


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


# ----------------------------------------------------------------------------------------------
# the draft: a layout in the canonical frame, before extras, mirroring and rounding


@dataclass
class _Draft:
    x_lo: float
    x_hi: float
    y_lo: float
    y_hi: float
    aisle_m: float
    row_depth_m: float
    goal: np.ndarray  # rear-axle pose [3]
    slot: Polygon  # the goal slot / bay
    corridor_half_m: float  # half-width, along the aisle, of the band kept clear in front of it
    far_side: str
    back_side: str
    back_zone: Polygon  # behind the row (sidewalk or the strip behind the back wall)
    slot_length_m: float | None = None
    bay_width_m: float | None = None
    bay_angle_deg: float | None = None
    goal_direction: str = ""
    obstacles: list[tuple[ObstacleKind, np.ndarray]] = field(default_factory=list)
    num_neighbours: int = 0
    # Empty bays of the slot row, |k| >= 2 from the goal, as (centre x, centre y, axis yaw, bay).
    empty_bays: list[tuple[float, float, float, Polygon]] = field(default_factory=list)
    aisle_ends: Polygon | None = None  # where the aisle may hold extras (set with the start)

    def add(self, kind: ObstacleKind, vertices: np.ndarray) -> None:
        self.obstacles.append((kind, np.asarray(vertices, dtype=float)))

    @property
    def bounds_box(self) -> Polygon:
        return box(self.x_lo, self.y_lo, self.x_hi, self.y_hi)


def _car_dims(rng: np.random.Generator) -> tuple[float, float]:
    return _uniform(rng, _CAR_LENGTH_M), _uniform(rng, _CAR_WIDTH_M)


def _scene_extent(rng: np.random.Generator) -> tuple[float, float]:
    """x range of the bounds: 30-40 m along the aisle, the slot (at x = 0) not always central."""
    total = float(rng.uniform(30.0, 40.0))
    lo = -total * float(rng.uniform(0.42, 0.58))
    return lo, lo + total


def _parallel_lane_cars(
    d: _Draft,
    rng: np.random.Generator,
    level: Level,
    x_start: float,
    direction: int,
    lane_lo: float,
    lane_hi: float,
    curb_side: str,
) -> int:
    """Parked cars along a parallel lane from x_start towards direction (+1 / -1), until the bounds.

    The first car touches x_start with its bumper. curb_side "low" / "high" says which side of the
    lane (y = lane_lo or lane_hi) the curb is on, which the cars hug. Returns how many were placed.
    """
    edge, count = x_start, 0
    while True:
        length, width = _car_dims(rng)
        yaw = math.radians(float(rng.uniform(-1.5, 1.5)))
        car = _rect(0.0, 0.0, length, width, yaw)
        gap_curb = float(rng.uniform(0.1, 0.35))
        if curb_side == "low":
            car[:, 1] += lane_lo + gap_curb - car[:, 1].min()
            car[:, 1] -= max(0.0, car[:, 1].max() - (lane_hi - 0.02))
        else:
            car[:, 1] += lane_hi - gap_curb - car[:, 1].max()
            car[:, 1] += max(0.0, (lane_lo + 0.02) - car[:, 1].min())
        if direction > 0:
            car[:, 0] += edge - car[:, 0].min()
            if car[:, 0].max() > d.x_hi:
                return count
            edge = float(car[:, 0].max())
        else:
            car[:, 0] += edge - car[:, 0].max()
            if car[:, 0].min() < d.x_lo:
                return count
            edge = float(car[:, 0].min())
        d.add(ObstacleKind.VEHICLE, car)
        count += 1
        tight = rng.random() < _PARALLEL_TIGHT_GAP[level]
        gap = float(rng.uniform(0.6, 1.6)) if tight else float(rng.uniform(2.5, 7.0))
        edge += direction * gap


def _layout_parallel(rng: np.random.Generator, level: Level, v: VehicleParams) -> _Draft:
    ranges = level_ranges(ParkingKind.PARALLEL, level, v)
    slot_m = _uniform(rng, ranges["slot_length_m"])
    aisle_m = _uniform(rng, ranges["aisle_width_m"])
    lane_m = float(rng.uniform(2.3, 2.6))  # curb to the lane's outer edge (y = 0)
    curb_m = float(rng.uniform(0.15, 0.3))
    sidewalk_m = float(rng.uniform(1.2, 2.5))
    x_lo, x_hi = _scene_extent(rng)
    y_lo = -lane_m - curb_m - sidewalk_m

    # 1) goal in the slot: aligned with the curb, a little off its centre
    cx = float(rng.uniform(-1.0, 1.0)) * 0.25 * (slot_m - v.length_m) / 2
    # 0.25 m or more from the curb: the rear corner swings towards it while the car wriggles out
    cy = -lane_m + float(rng.uniform(0.25, 0.35)) + v.width_m / 2
    goal = _pose_from_centre(cx, cy, 0.0, v)
    slot = box(-slot_m / 2, -lane_m, slot_m / 2, 0.0)

    # 2) far side of the road: a curb, an opposite parking lane, or a wall
    far_side = str(rng.choice(["curb", "parked", "wall"], p=[0.4, 0.4, 0.2]))
    if far_side == "curb":
        y_hi = aisle_m + curb_m + float(rng.uniform(1.2, 2.5))
    elif far_side == "parked":
        far_lane_m = float(rng.uniform(2.3, 2.6))
        y_hi = aisle_m + far_lane_m + curb_m + float(rng.uniform(0.5, 1.5))
    else:
        y_hi = aisle_m + 0.3 + float(rng.uniform(0.5, 1.2))
    d = _Draft(
        x_lo=x_lo,
        x_hi=x_hi,
        y_lo=y_lo,
        y_hi=y_hi,
        aisle_m=aisle_m,
        row_depth_m=lane_m,
        goal=goal,
        slot=slot,
        corridor_half_m=slot_m / 2 + 3.0,
        far_side=far_side,
        back_side="curb",
        back_zone=box(x_lo, y_lo, x_hi, -lane_m - curb_m),
        slot_length_m=slot_m,
        goal_direction="reverse-in",
    )
    d.add(ObstacleKind.CURB, _rect((x_lo + x_hi) / 2, -lane_m - curb_m / 2, x_hi - x_lo, curb_m, 0))

    # 3) the two neighbours that make the slot, and the rest of the lane
    behind = _parallel_lane_cars(d, rng, level, -slot_m / 2, -1, -lane_m, 0.0, "low")
    ahead = _parallel_lane_cars(d, rng, level, slot_m / 2, +1, -lane_m, 0.0, "low")
    if behind == 0 or ahead == 0:
        raise _Retry("parallel slot without both neighbours")
    d.num_neighbours = behind + ahead

    if far_side == "curb":
        d.add(
            ObstacleKind.CURB,
            _rect((x_lo + x_hi) / 2, aisle_m + curb_m / 2, x_hi - x_lo, curb_m, 0),
        )
    elif far_side == "parked":
        top = aisle_m + far_lane_m
        d.add(ObstacleKind.CURB, _rect((x_lo + x_hi) / 2, top + curb_m / 2, x_hi - x_lo, curb_m, 0))
        first = x_lo + float(rng.uniform(0.2, 3.0))
        _parallel_lane_cars(d, rng, level, first, +1, aisle_m + 0.02, top, "high")
    else:
        d.add(ObstacleKind.WALL, _rect((x_lo + x_hi) / 2, aisle_m + 0.15, x_hi - x_lo, 0.3, 0))
    return d


def _bay_polygon(x_ref: float, y_mid: float, depth: float, pitch: float, axis_yaw: float):
    """Parallelogram bay whose axis (direction axis_yaw) passes through (x_ref, y_mid).

    Near and far edges are parallel to the aisle, depth apart; pitch is its width along the aisle.
    """
    u = np.array([math.cos(axis_yaw), math.sin(axis_yaw)])
    half = (depth / 2) / abs(u[1])
    near = np.array([x_ref, y_mid]) - half * u
    far = np.array([x_ref, y_mid]) + half * u
    dx = np.array([pitch / 2, 0.0])
    return Polygon([near - dx, near + dx, far + dx, far - dx])


def _place_in_bay(
    rng: np.random.Generator,
    bay: Polygon,
    axis_yaw: float,
    x_ref: float,
    y_mid: float,
    depth: float,
    bay_width: float,
    deep_side: float,
) -> np.ndarray | None:
    """A parked car's rectangle inside `bay`, jittered; None if it does not fit.

    (x_ref, y_mid) is the bay axis' midpoint, deep_side -1 / +1 whether the bay's far end is below
    or above it (the car sits towards that end).
    """
    inner = bay.buffer(-0.03)
    n_vec = np.array([math.sin(axis_yaw), -math.cos(axis_yaw)])  # across the axis
    for attempt in range(5):
        if attempt < 4:
            length, width = _car_dims(rng)
            yaw_j = math.radians(float(rng.uniform(-2.5, 2.5)))
            lateral = float(rng.uniform(-1.0, 1.0)) * max(0.0, (bay_width - width) / 2 - 0.06) * 0.8
            depth_frac = float(rng.uniform(0.0, 0.6))
        else:  # the smallest car, square in its bay
            length, width, yaw_j, lateral, depth_frac = _CAR_LENGTH_M[0], _CAR_WIDTH_M[0], 0, 0, 0
        yaw = axis_yaw + yaw_j
        hy = _half_extent_y(length, width, yaw)
        room = depth / 2 - 0.05 - hy  # how far the centre may move from the axis midpoint in y
        if room < 0:
            continue
        dy = deep_side * room * (1.0 - depth_frac)
        # move along the axis so that the centre's y changes by dy
        along = dy / math.sin(axis_yaw) if abs(math.sin(axis_yaw)) > 1e-9 else 0.0
        cx = x_ref + along * math.cos(axis_yaw) + lateral * n_vec[0]
        cy = y_mid + along * math.sin(axis_yaw) + lateral * n_vec[1]
        car = _rect(cx, cy, length, width, yaw)
        if inner.contains(Polygon(car)):
            return car
    return None


def _layout_bays(
    rng: np.random.Generator, kind: ParkingKind, level: Level, v: VehicleParams
) -> _Draft:
    ranges = level_ranges(kind, level, v)
    bay_w = _uniform(rng, ranges["bay_width_m"])
    if kind == ParkingKind.DIAGONAL:
        angle_deg = _uniform(rng, DIAGONAL_ANGLE_DEG)
        aisle_m = _uniform(rng, _band(_diagonal_min_aisle_m(angle_deg), MAX_AISLE_WIDTH_M, level))
    else:
        angle_deg = 90.0
        aisle_m = _uniform(rng, ranges["aisle_width_m"])
    theta = math.radians(angle_deg)
    pitch = bay_w / math.sin(theta)  # bay spacing along the aisle
    axis_down = -theta  # direction into a bay of the slot row
    depth = _half_extent_y(v.length_m, v.width_m, axis_down) * 2 + float(rng.uniform(0.35, 0.8))
    back_side = str(rng.choice(["wall", "curb"], p=[0.7, 0.3]))
    back_t = 0.3 if back_side == "wall" else float(rng.uniform(0.15, 0.3))
    x_lo, x_hi = _scene_extent(rng)
    y_lo = -depth - back_t - float(rng.uniform(0.8, 1.5))

    # 1) goal: backed into a perpendicular bay / driven into a diagonal one, deep in the bay
    goal_yaw = math.pi / 2 if kind == ParkingKind.PERPENDICULAR else axis_down
    hy = _half_extent_y(v.length_m, v.width_m, goal_yaw)
    cy_lo, cy_hi = -depth + 0.15 + hy, -0.05 - hy
    cy = cy_lo + float(rng.uniform(0.0, 0.5)) * (cy_hi - cy_lo)
    along = (cy + depth / 2) / math.sin(axis_down)
    lateral = float(rng.uniform(-1.0, 1.0)) * 0.2 * (bay_w - v.width_m) / 2
    cx = along * math.cos(axis_down) + lateral * math.sin(axis_down)
    cy += -lateral * math.cos(axis_down)
    goal = _pose_from_centre(cx, cy, goal_yaw, v)
    slot = _bay_polygon(0.0, -depth / 2, depth, pitch, axis_down)

    # 2) far side: a wall, or an opposite row of bays (mirrored in y) with a wall behind
    far_side = str(rng.choice(["wall", "bays"]))
    far_depth = depth + (0.0 if kind == ParkingKind.DIAGONAL else float(rng.uniform(-0.2, 0.3)))
    y_hi = aisle_m + 0.3 + float(rng.uniform(0.8, 1.5))
    if far_side == "bays":
        y_hi += far_depth
    d = _Draft(
        x_lo=x_lo,
        x_hi=x_hi,
        y_lo=y_lo,
        y_hi=y_hi,
        aisle_m=aisle_m,
        row_depth_m=depth,
        goal=goal,
        slot=slot,
        corridor_half_m=max(4.0, 1.5 * pitch),
        far_side=far_side,
        back_side=back_side,
        back_zone=box(x_lo, y_lo, x_hi, -depth - back_t),
        bay_width_m=bay_w,
        bay_angle_deg=angle_deg,
        goal_direction="backed-in" if kind == ParkingKind.PERPENDICULAR else "forward-in",
    )
    back_kind = ObstacleKind.WALL if back_side == "wall" else ObstacleKind.CURB
    d.add(back_kind, _rect((x_lo + x_hi) / 2, -depth - back_t / 2, x_hi - x_lo, back_t, 0))

    # 3) neighbours in the slot row
    bounds_box = d.bounds_box
    k_max = int(math.ceil((x_hi - x_lo) / pitch)) + 2
    for k in sorted(range(-k_max, k_max + 1), key=lambda k: (abs(k), k)):
        if k == 0:
            continue
        x_ref = k * pitch
        bay = _bay_polygon(x_ref, -depth / 2, depth, pitch, axis_down)
        if not bounds_box.contains(bay):
            continue
        p_occ = _ADJACENT_OCCUPIED[level] if abs(k) == 1 else _ROW_OCCUPIED[level]
        occupied = rng.random() < p_occ
        if occupied:
            car = _place_in_bay(rng, bay, axis_down, x_ref, -depth / 2, depth, bay_w, -1.0)
            if car is not None:
                d.add(ObstacleKind.VEHICLE, car)
                d.num_neighbours += 1
                continue
        if abs(k) >= 2:
            d.empty_bays.append((x_ref, -depth / 2, axis_down, bay))

    # 4) far side
    if far_side == "bays":
        top = aisle_m + far_depth
        d.add(ObstacleKind.WALL, _rect((x_lo + x_hi) / 2, top + 0.15, x_hi - x_lo, 0.3, 0))
        phase = float(rng.uniform(0.0, pitch))
        axis_up = theta
        for k in range(-k_max, k_max + 1):
            x_ref = phase + k * pitch
            bay = _bay_polygon(x_ref, aisle_m + far_depth / 2, far_depth, pitch, axis_up)
            if not bounds_box.contains(bay):
                continue
            if rng.random() < _ROW_OCCUPIED[level]:
                car = _place_in_bay(
                    rng, bay, axis_up, x_ref, aisle_m + far_depth / 2, far_depth, bay_w, 1.0
                )
                if car is not None:
                    d.add(ObstacleKind.VEHICLE, car)
    else:
        d.add(ObstacleKind.WALL, _rect((x_lo + x_hi) / 2, aisle_m + 0.15, x_hi - x_lo, 0.3, 0))
    return d


# ----------------------------------------------------------------------------------------------
# start pose and extra obstacles


class _Retry(Exception):
    """This draw failed a check; draw the layout again from the same stream."""


def _sample_start(
    d: _Draft, rng: np.random.Generator, v: VehicleParams, level: Level
) -> tuple[np.ndarray, float]:
    """Start pose in the aisle, heading +x within the level's yaw range; also returns its offset."""
    obstacles = [Obstacle(k, tuple(map(tuple, p))) for k, p in d.obstacles]
    bounds = Bounds(d.x_lo, d.x_hi, d.y_lo, d.y_hi)
    goal_cx = d.goal[0] + v.centre_offset_m * math.cos(d.goal[2])
    for _ in range(50):
        yaw = float(rng.uniform(-1.0, 1.0)) * math.radians(START_YAW_MAX_DEG[level])
        approach = _uniform(rng, START_APPROACH_M[level])
        offset = -approach if d.goal_direction == "forward-in" else approach
        y_span = (_AISLE_MARGIN_M, d.aisle_m - _AISLE_MARGIN_M)
        for _halve in range(8):
            hy = _half_extent_y(v.length_m, v.width_m, yaw)
            if y_span[1] - y_span[0] >= 2 * hy:
                break
            yaw *= 0.5  # too steep to fit the aisle: straighten up
        else:
            continue
        cy = float(rng.uniform(y_span[0] + hy, y_span[1] - hy))
        pose = _pose_from_centre(goal_cx + offset, cy, yaw, v)
        corners = footprint_corners(pose, v)
        if corners[:, 0].min() < d.x_lo + _BOUNDS_MARGIN_M:
            continue
        if corners[:, 0].max() > d.x_hi - _BOUNDS_MARGIN_M:
            continue
        if pose_problem(bounds, obstacles, v, Pose(*pose)) is None:
            return pose, offset
    raise _Retry("no free start pose")


def _extra_shape(
    rng: np.random.Generator, site: str, d: _Draft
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
            return ObstacleKind.PILLAR, _rect(
                cx, cy, size, size, float(rng.choice([0.0, math.pi / 4]))
            )
        return ObstacleKind.PILLAR, _octagon(cx, cy, size / 2, 0.0)
    if shape == "box":
        a, b = float(rng.uniform(0.4, 1.6)), float(rng.uniform(0.4, 1.2))
        return ObstacleKind.GENERIC, _rect(cx, cy, a, b, yaw)
    if shape == "l":
        a, b = float(rng.uniform(1.0, 2.0)), float(rng.uniform(0.8, 1.6))
        t = float(rng.uniform(0.3, 0.6))
        return ObstacleKind.GENERIC, _l_shape(cx, cy, a, b, t, yaw)
    if shape == "barrier":
        length = float(rng.uniform(1.0, 3.0))
        yaw = float(rng.choice([0.0, math.pi / 2])) + math.radians(float(rng.uniform(-10, 10)))
        return ObstacleKind.WALL, _rect(cx, cy, length, float(rng.uniform(0.2, 0.3)), yaw)
    # an extra parked car in an empty bay well away from the goal
    if not d.empty_bays:
        return None
    i = int(rng.integers(len(d.empty_bays)))
    x_ref, y_mid, axis, bay = d.empty_bays[i]
    car = _place_in_bay(rng, bay, axis, x_ref, y_mid, d.row_depth_m, d.bay_width_m or 2.5, -1.0)
    return None if car is None else (ObstacleKind.VEHICLE, car)


def _site_zone(site: str, d: _Draft) -> Polygon | None:
    if site == "row":
        return box(d.x_lo, -d.row_depth_m, d.x_hi, 0.0)
    if site == "back":
        return d.back_zone
    if site == "far":
        return box(d.x_lo, d.aisle_m, d.x_hi, d.y_hi)
    return d.aisle_ends


def _place_extras(
    d: _Draft, rng: np.random.Generator, v: VehicleParams, start: np.ndarray, count: int
) -> list[tuple[ObstacleKind, np.ndarray]]:
    """Extra obstacles that make the scene busier without closing the way to the goal."""
    start_fp, goal_fp = _footprint(start, v), _footprint(d.goal, v)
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
            raise _Retry("no room for the extra obstacles")
    return extras


def _fallback_pillar(rng: np.random.Generator, d: _Draft) -> tuple[ObstacleKind, np.ndarray]:
    x0, y0, x1, y1 = d.back_zone.bounds
    size = float(rng.uniform(0.3, 0.4))
    cx = float(rng.uniform(x0 + size, x1 - size))
    cy = float(rng.uniform(y0 + size, max(y0 + size, y1 - size)))
    return ObstacleKind.PILLAR, _rect(cx, cy, size, size, 0.0)


# ----------------------------------------------------------------------------------------------
# assembling, mirroring, rounding


def _round_xy(vertices: np.ndarray) -> tuple[tuple[float, float], ...]:
    return tuple((round(float(x), 4) + 0.0, round(float(y), 4) + 0.0) for x, y in vertices)


def _round_pose(pose: np.ndarray) -> Pose:
    """Pose rounded to 1e-4 m / 1e-6 rad, yaw snapped to the value `wrap_angle` maps to itself.

    Loading re-wraps the yaw, which moves about half of all rounded angles by one ulp; storing the
    wrapped value makes load(dump(s)) == s exactly.
    """
    yaw = round(float(wrap_angle(float(pose[2]))), 6)
    if abs(yaw) > math.pi:  # rounding pushed it past +-pi
        yaw = math.floor(math.pi * 1e6) / 1e6
    yaw = float(wrap_angle(yaw)) + 0.0
    return Pose(round(float(pose[0]), 4) + 0.0, round(float(pose[1]), 4) + 0.0, yaw)


def _mirror_pose(pose: np.ndarray) -> np.ndarray:
    return np.array([-pose[0], pose[1], float(wrap_angle(math.pi - pose[2]))])


def _rng(config: GeneratorConfig, split: str, kind: ParkingKind, level: Level, index: int):
    ids = [config.seed, SPLITS.index(split), KINDS.index(kind), LEVELS.index(level), index]
    return np.random.default_rng(ids)


def _build(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    index: int,
    config: GeneratorConfig,
) -> tuple[Scenario, Layout]:
    kind, level, split = _kind(kind), _level(level), _split(split)
    if not isinstance(config, GeneratorConfig):
        raise ValueError(f"config must be a GeneratorConfig, got {type(config).__name__}")
    size = config.split_size(split)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise ValueError(f"index must be an integer, got {index!r}")
    if not 0 <= index < size:
        raise ValueError(
            f"index {index} outside the {split} split's [0, {size}) "
            f"(size_per_cell {config.size_per_cell})"
        )
    index = int(index)
    v = VehicleParams()
    rng = _rng(config, split, kind, level, index)
    name = f"{kind.value}-{level.value}-{split}-{index:06d}"
    for attempt in range(1, _MAX_ATTEMPTS + 1):
        try:
            # 1) layout: slot row, goal, aisle, far side
            if kind == ParkingKind.PARALLEL:
                d = _layout_parallel(rng, level, v)
            else:
                d = _layout_bays(rng, kind, level, v)
            # 2) start in the aisle
            start, offset = _sample_start(d, rng, v, level)
            # 3) extra obstacles
            extras = _place_extras(d, rng, v, start, EXTRA_OBSTACLES[level])
            # 4) mirror half of the scenes, round, check
            mirrored = bool(rng.random() < 0.5)
            scenario = _assemble(
                name, d, start, extras, mirrored, v, config, kind, level, split, index
            )
        except _Retry:
            continue
        layout = Layout(
            layout="aisle",
            name=name,
            parking_kind=kind.value,
            level=level.value,
            split=split,
            index=index,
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
    raise RuntimeError(f"{name}: no valid layout in {_MAX_ATTEMPTS} draws")


def _assemble(
    name: str,
    d: _Draft,
    start: np.ndarray,
    extras: list[tuple[ObstacleKind, np.ndarray]],
    mirrored: bool,
    v: VehicleParams,
    config: GeneratorConfig,
    kind: ParkingKind,
    level: Level,
    split: str,
    index: int,
) -> Scenario:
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
        verts = _round_xy(_ccw(p))
        shape = Polygon(verts)
        if not shape.is_valid or shape.area <= 1e-6:
            raise _Retry("degenerate polygon")
        if not bool(np.all(bounds.contains(np.asarray(verts)))):
            raise _Retry("obstacle outside the bounds")
        obstacles.append(Obstacle(k, verts))
    start_pose, goal_pose = _round_pose(start), _round_pose(goal)
    for pose in (start_pose, goal_pose):
        if pose_problem(bounds, obstacles, v, pose) is not None:
            raise _Retry("start or goal not free")
    meta = ScenarioMeta(kind.value, level.value, split, index, config.seed, "aisle")
    return Scenario(name, v, start_pose, goal_pose, bounds, tuple(obstacles), meta)


# ----------------------------------------------------------------------------------------------
# public API


def _builder(layout: str) -> Callable[..., tuple[Scenario, Any]]:
    """The layout's build function: (kind, level, split, index, config) -> (scenario, numbers)."""
    if layout == "aisle":
        return _build
    if layout == "lot":
        # Imported here: the lot layout builds on this module's helpers.
        from parkzero.scenario.layouts.lot import build_lot

        return build_lot
    raise ValueError(f"unknown layout {layout!r}; one of {list(LAYOUTS)}")


def generate(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    index: int,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008 - frozen, so a shared default is safe
    *,
    layout: str = "aisle",
) -> Scenario:
    """Scenario `index` of the (kind, level) cell of a split; the same on every machine."""
    return _builder(layout)(kind, level, split, index, config)[0]


def describe(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    index: int,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008
    *,
    layout: str = "aisle",
) -> dict[str, Any]:
    """The layout numbers sampled for the scenario `generate` returns with the same arguments."""
    return _builder(layout)(kind, level, split, index, config)[1].as_dict()


def generate_many(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    n: int,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008
    start_index: int = 0,
    *,
    layout: str = "aisle",
) -> list[Scenario]:
    """Scenarios start_index .. start_index + n - 1 of one cell."""
    build = _builder(layout)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be an integer >= 0, got {n!r}")
    return [build(kind, level, split, i, config)[0] for i in range(start_index, start_index + n)]


def iter_split(
    split: str,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008
    kinds: Iterable[str | ParkingKind] | None = None,
    levels: Iterable[str | Level] | None = None,
    *,
    layout: str = "aisle",
) -> Iterator[Scenario]:
    """Every scenario of a split, round-robin over kinds x levels: index 0 of every cell first."""
    build = _builder(layout)
    split = _split(split)
    kinds_ = [_kind(k) for k in (KINDS if kinds is None else kinds)]
    levels_ = [_level(lv) for lv in (LEVELS if levels is None else levels)]
    for index in range(config.split_size(split)):
        for kind in kinds_:
            for level in levels_:
                yield build(kind, level, split, index, config)[0]
