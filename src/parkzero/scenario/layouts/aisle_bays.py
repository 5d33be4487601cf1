"""Bays off an aisle: a row of perpendicular (backed-in) or diagonal (driven-in, 45-60 degrees) bays
with a wall or curb behind; on the far side a wall, or an opposite row of bays."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon, box

from parkzero.scenario.layouts.draft import (
    CAR_LENGTH_M,
    CAR_WIDTH_M,
    Draft,
    car_dims,
    scene_extent,
    uniform,
)
from parkzero.scenario.layouts.levels import (
    DIAGONAL_ANGLE_DEG,
    MAX_AISLE_WIDTH_M,
    band,
    diagonal_min_aisle_m,
    level_ranges,
)
from parkzero.scenario.layouts.shapes import half_extent_y, pose_from_centre, rect
from parkzero.scenario.model import Bounds, Level, ObstacleKind, ParkingKind
from parkzero.vehicle import VehicleParams

# Occupancy of the bays next to the goal and of the other bays in its row (and of the far row).
_ADJACENT_OCCUPIED = {Level.NORMAL: 0.75, Level.COMPLEX: 0.9, Level.EXTREME: 1.0}
_ROW_OCCUPIED = {Level.NORMAL: 0.5, Level.COMPLEX: 0.7, Level.EXTREME: 0.85}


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


def place_in_bay(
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
            length, width = car_dims(rng)
            yaw_j = math.radians(float(rng.uniform(-2.5, 2.5)))
            lateral = float(rng.uniform(-1.0, 1.0)) * max(0.0, (bay_width - width) / 2 - 0.06) * 0.8
            depth_frac = float(rng.uniform(0.0, 0.6))
        else:  # the smallest car, square in its bay
            length, width, yaw_j, lateral, depth_frac = CAR_LENGTH_M[0], CAR_WIDTH_M[0], 0, 0, 0
        yaw = axis_yaw + yaw_j
        hy = half_extent_y(length, width, yaw)
        room = depth / 2 - 0.05 - hy  # how far the centre may move from the axis midpoint in y
        if room < 0:
            continue
        dy = deep_side * room * (1.0 - depth_frac)
        # move along the axis so that the centre's y changes by dy
        along = dy / math.sin(axis_yaw) if abs(math.sin(axis_yaw)) > 1e-9 else 0.0
        cx = x_ref + along * math.cos(axis_yaw) + lateral * n_vec[0]
        cy = y_mid + along * math.sin(axis_yaw) + lateral * n_vec[1]
        car = rect(cx, cy, length, width, yaw)
        if inner.contains(Polygon(car)):
            return car
    return None


def layout_bays(
    rng: np.random.Generator, kind: ParkingKind, level: Level, v: VehicleParams
) -> Draft:
    ranges = level_ranges(kind, level, v)
    bay_w = uniform(rng, ranges["bay_width_m"])
    if kind == ParkingKind.DIAGONAL:
        angle_deg = uniform(rng, DIAGONAL_ANGLE_DEG)
        aisle_m = uniform(rng, band(diagonal_min_aisle_m(angle_deg), MAX_AISLE_WIDTH_M, level))
    else:
        angle_deg = 90.0
        aisle_m = uniform(rng, ranges["aisle_width_m"])
    theta = math.radians(angle_deg)
    pitch = bay_w / math.sin(theta)  # bay spacing along the aisle
    axis_down = -theta  # direction into a bay of the slot row
    depth = half_extent_y(v.length_m, v.width_m, axis_down) * 2 + float(rng.uniform(0.35, 0.8))
    back_side = str(rng.choice(["wall", "curb"], p=[0.7, 0.3]))
    back_t = 0.3 if back_side == "wall" else float(rng.uniform(0.15, 0.3))
    x_lo, x_hi = scene_extent(rng)
    y_lo = -depth - back_t - float(rng.uniform(0.8, 1.5))

    # 1) goal: backed into a perpendicular bay / driven into a diagonal one, deep in the bay
    goal_yaw = math.pi / 2 if kind == ParkingKind.PERPENDICULAR else axis_down
    hy = half_extent_y(v.length_m, v.width_m, goal_yaw)
    cy_lo, cy_hi = -depth + 0.15 + hy, -0.05 - hy
    cy = cy_lo + float(rng.uniform(0.0, 0.5)) * (cy_hi - cy_lo)
    along = (cy + depth / 2) / math.sin(axis_down)
    lateral = float(rng.uniform(-1.0, 1.0)) * 0.2 * (bay_w - v.width_m) / 2
    cx = along * math.cos(axis_down) + lateral * math.sin(axis_down)
    cy += -lateral * math.cos(axis_down)
    goal = pose_from_centre(cx, cy, goal_yaw, v)
    slot = _bay_polygon(0.0, -depth / 2, depth, pitch, axis_down)

    # 2) far side: a wall, or an opposite row of bays (mirrored in y) with a wall behind
    far_side = str(rng.choice(["wall", "bays"]))
    far_depth = depth + (0.0 if kind == ParkingKind.DIAGONAL else float(rng.uniform(-0.2, 0.3)))
    y_hi = aisle_m + 0.3 + float(rng.uniform(0.8, 1.5))
    if far_side == "bays":
        y_hi += far_depth
    d = Draft(
        bounds=Bounds(x_lo, x_hi, y_lo, y_hi),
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
    d.add(back_kind, rect((x_lo + x_hi) / 2, -depth - back_t / 2, x_hi - x_lo, back_t, 0))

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
            car = place_in_bay(rng, bay, axis_down, x_ref, -depth / 2, depth, bay_w, -1.0)
            if car is not None:
                d.add(ObstacleKind.VEHICLE, car)
                d.num_neighbours += 1
                continue
        if abs(k) >= 2:
            d.empty_bays.append((x_ref, -depth / 2, axis_down, bay))

    # 4) far side
    if far_side == "bays":
        top = aisle_m + far_depth
        d.add(ObstacleKind.WALL, rect((x_lo + x_hi) / 2, top + 0.15, x_hi - x_lo, 0.3, 0))
        phase = float(rng.uniform(0.0, pitch))
        axis_up = theta
        for k in range(-k_max, k_max + 1):
            x_ref = phase + k * pitch
            bay = _bay_polygon(x_ref, aisle_m + far_depth / 2, far_depth, pitch, axis_up)
            if not bounds_box.contains(bay):
                continue
            if rng.random() < _ROW_OCCUPIED[level]:
                car = place_in_bay(
                    rng, bay, axis_up, x_ref, aisle_m + far_depth / 2, far_depth, bay_w, 1.0
                )
                if car is not None:
                    d.add(ObstacleKind.VEHICLE, car)
    else:
        d.add(ObstacleKind.WALL, rect((x_lo + x_hi) / 2, aisle_m + 0.15, x_hi - x_lo, 0.3, 0))
    return d


__all__ = ["layout_bays", "place_in_bay"]
