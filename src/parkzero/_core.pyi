"""Types of the compiled planning core built from src/parkzero/core/ (see bindings.cpp there;
parkzero.planning.reeds_shepp is its typed facade)."""

from collections.abc import Sequence
from typing import Any

import numpy as np

CORE_VERSION: int
GEAR_EPS_M: float

def rs_words(
    start: Any, goal: Any, radius_m: float
) -> list[tuple[str, tuple[float, ...], float]]: ...
def dubins_words(
    start: Any, goal: Any, radius_m: float
) -> list[tuple[str, tuple[float, ...], float]]: ...
def rs_shortest_length(start: Any, goal: Any, radius_m: float) -> float: ...
def rs_shortest_lengths(starts: Any, goals: Any, radius_m: float) -> np.ndarray: ...
def sample_paths(
    starts: Any, paths: Sequence[Any], max_spacing_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]: ...
def grid_blocked(
    xs: Any,
    ys: Any,
    bounds: tuple[float, float, float, float],
    polygons: Sequence[Any],
    threshold_m: float,
) -> np.ndarray: ...
def grid_distances(blocked: Any, target: int, resolution_m: float) -> np.ndarray: ...

FEATURE_CHANNELS: tuple[str, ...]

def render_features(
    out: np.ndarray,
    scenes: Sequence[
        tuple[
            np.ndarray,
            float,
            float,
            float,
            tuple[float, float, float, float],
            tuple[float, float, float, float, float],
        ]
    ],
    scene_index: Any,
    pose: Any,
    parent_pose: Any,
    target_pose: Any,
    gear: Any,
    steer_rad: Any,
    parent_gear: Any,
    parent_steer_rad: Any,
    *,
    resolution_m: float,
    supersample: int,
    target_scale_m: float,
    routes: Sequence[tuple[np.ndarray, float, float, float]] | None = None,
    route_index: Any = None,
    route_scale_m: float = 1.0,
) -> None: ...
def rasterise_obstacles(
    bounds: tuple[float, float, float, float],
    resolution_m: float,
    polygons: Sequence[Any],
    bits: Sequence[int],
    dilate_cells: int,
) -> np.ndarray: ...
