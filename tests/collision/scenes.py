"""Hand-made scenes of the collision tests (pytest puts this directory on the path): their
obstacles are simple enough to check by hand and varied enough to reach every stage."""

from __future__ import annotations

import math

import numpy as np

from parkzero.scenario import Bounds, Obstacle, ObstacleKind, Pose, Scenario, scenario_from_dict
from parkzero.vehicle import VehicleParams

L_SHAPE = [(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)]
U_SHAPE = [(8, -6), (14, -6), (14, -1), (12.5, -1), (12.5, -4.5), (9.5, -4.5), (9.5, -1), (8, -1)]


def star(cx, cy, r_out, r_in, n):
    a = np.arange(2 * n) * math.pi / n
    r = np.where(np.arange(2 * n) % 2 == 0, r_out, r_in)
    return [(cx + ri * math.cos(ai), cy + ri * math.sin(ai)) for ri, ai in zip(r, a, strict=True)]


def rect(cx, cy, length, width, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    local = [(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2),
             (-length / 2, width / 2)]  # fmt: skip
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in local]


def scenario(name, bounds, polygons, kind=ObstacleKind.GENERIC):
    obstacles = tuple(Obstacle(kind, tuple((float(x), float(y)) for x, y in p)) for p in polygons)
    return Scenario(name, VehicleParams(), Pose(0, 0, 0), Pose(0, 0, 0), Bounds(*bounds), obstacles)


def lot():
    """Open lot: L, U, a star, a tilted parked car and a small pillar."""
    return scenario(
        "lot",
        (-15, 25, -15, 15),
        [L_SHAPE, U_SHAPE, star(-6, -6, 2.5, 1.0, 6), rect(-8, 7, 4.7, 1.9, 0.4),
         rect(18, 8, 0.4, 0.4, 0.0)],
    )  # fmt: skip


def bays():
    """Perpendicular bays between parked cars, a notched (non-convex) curb behind them, given as a
    scenario document so it also goes through the loader."""
    cars = [rect(x, -4.0, 1.9, 4.7, 0.0) for x in (-7.5, -5.0, 0.5, 3.0, 5.5)]
    curb = [(-10, -8), (10, -8), (10, -6.6), (2, -6.6), (2, -7.2), (-2, -7.2), (-2, -6.6),
            (-10, -6.6)]  # fmt: skip
    doc = {
        "format": "parkzero.scenario/1",
        "name": "bays",
        "vehicle": VehicleParams().to_dict(),
        "start": {"x_m": -6.0, "y_m": 2.0, "yaw_rad": 0.0},
        "goal": {"x_m": -2.2, "y_m": -2.0, "yaw_rad": -math.pi / 2},
        "bounds": {"x_min_m": -10.0, "x_max_m": 10.0, "y_min_m": -8.0, "y_max_m": 8.0},
        "obstacles": [{"kind": "vehicle", "polygon": [list(v) for v in c]} for c in cars]
        + [{"kind": "curb", "polygon": [list(v) for v in curb]},
           {"kind": "wall", "polygon": [list(v) for v in U_SHAPE]}],
    }  # fmt: skip
    return scenario_from_dict(doc)


def corridor():
    """A deep U enclosing most of a small map, an L inside it: most poses are near something."""
    big_u = [(-6, -6), (12, -6), (12, 6), (11, 6), (11, -5), (-5, -5), (-5, 6), (-6, 6)]
    inner_l = [(2, -1), (5, -1), (5, 0), (3, 0), (3, 3), (2, 3)]
    return scenario("corridor", (-9, 15, -8, 9), [big_u, inner_l], ObstacleKind.WALL)


def empty():
    return scenario("empty", (-10, 10, -6, 6), [])


SCENARIOS = {"lot": lot, "bays": bays, "corridor": corridor, "empty": empty}
