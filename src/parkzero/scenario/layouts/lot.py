"""The ``lot`` layout: car parks with rows of bays, parallel spaces, islands, pillars and dead ends.

Canonical frame (metres, before one of the eight symmetries of the rectangle is applied):

    bounds          [0, X] x [0, Y], X and Y each 25-60 m; a wall (garage) or kerb (surface lot)
                    0.2-0.3 m thick runs along every side inside the bounds
    aisles          1-3 strips along x, 3.5-6.5 m wide, stacked in y. Below the first aisle a
                    row; between two aisles a band of two rows back to back (nothing, a kerb, a
                    wall or a planted median between them; a kerb at least behind parallel
                    spaces); above the last aisle a row or an open paved area (at most 12 m deep,
                    its far edge cluttered). No aisle runs along the perimeter, so the cross
                    aisles run on past the outermost ones and every corner is a T: leaving a
                    narrow aisle at an L-corner takes one exact sweep that today's planners
                    rarely find
    rows            perpendicular bays (5.0-5.5 m deep), diagonal bays (45-60 degrees, leaning
                    with the aisle's one way, 0.35-0.8 m deeper than the car needs) or a lane of
                    parallel spaces (2.3-2.6 m), facing their aisle
    cross aisles    strips along y at the left end (always) and the right end (55 % of lots),
                    joining every aisle; without the right one every aisle is a dead end at the
                    right wall. Garages put pilasters on the walls beside them (concave walls)
    row ends        kerbed islands (1.5-3.0 m) between a cross aisle and the rows, their noses
                    towards the aisles chamfered or rounded (1.0-2.5 m, the turning corner), some
                    notched by a footpath (concave); a band's diagonal rows' triangular ends, its
                    median and its islands merge into one polygon
    necks           in some lots a cross aisle narrows for 1 m or more between two junctions, at
                    least 4.0-4.5 m from either: a narrow corridor the car must come down

Then the scene is transposed and/or mirrored in x and y (each with probability 1/2), so aisles run
along x or y and the bounds stay [0, width] x [0, height].

Goal conventions, as in the aisle layout: a parallel slot is reversed into, the car along the kerb
facing either way; a perpendicular bay is backed into (the car faces its aisle); a diagonal bay is
driven into forwards. The goal is an interior bay or space of a row of the scenario's kind, with a
parked car on each side (in dead-end lots, a third of the goals are among the last bays before
the dead end); its aisle's other row is of a kind that needs no wider aisle (parallel opposite
parallel, diagonal opposite diagonal or parallel, perpendicular opposite anything).

Slack and widths by level (L = 4.689 m vehicle length, W = 1.942 m width; ``lot_level_ranges``):

    parallel slot length   normal L + 1.2 .. 1.6   complex L + 0.8 .. 1.1   extreme L + 0.5 .. 0.7
                           (gap between the bumpers of the two neighbours). Below about L + 1.0
                           half the slack is under 0.5 m and no whole 0.5 m step leaves the slot:
                           the planners' cut motions (planning/motions.py) do
    bay width              normal W + 0.9 .. 1.2   complex W + 0.6 .. 0.9   extreme W + 0.4 .. 0.6
                           (across the bay's axis; every bay row of the lot uses the same band)
    aisle width            the top / middle / bottom third of [A_min, 6.5 m] for normal / complex /
                           extreme, A_min = 3.5 m parallel, 4.1 m perpendicular, 3.5 (45 deg) ..
                           4.0 m (60 deg) diagonal; an aisle takes the A_min of its rows' kinds
    cross aisle width      normal 6.0 .. 6.5, complex 5.5 .. 6.0, extreme 5.0 .. 5.5 m
    neck                   chance 0.3 / 0.45 / 0.6 (where a band is deep enough: about one lot in
                           six), width 4.2-4.5 / 3.9-4.2 / 3.6-3.9 m
    clutter                bays occupied 55 / 75 / 90 %, badly parked 8 / 15 / 25 % of the parked
                           cars away from the goal and the row ends (skewed 4-10 degrees, over a
                           line, standing out 0.15 / 0.3 / 0.4 m into the aisle), 3-6 / 6-10 /
                           10-15 extra obstacles (bins, motorbikes, trolley shelters, L-shapes,
                           barriers, pillars, irregular blobs) in empty bays, at the closed ends of
                           dead ends and along the far edge of an open area

Parked cars are 4.2-5.2 m long and 1.7-2.0 m wide. Garages (40 %) have walls, wall medians and
pillars on the bay lines near the back of the rows; surface lots have kerbs, planted medians and
tree islands in place of a bay.

The start is on drivable space (an aisle, a cross aisle or the open area; its footprint 0.15 m
inside it and 0.25 m clear of every obstacle), its centre 5-45 m from the goal's:
- "entry" (30 / 20 / 10 % of bay scenes, where the aisle has room): the bay's own entry run
  backwards, out of the bay and one arc at 1.0-1.3 x the minimum radius onto the aisle's heading,
  checked free every 0.1 m; from there one Reeds-Shepp word (arc, then straight) reaches the goal;
- "near" (30 / 20 / 10 % of the rest): in the goal's aisle, centres 5-12 m apart;
- "anywhere": an aisle (the goal's a fifth of the time), a cross aisle or the open area, centres
  10-45 m apart.
Near and anywhere starts head along their aisle either way within 15 / 25 / 35 degrees, or (one in
five) at a uniform heading: half of them face away from the slot. From nine in ten starts no
Reeds-Shepp curve reaches the goal without a collision (parked cars, rows between them).

Extra obstacles keep 1 m from the start and 0.5 m from the goal, stay out of the goal's slot and
out of the aisle in front of it, and stand in an aisle only at the closed end of a dead end (within
1.5 m of its wall), where the start is never placed: they never close the way.

Determinism: scenario ``index`` of a split draws only from ``np.random.default_rng([seed,
split_id, kind_id, level_id, index, LOT_STREAM])``, apart from the aisle layout's stream; a draw
that fails its checks is redrawn from the same stream. Coordinates are rounded as in the aisle
layout (1e-4 m, 1e-6 rad), so the JSON text is identical on every machine. The extra obstacles are
the last ``num_extra_obstacles`` of the scenario's obstacles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import Polygon

from parkzero.scenario.generator import KINDS, LEVELS, GeneratorConfig
from parkzero.scenario.layouts.draft import Retry
from parkzero.scenario.layouts.lot_levels import (
    lot_level_ranges,
)
from parkzero.scenario.layouts.lot_parking import (
    _fill_bays,
    _fill_other_lanes,
    _place_goal_bay,
    _place_goal_lane,
)
from parkzero.scenario.layouts.lot_plan import (
    _add_pillars,
    _Lot,
    _plan,
)
from parkzero.scenario.layouts.lot_start import (
    _place_extras,
    _sample_start,
    _sites,
)
from parkzero.scenario.layouts.shapes import round_pose, round_xy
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
from parkzero.scenario.sets import SPLITS, as_kind, as_level, as_split
from parkzero.vehicle import VehicleParams, footprint_corners, wrap_angle

__all__ = ["LOT_STREAM", "LotLayout", "build_lot", "lot_level_ranges"]

LOT_STREAM = 0x4C4F54  # "LOT": the sixth seed word, which the aisle layout's seeds do not have
_MAX_ATTEMPTS = 100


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
    start_draw: str  # entry (the bay's entry is one Reeds-Shepp word) | near | anywhere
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
    verts = [round_xy(_apply_points(p, sym, w, h)) for _, p in polys]
    counts = np.array([len(vs) for vs in verts])
    flat = np.array([xy for vs in verts for xy in vs], dtype=float)
    if not bool(np.all(bounds.contains(flat))):
        raise Retry("obstacle outside the bounds")
    rings = shapely.linearrings(flat, indices=np.repeat(np.arange(len(verts)), counts))
    shapes = shapely.polygons(rings)
    if not (shapely.is_valid(shapes).all() and (shapely.area(shapes) > 1e-6).all()):
        raise Retry("degenerate polygon")
    ccw = shapely.is_ccw(rings)
    obstacles = tuple(
        Obstacle(k, vs if is_ccw else vs[::-1])
        for (k, _), vs, is_ccw in zip(polys, verts, ccw, strict=True)
    )
    start_pose = round_pose(_apply_pose(start, sym, w, h))
    goal_pose = round_pose(_apply_pose(lot.goal, sym, w, h))
    tree = STRtree(shapes)
    for pose in (start_pose, goal_pose):
        corners = footprint_corners(pose.as_array(), v)
        if not bool(np.all(bounds.contains(corners))):
            raise Retry("start or goal outside the bounds")
        if tree.query(Polygon(corners), predicate="intersects").size:
            raise Retry("start or goal not free")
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
    kind, level, split = as_kind(kind), as_level(level), as_split(split)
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
            start, region, start_draw = _sample_start(lot, rng, v, level, tree)
            # 5) extras
            extras = _place_extras(lot, rng, v, start, level)
            # 6) symmetry, rounding, checks
            sym = _symmetry(rng)
            scenario = _assemble(name, lot, start, extras, sym, v, meta)
        except Retry:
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
            start_draw=start_draw,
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
