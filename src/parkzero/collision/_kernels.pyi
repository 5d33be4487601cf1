"""Types of the compiled module built from _kernels.c (see there, compiled.py, world.py and
distance_field.py)."""

from typing import Any

KERNEL_VERSION: int
FREE: int
OUTSIDE: int
HIT: int
UNDECIDED: int
SKIPPED: int

class Kernel:
    shape_yx: tuple[int, int]
    def __init__(
        self,
        grid: Any,
        origin_x_m: float,
        origin_y_m: float,
        resolution_m: float,
        bounds: tuple[float, float, float, float],
        length_m: float,
        width_m: float,
        centre_offset_m: float,
        bounding_radius_m: float,
        circle_radius_m: float,
        circle_offsets_m: Any,
        corners: Any,
        edge_points: Any,
        tol_m: float,
    ) -> None: ...
    def prefilter(
        self,
        poses: Any,
        cos: Any,
        sin: Any,
        poses_per_motion: int,
        prefix: bool,
        verdict: Any,
        blocked: Any | None,
        first: Any | None,
        undecided: Any | None,
    ) -> tuple[int, int, int, int, int]: ...
    def clearance_lower_bound(
        self, poses: Any, cos: Any, sin: Any, slack: float, out: Any
    ) -> None: ...

def min_polygons_signed_distance(field: Any, xs: Any, ys: Any, polygons: Any) -> None: ...
