"""Hybrid A* heuristics: obstacle-aware 2-D grid distance, obstacle-free Reeds–Shepp length.

The grid heuristic is the length of the shortest 8-connected path of the rear-axle centre from a
pose's grid node to the target's node, through nodes the rear axle can occupy. In any collision-free
pose the rear axle is at least ``min(rear_overhang, width / 2)`` from every obstacle and from the
bounds, so a node is blocked only when its exact signed distance is below that radius less the
largest node-to-point gap (``resolution / sqrt(2)``): no node a collision-free rear axle can be
nearest to is ever blocked, so the grid never cuts off a feasible path (unreachable = infeasible)
and stays close to admissible (8-connected paths overestimate straight lines by at most 8 %).

Both steps run in the compiled core (src/parkzero/core/grid_heuristic.cpp), built on every plan:
the mask evaluates each polygon's exact distance only where it can block (its box plus the
threshold, its nearby edges), never the whole distance field, and equals `field < threshold` bit
for bit; the Dijkstra runs over the graph scipy's csgraph was given, on two FIFO queues (two edge
lengths) instead of a heap, to scipy's values exactly (tests/planning/grid_heuristic_reference.py
is that oracle). About 1 ms on a car park at 0.2 m, where the field and scipy took 20-60 ms.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from parkzero import _core
from parkzero.collision.distance_field import grid_nodes
from parkzero.planning import reeds_shepp
from parkzero.scenario.model import Scenario
from parkzero.vehicle import VehicleParams

if not hasattr(_core, "grid_blocked"):  # built from sources older than the grid heuristic's
    raise ImportError(
        "parkzero._core is a stale build without grid_blocked / grid_distances: rebuild it with "
        "`make setup` (pip install -e .) or `python setup.py build_ext --inplace`"
    )

__all__ = [
    "GridHeuristic",
    "build_grid_heuristic",
    "grid_blocked_yx",
    "rear_axle_clearance_m",
    "route_grid",
    "rs_lengths",
]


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

    @property
    def core_grid(self) -> tuple[np.ndarray, float, float, float]:
        """(distance_yx_m, origin_x_m, origin_y_m, resolution_m): how the compiled core takes the
        grid (the features' route planes, MCTS's cost-to-go)."""
        return (self.distance_yx_m, self.origin_x_m, self.origin_y_m, self.resolution_m)

    def node_index(self, points_xy: np.ndarray) -> np.ndarray:
        """Flat index [...] of the nearest node (points off the grid clamp to the border)."""
        return _node_index(
            self.origin_x_m, self.origin_y_m, self.resolution_m, self.shape_yx, points_xy
        )

    def lookup(self, points_xy: np.ndarray) -> np.ndarray:
        """Heuristic distance [...] (m) of points [..., 2]: node distance less one node spacing.

        The point and the target each sit up to resolution / sqrt(2) from their nodes; taking one
        spacing off keeps the value below the node-to-node distance of the two points themselves.
        """
        d = self.distance_yx_m.ravel()[self.node_index(points_xy)]
        return np.maximum(d - self.resolution_m * math.sqrt(2.0), 0.0)


def _node_index(
    origin_x_m: float,
    origin_y_m: float,
    resolution_m: float,
    shape_yx: tuple[int, int],
    points_xy: np.ndarray,
) -> np.ndarray:
    """GridHeuristic.node_index for a grid's geometry (the build needs it before the grid)."""
    p = np.asarray(points_xy, dtype=float)
    ny, nx = shape_yx
    inv = 1.0 / resolution_m
    ix = np.clip(np.rint((p[..., 0] - origin_x_m) * inv), 0, nx - 1).astype(np.intp)
    iy = np.clip(np.rint((p[..., 1] - origin_y_m) * inv), 0, ny - 1).astype(np.intp)
    return iy * nx + ix


def grid_blocked_yx(
    scenario: Scenario, resolution_m: float, inflation_m: float | None = None
) -> np.ndarray:
    """bool [ny, nx]: the nodes of the bounds' grid a rear axle with inflation_m clearance cannot
    occupy (default `rear_axle_clearance_m(vehicle)`), the grid of `grid_nodes`."""
    if inflation_m is None:
        inflation_m = rear_axle_clearance_m(scenario.vehicle)
    b = scenario.bounds
    xs, ys = grid_nodes(b, resolution_m)
    return _core.grid_blocked(
        xs,
        ys,
        (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m),
        [o.vertices for o in scenario.obstacles],
        inflation_m - resolution_m / math.sqrt(2.0),
    )


def build_grid_heuristic(
    scenario: Scenario,
    target_xy: np.ndarray,
    resolution_m: float,
    inflation_m: float | None = None,
) -> GridHeuristic:
    """Dijkstra from the target's node over the 8-connected free nodes of the bounds.

    inflation_m: rear-axle clearance a node needs; default `rear_axle_clearance_m(vehicle)`.
    """
    blocked = grid_blocked_yx(scenario, resolution_m, inflation_m)
    b = scenario.bounds
    target_xy = np.asarray(target_xy, dtype=float)[:2]
    target = int(_node_index(b.x_min_m, b.y_min_m, resolution_m, blocked.shape, target_xy))
    blocked.ravel()[target] = False  # a collision-free target is never blocked; be safe anyway
    dist = _core.grid_distances(blocked, target, resolution_m)
    dist.setflags(write=False)
    blocked.setflags(write=False)
    return GridHeuristic(b.x_min_m, b.y_min_m, float(resolution_m), dist, blocked)


# route_grid's grids, most recently used last: a process plans or renders a few scenes at a time
# (a self-play task's 4, a bench case's 1); a learner's replay window keeps its own larger cache
# (learning.features.FeatureRenderer) over this one.
_ROUTE_GRIDS: OrderedDict[tuple, tuple[Scenario, GridHeuristic]] = OrderedDict()
_ROUTE_GRIDS_KEPT = 64


def route_grid(scenario: Scenario, target_xy: np.ndarray, resolution_m: float) -> GridHeuristic:
    """build_grid_heuristic to target_xy rounded to 0.1 mm, shared by the process: MCTS's
    cost-to-go and the network's route planes read the same grid, built once per scene and
    target (a scene is recognised by its name and checked equal)."""
    target = np.round(np.asarray(target_xy, dtype=float)[:2], 4)
    key = (scenario.name, float(target[0]), float(target[1]), float(resolution_m))
    hit = _ROUTE_GRIDS.get(key)
    if hit is not None and (hit[0] is scenario or hit[0] == scenario):
        _ROUTE_GRIDS.move_to_end(key)
        return hit[1]
    grid = build_grid_heuristic(scenario, target, resolution_m)
    _ROUTE_GRIDS[key] = (scenario, grid)
    while len(_ROUTE_GRIDS) > _ROUTE_GRIDS_KEPT:
        _ROUTE_GRIDS.popitem(last=False)
    return grid


def rs_lengths(
    poses: np.ndarray, target: np.ndarray, radius_m: float, *, to_target: bool
) -> np.ndarray:
    """Obstacle-free Reeds–Shepp length [N] between poses [N, 3] and one target pose, in driving
    order (poses -> target when to_target, else target -> poses)."""
    if to_target:
        return reeds_shepp.shortest_lengths(poses, target, radius_m)
    return reeds_shepp.shortest_lengths(target, poses, radius_m)
