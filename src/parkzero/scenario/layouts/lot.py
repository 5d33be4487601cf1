"""The ``lot`` layout: car parks with rows of bays, parallel spaces, islands, pillars and dead ends.

Canonical frame (metres, before one of the eight symmetries of the rectangle is applied):

    bounds          [0, X] x [0, Y], X and Y each 25-60 m; a wall (garage) or kerb (surface lot)
                    0.2-0.3 m thick runs along every side inside the bounds
    aisles          1-3 strips along x, 3.5-6.5 m wide, stacked in y; between two aisles a band of
                    two rows back to back (with nothing, a kerb, a wall or a planted median between
                    them), below the first and above the last a single row, an open paved area or
                    nothing (the aisle then runs along the perimeter)
    rows            perpendicular bays, diagonal bays (45-60 degrees, leaning with the aisle's one
                    way), or a lane of parallel spaces, facing their aisle
    cross aisles    strips along y at the left end (always) and the right end (55 % of lots), 5.0-6.5
                    m wide, joining every aisle; without the right one every aisle is a dead end at
                    the right wall. Garages put pilasters on the walls beside them (concave walls).
    row ends        kerbed islands between a cross aisle and the rows, their noses chamfered or
                    rounded so a car can turn the corner, some notched (concave); diagonal rows'
                    triangular ends, the median and the islands of one band merge into one polygon
    necks           in some lots a cross aisle narrows to 3.6-4.5 m for a few metres between two
                    junctions (a narrow corridor the car must come down)

Then the scene is transposed and/or mirrored in x and y (each with probability 1/2), so aisles run
along x or y and the bounds stay [0, width] x [0, height].

Goal conventions, as in the aisle layout: a parallel slot is reversed into, the car along the kerb
facing either way; a perpendicular bay is backed into (the car faces its aisle); a diagonal bay is
driven into forwards. The goal is an interior bay or space of a row of the scenario's kind, with a
parked car on each side; its aisle's other row is of a kind that needs no wider aisle (parallel
opposite parallel, diagonal opposite diagonal or parallel, perpendicular opposite anything).

Slack and widths by level (L = 4.689 m vehicle length, W = 1.942 m width; ``lot_level_ranges``):

    parallel slot length   normal L + 1.2 .. 1.6   complex L + 0.8 .. 1.2   extreme L + 0.5 .. 0.7
                           (gap between the bumpers of the two neighbours)
    bay width              normal W + 0.9 .. 1.2   complex W + 0.6 .. 0.9   extreme W + 0.4 .. 0.6
                           (across the bay's axis; every bay row of the lot uses the same band)
    aisle width            the top / middle / bottom third of [A_min, 6.5 m] for normal / complex /
                           extreme, A_min = 3.5 m parallel, 4.1 m perpendicular, 3.5 (45 deg) ..
                           4.0 m (60 deg) diagonal; an aisle takes the A_min of its rows' kinds
    cross aisle width      normal 6.0 .. 6.5, complex 5.5 .. 6.0, extreme 5.0 .. 5.5 m
    neck                   chance 0.2 / 0.35 / 0.5, width 4.2-4.5 / 3.9-4.2 / 3.6-3.9 m
    clutter                bays occupied 55 / 75 / 90 %, badly parked 8 / 15 / 25 % of the parked
                           cars away from the goal (skewed up to 10 degrees, over a line, standing
                           out 0.15 / 0.3 / 0.4 m into the aisle), 3-6 / 6-10 / 10-15 extra
                           obstacles (bins, motorbikes, trolley shelters, L-shapes, barriers,
                           irregular blobs) in empty bays, at the closed ends of dead ends and along
                           the edge of an open area

Parked cars are 4.2-5.2 m long and 1.7-2.0 m wide. Garages (40 %) have walls and pillars on the bay
lines; surface lots have kerbs, planted medians and tree islands in place of a bay.

The start is on drivable space (an aisle, a cross aisle or the open area; footprint inside it,
0.25 m clear of every obstacle), its centre 5-45 m from the goal's, at any heading: along its
aisle either way within 15 / 25 / 35 degrees, or (one in five) uniform. Half of them face away from
the slot; most are in another aisle, behind rows of parked cars, where no Reeds-Shepp curve
reaches the goal without a collision. Extra obstacles keep 1 m from the start and 0.5 m from the
goal, stay out of the goal's slot and out of the aisle in front of it, and never stand in an aisle
the car has to drive: only at the closed end of a dead end, where the start is never placed.

Determinism: scenario ``index`` of a split draws only from ``np.random.default_rng([seed,
split_id, kind_id, level_id, index, LOT_STREAM])``, apart from the aisle layout's stream; a draw
that fails its checks is redrawn from the same stream. Coordinates are rounded as in the aisle
layout (1e-4 m, 1e-6 rad), so the JSON text is identical on every machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from parkzero.scenario.generator import (
    KINDS,
    LEVELS,
    SPLITS,
    GeneratorConfig,
    _band,
    _half_extent_y,
    _kind,
    _l_shape,
    _level,
    _octagon,
    _pose_from_centre,
    _rect,
    _Retry,
    _round_pose,
    _round_xy,
    _split,
)
from parkzero.scenario.layouts.lot_shapes import (
    chamfered_box,
    irregular_blob,
    pilaster_wall,
    polygons_of,
)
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

__all__ = ["LOT_STREAM", "LotLayout", "build_lot", "lot_level_ranges"]

LOT_STREAM = 0x4C4F54  # "LOT": the sixth seed word, which the aisle layout's seeds do not have

MAP_SIZE_M = (25.0, 60.0)
START_DISTANCE_M = (5.0, 45.0)
MAX_AISLE_WIDTH_M = 6.5
MIN_AISLE_WIDTH_M = {ParkingKind.PARALLEL: 3.5, ParkingKind.PERPENDICULAR: 4.1}
MIN_AISLE_DIAGONAL_45_M, MIN_AISLE_DIAGONAL_60_M = 3.5, 4.0
DIAGONAL_ANGLE_DEG = (45.0, 60.0)
# Slack over the vehicle's length (parallel) or width (bays), by level.
PARALLEL_SLACK_M = {Level.NORMAL: (1.2, 1.6), Level.COMPLEX: (1.05, 1.2), Level.EXTREME: (0.5, 0.7)}
BAY_SLACK_M = {Level.NORMAL: (0.9, 1.2), Level.COMPLEX: (0.6, 0.9), Level.EXTREME: (0.4, 0.6)}
CROSS_AISLE_WIDTH_M = {
    Level.NORMAL: (6.0, 6.5),
    Level.COMPLEX: (5.5, 6.0),
    Level.EXTREME: (5.0, 5.5),
}
NECK_WIDTH_M = {Level.NORMAL: (4.2, 4.5), Level.COMPLEX: (3.9, 4.2), Level.EXTREME: (3.6, 3.9)}
NECK_CHANCE = {Level.NORMAL: 0.3, Level.COMPLEX: 0.45, Level.EXTREME: 0.6}
OCCUPANCY = {Level.NORMAL: 0.55, Level.COMPLEX: 0.75, Level.EXTREME: 0.9}
BADLY_PARKED = {Level.NORMAL: 0.08, Level.COMPLEX: 0.15, Level.EXTREME: 0.25}
PROTRUSION_M = {Level.NORMAL: 0.15, Level.COMPLEX: 0.3, Level.EXTREME: 0.4}
EXTRA_OBSTACLES = {Level.NORMAL: (3, 6), Level.COMPLEX: (6, 10), Level.EXTREME: (10, 15)}
START_YAW_JITTER_DEG = {Level.NORMAL: 15.0, Level.COMPLEX: 25.0, Level.EXTREME: 35.0}
# Chance that the start is drawn near the slot in its own aisle (centres 5-12 m apart), where a
# Reeds-Shepp curve straight in is sometimes free; otherwise anywhere on the drivable space.
NEAR_START_CHANCE = {Level.NORMAL: 0.3, Level.COMPLEX: 0.2, Level.EXTREME: 0.1}
NEAR_START_M = 12.0
# Parallel lanes: chance that the gap to the next parked car is a short one (else an empty stretch).
TIGHT_GAP_CHANCE = {Level.NORMAL: 0.45, Level.COMPLEX: 0.65, Level.EXTREME: 0.85}

CAR_LENGTH_M = (4.2, 5.2)
CAR_WIDTH_M = (1.7, 2.0)
PERPENDICULAR_DEPTH_M = (5.0, 5.5)
PARALLEL_LANE_M = (2.3, 2.6)
END_ISLAND_M = (1.5, 3.0)  # length along the aisle of the islands at the row ends
GARAGE_CHANCE = 0.4
RIGHT_CROSS_AISLE_CHANCE = 0.55

_MAX_ATTEMPTS = 100
_START_CLEARANCE_M = 0.25  # the start footprint keeps this far from every obstacle
_START_DRIVABLE_MARGIN_M = 0.15  # ... and this far inside the drivable space
_EXTRA_START_CLEARANCE_M = 1.0  # extras keep this far from the start footprint
_EXTRA_GOAL_CLEARANCE_M = 0.5  # ... and from the goal footprint
_EXTRA_SLOT_CLEARANCE_M = 0.3  # ... and from the goal slot
_OBSTACLE_GAP_M = 0.1  # extras do not touch other obstacles
_CAR_GAP_M = 0.05  # parked cars keep this far from pillars and from a badly parked neighbour
_DEAD_END_SITE_M = 1.5  # extras in a dead end stand within this of its closing wall
_APPROACH_MARGIN_M = 3.5  # the aisle in front of the goal is clear this far beyond its slot


@dataclass(frozen=True, slots=True)
class LotLayout:
    """The sampled numbers behind one lot scenario (what `describe` returns, as a dict)."""

    layout: str  # "lot"
    name: str
    parking_kind: str
    level: str
    split: str
    index: int
    width_m: float  # the bounds: [0, width_m] x [0, height_m]
    height_m: float
    symmetry: str  # "identity", or "+"-joined transpose / mirror_x / mirror_y, in that order
    style: str  # garage | surface
    num_aisles: int
    aisle_widths_m: tuple[float, ...]
    goal_aisle_width_m: float
    cross_aisle_widths_m: tuple[float, ...]  # left, then right when there is one
    dead_ends: bool  # no right cross aisle: every aisle ends at a wall
    neck_width_m: float | None
    row_kinds: tuple[str, ...]  # bottom to top, in the canonical frame
    slot_length_m: float | None  # parallel: gap between the bumpers of the two neighbours
    bay_width_m: float | None  # perpendicular, diagonal: across the bay's axis
    bay_angle_deg: float | None  # perpendicular 90, diagonal 45..60
    goal_direction: str  # "reverse-in" (parallel), "backed-in", "forward-in"
    goal_aisle_yaw_rad: float  # direction of the goal's aisle in the scenario's frame (0 or pi/2)
    start_region: str  # goal_aisle | other_aisle | cross_aisle | open_area
    start_distance_m: float  # start footprint centre to goal footprint centre
    start_facing_away: bool  # the start heading points away from the goal (> 90 degrees)
    num_parked: int
    num_islands: int
    num_pillars: int
    num_extra_obstacles: int
    attempts: int  # layouts drawn until one passed its checks

    def as_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


# ----------------------------------------------------------------------------------------------
# level bands


def _min_aisle_m(kind: ParkingKind, angle_deg: float) -> float:
    if kind != ParkingKind.DIAGONAL:
        return MIN_AISLE_WIDTH_M[kind]
    t = (angle_deg - DIAGONAL_ANGLE_DEG[0]) / (DIAGONAL_ANGLE_DEG[1] - DIAGONAL_ANGLE_DEG[0])
    return MIN_AISLE_DIAGONAL_45_M + t * (MIN_AISLE_DIAGONAL_60_M - MIN_AISLE_DIAGONAL_45_M)


def lot_level_ranges(
    kind: str | ParkingKind, level: str | Level, vehicle: VehicleParams | None = None
) -> dict[str, tuple[float, float]]:
    """The ranges a level draws the goal's slot, its aisle and the cross aisles from (m, deg)."""
    kind, level = _kind(kind), _level(level)
    v = vehicle or VehicleParams()
    out: dict[str, tuple[float, float]] = {}
    if kind == ParkingKind.PARALLEL:
        lo, hi = PARALLEL_SLACK_M[level]
        out["slot_length_m"] = (v.length_m + lo, v.length_m + hi)
    else:
        lo, hi = BAY_SLACK_M[level]
        out["bay_width_m"] = (v.width_m + lo, v.width_m + hi)
    if kind == ParkingKind.DIAGONAL:
        out["bay_angle_deg"] = DIAGONAL_ANGLE_DEG
        a45 = _band(_min_aisle_m(kind, DIAGONAL_ANGLE_DEG[0]), MAX_AISLE_WIDTH_M, level)
        a60 = _band(_min_aisle_m(kind, DIAGONAL_ANGLE_DEG[1]), MAX_AISLE_WIDTH_M, level)
        out["aisle_width_m"] = (a45[0], a60[1])  # the band moves with the angle
    else:
        out["aisle_width_m"] = _band(MIN_AISLE_WIDTH_M[kind], MAX_AISLE_WIDTH_M, level)
    out["cross_aisle_width_m"] = CROSS_AISLE_WIDTH_M[level]
    out["neck_width_m"] = NECK_WIDTH_M[level]
    return out


