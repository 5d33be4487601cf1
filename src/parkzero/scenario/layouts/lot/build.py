"""Assembling a lot scene: the steps of `plan`, `parking` and `start` in order, then one of the
rectangle's eight symmetries, rounding and the loader's checks; `build_lot` is the entry point."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import Polygon

from parkzero.scenario.layouts.cell import Cell, redraw
from parkzero.scenario.layouts.draft import Retry
from parkzero.scenario.layouts.lot.parking import (
    fill_bays,
    fill_other_lanes,
    place_goal_bay,
    place_goal_lane,
)
from parkzero.scenario.layouts.lot.plan import Lot, add_pillars, plan
from parkzero.scenario.layouts.lot.start import add_sites, place_extras, sample_start
from parkzero.scenario.layouts.shapes import round_pose, round_xy
from parkzero.scenario.model import Bounds, Obstacle, ObstacleKind, ParkingKind, Pose, Scenario
from parkzero.vehicle import VehicleParams, footprint_corners, wrap_angle

LOT_STREAM = 0x4C4F54  # "LOT": the sixth seed word, which the aisle layout's seeds do not have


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


def _assemble(
    cell: Cell,
    lot: Lot,
    start: np.ndarray,
    extras: list[tuple[ObstacleKind, np.ndarray]],
    sym: tuple[bool, bool, bool],
    v: VehicleParams,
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
    return Scenario(cell.name("lot"), v, start_pose, goal_pose, bounds, obstacles, cell.meta("lot"))


def _centre(pose: Pose, v: VehicleParams) -> np.ndarray:
    """The footprint's centre [2] of a car at a rear-axle pose."""
    heading = np.array([math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)])
    return np.array([pose.x_m, pose.y_m]) + v.centre_offset_m * heading


def _facing_away(start: Pose, goal: Pose, v: VehicleParams) -> bool:
    to_goal = _centre(goal, v) - _centre(start, v)
    heading = np.array([math.cos(start.yaw_rad), math.sin(start.yaw_rad)])
    return bool(float(np.dot(to_goal, heading)) < 0.0)


def _centre_distance_m(a: Pose, b: Pose, v: VehicleParams) -> float:
    return float(np.hypot(*(_centre(a, v) - _centre(b, v))))


# ----------------------------------------------------------------------------------------------
# public entry point (dispatched to by generator.generate(..., layout="lot"))


def build_lot(cell: Cell) -> tuple[Scenario, LotLayout]:
    """The cell's lot scenario, and the numbers behind it."""
    kind, level = cell.kind, cell.level
    v = VehicleParams()
    rng = cell.rng(LOT_STREAM)
    name = cell.name("lot")

    def draw(attempt: int) -> tuple[Scenario, LotLayout]:
        # 1) the plan: aisles, rows, cross aisles, row ends, perimeter, a neck
        lot = plan(rng, kind, level, v)
        # 2) + 3) the goal and the parked cars (pillars first: cars keep clear of them)
        if kind == ParkingKind.PARALLEL:
            place_goal_lane(lot, rng, level, v)
            blockers = add_pillars(lot, rng, -10)
            fill_bays(lot, rng, level, -10, blockers)
        else:
            goal_k = place_goal_bay(lot, rng, v)
            blockers = add_pillars(lot, rng, goal_k)
            fill_bays(lot, rng, level, goal_k, blockers)
        fill_other_lanes(lot, rng, level)
        add_sites(lot)
        # 4) the start
        tree = STRtree([Polygon(p) for _, p in lot.obstacles])
        start, region, start_draw = sample_start(lot, rng, v, level, tree)
        # 5) extras
        extras = place_extras(lot, rng, v, start, level)
        # 6) symmetry, rounding, checks
        sym = _symmetry(rng)
        scenario = _assemble(cell, lot, start, extras, sym, v)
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
            split=cell.split,
            index=cell.index,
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

    return redraw(name, draw)


__all__ = ["LOT_STREAM", "LotLayout", "build_lot"]
