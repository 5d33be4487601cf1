"""What the levels tighten: the sub-ranges of slot length, bay width and aisle width each level
draws from (see the generator's docstring for the spans and why the aisle's lower end differs)."""

from __future__ import annotations

from parkzero.scenario.model import Level, ParkingKind
from parkzero.scenario.sets import as_kind, as_level
from parkzero.vehicle import VehicleParams

MAX_AISLE_WIDTH_M = 7.0
# The narrowest aisle each manoeuvre is still possible in (see the generator's docstring).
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
    out: dict[str, tuple[float, float]] = {}
    if kind == ParkingKind.PARALLEL:
        out["slot_length_m"] = band(v.length_m + 0.6, 1.25 * v.length_m + 0.5, level)
    else:
        out["bay_width_m"] = band(v.width_m + 0.4, v.width_m + 1.2, level)
    if kind == ParkingKind.DIAGONAL:
        out["bay_angle_deg"] = DIAGONAL_ANGLE_DEG
        lo45 = band(MIN_AISLE_DIAGONAL_45_M, MAX_AISLE_WIDTH_M, level)
        lo60 = band(MIN_AISLE_DIAGONAL_60_M, MAX_AISLE_WIDTH_M, level)
        out["aisle_width_m"] = (lo45[0], lo60[1])  # the band moves with the angle
    else:
        out["aisle_width_m"] = band(MIN_AISLE_WIDTH_M[kind], MAX_AISLE_WIDTH_M, level)
    return out


def diagonal_min_aisle_m(angle_deg: float) -> float:
    t = (angle_deg - DIAGONAL_ANGLE_DEG[0]) / (DIAGONAL_ANGLE_DEG[1] - DIAGONAL_ANGLE_DEG[0])
    return MIN_AISLE_DIAGONAL_45_M + t * (MIN_AISLE_DIAGONAL_60_M - MIN_AISLE_DIAGONAL_45_M)


__all__ = [
    "DIAGONAL_ANGLE_DEG",
    "MAX_AISLE_WIDTH_M",
    "MIN_AISLE_WIDTH_M",
    "band",
    "diagonal_min_aisle_m",
    "level_ranges",
]
