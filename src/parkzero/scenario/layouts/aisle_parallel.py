"""Parallel parking: a lane of parked cars along the aisle, a curb behind it, the goal reversed in
between two of them; on the far side a curb, an opposite parked lane, or a wall."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import box

from parkzero.scenario.layouts.draft import Draft, Retry, car_dims, scene_extent, uniform
from parkzero.scenario.layouts.levels import level_ranges
from parkzero.scenario.layouts.shapes import pose_from_centre, rect
from parkzero.scenario.model import Bounds, Level, ObstacleKind, ParkingKind
from parkzero.vehicle import VehicleParams

# Chance that the gap to the next parked car is a short one (else an empty stretch).
_PARALLEL_TIGHT_GAP = {Level.NORMAL: 0.5, Level.COMPLEX: 0.7, Level.EXTREME: 0.85}


def _parallel_lane_cars(
    d: Draft,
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
        length, width = car_dims(rng)
        yaw = math.radians(float(rng.uniform(-1.5, 1.5)))
        car = rect(0.0, 0.0, length, width, yaw)
        gap_curb = float(rng.uniform(0.1, 0.35))
        if curb_side == "low":
            car[:, 1] += lane_lo + gap_curb - car[:, 1].min()
            car[:, 1] -= max(0.0, car[:, 1].max() - (lane_hi - 0.02))
        else:
            car[:, 1] += lane_hi - gap_curb - car[:, 1].max()
            car[:, 1] += max(0.0, (lane_lo + 0.02) - car[:, 1].min())
        if direction > 0:
            car[:, 0] += edge - car[:, 0].min()
            if car[:, 0].max() > d.bounds.x_max_m:
                return count
            edge = float(car[:, 0].max())
        else:
            car[:, 0] += edge - car[:, 0].max()
            if car[:, 0].min() < d.bounds.x_min_m:
                return count
            edge = float(car[:, 0].min())
        d.add(ObstacleKind.VEHICLE, car)
        count += 1
        tight = rng.random() < _PARALLEL_TIGHT_GAP[level]
        gap = float(rng.uniform(0.6, 1.6)) if tight else float(rng.uniform(2.5, 7.0))
        edge += direction * gap


def layout_parallel(rng: np.random.Generator, level: Level, v: VehicleParams) -> Draft:
    ranges = level_ranges(ParkingKind.PARALLEL, level, v)
    slot_m = uniform(rng, ranges["slot_length_m"])
    aisle_m = uniform(rng, ranges["aisle_width_m"])
    lane_m = float(rng.uniform(2.3, 2.6))  # curb to the lane's outer edge (y = 0)
    curb_m = float(rng.uniform(0.15, 0.3))
    sidewalk_m = float(rng.uniform(1.2, 2.5))
    x_lo, x_hi = scene_extent(rng)
    y_lo = -lane_m - curb_m - sidewalk_m

    # 1) goal in the slot: aligned with the curb, a little off its centre
    cx = float(rng.uniform(-1.0, 1.0)) * 0.25 * (slot_m - v.length_m) / 2
    # 0.25 m or more from the curb: the rear corner swings towards it while the car wriggles out
    cy = -lane_m + float(rng.uniform(0.25, 0.35)) + v.width_m / 2
    goal = pose_from_centre(cx, cy, 0.0, v)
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
    d = Draft(
        bounds=Bounds(x_lo, x_hi, y_lo, y_hi),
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
    d.add(ObstacleKind.CURB, rect((x_lo + x_hi) / 2, -lane_m - curb_m / 2, x_hi - x_lo, curb_m, 0))

    # 3) the two neighbours that make the slot, and the rest of the lane
    behind = _parallel_lane_cars(d, rng, level, -slot_m / 2, -1, -lane_m, 0.0, "low")
    ahead = _parallel_lane_cars(d, rng, level, slot_m / 2, +1, -lane_m, 0.0, "low")
    if behind == 0 or ahead == 0:
        raise Retry("parallel slot without both neighbours")
    d.num_neighbours = behind + ahead

    if far_side == "curb":
        d.add(
            ObstacleKind.CURB,
            rect((x_lo + x_hi) / 2, aisle_m + curb_m / 2, x_hi - x_lo, curb_m, 0),
        )
    elif far_side == "parked":
        top = aisle_m + far_lane_m
        d.add(ObstacleKind.CURB, rect((x_lo + x_hi) / 2, top + curb_m / 2, x_hi - x_lo, curb_m, 0))
        first = x_lo + float(rng.uniform(0.2, 3.0))
        _parallel_lane_cars(d, rng, level, first, +1, aisle_m + 0.02, top, "high")
    else:
        d.add(ObstacleKind.WALL, rect((x_lo + x_hi) / 2, aisle_m + 0.15, x_hi - x_lo, 0.3, 0))
    return d


__all__ = ["layout_parallel"]
