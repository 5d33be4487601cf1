"""Vehicle geometry and kinematics."""

from parkzero.vehicle.footprint import footprint_corners, footprint_polygon
from parkzero.vehicle.kinematics import (
    advance,
    advance_scalar,
    arc_samples,
    wrap_angle,
)
from parkzero.vehicle.params import VehicleParams

__all__ = [
    "VehicleParams",
    "advance",
    "advance_scalar",
    "arc_samples",
    "footprint_corners",
    "footprint_polygon",
    "wrap_angle",
]
