"""Who parks where in a lot: the goal in its bay or parallel slot, between two parked cars,
and the other bays and lanes filled by the level's occupancy, some cars badly parked."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from parkzero.scenario.layouts.draft import Retry, car_dims, uniform
from parkzero.scenario.layouts.lot.levels import (
    BADLY_PARKED,
    CAR_LENGTH_M,
    CAR_WIDTH_M,
    OCCUPANCY,
    PARALLEL_SLACK_M,
    PROTRUSION_M,
    TIGHT_GAP_CHANCE,
)
from parkzero.scenario.layouts.lot.plan import Lot, Row
from parkzero.scenario.layouts.shapes import half_extent_y, pose_from_centre, rect
from parkzero.scenario.model import Level, ObstacleKind, ParkingKind
from parkzero.vehicle import VehicleParams, footprint_corners, wrap_angle

CAR_GAP_M = 0.05  # parked cars keep this far from pillars and from a badly parked neighbour
_APPROACH_MARGIN_M = 3.5  # the aisle in front of the goal is clear this far beyond its slot


# ----------------------------------------------------------------------------------------------
# goal and parked cars


def place_goal_bay(lot: Lot, rng: np.random.Generator, v: VehicleParams) -> int:
    """2) the goal: an interior bay of its row, deep in the bay; returns the bay index."""
    row = lot.rows[lot.goal_row]
    if row.n_bays < 3:
        raise Retry("goal row too short")
    interior = np.arange(1, row.n_bays - 1)
    if lot.dead_ends and rng.random() < 0.35:
        interior = interior[-3:]  # the dead end ahead (the paper's Fig. 6(b))
    k = int(rng.choice(interior))
    backed_in = row.kind == ParkingKind.PERPENDICULAR
    yaw = row.axis_yaw + (math.pi if backed_in else 0.0)
    hy = half_extent_y(v.length_m, v.width_m, yaw)
    near, deep = hy + 0.05, row.depth_m - 0.15 - hy
    if deep < near:
        raise Retry("bay too shallow for the car")
    dist = deep - float(rng.uniform(0.0, 0.5)) * (deep - near)
    bay = Polygon(row.bay(k))
    for lateral_frac in (float(rng.uniform(-1.0, 1.0)), 0.0):
        lateral = lateral_frac * 0.2 * (row.bay_w - v.width_m) / 2
        c = row.bay_point(k, dist, lateral)
        pose = pose_from_centre(float(c[0]), float(c[1]), float(wrap_angle(yaw)), v)
        if bay.buffer(-0.02, join_style=2).contains(Polygon(footprint_corners(pose, v))):
            break
    else:
        raise Retry("goal does not fit its bay")
    lot.goal = pose
    lot.slot = bay
    mid = row.near_mid(k)
    reach = row.pitch_m + _APPROACH_MARGIN_M + abs(row.shift_m)
    a = lot.goal_aisle
    lot.approach = box(mid[0] - reach, a.y0, mid[0] + reach, a.y1)
    return k


def _car_in_bay(
    rng: np.random.Generator,
    row: Row,
    k: int,
    blockers: list[Polygon],
    *,
    bad: bool,
    protrusion_m: float,
) -> np.ndarray | None:
    """A parked car's rectangle in bay k, jittered (bad: skewed, over a line, standing out into
    the aisle by up to protrusion_m); None if none fits CAR_GAP_M clear of the blockers."""
    for attempt in range(6):
        if attempt < 5:
            length, width = car_dims(rng, CAR_LENGTH_M, CAR_WIDTH_M)
        else:  # the smallest car, square in its bay
            length, width, bad = CAR_LENGTH_M[0], CAR_WIDTH_M[0], False
        if bad:
            skew = math.radians(float(rng.uniform(4.0, 10.0))) * (1 if rng.random() < 0.5 else -1)
        else:
            skew = math.radians(float(rng.uniform(-2.5, 2.5))) if attempt < 5 else 0.0
        yaw = row.axis_yaw + skew
        hy = half_extent_y(length, width, yaw)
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
        car = rect(float(c[0]), float(c[1]), length, width, yaw)
        if bad:
            # stays in the row's band and x range, standing out into the aisle
            if not row.band_contains(car, protrusion_m, 0.03):
                continue
        elif not row.bay_contains(k, car, 0.03):
            continue
        if blockers and shapely.dwithin(Polygon(car), blockers, CAR_GAP_M).any():
            continue
        return car
    return None


def fill_bays(
    lot: Lot, rng: np.random.Generator, level: Level, goal_k: int, blockers: list[list[Polygon]]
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
                    raise Retry("no neighbour fits beside the goal")
                lot.empty_bays.append((bay, row.axis_yaw))
                continue
            lot.add(ObstacleKind.VEHICLE, car)
            lot.num_parked += 1
            if bad:  # only a car over a line can come near the next bay's car
                placed.append(Polygon(car))


def _tree_island(
    lot: Lot, rng: np.random.Generator, j: int, goal_k: int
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
    rng: np.random.Generator, row: Row, *, bad: bool, protrusion_m: float, length_m: float
) -> np.ndarray:
    """A parallel-parked car at x = 0 along the kerb at the row's back (bad: standing out)."""
    width = uniform(rng, CAR_WIDTH_M)
    skew = float(rng.uniform(-1.5, 1.5)) + (float(rng.uniform(2.0, 4.0)) if bad else 0.0)
    car = rect(0.0, 0.0, length_m, width, math.radians(skew))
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
    lot: Lot,
    rng: np.random.Generator,
    level: Level,
    row: Row,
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
            length_m=uniform(rng, CAR_LENGTH_M),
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