# ----------------------------------------------------------------------------------------------
# the plan of the lot: aisles, rows, cross aisles (canonical frame)


@dataclass
class _Aisle:
    y0: float
    width_m: float
    x0: float = 0.0
    x1: float = 0.0

    @property
    def y1(self) -> float:
        return self.y0 + self.width_m

    @property
    def rect(self) -> Polygon:
        return box(self.x0, self.y0, self.x1, self.y1)


@dataclass
class _Row:
    """A row facing one aisle: bays (perpendicular, diagonal) or a lane of parallel spaces."""

    kind: ParkingKind
    aisle: int
    out: int  # -1: the row lies below its aisle (y < aisle.y0), +1: above it
    depth_m: float
    angle_deg: float = 90.0
    lean: int = 1  # diagonal bays are entered driving along +x (1) or -x (-1)
    bay_w: float = 0.0
    edge_y: float = 0.0  # the row's aisle-side line
    x0: float = 0.0
    x1: float = 0.0
    first_x: float = 0.0  # x of bay 0's near-left corner
    n_bays: int = 0

    @property
    def back_y(self) -> float:
        return self.edge_y + self.out * self.depth_m

    @property
    def y_lo(self) -> float:
        return min(self.edge_y, self.back_y)

    @property
    def y_hi(self) -> float:
        return max(self.edge_y, self.back_y)

    @property
    def is_bays(self) -> bool:
        return self.kind != ParkingKind.PARALLEL

    @property
    def pitch_m(self) -> float:
        return self.bay_w / math.sin(math.radians(self.angle_deg))

    @property
    def shift_m(self) -> float:
        """x offset of a bay's back edge against its aisle edge (0 for perpendicular bays)."""
        t = math.radians(self.angle_deg)
        return self.lean * self.depth_m * math.cos(t) / math.sin(t)

    @property
    def axis_yaw(self) -> float:
        """Direction from the aisle into a bay, along its axis."""
        t = math.radians(self.angle_deg)
        return math.atan2(self.out * math.sin(t), self.lean * math.cos(t))

    def bay(self, k: int) -> np.ndarray:
        a, p, s = self.first_x + k * self.pitch_m, self.pitch_m, self.shift_m
        e, b = self.edge_y, self.back_y
        return np.array([(a, e), (a + p, e), (a + p + s, b), (a + s, b)], dtype=float)

    def near_mid(self, k: int) -> np.ndarray:
        return np.array([self.first_x + (k + 0.5) * self.pitch_m, self.edge_y])

    def bay_contains(self, k: int, points: np.ndarray, margin_m: float) -> bool:
        """Whether points [N, 2] lie in bay k at least margin_m inside its four sides.

        Analytic, not shapely: the test runs for every car tried in every bay. The side lines
        are slanted; a point's distance to one is its horizontal offset times sin(angle).
        """
        x, y = points[:, 0], points[:, 1]
        depth = (y - self.edge_y) * self.out  # 0 at the aisle edge, depth_m at the back
        if depth.min() < margin_m or depth.max() > self.depth_m - margin_m:
            return False
        left = self.first_x + k * self.pitch_m + self.shift_m * depth / self.depth_m
        sin_t = math.sin(math.radians(self.angle_deg))
        offset = (x - left) * sin_t
        return bool(offset.min() >= margin_m and offset.max() <= self.bay_w - margin_m)

    def band_contains(self, points: np.ndarray, stand_out_m: float, margin_m: float) -> bool:
        """Whether points [N, 2] lie within the row's x range and depth, margin_m inside, where
        the row reaches stand_out_m into its aisle."""
        x, y = points[:, 0], points[:, 1]
        depth = (y - self.edge_y) * self.out
        return bool(
            depth.min() >= margin_m - stand_out_m
            and depth.max() <= self.depth_m - margin_m
            and x.min() >= self.x0 + margin_m
            and x.max() <= self.x1 - margin_m
        )

    def bay_point(self, k: int, dist_from_edge_m: float, lateral_m: float) -> np.ndarray:
        """Point on bay k's axis dist_from_edge_m from the aisle edge, moved lateral_m across it."""
        t = math.radians(self.angle_deg)
        yaw = self.axis_yaw
        along = dist_from_edge_m / math.sin(t)
        u = np.array([math.cos(yaw), math.sin(yaw)])
        n = np.array([-u[1], u[0]])
        return self.near_mid(k) + along * u + lateral_m * n


