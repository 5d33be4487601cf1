"""The numpy reference of the compiled distance field (core/distance_field.cpp), shared by the
collision tests' oracles and the grid heuristic's: the exact signed distance of every grid node to
the bound walls and to every polygon, written as plain array code in the core's order of
operations (no contraction), so the tests hold the core to it bit for bit."""

from __future__ import annotations

import math

import numpy as np

from parkzero.collision.distance_field import wall_signed_distance
from parkzero.scenario.model import Bounds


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


def polygon_signed_distance(xs: np.ndarray, ys: np.ndarray, vertices) -> np.ndarray:
    """Exact signed distance [ny, nx] from the grid nodes to one simple polygon, negative inside:
    per edge the squared distance and a crossing-number toggle for the inside test."""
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


def build_distance_field(bounds: Bounds, polygons, resolution_m: float) -> np.ndarray:
    """The field [ny, nx] as the core builds it: the walls, then every polygon (largest box
    first) over the window of nodes within the field's current maximum of its box."""
    nx = int(math.ceil(bounds.width_m / resolution_m - 1e-9)) + 1
    ny = int(math.ceil(bounds.height_m / resolution_m - 1e-9)) + 1
    xs = bounds.x_min_m + resolution_m * np.arange(nx)
    ys = bounds.y_min_m + resolution_m * np.arange(ny)
    field = wall_signed_distance(xs, ys, bounds)
    shapes = [np.asarray(v, dtype=float) for v in polygons]
    shapes = sorted(shapes, key=lambda v: -float(np.prod(v.max(axis=0) - v.min(axis=0))))
    for vertices in shapes:
        reach_m = float(field.max())
        lo, hi = vertices.min(axis=0) - reach_m, vertices.max(axis=0) + reach_m
        i0, i1 = np.searchsorted(xs, lo[0], "left"), np.searchsorted(xs, hi[0], "right")
        j0, j1 = np.searchsorted(ys, lo[1], "left"), np.searchsorted(ys, hi[1], "right")
        if i0 >= i1 or j0 >= j1:
            continue
        window = field[j0:j1, i0:i1]
        np.minimum(window, polygon_signed_distance(xs[i0:i1], ys[j0:j1], vertices), out=window)
    return field
