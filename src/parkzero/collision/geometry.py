"""Plane geometry for the collision world: polygon triangulation and scalar distance references."""

from __future__ import annotations

import math

import numpy as np
import shapely

# Triangles thinner than this (m^2) carry no area; fcl gains nothing from them.
_MIN_TRIANGLE_AREA_M2 = 1e-12


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area of a ring [M, 2]; > 0 when counter-clockwise."""
    v = np.asarray(vertices, dtype=float)
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _in_triangle(p, a, b, c) -> bool:
    """p inside or on the counter-clockwise triangle abc."""
    return _cross(a, b, p) >= 0 and _cross(b, c, p) >= 0 and _cross(c, a, p) >= 0


def ear_clip_triangles(vertices: np.ndarray) -> np.ndarray:
    """Vertex indices [T, 3] of a triangulation of a simple polygon [M, 2] (either orientation).

    Plain O(M^3) ear clipping: the fallback when shapely has no constrained Delaunay triangulation.
    Triangles come out counter-clockwise; zero-area ones (from collinear vertices) are dropped.
    """
    v = np.asarray(vertices, dtype=float)
    order = list(range(len(v)))
    if signed_area(v) < 0:
        order.reverse()
    pts = [tuple(v[i]) for i in range(len(v))]
    triangles: list[tuple[int, int, int]] = []
    while len(order) > 3:
        n = len(order)
        best = None  # most convex corner: used only if rounding hides every ear
        for k in range(n):
            i_prev, i, i_next = order[k - 1], order[k], order[(k + 1) % n]
            a, b, c = pts[i_prev], pts[i], pts[i_next]
            turn = _cross(a, b, c)
            if best is None or turn > best[0]:
                best = (turn, k)
            if turn <= 0:
                continue  # reflex or flat corner: not an ear
            blocked = False
            for j in order:
                if j in (i_prev, i, i_next):
                    continue
                p = pts[j]
                # A vertex at the same place as a corner (a pinch) does not block.
                if p in (a, b, c):
                    continue
                if _in_triangle(p, a, b, c):
                    blocked = True
                    break
            if not blocked:
                triangles.append((i_prev, i, i_next))
                del order[k]
                break
        else:
            assert best is not None
            k = best[1]
            triangles.append((order[k - 1], order[k], order[(k + 1) % n]))
            del order[k]
    triangles.append((order[0], order[1], order[2]))
    out = [
        t
        for t in triangles
        if abs(_cross(pts[t[0]], pts[t[1]], pts[t[2]])) > 2 * _MIN_TRIANGLE_AREA_M2
    ]
    return np.asarray(out, dtype=np.intp).reshape(-1, 3)


def triangulate_polygon(vertices: np.ndarray, *, use_shapely: bool = True) -> np.ndarray:
    """Triangles [T, 3, 2] covering a simple polygon [M, 2] exactly, convex or not.

    shapely >= 2.1's constrained Delaunay triangulation when present (it avoids the slivers ear
    clipping makes), otherwise our ear clipping.
    """
    v = np.asarray(vertices, dtype=float)
    if use_shapely and hasattr(shapely, "constrained_delaunay_triangles"):
        parts = shapely.get_parts(shapely.constrained_delaunay_triangles(shapely.Polygon(v)))
        tris = np.array([np.asarray(p.exterior.coords)[:3] for p in parts], dtype=float)
        tris = tris.reshape(-1, 3, 2)
    else:
        tris = v[ear_clip_triangles(v)]
    if len(tris) == 0:
        return tris
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return tris[area > _MIN_TRIANGLE_AREA_M2]


def point_segment_distance(p, a, b) -> float:
    """Scalar reference: distance from point p to segment ab."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    dx, dy = p[0] - a[0], p[1] - a[1]
    length2 = ex * ex + ey * ey
    t = 0.0 if length2 == 0 else min(1.0, max(0.0, (dx * ex + dy * ey) / length2))
    return math.hypot(dx - t * ex, dy - t * ey)


def point_in_polygon(p, vertices) -> bool:
    """Scalar reference: crossing-number test (points on the boundary may go either way)."""
    inside = False
    n = len(vertices)
    for j in range(n):
        a, b = vertices[j], vertices[(j + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x_cross = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if p[0] < x_cross:
                inside = not inside
    return inside


def point_polygon_signed_distance(p, vertices) -> float:
    """Scalar reference: distance from p to the polygon's boundary, negative inside."""
    n = len(vertices)
    d = min(point_segment_distance(p, vertices[j], vertices[(j + 1) % n]) for j in range(n))
    return -d if point_in_polygon(p, vertices) else d