@dataclass
class _Lot:
    """The draft of one lot in the canonical frame, before extras, symmetry and rounding."""

    width_m: float
    height_m: float
    style: str
    aisles: list[_Aisle]
    rows: list[_Row]
    goal_row: int
    cross: list[tuple[float, float]]  # x ranges of the cross aisles
    drive_y: tuple[float, float]  # y range of the cross aisles
    open_area: Polygon | None
    dead_ends: bool
    obstacles: list[tuple[ObstacleKind, np.ndarray]] = field(default_factory=list)
    blocked: list[Polygon] = field(default_factory=list)  # necks: drivable space taken away
    neck_width_m: float | None = None
    num_islands: int = 0
    num_pillars: int = 0
    num_parked: int = 0
    goal: np.ndarray | None = None  # rear-axle pose [3]
    slot: Polygon | None = None
    approach: Polygon | None = None  # the aisle in front of the goal slot, kept clear
    slot_length_m: float | None = None
    empty_bays: list[tuple[Polygon, float]] = field(default_factory=list)  # (bay, axis yaw)
    dead_end_sites: list[Polygon] = field(default_factory=list)
    edge_sites: list[Polygon] = field(default_factory=list)

    def add(self, kind: ObstacleKind, vertices: np.ndarray) -> None:
        self.obstacles.append((kind, np.asarray(vertices, dtype=float)))

    @property
    def goal_aisle(self) -> _Aisle:
        return self.aisles[self.rows[self.goal_row].aisle]


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _car_dims(rng: np.random.Generator) -> tuple[float, float]:
    return _uniform(rng, CAR_LENGTH_M), _uniform(rng, CAR_WIDTH_M)


_ROW_KIND_WEIGHTS = (
    (ParkingKind.PERPENDICULAR, ParkingKind.DIAGONAL, ParkingKind.PARALLEL),
    (0.5, 0.25, 0.25),
)


def _row_kind(rng: np.random.Generator, goal_kind: ParkingKind, opposite_goal: bool) -> ParkingKind:
    """A row's kind; the goal aisle's other row is of a kind that needs no wider aisle."""
    if opposite_goal and goal_kind == ParkingKind.PARALLEL:
        return ParkingKind.PARALLEL
    if opposite_goal and goal_kind == ParkingKind.DIAGONAL:
        return ParkingKind.DIAGONAL if rng.random() < 0.7 else ParkingKind.PARALLEL
    kinds, p = _ROW_KIND_WEIGHTS
    return kinds[int(rng.choice(len(kinds), p=p))]


def _row_depth_m(rng: np.random.Generator, row: _Row, v: VehicleParams) -> float:
    if row.kind == ParkingKind.PARALLEL:
        return _uniform(rng, PARALLEL_LANE_M)
    if row.kind == ParkingKind.PERPENDICULAR:
        return _uniform(rng, PERPENDICULAR_DEPTH_M)
    t = math.radians(row.angle_deg)
    return v.length_m * math.sin(t) + v.width_m * math.cos(t) + float(rng.uniform(0.35, 0.8))