def place_goal_lane(lot: Lot, rng: np.random.Generator, level: Level, v: VehicleParams) -> None:
    """2) + 3) parallel goal: a slot between two parked cars, reversed into along the kerb."""
    row = lot.rows[lot.goal_row]
    lo, hi = PARALLEL_SLACK_M[level]
    slot = v.length_m + uniform(rng, (lo, hi))
    room = CAR_LENGTH_M[1] + 0.2
    x_lo, x_hi = row.x0 + room + slot / 2, row.x1 - room - slot / 2
    if x_hi < x_lo:
        raise Retry("lane too short for the slot")
    x_s = uniform(rng, (x_lo, x_hi))
    if lot.dead_ends and rng.random() < 0.35:
        x_s = x_hi - float(rng.uniform(0.0, min(6.0, x_hi - x_lo)))
    lot.slot_length_m = slot
    lot.slot = box(x_s - slot / 2, row.y_lo, x_s + slot / 2, row.y_hi)
    a = lot.goal_aisle
    reach = slot / 2 + _APPROACH_MARGIN_M
    lot.approach = box(x_s - reach, a.y0, x_s + reach, a.y1)
    # 2.1) the two neighbours, bumpers exactly slot apart
    behind = _lane_car(rng, row, bad=False, protrusion_m=0.0, length_m=uniform(rng, CAR_LENGTH_M))
    behind[:, 0] += (x_s - slot / 2) - behind[:, 0].max()
    ahead = _lane_car(rng, row, bad=False, protrusion_m=0.0, length_m=uniform(rng, CAR_LENGTH_M))
    ahead[:, 0] += (x_s + slot / 2) - ahead[:, 0].min()
    for car in (behind, ahead):
        lot.add(ObstacleKind.VEHICLE, car)
        lot.num_parked += 1
    # 2.2) the goal: along the kerb, facing either way, a little off the slot's centre
    heading = 0.0 if rng.random() < 0.5 else math.pi
    cx = x_s + float(rng.uniform(-1.0, 1.0)) * 0.25 * (slot - v.length_m) / 2
    kerb_gap = float(rng.uniform(0.25, 0.35))  # the rear corner swings towards the kerb
    cy = row.back_y - row.out * (kerb_gap + v.width_m / 2)
    lot.goal = pose_from_centre(cx, cy, heading, v)
    # 3) the rest of the lane
    _fill_lane(lot, rng, level, row, float(behind[:, 0].min()), -1, allow_bad=True)
    _fill_lane(lot, rng, level, row, float(ahead[:, 0].max()), +1, allow_bad=True)


def fill_other_lanes(lot: Lot, rng: np.random.Generator, level: Level) -> None:
    for j, row in enumerate(lot.rows):
        if row.is_bays or j == lot.goal_row:
            continue
        _fill_lane(lot, rng, level, row, row.x0, +1, allow_bad=True)
