"""The lot layout's numbers by level: slack, widths, clutter, starts (see `lot` for what
each means)."""

from __future__ import annotations

from parkzero.scenario.layouts.levels import diagonal_min_aisle_m, slot_and_aisle_ranges
from parkzero.scenario.model import Level, ParkingKind
from parkzero.scenario.sets import as_kind, as_level
from parkzero.vehicle import VehicleParams

MAP_SIZE_M = (25.0, 60.0)
START_DISTANCE_M = (5.0, 45.0)
MAX_AISLE_WIDTH_M = 6.5
MIN_AISLE_WIDTH_M = {ParkingKind.PARALLEL: 3.5, ParkingKind.PERPENDICULAR: 4.1}
# Slack over the vehicle's length (parallel) or width (bays), by level.
PARALLEL_SLACK_M = {Level.NORMAL: (1.2, 1.6), Level.COMPLEX: (0.8, 1.1), Level.EXTREME: (0.5, 0.7)}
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
# Chance that the start is where the bay's own entry is one free Reeds-Shepp word (bays only;
# `_entry_start`, where the aisle has room for it), else that it is drawn near the slot in its own
# aisle (centres 5-12 m apart); otherwise it is anywhere on the drivable space.
ENTRY_START_CHANCE = {Level.NORMAL: 0.3, Level.COMPLEX: 0.2, Level.EXTREME: 0.1}
NEAR_START_CHANCE = {Level.NORMAL: 0.3, Level.COMPLEX: 0.2, Level.EXTREME: 0.1}
NEAR_START_M = 12.0
FAR_START_M = 10.0  # the other starts are at least this far from the goal (centres)
# Parallel lanes: chance that the gap to the next parked car is a short one (else an empty stretch).
TIGHT_GAP_CHANCE = {Level.NORMAL: 0.45, Level.COMPLEX: 0.65, Level.EXTREME: 0.85}

CAR_LENGTH_M = (4.2, 5.2)
CAR_WIDTH_M = (1.7, 2.0)
PERPENDICULAR_DEPTH_M = (5.0, 5.5)
PARALLEL_LANE_M = (2.3, 2.6)
END_ISLAND_M = (1.5, 3.0)  # length along the aisle of the islands at the row ends
GARAGE_CHANCE = 0.4
MAX_OPEN_AREA_M = 12.0  # depth of an open paved area across the lot
RIGHT_CROSS_AISLE_CHANCE = 0.55


# ----------------------------------------------------------------------------------------------
# level bands


def min_aisle_m(kind: ParkingKind, angle_deg: float) -> float:
    """The narrowest aisle a row of this kind (diagonal: at this angle) may face in a lot."""
    if kind != ParkingKind.DIAGONAL:
        return MIN_AISLE_WIDTH_M[kind]
    return diagonal_min_aisle_m(angle_deg)


def lot_level_ranges(
    kind: str | ParkingKind, level: str | Level, vehicle: VehicleParams | None = None
) -> dict[str, tuple[float, float]]:
    """The ranges a level draws the goal's slot, its aisle and the cross aisles from (m, deg)."""
    kind, level = as_kind(kind), as_level(level)
    v = vehicle or VehicleParams()
    slot_lo, slot_hi = PARALLEL_SLACK_M[level]
    bay_lo, bay_hi = BAY_SLACK_M[level]
    out = slot_and_aisle_ranges(
        kind,
        level,
        slot_length_m=(v.length_m + slot_lo, v.length_m + slot_hi),
        bay_width_m=(v.width_m + bay_lo, v.width_m + bay_hi),
        min_aisle_m=MIN_AISLE_WIDTH_M,
        max_aisle_m=MAX_AISLE_WIDTH_M,
    )
    out["cross_aisle_width_m"] = CROSS_AISLE_WIDTH_M[level]
    out["neck_width_m"] = NECK_WIDTH_M[level]
    return out
