"""The grid heuristic as parkzero.planning.heuristics built it before the compiled core took it
over, kept as the tests' oracle: the full signed distance field (collision.distance_field), the
mask `field < threshold`, and scipy's Dijkstra over the 8-connected free nodes."""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from field_reference import build_distance_field  # tests/field_reference.py
from parkzero.scenario.model import Scenario


def reference_blocked(scenario: Scenario, resolution_m: float, threshold_m: float) -> np.ndarray:
    """bool [ny, nx]: nodes whose exact signed distance is below threshold_m."""
    polygons = [o.vertices for o in scenario.obstacles]
    return build_distance_field(scenario.bounds, polygons, resolution_m) < threshold_m


def reference_distances(blocked: np.ndarray, target: int, resolution_m: float) -> np.ndarray:
    """float [ny, nx]: scipy's Dijkstra from the flat node target (forced free) through the free
    nodes, edges resolution_m and resolution_m * sqrt(2); inf at blocked nodes."""
    ny, nx = blocked.shape
    blocked = blocked.copy()
    blocked.ravel()[target] = False
    free = ~blocked
    index = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, weights = [], [], []
    diag = resolution_m * math.sqrt(2.0)
    # Four of the eight neighbours; the graph is undirected, so that covers all eight.
    for dy, dx, edge_m in (
        (0, 1, resolution_m), (1, 0, resolution_m), (1, 1, diag), (1, -1, diag)
    ):  # fmt: skip
        a_sl = (slice(0, ny - dy), slice(max(0, -dx), nx - max(0, dx)))
        b_sl = (slice(dy, ny), slice(max(0, dx), nx - max(0, -dx)))
        both = free[a_sl] & free[b_sl]
        rows.append(index[a_sl][both])
        cols.append(index[b_sl][both])
        weights.append(np.full(int(both.sum()), edge_m))
    edges = (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols)))
    graph = coo_matrix(edges, shape=(ny * nx, ny * nx)).tocsr()
    dist = np.asarray(dijkstra(graph, directed=False, indices=target), dtype=float)
    dist = dist.reshape(ny, nx)
    dist[blocked] = np.inf
    return dist
