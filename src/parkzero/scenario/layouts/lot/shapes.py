"""Polygons of the lot layout: kerbed islands with chamfered or rounded noses, notched islands,
walls with pilasters, and irregular blobs like those of public real-lot parking cases.

Every function returns vertices [N, 2] of one simple polygon (numpy, canonical frame); the
orientation is left to the assembler, which makes every polygon counter-clockwise.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry


def chamfered_box(
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    cuts_m: tuple[float, float, float, float],
    *,
    rounded: bool = False,
) -> np.ndarray:
    """Box [x0, x1] x [y0, y1] with its corners (x0,y0), (x1,y0), (x1,y1), (x0,y1) cut by cuts_m.

    A cut replaces the corner with a 45-degree chamfer of that leg length, or with a quarter
    circle of that radius in three segments when rounded (a kerbed island's nose).
    """
    w, h = x1 - x0, y1 - y0
    corners = [(x0, y0, 1, 1), (x1, y0, -1, 1), (x1, y1, -1, -1), (x0, y1, 1, -1)]
    points: list[tuple[float, float]] = []
    for i, (cx, cy, sx, sy) in enumerate(corners):
        c = min(cuts_m[i], 0.49 * w, 0.49 * h)
        if c <= 1e-3:
            points.append((cx, cy))
            continue
        # Walk counter-clockwise: from the edge before the corner to the edge after it.
        if i % 2 == 0:  # bottom-left, top-right: the previous edge is vertical
            a = (cx, cy + sy * c)
            b = (cx + sx * c, cy)
        else:  # bottom-right, top-left: the previous edge is horizontal
            a = (cx + sx * c, cy)
            b = (cx, cy + sy * c)
        if not rounded:
            points += [a, b]
            continue
        # Quarter circle centred (cx + sx c, cy + sy c), from a to b.
        ox, oy = cx + sx * c, cy + sy * c
        t0 = math.atan2(a[1] - oy, a[0] - ox)
        t1 = math.atan2(b[1] - oy, b[0] - ox)
        dt = (t1 - t0 + math.pi) % (2 * math.pi) - math.pi
        for f in (0.0, 1 / 3, 2 / 3, 1.0):
            t = t0 + f * dt
            points.append((ox + c * math.cos(t), oy + c * math.sin(t)))
    return np.array(points, dtype=float)


def notched_box(
    x0: float, y0: float, x1: float, y1: float, notch_y: tuple[float, float], depth_m: float
) -> np.ndarray:
    """Concave box with a rectangular notch cut into its x0 face between notch_y (a footpath
    through a planted island)."""
    n0, n1 = notch_y
    d = min(depth_m, 0.6 * (x1 - x0))
    return np.array(
        [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, n1), (x0 + d, n1), (x0 + d, n0), (x0, n0)],
        dtype=float,
    )


def pilaster_wall(
    x0: float,
    x1: float,
    y_back: float,
    thickness_m: float,
    pilasters_x: list[float],
    pilaster_width_m: float,
    pilaster_depth_m: float,
) -> np.ndarray:
    """A wall along x from x0 to x1, thickness_m thick above y_back, with pilasters (buttresses)
    pilaster_depth_m deep standing out of its face at the given centres: a comb, concave."""
    face = y_back + thickness_m
    half = pilaster_width_m / 2
    points = [(x0, y_back), (x1, y_back), (x1, face)]
    for px in sorted(pilasters_x, reverse=True):
        a, b = px + half, px - half
        if a >= x1 - 1e-6 or b <= x0 + 1e-6:
            continue
        points += [(a, face), (a, face + pilaster_depth_m), (b, face + pilaster_depth_m), (b, face)]
    points.append((x0, face))
    return np.array(points, dtype=float)


def irregular_blob(
    rng: np.random.Generator, cx: float, cy: float, radius_m: float, num_vertices: int
) -> np.ndarray:
    """Star-shaped polygon about (cx, cy): vertices at increasing angles, radii 45-100 % of
    radius_m. Simple by construction (each ray from the centre crosses the boundary once) and
    usually concave, like the hand-drawn obstacles of real-lot parking cases."""
    # Evenly spaced angles jittered by up to 30 % of the spacing: consecutive vertices stay apart
    # and every gap is below pi (num_vertices >= 4), so the centre sees the whole boundary.
    step = 2 * math.pi / num_vertices
    jitter = rng.uniform(-0.3, 0.3, num_vertices)
    angles = float(rng.uniform(0.0, 2 * math.pi)) + (np.arange(num_vertices) + jitter) * step
    radii = radius_m * rng.uniform(0.45, 1.0, num_vertices)
    return np.column_stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)])


def polygons_of(geometry: BaseGeometry, grid_m: float = 1e-4) -> list[np.ndarray]:
    """Exterior vertices [N, 2] of each polygon of a shapely geometry, snapped to a grid_m grid
    (the scenario file's precision), collinear points dropped.

    Used for islands built as unions of pieces. Pieces meant to share an edge miss each other by
    rounding error; snapping closes those slivers, which would otherwise leave the union with a
    spike that rounding the file's coordinates turns into a self-intersection. The pieces never
    enclose a hole, so the exterior is the whole polygon.
    """
    geometry = shapely.set_precision(geometry, grid_m)
    if geometry.is_empty:
        return []
    parts = list(geometry.geoms) if isinstance(geometry, MultiPolygon) else [geometry]
    out = []
    for part in parts:
        if not isinstance(part, Polygon) or part.area <= 1e-6:
            continue
        simple = part.simplify(1e-6, preserve_topology=True)
        coords = np.asarray(simple.exterior.coords, dtype=float)[:-1]
        if len(coords) >= 3:
            out.append(coords)
    return out


__all__ = ["chamfered_box", "irregular_blob", "notched_box", "pilaster_wall", "polygons_of"]
