"""The ``aisle`` layout: one slot row beside a clear aisle, the car waiting a few metres away.

`aisle_parallel` and `aisle_bays` draw the slot row, the goal and the far side, `aisle_start` the
start and the extra obstacles; this module mirrors, rounds and checks the scene (``build_aisle``,
which `parkzero.scenario.generator` dispatches to for ``layout="aisle"``).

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
from shapely.geometry import Polygon

from parkzero.scenario.io import pose_problem
from parkzero.scenario.layouts.aisle_bays import layout_bays
from parkzero.scenario.layouts.aisle_parallel import layout_parallel
from parkzero.scenario.layouts.aisle_start import place_extras, sample_start
from parkzero.scenario.layouts.cell import Cell, redraw
from parkzero.scenario.layouts.draft import Draft, Retry
from parkzero.scenario.layouts.shapes import ccw, round_pose, round_xy
from parkzero.scenario.model import Bounds, Obstacle, ObstacleKind, ParkingKind, Scenario
from parkzero.vehicle import VehicleParams, wrap_angle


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
    b = d.bounds
    x_lo, x_hi = b.x_min_m, b.x_max_m
    polys = list(d.obstacles) + list(extras)
    if mirrored:
        start, goal = _mirror_pose(start), _mirror_pose(goal)
        x_lo, x_hi = -b.x_max_m, -b.x_min_m
        polys = [(k, p * [-1.0, 1.0]) for k, p in polys]
    bounds = Bounds(
        round(x_lo, 4) + 0.0,
        round(x_hi, 4) + 0.0,
        round(b.y_min_m, 4) + 0.0,
        round(b.y_max_m, 4) + 0.0,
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


def build_aisle(cell: Cell) -> tuple[Scenario, AisleLayout]:
    """The cell's aisle scenario, and the numbers behind it."""
    v = VehicleParams()
    rng = cell.rng()

    def draw(attempt: int) -> tuple[Scenario, AisleLayout]:
        # 1) layout: slot row, goal, aisle, far side
        if cell.kind == ParkingKind.PARALLEL:
            d = layout_parallel(rng, cell.level, v)
        else:
            d = layout_bays(rng, cell.kind, cell.level, v)
        # 2) start in the aisle
        start, offset = sample_start(d, rng, v, cell.level)
        # 3) extra obstacles
        extras = place_extras(d, rng, v, start, cell.level)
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


__all__ = ["AisleLayout", "build_aisle"]