def _plan(rng: np.random.Generator, kind: ParkingKind, level: Level, v: VehicleParams) -> _Lot:
    """1) the lot's plan: aisles and rows stacked in y, cross aisles and row ends in x."""
    style = "garage" if rng.random() < GARAGE_CHANCE else "surface"
    n_aisles = int(rng.choice([1, 2, 3], p=[0.25, 0.5, 0.25]))
    # Every aisle has a row or an open area on both sides, never the perimeter: the cross aisles
    # run on past the outermost aisles, so every corner is a T, not an L (a car leaving a narrow
    # aisle at an L-corner has to hit one exact sweep, which today's planners rarely find).
    top = str(rng.choice(["row", "open"], p=[0.8, 0.2]))
    # 1.1) rows as (aisle, side), bottom to top
    sides: list[tuple[int, int]] = [(0, -1)]
    for i in range(n_aisles - 1):
        sides += [(i, +1), (i + 1, -1)]
    if top == "row":
        sides.append((n_aisles - 1, +1))
    goal_row = int(rng.integers(len(sides)))
    goal_aisle = sides[goal_row][0]
    angles = [_uniform(rng, DIAGONAL_ANGLE_DEG) for _ in range(n_aisles)]
    leans = [1 if rng.random() < 0.5 else -1 for _ in range(n_aisles)]
    bay_lo, bay_hi = BAY_SLACK_M[level]
    bay_band = (v.width_m + bay_lo, v.width_m + bay_hi)
    rows: list[_Row] = []
    for j, (a, out) in enumerate(sides):
        row_kind = kind if j == goal_row else _row_kind(rng, kind, a == goal_aisle)
        row = _Row(row_kind, a, out, 0.0, angle_deg=90.0, lean=leans[a])
        if row_kind == ParkingKind.DIAGONAL:
            row.angle_deg = angles[a]
        row.depth_m = _row_depth_m(rng, row, v)
        if row.is_bays:
            row.bay_w = _uniform(rng, bay_band)
        rows.append(row)
    # 1.2) aisle widths: the level's third of [A_min, 6.5], A_min of the most demanding row
    widths = []
    for a in range(n_aisles):
        facing = [r for r in rows if r.aisle == a]
        a_min = max((_min_aisle_m(r.kind, r.angle_deg) for r in facing), default=3.5)
        widths.append(_uniform(rng, _band(a_min, MAX_AISLE_WIDTH_M, level)))
    # 1.3) stack in y: perimeter, bottom row, aisle, (row, spine, row, aisle)*, top row / open
    wall_t = float(rng.uniform(0.2, 0.3))
    y = wall_t
    aisles: list[_Aisle] = []
    row_iter = iter(rows)
    spines: list[tuple[float, float, str]] = []  # (y0, y1, kind) between back-to-back rows
    r = next(row_iter)
    r.edge_y = y + r.depth_m
    y += r.depth_m
    for a in range(n_aisles):
        aisles.append(_Aisle(y, widths[a]))
        y += widths[a]
        if a == n_aisles - 1:
            break
        lower, upper = next(row_iter), next(row_iter)
        lower.edge_y = y
        y += lower.depth_m
        spine = _spine_kind(rng, style)
        if spine == "none" and ParkingKind.PARALLEL in (lower.kind, upper.kind):
            spine = "kerb"  # parallel spaces run along a kerb
        t = _spine_thickness_m(rng, spine)
        spines.append((y, y + t, spine))
        y += t
        upper.edge_y = y + upper.depth_m
        y += upper.depth_m
    back_kerb: tuple[float, float] | None = None
    if top == "row":
        r = next(row_iter)
        r.edge_y = y
        y += r.depth_m
    open_y0: float | None = None
    if top == "open":
        open_y0 = y
        y += float(rng.uniform(7.0, 12.0))
    if y + wall_t < MAP_SIZE_M[0]:
        # too small a lot: an open paved area on top makes up the rest
        if open_y0 is None:
            if top == "row":  # a kerb closes the top row off from it
                back_kerb = (y, y + 0.2)
                y += 0.2
            open_y0 = y
        y = MAP_SIZE_M[0] - wall_t + float(rng.uniform(0.0, 5.0))
        if y - open_y0 < 4.0:
            y = open_y0 + 4.0
    # On the file's 1e-4 m grid, so that mirroring keeps grid points on the grid.
    height = round(y + wall_t, 4)
    if height > MAP_SIZE_M[1]:
        raise _Retry("lot too tall")
    # 1.4) x: perimeter (+ pilasters), cross aisle, end island, rows, [end island, cross aisle]
    pilaster_m = float(rng.uniform(0.25, 0.4)) if style == "garage" and rng.random() < 0.6 else 0.0
    cross_l = _uniform(rng, CROSS_AISLE_WIDTH_M[level])
    right = bool(rng.random() < RIGHT_CROSS_AISLE_CHANCE)
    cross_r = _uniform(rng, CROSS_AISLE_WIDTH_M[level]) if right else 0.0
    island_l = _uniform(rng, END_ISLAND_M)
    island_r = _uniform(rng, END_ISLAND_M) if right else 0.0
    gap_r = 0.0 if right else float(rng.uniform(0.0, 0.6))
    xr0 = wall_t + pilaster_m + cross_l + island_l
    fixed_right = (island_r + cross_r + pilaster_m + wall_t) if right else (gap_r + wall_t)
    longest_pitch = max([r.pitch_m + abs(r.shift_m) for r in rows if r.is_bays], default=0.0)
    # room for the goal between two neighbours: five bays, or a slot and two long cars
    min_rows_m = max(18.0 if kind == ParkingKind.PARALLEL else 14.0, 5 * longest_pitch)
    width = round(max(float(rng.uniform(26.0, 58.0)), xr0 + min_rows_m + fixed_right), 4)
    if width > MAP_SIZE_M[1]:
        raise _Retry("lot too wide")
    xr1 = width - fixed_right
    cross = [(wall_t + pilaster_m, wall_t + pilaster_m + cross_l)]
    if right:
        cross.append((width - wall_t - pilaster_m - cross_r, width - wall_t - pilaster_m))
    aisle_x1 = cross[1][0] if right else width - wall_t
    for aisle in aisles:
        aisle.x0, aisle.x1 = cross[0][1], aisle_x1
    for r in rows:
        r.x0, r.x1 = xr0, xr1
        if r.is_bays:
            room = xr1 - xr0 - abs(r.shift_m)
            r.n_bays = int(room // r.pitch_m)
            leftover = room - r.n_bays * r.pitch_m
            r.first_x = xr0 + max(0.0, -r.shift_m) + float(rng.uniform(0.0, 1.0)) * leftover
    open_area = None
    if open_y0 is not None:
        open_area = box(wall_t + pilaster_m, open_y0, width - wall_t, height - wall_t)
    lot = _Lot(
        width_m=width,
        height_m=height,
        style=style,
        aisles=aisles,
        rows=rows,
        goal_row=goal_row,
        cross=cross,
        drive_y=(wall_t, height - wall_t),
        open_area=open_area,
        dead_ends=not right,
    )
    _add_perimeter(lot, rng, wall_t, pilaster_m)
    _add_row_ends(lot, rng, spines, back_kerb, island_l, island_r)
    _add_neck(lot, rng, level, spines)
    return lot


def _spine_kind(rng: np.random.Generator, style: str) -> str:
    if style == "garage":
        return str(rng.choice(["none", "wall", "kerb"], p=[0.4, 0.4, 0.2]))
    return str(rng.choice(["none", "kerb", "median"], p=[0.2, 0.4, 0.4]))


def _spine_thickness_m(rng: np.random.Generator, spine: str) -> float:
    return {
        "none": 0.0,
        "kerb": float(rng.uniform(0.15, 0.3)),
        "wall": float(rng.uniform(0.2, 0.3)),
        "median": float(rng.uniform(1.0, 2.5)),
    }[spine]


# ----------------------------------------------------------------------------------------------
# fixed obstacles: perimeter, row ends and medians, necks, pillars, tree islands


def _add_perimeter(lot: _Lot, rng: np.random.Generator, wall_t: float, pilaster_m: float) -> None:
    """Walls (garage) or kerbs (surface lot) inside the bounds; pilasters beside cross aisles."""
    kind = ObstacleKind.WALL if lot.style == "garage" else ObstacleKind.CURB
    w, h = lot.width_m, lot.height_m
    lot.add(kind, _rect(w / 2, wall_t / 2, w, wall_t, 0.0))
    lot.add(kind, _rect(w / 2, h - wall_t / 2, w, wall_t, 0.0))
    for side in (0, 1):
        beside_cross = side == 0 or not lot.dead_ends
        if pilaster_m > 0 and beside_cross:
            spacing = float(rng.uniform(5.0, 8.0))
            first = wall_t + float(rng.uniform(1.0, spacing))
            centres = list(np.arange(first, h - wall_t - 0.5, spacing))
            width_p = float(rng.uniform(0.4, 0.6))
            comb = pilaster_wall(wall_t, h - wall_t, 0.0, wall_t, centres, width_p, pilaster_m)
            # the comb is drawn along u with its face towards +v: (x, y) = (v, u) on the left
            verts = comb[:, ::-1].copy()
            if side == 1:
                verts[:, 0] = w - verts[:, 0]
            lot.add(kind, verts)
        else:
            x = wall_t / 2 if side == 0 else w - wall_t / 2
            lot.add(kind, _rect(x, h / 2, wall_t, h - 2 * wall_t, 0.0))


def _row_end_pieces(row: _Row) -> tuple[list[Polygon], list[Polygon]]:
    """The parts of the row outside its bays at its left and right ends (diagonal rows' triangles,
    the bit left over past the last bay)."""
    if not row.is_bays or row.n_bays == 0:
        return [], []
    e, b, s = row.edge_y, row.back_y, row.shift_m
    a0 = row.first_x
    a1 = row.first_x + row.n_bays * row.pitch_m
    left = Polygon([(row.x0, e), (a0, e), (a0 + s, b), (row.x0, b)])
    right = Polygon([(a1, e), (row.x1, e), (row.x1, b), (a1 + s, b)])

    def kept(piece: Polygon) -> list[Polygon]:
        return [piece] if piece.is_valid and piece.area > 0.02 else []

    return kept(left), kept(right)


def _add_row_ends(
    lot: _Lot,
    rng: np.random.Generator,
    spines: list[tuple[float, float, str]],
    back_kerb: tuple[float, float] | None,
    island_l: float,
    island_r: float,
) -> None:
    """Islands at both ends of every band of rows, merged with the band's kerbs and medians."""
    kind_wall = ObstacleKind.WALL
    bands: list[tuple[list[_Row], tuple[float, float, str] | None]] = []
    rows = list(lot.rows)
    # group the rows into bands: a row alone against the perimeter, or two back to back
    i, s = 0, 0
    while i < len(rows):
        r = rows[i]
        if r.out == 1 and i + 1 < len(rows) and rows[i + 1].out == -1:
            bands.append(([r, rows[i + 1]], spines[s]))
            s += 1
            i += 2
        else:
            bands.append(([r], None))
            i += 1
    x_l = lot.cross[0][1]
    x_r = lot.cross[1][0] if len(lot.cross) > 1 else None
    for band_rows, spine in bands:
        y0 = min(r.y_lo for r in band_rows)
        y1 = max(r.y_hi for r in band_rows)
        if spine is not None:
            y0, y1 = min(y0, spine[0]), max(y1, spine[1])
        aisle_below = any(r.out == 1 for r in band_rows)
        aisle_above = any(r.out == -1 for r in band_rows)
        lefts: list[Polygon] = []
        rights: list[Polygon] = []
        for r in band_rows:
            lp, rp = _row_end_pieces(r)
            lefts += lp
            rights += rp
        middle: list[Polygon] = []
        xr0, xr1 = band_rows[0].x0, band_rows[0].x1
        if spine is not None and spine[1] - spine[0] > 0:
            piece = box(xr0, spine[0], xr1, spine[1])
            if spine[2] == "wall":
                lot.add(kind_wall, np.asarray(piece.exterior.coords)[:-1])
            else:
                middle.append(piece)
        if back_kerb is not None and band_rows[-1] is lot.rows[-1] and band_rows[-1].out == 1:
            y1 = max(y1, back_kerb[1])
            middle.append(box(xr0, back_kerb[0], xr1, back_kerb[1]))
        # 2.1) the islands' noses towards the aisles are chamfered or rounded: the turning corner
        rounded = bool(rng.random() < 0.7)
        cut_b = float(rng.uniform(1.0, 2.5)) if aisle_below else 0.0
        cut_t = float(rng.uniform(1.0, 2.5)) if aisle_above else 0.0
        left = Polygon(
            chamfered_box(x_l, y0, x_l + island_l, y1, (cut_b, 0.2 * cut_b, 0.2 * cut_t, cut_t),
                          rounded=rounded)
        )  # fmt: skip
        if lot.style == "surface" and y1 - y0 > 4.0 and rng.random() < 0.3:
            # a footpath notched into the island's face: concave
            mid = float(rng.uniform(y0 + 1.5, y1 - 1.5))
            half = float(rng.uniform(0.4, 0.75))
            depth = min(0.5, 0.35 * island_l)
            left = left.difference(box(x_l - 0.1, mid - half, x_l + depth, mid + half))
        pieces_l: list[Polygon] = [left, *lefts]
        pieces_r: list[Polygon] = list(rights)
        if x_r is not None:
            right_island = Polygon(
                chamfered_box(x_r - island_r, y0, x_r, y1, (0.2 * cut_b, cut_b, cut_t, 0.2 * cut_t),
                              rounded=rounded)
            )  # fmt: skip
            pieces_r.append(right_island)
        # a median touches both ends' islands: one polygon for the whole band
        groups = [pieces_l + pieces_r + middle] if middle else [pieces_l, pieces_r]
        for g in groups:
            for verts in polygons_of(unary_union(g)):
                lot.add(ObstacleKind.CURB, verts)
                lot.num_islands += 1


def _add_neck(
    lot: _Lot, rng: np.random.Generator, level: Level, spines: list[tuple[float, float, str]]
) -> None:
    """A cross aisle narrowed between two junctions: a wall or kerb on its outer side."""
    if not spines or rng.random() >= NECK_CHANCE[level]:
        return
    i = int(rng.integers(len(spines)))
    y_lo = lot.aisles[i].y1
    y_hi = lot.aisles[i + 1].y0
    # Full width within this of a junction: a car comes out of its turn before the neck begins.
    margin = float(rng.uniform(4.0, 4.5))
    if y_hi - y_lo - 2 * margin < 1.0:
        return
    side = int(rng.integers(len(lot.cross)))
    cx0, cx1 = lot.cross[side]
    neck = _uniform(rng, NECK_WIDTH_M[level])
    depth = (cx1 - cx0) - neck
    if depth <= 0.3:
        return
    x0, x1 = (cx0, cx0 + depth) if side == 0 else (cx1 - depth, cx1)
    y0, y1 = y_lo + margin, y_hi - margin
    cut = min(0.6, depth / 2)
    # the ends towards the junctions are chamfered on the aisle side
    cuts = (0.0, cut, cut, 0.0) if side == 0 else (cut, 0.0, 0.0, cut)
    kind = ObstacleKind.WALL if lot.style == "garage" else ObstacleKind.CURB
    verts = chamfered_box(x0, y0, x1, y1, cuts)
    lot.add(kind, verts)
    lot.blocked.append(Polygon(verts))
    lot.neck_width_m = neck


def _add_pillars(lot: _Lot, rng: np.random.Generator, goal_k: int) -> list[list[Polygon]]:
    """Garage pillars on the bay lines near the back of the rows; none beside the goal bay.

    Returns per row the polygons cars of that row must avoid (pillars, tree islands).
    """
    blockers: list[list[Polygon]] = [[] for _ in lot.rows]
    if lot.style != "garage":
        return blockers
    fixed = [Polygon(p) for _, p in lot.obstacles]
    tree = STRtree(fixed)
    for j, row in enumerate(lot.rows):
        if not row.is_bays or row.n_bays < 3:
            continue
        every = int(rng.integers(2, 4))
        phase = int(rng.integers(every))
        size = float(rng.uniform(0.4, 0.6))
        octagonal = bool(rng.random() < 0.3)
        frac = float(rng.uniform(0.82, 0.9))
        for line in range(row.n_bays + 1):
            if (line - phase) % every:
                continue
            if j == lot.goal_row and line in (goal_k, goal_k + 1):
                continue
            x = row.first_x + line * row.pitch_m + frac * row.shift_m
            y = row.edge_y + row.out * frac * row.depth_m
            verts = _octagon(x, y, size / 2, 0.0) if octagonal else _rect(x, y, size, size, 0.0)
            shape = Polygon(verts)
            if tree.query(shape.buffer(0.05), predicate="intersects").size:
                continue
            lot.add(ObstacleKind.PILLAR, verts)
            lot.num_pillars += 1
            blockers[j].append(shape)
    return blockers


# ----------------------------------------------------------------------------------------------
# goal and parked cars


def _place_goal_bay(lot: _Lot, rng: np.random.Generator, v: VehicleParams) -> int:
    """2) the goal: an interior bay of its row, deep in the bay; returns the bay index."""
    row = lot.rows[lot.goal_row]
    if row.n_bays < 3:
        raise _Retry("goal row too short")
    interior = np.arange(1, row.n_bays - 1)
    if lot.dead_ends and rng.random() < 0.35:
        interior = interior[-3:]  # the dead end ahead (the paper's Fig. 6(b))
    k = int(rng.choice(interior))
    backed_in = row.kind == ParkingKind.PERPENDICULAR
    yaw = row.axis_yaw + (math.pi if backed_in else 0.0)
    hy = _half_extent_y(v.length_m, v.width_m, yaw)
    near, deep = hy + 0.05, row.depth_m - 0.15 - hy
    if deep < near:
        raise _Retry("bay too shallow for the car")
    dist = deep - float(rng.uniform(0.0, 0.5)) * (deep - near)
    bay = Polygon(row.bay(k))
    for lateral_frac in (float(rng.uniform(-1.0, 1.0)), 0.0):
        lateral = lateral_frac * 0.2 * (row.bay_w - v.width_m) / 2
        c = row.bay_point(k, dist, lateral)
        pose = _pose_from_centre(float(c[0]), float(c[1]), float(wrap_angle(yaw)), v)
        if bay.buffer(-0.02, join_style=2).contains(Polygon(footprint_corners(pose, v))):
            break
    else:
        raise _Retry("goal does not fit its bay")
    lot.goal = pose
    lot.slot = bay
    mid = row.near_mid(k)
    reach = row.pitch_m + _APPROACH_MARGIN_M + abs(row.shift_m)
    a = lot.goal_aisle
    lot.approach = box(mid[0] - reach, a.y0, mid[0] + reach, a.y1)
    return k


def _car_in_bay(
    rng: np.random.Generator,
    row: _Row,
    k: int,
    blockers: list[Polygon],
    *,
    bad: bool,
    protrusion_m: float,
) -> np.ndarray | None:
    """A parked car's rectangle in bay k, jittered (bad: skewed, over a line, standing out into
    the aisle by up to protrusion_m); None if none fits _CAR_GAP_M clear of the blockers."""
    for attempt in range(6):
        if attempt < 5:
            length, width = _car_dims(rng)
        else:  # the smallest car, square in its bay
            length, width, bad = CAR_LENGTH_M[0], CAR_WIDTH_M[0], False
        if bad:
            skew = math.radians(float(rng.uniform(4.0, 10.0))) * (1 if rng.random() < 0.5 else -1)
        else:
            skew = math.radians(float(rng.uniform(-2.5, 2.5))) if attempt < 5 else 0.0
        yaw = row.axis_yaw + skew
        hy = _half_extent_y(length, width, yaw)
        deep = row.depth_m - 0.05 - hy
        near = hy - protrusion_m if bad else hy + 0.05
        if deep < near:
            continue
        frac = float(rng.uniform(0.6, 1.0)) if bad else float(rng.uniform(0.0, 0.6))
        dist = deep - frac * (deep - near)
        room = max(0.0, (row.bay_w - width) / 2 - 0.06)
        if bad:
            lateral = (room + float(rng.uniform(0.05, 0.3))) * (1 if rng.random() < 0.5 else -1)
        elif attempt < 5:
            lateral = float(rng.uniform(-1.0, 1.0)) * 0.8 * room
        else:
            lateral = 0.0
        c = row.bay_point(k, dist, lateral)
        car = _rect(float(c[0]), float(c[1]), length, width, yaw)
        if bad:
            # stays in the row's band and x range, standing out into the aisle
            if not row.band_contains(car, protrusion_m, 0.03):
                continue
        elif not row.bay_contains(k, car, 0.03):
            continue
        if blockers and shapely.dwithin(Polygon(car), blockers, _CAR_GAP_M).any():
            continue
        return car
    return None


def _fill_bays(
    lot: _Lot, rng: np.random.Generator, level: Level, goal_k: int, blockers: list[list[Polygon]]
) -> None:
    """3) parked cars: both of the goal's neighbours, the other bays by the level's occupancy."""
    approach = lot.approach
    assert approach is not None
    for j, row in enumerate(lot.rows):
        if not row.is_bays:
            continue
        faces_goal_aisle = row.aisle == lot.rows[lot.goal_row].aisle
        island_k, island = _tree_island(lot, rng, j, goal_k)
        placed: list[Polygon] = list(blockers[j]) + island
        for k in range(row.n_bays):
            if k == island_k or (j == lot.goal_row and k == goal_k):
                continue
            bay = Polygon(row.bay(k))
            neighbour = j == lot.goal_row and abs(k - goal_k) == 1
            if not neighbour and rng.random() >= OCCUPANCY[level]:
                lot.empty_bays.append((bay, row.axis_yaw))
                continue
            bad = (
                not neighbour
                and 2 <= k < row.n_bays - 2
                and rng.random() < BADLY_PARKED[level]
                and not (faces_goal_aisle and bay.buffer(2.0).intersects(approach))
            )
            car = _car_in_bay(
                rng, row, k, placed, bad=bad, protrusion_m=PROTRUSION_M[level] if bad else 0.0
            )
            if car is None:
                if neighbour:
                    raise _Retry("no neighbour fits beside the goal")
                lot.empty_bays.append((bay, row.axis_yaw))
                continue
            lot.add(ObstacleKind.VEHICLE, car)
            lot.num_parked += 1
            if bad:  # only a car over a line can come near the next bay's car
                placed.append(Polygon(car))


def _tree_island(
    lot: _Lot, rng: np.random.Generator, j: int, goal_k: int
) -> tuple[int | None, list[Polygon]]:
    """Surface lots: one bay of a long row planted as a kerbed island (not beside the goal);
    returns its index and the island, which a car over a line must miss."""
    row = lot.rows[j]
    if lot.style != "surface" or row.n_bays < 8 or rng.random() >= 0.35:
        return None, []
    choices = [k for k in range(2, row.n_bays - 2) if j != lot.goal_row or abs(k - goal_k) > 2]
    if not choices:
        return None, []
    k = int(rng.choice(choices))
    shape = Polygon(row.bay(k)).buffer(-0.1, join_style=2)
    lot.add(ObstacleKind.CURB, np.asarray(shape.exterior.coords, dtype=float)[:-1])
    lot.num_islands += 1
    return k, [shape]


def _lane_car(
    rng: np.random.Generator, row: _Row, *, bad: bool, protrusion_m: float, length_m: float
) -> np.ndarray:
    """A parallel-parked car at x = 0 along the kerb at the row's back (bad: standing out)."""
    width = _uniform(rng, CAR_WIDTH_M)
    skew = float(rng.uniform(-1.5, 1.5)) + (float(rng.uniform(2.0, 4.0)) if bad else 0.0)
    car = _rect(0.0, 0.0, length_m, width, math.radians(skew))
    gap = float(rng.uniform(0.1, 0.35)) + (protrusion_m if bad else 0.0)
    limit = 0.02 if not bad else -protrusion_m  # how far inside the edge the car must stay
    if row.out == -1:  # the kerb is below
        car[:, 1] += row.back_y + gap - car[:, 1].min()
        car[:, 1] -= max(0.0, car[:, 1].max() - (row.edge_y - limit))
    else:
        car[:, 1] += row.back_y - gap - car[:, 1].max()
        car[:, 1] += max(0.0, (row.edge_y + limit) - car[:, 1].min())
    return car


def _fill_lane(
    lot: _Lot,
    rng: np.random.Generator,
    level: Level,
    row: _Row,
    edge_x: float,
    direction: int,
    *,
    allow_bad: bool,
) -> None:
    """Parked cars along a lane from edge_x towards direction (+1 / -1) until the row's end."""
    approach = lot.approach
    assert approach is not None
    while True:
        gap_tight = rng.random() < TIGHT_GAP_CHANCE[level]
        edge_x += direction * (
            float(rng.uniform(0.6, 1.6)) if gap_tight else float(rng.uniform(2.5, 7.0))
        )
        bad = allow_bad and rng.random() < BADLY_PARKED[level]
        car = _lane_car(
            rng,
            row,
            bad=bad,
            protrusion_m=PROTRUSION_M[level],
            length_m=_uniform(rng, CAR_LENGTH_M),
        )
        if direction > 0:
            car[:, 0] += edge_x - car[:, 0].min()
            if car[:, 0].max() > row.x1 - 0.05:
                return
            edge_x = float(car[:, 0].max())
        else:
            car[:, 0] += edge_x - car[:, 0].max()
            if car[:, 0].min() < row.x0 + 0.05:
                return
            edge_x = float(car[:, 0].min())
        if bad and Polygon(car).buffer(2.0).intersects(approach):
            continue  # no one stands out in front of the goal: leave the space empty
        lot.add(ObstacleKind.VEHICLE, car)
        lot.num_parked += 1


def _place_goal_lane(lot: _Lot, rng: np.random.Generator, level: Level, v: VehicleParams) -> None:
    """2) + 3) parallel goal: a slot between two parked cars, reversed into along the kerb."""
    row = lot.rows[lot.goal_row]
    lo, hi = PARALLEL_SLACK_M[level]
    slot = v.length_m + _uniform(rng, (lo, hi))
    room = CAR_LENGTH_M[1] + 0.2
    x_lo, x_hi = row.x0 + room + slot / 2, row.x1 - room - slot / 2
    if x_hi < x_lo:
        raise _Retry("lane too short for the slot")
    x_s = _uniform(rng, (x_lo, x_hi))
    if lot.dead_ends and rng.random() < 0.35:
        x_s = x_hi - float(rng.uniform(0.0, min(6.0, x_hi - x_lo)))
    lot.slot_length_m = slot
    lot.slot = box(x_s - slot / 2, row.y_lo, x_s + slot / 2, row.y_hi)
    a = lot.goal_aisle
    reach = slot / 2 + _APPROACH_MARGIN_M
    lot.approach = box(x_s - reach, a.y0, x_s + reach, a.y1)
    # 2.1) the two neighbours, bumpers exactly slot apart
    behind = _lane_car(rng, row, bad=False, protrusion_m=0.0, length_m=_uniform(rng, CAR_LENGTH_M))
    behind[:, 0] += (x_s - slot / 2) - behind[:, 0].max()
    ahead = _lane_car(rng, row, bad=False, protrusion_m=0.0, length_m=_uniform(rng, CAR_LENGTH_M))
    ahead[:, 0] += (x_s + slot / 2) - ahead[:, 0].min()
    for car in (behind, ahead):
        lot.add(ObstacleKind.VEHICLE, car)
        lot.num_parked += 1
    # 2.2) the goal: along the kerb, facing either way, a little off the slot's centre
    heading = 0.0 if rng.random() < 0.5 else math.pi
    cx = x_s + float(rng.uniform(-1.0, 1.0)) * 0.25 * (slot - v.length_m) / 2
    kerb_gap = float(rng.uniform(0.25, 0.35))  # the rear corner swings towards the kerb
    cy = row.back_y - row.out * (kerb_gap + v.width_m / 2)
    lot.goal = _pose_from_centre(cx, cy, heading, v)
    # 3) the rest of the lane
    _fill_lane(lot, rng, level, row, float(behind[:, 0].min()), -1, allow_bad=True)
    _fill_lane(lot, rng, level, row, float(ahead[:, 0].max()), +1, allow_bad=True)


def _fill_other_lanes(lot: _Lot, rng: np.random.Generator, level: Level) -> None:
    for j, row in enumerate(lot.rows):
        if row.is_bays or j == lot.goal_row:
            continue
        _fill_lane(lot, rng, level, row, row.x0, +1, allow_bad=True)


# ----------------------------------------------------------------------------------------------
# sites for extras, the start, the extras


def _sites(lot: _Lot) -> None:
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


def _drivable(lot: _Lot) -> list[tuple[str, Polygon, float, float]]:
    """(region name, rectangle, axis yaw, weight) of the drivable space, canonical frame."""
    goal_aisle = lot.rows[lot.goal_row].aisle
    others = [a for i, a in enumerate(lot.aisles) if i != goal_aisle]
    regions = [("goal_aisle", lot.aisles[goal_aisle].rect, 0.0, 0.3)]
    regions += [("other_aisle", a.rect, 0.0, 0.35 / len(others)) for a in others]
    y_lo, y_hi = lot.drive_y
    regions += [
        ("cross_aisle", box(cx0, y_lo, cx1, y_hi), math.pi / 2, 0.25 / len(lot.cross))
        for cx0, cx1 in lot.cross
    ]
    if lot.open_area is not None:
        regions.append(("open_area", lot.open_area, 0.0, 0.1))
    return regions


def _sample_start(
    lot: _Lot, rng: np.random.Generator, v: VehicleParams, level: Level, tree: STRtree
) -> tuple[np.ndarray, str]:
    """4) the start: on drivable space, clear of obstacles, 5-45 m from the goal, any heading."""
    assert lot.goal is not None
    regions = _drivable(lot)
    space = unary_union([r[1] for r in regions])
    if lot.blocked:
        space = space.difference(unary_union(lot.blocked))
    space = space.buffer(-_START_DRIVABLE_MARGIN_M, join_style=2)
    keep_off = unary_union(lot.dead_end_sites) if lot.dead_end_sites else None
    weights = np.array([r[3] for r in regions])
    weights /= weights.sum()
    goal_c = lot.goal[:2] + v.centre_offset_m * np.array(
        [math.cos(lot.goal[2]), math.sin(lot.goal[2])]
    )
    jitter = math.radians(START_YAW_JITTER_DEG[level])
    near = bool(rng.random() < NEAR_START_CHANCE[level])
    max_distance = NEAR_START_M if near else START_DISTANCE_M[1]
    for _ in range(400):
        if near:
            name, rect, axis, _w = regions[0]  # the goal's aisle, within reach of the slot
            rect = rect.intersection(
                box(goal_c[0] - NEAR_START_M, rect.bounds[1], goal_c[0] + NEAR_START_M,
                    rect.bounds[3])
            )  # fmt: skip
        else:
            name, rect, axis, _w = regions[int(rng.choice(len(regions), p=weights))]
        x0, y0, x1, y1 = rect.bounds
        cx, cy = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
        if rng.random() < 0.2:
            yaw = float(rng.uniform(-math.pi, math.pi))
        else:
            flip = math.pi if rng.random() < 0.5 else 0.0
            yaw = axis + flip + float(rng.uniform(-jitter, jitter))
        distance = math.hypot(cx - goal_c[0], cy - goal_c[1])
        if not START_DISTANCE_M[0] <= distance <= max_distance:
            continue
        pose = _pose_from_centre(cx, cy, float(wrap_angle(yaw)), v)
        body = Polygon(footprint_corners(pose, v))
        if not space.contains(body):
            continue
        if keep_off is not None and body.intersects(keep_off):
            continue
        if tree.query(body.buffer(_START_CLEARANCE_M), predicate="intersects").size:
            continue
        return pose, name
    raise _Retry("no free start pose")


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
        return ObstacleKind.VEHICLE, _rect(cx, cy, length, width, yaw)
    if shape == "box":  # trolley shelter, skip, ticket machine
        a = float(rng.uniform(0.5, 1.8))
        b = float(rng.uniform(0.4, min(1.3, 1.6 * across)))
        return ObstacleKind.GENERIC, _rect(cx, cy, a, b, yaw)
    if shape == "bin":
        return ObstacleKind.GENERIC, _octagon(cx, cy, float(rng.uniform(0.3, 0.5)), yaw)
    if shape == "pillar":
        size = float(rng.uniform(0.4, min(0.8, 1.6 * across)))
        return ObstacleKind.PILLAR, _rect(cx, cy, size, size, float(rng.choice([0, math.pi / 4])))
    if shape == "blob":  # like the hand-drawn obstacles of real-lot parking cases
        top = 1.8 if site == "edge" else 1.0
        radius = float(rng.uniform(0.5, max(0.55, min(top, 0.9 * across))))
        return ObstacleKind.GENERIC, irregular_blob(rng, cx, cy, radius, int(rng.integers(5, 9)))
    if shape == "l":
        a = float(rng.uniform(1.0, 1.8))
        b = float(rng.uniform(0.6, max(0.65, min(1.4, 1.6 * across))))
        return ObstacleKind.GENERIC, _l_shape(cx, cy, a, b, float(rng.uniform(0.3, 0.5)), yaw)
    # a barrier along the closing wall
    length = float(rng.uniform(1.0, 2.5))
    return ObstacleKind.WALL, _rect(cx, cy, length, float(rng.uniform(0.2, 0.3)), axis_yaw)


def _place_extras(
    lot: _Lot, rng: np.random.Generator, v: VehicleParams, start: np.ndarray, level: Level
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


# ----------------------------------------------------------------------------------------------
# symmetry, rounding, assembling


def _symmetry(rng: np.random.Generator) -> tuple[bool, bool, bool]:
    return bool(rng.random() < 0.5), bool(rng.random() < 0.5), bool(rng.random() < 0.5)


def _symmetry_name(sym: tuple[bool, bool, bool]) -> str:
    names = [n for n, on in zip(("transpose", "mirror_x", "mirror_y"), sym, strict=True) if on]
    return "+".join(names) or "identity"


def _apply_points(
    points: np.ndarray, sym: tuple[bool, bool, bool], w: float, h: float
) -> np.ndarray:
    transpose, mirror_x, mirror_y = sym
    x, y = points[:, 0], points[:, 1]
    if transpose:
        x, y, w, h = y, x, h, w
    if mirror_x:
        x = w - x
    if mirror_y:
        y = h - y
    return np.column_stack([x, y])


def _apply_pose(pose: np.ndarray, sym: tuple[bool, bool, bool], w: float, h: float) -> np.ndarray:
    transpose, mirror_x, mirror_y = sym
    xy = _apply_points(np.asarray(pose[:2], dtype=float)[None], sym, w, h)[0]
    yaw = float(pose[2])
    if transpose:
        yaw = math.pi / 2 - yaw
    if mirror_x:
        yaw = math.pi - yaw
    if mirror_y:
        yaw = -yaw
    return np.array([xy[0], xy[1], float(wrap_angle(yaw))])


def _rng(config: GeneratorConfig, split: str, kind: ParkingKind, level: Level, index: int):
    ids = [
        config.seed,
        SPLITS.index(split),
        KINDS.index(kind),
        LEVELS.index(level),
        index,
        LOT_STREAM,
    ]
    return np.random.default_rng(ids)


def _assemble(
    name: str,
    lot: _Lot,
    start: np.ndarray,
    extras: list[tuple[ObstacleKind, np.ndarray]],
    sym: tuple[bool, bool, bool],
    v: VehicleParams,
    meta: ScenarioMeta,
) -> Scenario:
    """6) symmetry, rounding to the file's grid, counter-clockwise polygons, and the loader's
    checks (simple polygons inside the bounds; start and goal free, as `io.pose_problem` has
    it, with the polygons built once for all)."""
    assert lot.goal is not None
    w, h = lot.width_m, lot.height_m
    out_w, out_h = (h, w) if sym[0] else (w, h)
    bounds = Bounds(0.0, round(out_w, 4) + 0.0, 0.0, round(out_h, 4) + 0.0)
    polys = list(lot.obstacles) + list(extras)
    verts = [_round_xy(_apply_points(p, sym, w, h)) for _, p in polys]
    counts = np.array([len(vs) for vs in verts])
    flat = np.array([xy for vs in verts for xy in vs], dtype=float)
    if not bool(np.all(bounds.contains(flat))):
        raise _Retry("obstacle outside the bounds")
    rings = shapely.linearrings(flat, indices=np.repeat(np.arange(len(verts)), counts))
    shapes = shapely.polygons(rings)
    if not (shapely.is_valid(shapes).all() and (shapely.area(shapes) > 1e-6).all()):
        raise _Retry("degenerate polygon")
    ccw = shapely.is_ccw(rings)
    obstacles = tuple(
        Obstacle(k, vs if is_ccw else vs[::-1])
        for (k, _), vs, is_ccw in zip(polys, verts, ccw, strict=True)
    )
    start_pose = _round_pose(_apply_pose(start, sym, w, h))
    goal_pose = _round_pose(_apply_pose(lot.goal, sym, w, h))
    tree = STRtree(shapes)
    for pose in (start_pose, goal_pose):
        corners = footprint_corners(pose.as_array(), v)
        if not bool(np.all(bounds.contains(corners))):
            raise _Retry("start or goal outside the bounds")
        if tree.query(Polygon(corners), predicate="intersects").size:
            raise _Retry("start or goal not free")
    return Scenario(name, v, start_pose, goal_pose, bounds, obstacles, meta)


def _facing_away(start: Pose, goal: Pose, v: VehicleParams) -> bool:
    sc = np.array([start.x_m, start.y_m]) + v.centre_offset_m * np.array(
        [math.cos(start.yaw_rad), math.sin(start.yaw_rad)]
    )
    gc = np.array([goal.x_m, goal.y_m]) + v.centre_offset_m * np.array(
        [math.cos(goal.yaw_rad), math.sin(goal.yaw_rad)]
    )
    to_goal = gc - sc
    heading = np.array([math.cos(start.yaw_rad), math.sin(start.yaw_rad)])
    return bool(float(np.dot(to_goal, heading)) < 0.0)


def _centre_distance_m(a: Pose, b: Pose, v: VehicleParams) -> float:
    ca = np.array([a.x_m, a.y_m]) + v.centre_offset_m * np.array(
        [math.cos(a.yaw_rad), math.sin(a.yaw_rad)]
    )
    cb = np.array([b.x_m, b.y_m]) + v.centre_offset_m * np.array(
        [math.cos(b.yaw_rad), math.sin(b.yaw_rad)]
    )
    return float(np.hypot(*(ca - cb)))


# ----------------------------------------------------------------------------------------------
# public entry point (dispatched to by generator.generate(..., layout="lot"))


def build_lot(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    index: int,
    config: GeneratorConfig,
) -> tuple[Scenario, LotLayout]:
    """Lot scenario `index` of the (kind, level) cell of a split, and the numbers behind it."""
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
    name = f"lot-{kind.value}-{level.value}-{split}-{index:06d}"
    meta = ScenarioMeta(kind.value, level.value, split, index, config.seed, "lot")
    for attempt in range(1, _MAX_ATTEMPTS + 1):
        try:
            # 1) the plan: aisles, rows, cross aisles, row ends, perimeter, a neck
            lot = _plan(rng, kind, level, v)
            # 2) + 3) the goal and the parked cars (pillars first: cars keep clear of them)
            if kind == ParkingKind.PARALLEL:
                _place_goal_lane(lot, rng, level, v)
                blockers = _add_pillars(lot, rng, -10)
                _fill_bays(lot, rng, level, -10, blockers)
            else:
                goal_k = _place_goal_bay(lot, rng, v)
                blockers = _add_pillars(lot, rng, goal_k)
                _fill_bays(lot, rng, level, goal_k, blockers)
            _fill_other_lanes(lot, rng, level)
            _sites(lot)
            # 4) the start
            tree = STRtree([Polygon(p) for _, p in lot.obstacles])
            start, region = _sample_start(lot, rng, v, level, tree)
            # 5) extras
            extras = _place_extras(lot, rng, v, start, level)
            # 6) symmetry, rounding, checks
            sym = _symmetry(rng)
            scenario = _assemble(name, lot, start, extras, sym, v, meta)
        except _Retry:
            continue
        row = lot.rows[lot.goal_row]
        goal_dir = {
            ParkingKind.PARALLEL: "reverse-in",
            ParkingKind.PERPENDICULAR: "backed-in",
            ParkingKind.DIAGONAL: "forward-in",
        }[kind]
        layout = LotLayout(
            layout="lot",
            name=name,
            parking_kind=kind.value,
            level=level.value,
            split=split,
            index=index,
            width_m=scenario.bounds.x_max_m,
            height_m=scenario.bounds.y_max_m,
            symmetry=_symmetry_name(sym),
            style=lot.style,
            num_aisles=len(lot.aisles),
            aisle_widths_m=tuple(round(a.width_m, 4) for a in lot.aisles),
            goal_aisle_width_m=round(lot.goal_aisle.width_m, 4),
            cross_aisle_widths_m=tuple(round(x1 - x0, 4) for x0, x1 in lot.cross),
            dead_ends=lot.dead_ends,
            neck_width_m=None if lot.neck_width_m is None else round(lot.neck_width_m, 4),
            row_kinds=tuple(r.kind.value for r in lot.rows),
            slot_length_m=None if lot.slot_length_m is None else round(lot.slot_length_m, 4),
            bay_width_m=round(row.bay_w, 4) if row.is_bays else None,
            bay_angle_deg=round(row.angle_deg, 4) if row.is_bays else None,
            goal_direction=goal_dir,
            goal_aisle_yaw_rad=math.pi / 2 if sym[0] else 0.0,
            start_region=region,
            start_distance_m=round(_centre_distance_m(scenario.start, scenario.goal, v), 4),
            start_facing_away=_facing_away(scenario.start, scenario.goal, v),
            num_parked=lot.num_parked,
            num_islands=lot.num_islands,
            num_pillars=lot.num_pillars,
            num_extra_obstacles=len(extras),
            attempts=attempt,
        )
        return scenario, layout
    raise RuntimeError(f"{name}: no valid layout in {_MAX_ATTEMPTS} draws")
