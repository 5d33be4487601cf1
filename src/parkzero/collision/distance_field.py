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
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from parkzero.collision.compiled import compiled_kernels, kernels_choice
from parkzero.scenario.model import Bounds


@dataclass(frozen=True, slots=True)
class DistanceField:
    """Exact signed distance f at the nodes of a regular grid; node [iy, ix] sits at
    (origin_x_m + ix * resolution_m, origin_y_m + iy * resolution_m)."""

    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    signed_distance_yx_m: np.ndarray  # [ny, nx], row = y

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

    def nearest_node(self, points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value f(g) at the nearest (clamped) node and the distance |p - g|, both [...]."""
        p = np.asarray(points_xy, dtype=float)
        return self.nearest_node_xy(p[..., 0], p[..., 1])

    def nearest_node_xy(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`nearest_node` for separate coordinate arrays (the hot path: no stacking)."""
        ny, nx = self.shape_yx
        inv = 1.0 / self.resolution_m
        # Work in grid units, in place: this lookup dominates the prefilter's time.
        u = (np.asarray(x_m, dtype=float) - self.origin_x_m) * inv
        v = (np.asarray(y_m, dtype=float) - self.origin_y_m) * inv
        iu = np.rint(u)
        np.clip(iu, 0, nx - 1, out=iu)
        iv = np.rint(v)
        np.clip(iv, 0, ny - 1, out=iv)
        u -= iu
        v -= iv
        u *= u
        v *= v
        u += v
        gap_m = np.sqrt(u, out=u)
        gap_m *= self.resolution_m
        iv *= nx
        iv += iu
        value = self.signed_distance_yx_m.ravel().take(iv.astype(np.intp))
        return value, gap_m

    def bounds_at(self, points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds [...] of f at points [..., 2] (1-Lipschitz, nearest node)."""
        value, gap_m = self.nearest_node(points_xy)
        return value - gap_m, value + gap_m


def _segment_distance_sq(xs, ys, a, b) -> np.ndarray:
    """Squared distance from every node (xs [nx] x ys [ny] -> [ny, nx]) to segment ab."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    dx = xs[None, :] - a[0]  # [1, nx]
    dy = ys[:, None] - a[1]  # [ny, 1]
    length2 = ex * ex + ey * ey
    if length2 == 0.0:
        return dx * dx + dy * dy
    t = np.clip((dx * (ex / length2)) + (dy * (ey / length2)), 0.0, 1.0)
    rx = dx - t * ex
    ry = dy - t * ey
    return rx * rx + ry * ry


def polygon_signed_distance(xs: np.ndarray, ys: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Exact signed distance [ny, nx] from the grid nodes to one simple polygon, negative inside.

    Vectorised over the nodes, one pass per polygon edge: the squared distance to the edge and a
    crossing-number toggle for the inside test.
    """
    v = np.asarray(vertices, dtype=float)
    best_sq = np.full((len(ys), len(xs)), np.inf)
    inside = np.zeros((len(ys), len(xs)), dtype=bool)
    n = len(v)
    for j in range(n):
        a, b = v[j], v[(j + 1) % n]
        np.minimum(best_sq, _segment_distance_sq(xs, ys, a, b), out=best_sq)
        # Rows this edge crosses; a horizontal edge crosses none (and is never divided by).
        rows = np.flatnonzero((a[1] > ys) != (b[1] > ys))
        if rows.size:
            x_cross = a[0] + (ys[rows] - a[1]) * ((b[0] - a[0]) / (b[1] - a[1]))
            inside[rows] ^= xs[None, :] < x_cross[:, None]
    d = np.sqrt(best_sq)
    return np.where(inside, -d, d)


def wall_signed_distance(xs: np.ndarray, ys: np.ndarray, bounds: Bounds) -> np.ndarray:
    """min(x - x_min, x_max - x, y - y_min, y_max - y) at every node [ny, nx]."""
    dx = np.minimum(xs - bounds.x_min_m, bounds.x_max_m - xs)
    dy = np.minimum(ys - bounds.y_min_m, bounds.y_max_m - ys)
    return np.minimum(dx[None, :], dy[:, None])


def _min_polygons_signed_distance(
    field: np.ndarray, xs: np.ndarray, ys: np.ndarray, shapes: list[np.ndarray]
) -> None:
    """field = min(field, every polygon's signed distance), in place: the numpy reference of
    `_kernels.min_polygons_signed_distance`."""
    # Largest polygons first: they lower the field most, which narrows the later windows.
    shapes = sorted(shapes, key=lambda v: -float(np.prod(v.max(axis=0) - v.min(axis=0))))
    for vertices in shapes:
        # A node farther than `reach` from the polygon's box is farther than that from the
        # polygon, and its value is at most `reach` already: only the window can change (exact).
        reach_m = float(field.max())
        lo, hi = vertices.min(axis=0) - reach_m, vertices.max(axis=0) + reach_m
        i0, i1 = np.searchsorted(xs, lo[0], "left"), np.searchsorted(xs, hi[0], "right")
        j0, j1 = np.searchsorted(ys, lo[1], "left"), np.searchsorted(ys, hi[1], "right")
        if i0 >= i1 or j0 >= j1:
            continue
        window = field[j0:j1, i0:i1]
        np.minimum(window, polygon_signed_distance(xs[i0:i1], ys[j0:j1], vertices), out=window)


def grid_nodes(bounds: Bounds, resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """World x [nx] and y [ny] of the field's nodes: x_min + i * resolution, covering x_max (the
    grid heuristic's nodes too)."""
    nx = int(math.ceil(bounds.width_m / resolution_m - 1e-9)) + 1
    ny = int(math.ceil(bounds.height_m / resolution_m - 1e-9)) + 1
    xs = bounds.x_min_m + resolution_m * np.arange(nx)
    ys = bounds.y_min_m + resolution_m * np.arange(ny)
    return xs, ys


def build_distance_field(
    bounds: Bounds,
    polygons: Sequence[np.ndarray],
    resolution_m: float,
    *,
    kernels: str | None = None,
) -> DistanceField:
    """The field over the bounds (nodes on x_min + i * resolution, covering x_max).

    kernels: "compiled" (every polygon in one C call, `_kernels.min_polygons_signed_distance`) or
    "numpy" (`_min_polygons_signed_distance`, its reference: the same field, value for value);
    None: the environment's choice, else compiled (`parkzero.collision.compiled`). The reference
    loops over polygons and their edges in Python: a car park of 100 polygons is thousands of small
    numpy calls, and the obstacle-aware grid heuristic builds a field on every plan.
    """
    xs, ys = grid_nodes(bounds, resolution_m)
    field = wall_signed_distance(xs, ys, bounds)
    shapes = [np.ascontiguousarray(v, dtype=float) for v in polygons]
    if kernels_choice(kernels) == "compiled":
        compiled_kernels().min_polygons_signed_distance(field, xs, ys, shapes)
    else:
        _min_polygons_signed_distance(field, xs, ys, shapes)
    field.setflags(write=False)
    return DistanceField(bounds.x_min_m, bounds.y_min_m, float(resolution_m), field)
