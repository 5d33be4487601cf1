"""Hybrid A* heuristics: obstacle-aware 2-D grid distance, obstacle-free Reeds–Shepp length.

The grid heuristic is the length of the shortest 8-connected path of the rear-axle centre from a
pose's grid node to the target's node, through nodes the rear axle can occupy. In any collision-free
pose the rear axle is at least ``min(rear_overhang, width / 2)`` from every obstacle and from the
bounds, so a node is blocked only when its exact signed distance is below that radius less the
largest node-to-point gap (``resolution / sqrt(2)``): no node a collision-free rear axle can be
nearest to is ever blocked, so the grid never cuts off a feasible path (unreachable = infeasible)
and stays close to admissible (8-connected paths overestimate straight lines by at most 8 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from parkzero.collision.distance_field import build_distance_field
from parkzero.planning import reeds_shepp
from parkzero.scenario.model import Scenario
from parkzero.vehicle import VehicleParams

__all__ = ["GridHeuristic", "build_grid_heuristic", "rear_axle_clearance_m", "rs_lengths"]


def rear_axle_clearance_m(vehicle: VehicleParams) -> float:
    """Smallest distance from the rear-axle centre to the footprint boundary."""
    front = vehicle.wheelbase_m + vehicle.front_overhang_m
    return min(vehicle.rear_overhang_m, front, vehicle.width_m / 2.0)


@dataclass(frozen=True, slots=True)
class GridHeuristic:
    """Distances [ny, nx] (m, inf where unreachable) from every grid node to the target's node."""

    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    distance_yx_m: np.ndarray
    blocked_yx: np.ndarray

    @property
    def shape_yx(self) -> tuple[int, int]:
        ny, nx = self.distance_yx_m.shape
        return ny, nx

    def node_index(self, points_xy: np.ndarray) -> np.ndarray:
        """Flat index [...] of the nearest node (points off the grid clamp to the border)."""
        p = np.asarray(points_xy, dtype=float)
        ny, nx = self.shape_yx
        inv = 1.0 / self.resolution_m
        ix = np.clip(np.rint((p[..., 0] - self.origin_x_m) * inv), 0, nx - 1).astype(np.intp)
        iy = np.clip(np.rint((p[..., 1] - self.origin_y_m) * inv), 0, ny - 1).astype(np.intp)
        return iy * nx + ix

    def lookup(self, points_xy: np.ndarray) -> np.ndarray:
        """Heuristic distance [...] (m) of points [..., 2]: node distance less one node spacing.

        The point and the target each sit up to resolution / sqrt(2) from their nodes; taking one
        spacing off keeps the value below the node-to-node distance of the two points themselves.
        """
        d = self.distance_yx_m.ravel()[self.node_index(points_xy)]
        return np.maximum(d - self.resolution_m * math.sqrt(2.0), 0.0)


def build_grid_heuristic(
    scenario: Scenario,
    target_xy: np.ndarray,
    resolution_m: float,
    inflation_m: float | None = None,
) -> GridHeuristic:
    """Dijkstra from the target's node over the 8-connected free nodes of the bounds.

    inflation_m: rear-axle clearance a node needs; default `rear_axle_clearance_m(vehicle)`.
    """
    if inflation_m is None:
        inflation_m = rear_axle_clearance_m(scenario.vehicle)
    field = build_distance_field(
        scenario.bounds, [o.vertices for o in scenario.obstacles], resolution_m
    )
    sd = field.signed_distance_yx_m
    ny, nx = sd.shape
    blocked = sd < inflation_m - resolution_m / math.sqrt(2.0)
    grid = GridHeuristic(field.origin_x_m, field.origin_y_m, resolution_m, sd, blocked)
    target = int(grid.node_index(np.asarray(target_xy, dtype=float)[:2]))
    blocked = blocked.copy()
    blocked.ravel()[target] = False  # a collision-free target is never blocked; be safe anyway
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
    dist = dijkstra(graph, directed=False, indices=target)
    dist = np.asarray(dist, dtype=float).reshape(ny, nx)
    dist[blocked] = np.inf
    dist.setflags(write=False)
    blocked.setflags(write=False)
    return GridHeuristic(field.origin_x_m, field.origin_y_m, resolution_m, dist, blocked)


def rs_lengths(
    poses: np.ndarray, target: np.ndarray, radius_m: float, *, to_target: bool
) -> np.ndarray:
    """Obstacle-free Reeds–Shepp length [N] between poses [N, 3] and one target pose, in driving
    order (poses -> target when to_target, else target -> poses)."""
    if to_target:
        return reeds_shepp.shortest_lengths(poses, target, radius_m)
    return reeds_shepp.shortest_lengths(target, poses, radius_m)
