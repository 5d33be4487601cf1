"""What the levels tighten: the sub-ranges of slot length, bay width and aisle width each level
draws from (see `aisle`'s docstring for the spans and why the aisle's lower end differs)."""

from __future__ import annotations

from collections.abc import Mapping

from parkzero.scenario.model import Level, ParkingKind
from parkzero.scenario.sets import as_kind, as_level
from parkzero.vehicle import VehicleParams

MAX_AISLE_WIDTH_M = 7.0
# The narrowest aisle each manoeuvre is still possible in (see `aisle`'s docstring).
MIN_AISLE_WIDTH_M = {ParkingKind.PARALLEL: 3.5, ParkingKind.PERPENDICULAR: 4.0}
MIN_AISLE_DIAGONAL_45_M, MIN_AISLE_DIAGONAL_60_M = 3.5, 4.0
DIAGONAL_ANGLE_DEG = (45.0, 60.0)


def band(lo: float, hi: float, level: Level) -> tuple[float, float]:
    """The level's third of [lo, hi]: normal the top (easiest) third, extreme the bottom one."""
    third = (hi - lo) / 3.0
    k = {Level.EXTREME: 0, Level.COMPLEX: 1, Level.NORMAL: 2}[level]
    return lo + k * third, lo + (k + 1) * third


def level_ranges(
    kind: str | ParkingKind, level: str | Level, vehicle: VehicleParams | None = None
) -> dict[str, tuple[float, float]]:
    """The sub-ranges a level draws its layout numbers from (metres, degrees)."""
    kind, level = as_kind(kind), as_level(level)
    v = vehicle or VehicleParams()
    return slot_and_aisle_ranges(
        kind,
        level,
        slot_length_m=band(v.length_m + 0.6, 1.25 * v.length_m + 0.5, level),
        bay_width_m=band(v.width_m + 0.4, v.width_m + 1.2, level),
        min_aisle_m=MIN_AISLE_WIDTH_M,
        max_aisle_m=MAX_AISLE_WIDTH_M,
    )


def slot_and_aisle_ranges(
    kind: ParkingKind,
    level: Level,
    *,
    slot_length_m: tuple[float, float],
    bay_width_m: tuple[float, float],
    min_aisle_m: Mapping[ParkingKind, float],
    max_aisle_m: float,
) -> dict[str, tuple[float, float]]:
    """The goal slot's ranges (its length if parallel, else its bays' width and, diagonal, angle)
    and its aisle's: the level's third of [A_min, max_aisle_m], A_min from min_aisle_m, or for
    diagonal bays sliding from 3.5 m at 45 degrees to 4.0 m at 60 (both layouts share the
    diagonal numbers; the perpendicular A_min differs)."""
    out: dict[str, tuple[float, float]] = {}
    if kind == ParkingKind.PARALLEL:
        out["slot_length_m"] = slot_length_m
    else:
        out["bay_width_m"] = bay_width_m
    if kind == ParkingKind.DIAGONAL:
        out["bay_angle_deg"] = DIAGONAL_ANGLE_DEG
        lo45 = band(diagonal_min_aisle_m(DIAGONAL_ANGLE_DEG[0]), max_aisle_m, level)
        lo60 = band(diagonal_min_aisle_m(DIAGONAL_ANGLE_DEG[1]), max_aisle_m, level)
        out["aisle_width_m"] = (lo45[0], lo60[1])  # the band moves with the angle
    else:
        out["aisle_width_m"] = band(min_aisle_m[kind], max_aisle_m, level)
    return out


def diagonal_min_aisle_m(angle_deg: float) -> float:
    """A_min of a diagonal row: linear in the bay angle, 3.5 m at 45 degrees to 4.0 m at 60."""
    t = (angle_deg - DIAGONAL_ANGLE_DEG[0]) / (DIAGONAL_ANGLE_DEG[1] - DIAGONAL_ANGLE_DEG[0])
    return MIN_AISLE_DIAGONAL_45_M + t * (MIN_AISLE_DIAGONAL_60_M - MIN_AISLE_DIAGONAL_45_M)


__all__ = [
    "DIAGONAL_ANGLE_DEG",
    "MAX_AISLE_WIDTH_M",
    "MIN_AISLE_WIDTH_M",
    "band",
    "diagonal_min_aisle_m",
    "level_ranges",
    "slot_and_aisle_ranges",
]
