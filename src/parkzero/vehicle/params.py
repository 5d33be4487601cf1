"""Vehicle dimensions."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """Rectangular car, pose at the rear-axle centre (the default vehicle of docs/design.md)."""

    wheelbase_m: float = 2.8
    front_overhang_m: float = 0.96
    rear_overhang_m: float = 0.929
    width_m: float = 1.942
    max_steer_rad: float = 0.75

    def __post_init__(self) -> None:
        for name in ("wheelbase_m", "width_m", "max_steer_rad"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"vehicle.{name} must be a finite number > 0, got {value!r}")
        for name in ("front_overhang_m", "rear_overhang_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"vehicle.{name} must be a finite number >= 0, got {value!r}")
        if self.max_steer_rad >= math.pi / 2:
            raise ValueError(f"vehicle.max_steer_rad must be < pi/2, got {self.max_steer_rad!r}")

    @property
    def length_m(self) -> float:
        return self.wheelbase_m + self.front_overhang_m + self.rear_overhang_m

    @property
    def min_turning_radius_m(self) -> float:
        """Radius of the rear-axle centre at full lock."""
        return self.wheelbase_m / math.tan(self.max_steer_rad)

    @property
    def max_curvature_per_m(self) -> float:
        return math.tan(self.max_steer_rad) / self.wheelbase_m

    @property
    def centre_offset_m(self) -> float:
        """Distance from the rear axle forward to the footprint's geometric centre."""
        return (self.wheelbase_m + self.front_overhang_m - self.rear_overhang_m) / 2.0

    @property
    def bounding_radius_m(self) -> float:
        """Radius of the circle about the footprint centre that holds the whole footprint."""
        return math.hypot(self.length_m / 2.0, self.width_m / 2.0)

    def to_dict(self) -> dict[str, float]:
        return {
            "wheelbase_m": self.wheelbase_m,
            "front_overhang_m": self.front_overhang_m,
            "rear_overhang_m": self.rear_overhang_m,
            "width_m": self.width_m,
            "max_steer_rad": self.max_steer_rad,
        }
