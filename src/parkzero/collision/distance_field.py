"""Signed distance field of the free space on a grid over the bounds, with Lipschitz bounds.

The field holds, at every grid node g, the exact value

    f(g) = min( min_i sd_i(g), wall(g) )

where sd_i is the signed distance to obstacle polygon i (negative inside) and
wall(g) = min(x - x_min, x_max - x, y - y_min, y_max - y) (negative outside the bounds).
f is a minimum of 1-Lipschitz functions, so it is 1-Lipschitz itself; in the free space it equals
the exact distance to the nearest obstacle or bound wall, and it is negative exactly inside an
obstacle or outside the bounds. Hence, for any point p and any node g,

    f(g) - |p - g|  <=  f(p)  <=  f(g) + |p - g|,

which is all the prefilter needs; using the nearest node keeps |p - g| <= resolution / sqrt(2).
Points off the grid are clamped to the nearest border node: the bounds still hold, only looser.

The polygons' part is built in the compiled core (`parkzero._core.min_polygons_signed_distance`,
core/distance_field.cpp), which also makes the lookups (core/collision.cpp);
tests/collision/oracles.py holds their numpy reference, equal value for value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from parkzero import _core
from parkzero.scenario.model import Bounds


@dataclass(frozen=True, slots=True)
class DistanceField:
    """Exact signed distance f at the nodes of a regular grid; node [iy, ix] sits at
    (origin_x_m + ix * resolution_m, origin_y_m + iy * resolution_m)."""

    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    signed_distance_yx_m: np.ndarray  # [ny, nx], row = y, read-only

    @property
    def shape_yx(self) -> tuple[int, int]:
        ny, nx = self.signed_distance_yx_m.shape
        return ny, nx

    def node_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """World x [nx] and y [ny] of the grid nodes."""
        ny, nx = self.shape_yx
        xs = self.origin_x_m + self.resolution_m * np.arange(nx)
        ys = self.origin_y_m + self.resolution_m * np.arange(ny)
        return xs, ys


def wall_signed_distance(xs: np.ndarray, ys: np.ndarray, bounds: Bounds) -> np.ndarray:
    """min(x - x_min, x_max - x, y - y_min, y_max - y) at every node [ny, nx]."""
    dx = np.minimum(xs - bounds.x_min_m, bounds.x_max_m - xs)
    dy = np.minimum(ys - bounds.y_min_m, bounds.y_max_m - ys)
    return np.minimum(dx[None, :], dy[:, None])


def grid_nodes(bounds: Bounds, resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """World x [nx] and y [ny] of the field's nodes: x_min + i * resolution, covering x_max (the
    grid heuristic's nodes too)."""
    nx = int(math.ceil(bounds.width_m / resolution_m - 1e-9)) + 1
    ny = int(math.ceil(bounds.height_m / resolution_m - 1e-9)) + 1
    xs = bounds.x_min_m + resolution_m * np.arange(nx)
    ys = bounds.y_min_m + resolution_m * np.arange(ny)
    return xs, ys


def build_distance_field(
    bounds: Bounds, polygons: Sequence[np.ndarray], resolution_m: float
) -> DistanceField:
    """The field over the bounds (nodes on x_min + i * resolution, covering x_max).

    The walls' part here (one vectorised expression), every polygon's in one compiled call: a car
    park of 100 polygons would be thousands of small numpy calls, and the obstacle-aware grid
    heuristic builds a field on every plan.
    """
    xs, ys = grid_nodes(bounds, resolution_m)
    field = _core.min_polygons_signed_distance(
        wall_signed_distance(xs, ys, bounds), xs, ys, polygons
    )
    field.setflags(write=False)
    return DistanceField(bounds.x_min_m, bounds.y_min_m, float(resolution_m), field)
