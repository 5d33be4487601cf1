"""The draft: a layout in the canonical frame, before extras, mirroring and rounding."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Polygon, box

from parkzero.scenario.model import Bounds, ObstacleKind

# Parked cars: length and width drawn uniformly from these ranges.
CAR_LENGTH_M = (4.6, 5.0)
CAR_WIDTH_M = (1.8, 2.0)


class Retry(Exception):
    """This draw failed a check; draw the layout again from the same stream."""


@dataclass
class Draft:
    """What a layout draws, in the canonical frame (the slot row below y = 0, the aisle from 0 to
    aisle_m): the bounds (unrounded), the goal and its slot, the obstacles so far, and the zones the
    aisle layout's extras may use (`aisle_start`)."""

    bounds: Bounds
    aisle_m: float
    row_depth_m: float
    goal: np.ndarray  # rear-axle pose [3]
    slot: Polygon  # the goal slot / bay
    corridor_half_m: float  # half-width, along the aisle, of the band kept clear in front of it
    far_side: str
    back_side: str
    back_zone: Polygon  # behind the row (sidewalk or the strip behind the back wall)
    slot_length_m: float | None = None
    bay_width_m: float | None = None
    bay_angle_deg: float | None = None
    goal_direction: str = ""
    obstacles: list[tuple[ObstacleKind, np.ndarray]] = field(default_factory=list)
    num_neighbours: int = 0
    # Empty bays of the slot row, |k| >= 2 from the goal, as (centre x, centre y, axis yaw, bay).
    empty_bays: list[tuple[float, float, float, Polygon]] = field(default_factory=list)
    aisle_ends: Polygon | None = None  # where the aisle may hold extras (set with the start)

    def add(self, kind: ObstacleKind, vertices: np.ndarray) -> None:
        self.obstacles.append((kind, np.asarray(vertices, dtype=float)))

    @property
    def bounds_box(self) -> Polygon:
        b = self.bounds
        return box(b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m)


def uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def car_dims(
    rng: np.random.Generator,
    length_m: tuple[float, float] = CAR_LENGTH_M,
    width_m: tuple[float, float] = CAR_WIDTH_M,
) -> tuple[float, float]:
    """A parked car's length and width, drawn in that order (the lot layout parks other sizes)."""
    return uniform(rng, length_m), uniform(rng, width_m)


def scene_extent(rng: np.random.Generator) -> tuple[float, float]:
    """x range of the bounds: 30-40 m along the aisle, the slot (at x = 0) not always central."""
    total = float(rng.uniform(30.0, 40.0))
    lo = -total * float(rng.uniform(0.42, 0.58))
    return lo, lo + total


__all__ = ["CAR_LENGTH_M", "CAR_WIDTH_M", "Draft", "Retry", "car_dims", "scene_extent", "uniform"]
