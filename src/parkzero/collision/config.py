"""Settings of the staged collision checker."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class CollisionConfig:
    """How the collision world is built; one per scenario (``collision.*`` in the config tree)."""

    grid_resolution_m: float = 0.1  # node spacing of the signed distance field
    num_circles: int = 5  # circles along the footprint axis for the prefilter
    safety_margin_m: float = 0.0  # the checked footprint is the car's, grown by this on every side

    def __post_init__(self) -> None:
        r = self.grid_resolution_m
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not math.isfinite(r) or r <= 0:
            raise ValueError(f"collision.grid_resolution_m must be a finite number > 0, got {r!r}")
        k = self.num_circles
        if isinstance(k, bool) or not isinstance(k, int):
            raise ValueError(f"collision.num_circles must be an integer, got {k!r}")
        if k < 1:
            raise ValueError(f"collision.num_circles must be >= 1, got {k!r}")
        m = self.safety_margin_m
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m < 0:
            raise ValueError(f"collision.safety_margin_m must be a finite number >= 0, got {m!r}")
