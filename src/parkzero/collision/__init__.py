"""Collision checking: a compiled staged checker per scenario (parkzero._core), clearance, and
python-fcl as the independent reference."""

from parkzero.collision.config import CollisionConfig
from parkzero.collision.distance_field import DistanceField, build_distance_field
from parkzero.collision.geometry import (
    ear_clip_triangles,
    point_polygon_signed_distance,
    triangulate_polygon,
)
from parkzero.collision.world import CollisionStats, CollisionWorld

__all__ = [
    "CollisionConfig",
    "CollisionStats",
    "CollisionWorld",
    "DistanceField",
    "build_distance_field",
    "ear_clip_triangles",
    "point_polygon_signed_distance",
    "triangulate_polygon",
]
