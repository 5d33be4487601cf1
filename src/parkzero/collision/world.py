"""The collision world of one scenario: staged, batched pose checks and clearance.

Checking a batch of poses goes in stages, each exact or conservative, so the answer is the exact
one (the footprint rectangle against the obstacle polygons and the bounds):

1) bounds (exact): a footprint corner outside the bounds is a collision;
2) distance-field prefilter (conservative both ways; see ``distance_field``):
   2.1) one circle holding the footprint is certainly clear, or the centre certainly inside;
   2.2) k circles along the axis covering the footprint are all certainly clear, or one of their
        centres is certainly inside an obstacle;
   2.3) a corner, then a point along an edge, is certainly inside an obstacle;
3) the exact footprint-against-polygon test (edges meeting, or containment) against the
   obstacles whose box meets the footprint's, only for the poses neither stage decided.

"Certainly" is with ``_DECISION_TOL_M`` to spare. All three stages and ``clearance_lower_bound``
run in the compiled core (``parkzero._core.CollisionCore``, core/collision.cpp): this class is its
facade, one core object per scenario, checking input once per call. tests/collision/oracles.py
holds the numpy reference of stages 1-2 and of the bound: the core's verdicts and bounds equal it
bit for bit, the tests check it.

python-fcl stays as the independent reference: ``collides_fcl`` (the tests, and the benchmark's
re-check of every path) and the exact ``clearance``, neither of which a planner calls per node.
fcl sees the plane as the slab z = 0: obstacles are flat triangles there, the car a box of height
``_BOX_HEIGHT_M`` centred on it, the bound walls four thick rectangles just outside the bounds (flat
triangles too, so that distances to them are mesh-to-mesh; see ``_box_mesh``). Its objects are
built on first use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property

import fcl
import numpy as np

from parkzero import _core
from parkzero.collision.config import CollisionConfig
from parkzero.collision.distance_field import DistanceField, build_distance_field
from parkzero.collision.geometry import triangulate_polygon
from parkzero.scenario.model import Scenario
from parkzero.vehicle.footprint import body_corners

# The world is planar; any height works as long as the flat triangles at z = 0 lie inside the box.
_BOX_HEIGHT_M = 1.0

# The prefilter decides only with this much to spare: a pose touching an obstacle to within it
# goes to the exact test.
_DECISION_TOL_M = 1e-5

# Keeps the field's lower bound below fcl's clearance despite rounding in either computation.
_LOWER_BOUND_SLACK_M = 1e-9

# Spacing of the outline points of stage 2.3: on cramped generated scenarios 0.5 m halved the poses
# left to stage 3 when that was python-fcl, at a quarter of an fcl call's cost; closer points gained
# little more. Kept so that the verdicts (and the planners' decisions) stay what they were.
_EDGE_POINT_SPACING_M = 0.5

# Verdicts of stages 1-2 (core/collision.hpp's Verdict): certainly free (0), outside the bounds
# (1), certainly colliding (2), left for the exact test (3), or not looked at because another pose
# of its motion already collides (4).
FREE, OUTSIDE, HIT, UNDECIDED, SKIPPED = 0, 1, 2, 3, 4


@dataclass(slots=True)
class CollisionStats:
    """Where the staged checks decided each pose; ``collides``, ``motion_collides``,
    ``free_prefix`` and ``clearance`` (through ``collides``) add to it, ``collides_fcl`` does not.

    poses_checked = outside_bounds + free_by_prefilter + colliding_by_prefilter + sent_to_exact
    + skipped (poses of a motion already known to collide, never tested exactly).
    """

    poses_checked: int = 0
    outside_bounds: int = 0
    free_by_prefilter: int = 0
    colliding_by_prefilter: int = 0
    sent_to_exact: int = 0
    skipped: int = 0

    def reset(self) -> None:
        for f in fields(self):
            setattr(self, f.name, 0)

    def add(self, counts: tuple[int, int, int, int, int]) -> None:
        """Counts of one core query: (free, outside, hit, exact tests, skipped)."""
        free, outside, hit, exact, skipped = counts
        self.poses_checked += free + outside + hit + exact + skipped
        self.free_by_prefilter += free
        self.outside_bounds += outside
        self.colliding_by_prefilter += hit
        self.sent_to_exact += exact
        self.skipped += skipped


def _outline_points(corners: np.ndarray, spacing_m: float) -> np.ndarray:
    """Points [P, 2] along the edges of a polygon [4, 2], <= spacing_m apart, corners excluded."""
    out = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing_m - 1e-9))
        t = np.arange(1, n)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out).reshape(-1, 2)


def _bvh(triangles_xy: np.ndarray) -> fcl.BVHModel:
    """A BVH of flat triangles [T, 3, 2] lying in z = 0."""
    t = np.asarray(triangles_xy, dtype=float).reshape(-1, 3, 2)
    vertices = np.zeros((3 * len(t), 3))
    vertices[:, :2] = t.reshape(-1, 2)
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(t))
    model.addSubModel(vertices, np.arange(len(vertices)).reshape(-1, 3))
    model.endModel()
    return model


def _box_mesh(length_m: float, width_m: float, height_m: float) -> fcl.BVHModel:
    """The car's box as a closed triangle mesh (12 triangles), centred at the origin.

    Used for distances only: fcl 0.7's GJK distance between an fcl.Box and a triangle is off by up
    to ~0.3 m, while mesh-to-mesh distance uses the exact triangle-triangle distance.
    """
    half = np.array([length_m, width_m, height_m]) / 2.0
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    vertices = signs * half  # index = 4 * (x > 0) + 2 * (y > 0) + (z > 0)
    faces = np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    )  # fmt: skip
    model = fcl.BVHModel()
    model.beginModel(8, 12)
    model.addSubModel(vertices.astype(float), faces)
    model.endModel()
    return model


def _wall_triangles(scenario: Scenario) -> np.ndarray:
    """Four wall rectangles just outside the bounds as triangles [8, 3, 2].

    Thick enough that any footprint reaching outside the bounds (while not wholly past the walls)
    overlaps one, and with the corners filled, so the distance from inside the bounds to the walls
    is the distance to the nearest bound line.
    """
    b = scenario.bounds
    t = max(b.width_m, b.height_m) + 2.0 * scenario.vehicle.length_m
    rects = [
        (b.x_min_m - t, b.y_min_m - t, b.x_min_m, b.y_max_m + t),  # left
        (b.x_max_m, b.y_min_m - t, b.x_max_m + t, b.y_max_m + t),  # right
        (b.x_min_m - t, b.y_min_m - t, b.x_max_m + t, b.y_min_m),  # bottom
        (b.x_min_m - t, b.y_max_m, b.x_max_m + t, b.y_max_m + t),  # top
    ]
    out = []
    for x0, y0, x1, y1 in rects:
        out.append([(x0, y0), (x1, y0), (x1, y1)])
        out.append([(x0, y0), (x1, y1), (x0, y1)])
    return np.asarray(out, dtype=float)


class CollisionWorld:
    """Staged collision checks and clearance for one scenario's vehicle, obstacles and bounds.

    Build once per scenario (distance field, core object); every query is batched over poses
    [..., 3] of the rear-axle centre, which must be finite (a ValueError names the argument).
    """

    def __init__(self, scenario: Scenario, config: CollisionConfig | None = None) -> None:
        self.scenario = scenario
        self.config = config if config is not None else CollisionConfig()
        self.stats = CollisionStats()
        vehicle = scenario.vehicle
        margin_m = self.config.safety_margin_m

        # Footprint in the rear-axle frame, grown by the margin on every side.
        corners = body_corners(vehicle)
        grow = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * margin_m
        self._local_corners = corners + grow  # [4, 2]
        self.length_m = vehicle.length_m + 2.0 * margin_m
        self.width_m = vehicle.width_m + 2.0 * margin_m
        rear_m = float(self._local_corners[0, 0])
        self.centre_offset_m = rear_m + self.length_m / 2.0  # rear axle -> footprint centre

        # k equal slices of the rectangle along its axis, one circle through each slice's corners.
        k = self.config.num_circles
        slice_m = self.length_m / k
        self.circle_offsets_m = rear_m + slice_m * (np.arange(k) + 0.5)  # [k], along heading
        self.circle_radius_m = math.hypot(slice_m / 2.0, self.width_m / 2.0)
        self.bounding_radius_m = math.hypot(self.length_m / 2.0, self.width_m / 2.0)
        self._edge_points = _outline_points(self._local_corners, _EDGE_POINT_SPACING_M)

        self._polygons = [np.asarray(o.vertices, dtype=float) for o in scenario.obstacles]
        self.field: DistanceField = build_distance_field(
            scenario.bounds, self._polygons, self.config.grid_resolution_m
        )
        b = scenario.bounds
        self._core = _core.CollisionCore(
            self.field.signed_distance_yx_m,
            self.field.origin_x_m,
            self.field.origin_y_m,
            self.field.resolution_m,
            (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m),
            self.length_m,
            self.width_m,
            self.centre_offset_m,
            self.bounding_radius_m,
            self.circle_radius_m,
            self.circle_offsets_m,
            self._local_corners,
            self._edge_points,
            _DECISION_TOL_M,
            self._polygons,
        )

    # ----------------------------------------------------------------- for the planning core
    @property
    def core(self) -> _core.CollisionCore:
        """The compiled collision world, which the planning core's expansion and goal shots query
        without a round trip through Python."""
        return self._core

    clearance_slack_m = _LOWER_BOUND_SLACK_M  # what `clearance_lower_bound` takes off

    # ----------------------------------------------------------------- grid for other modules
    @property
    def signed_distance_grid(self) -> np.ndarray:
        """Signed distance [ny, nx] (m) to the nearest obstacle or wall, < 0 inside; read-only."""
        return self.field.signed_distance_yx_m

    @property
    def grid_origin_xy_m(self) -> tuple[float, float]:
        """World (x, y) of grid node [0, 0]; node [iy, ix] is origin + resolution * (ix, iy)."""
        return self.field.origin_x_m, self.field.origin_y_m

    @property
    def grid_resolution_m(self) -> float:
        return self.field.resolution_m

    # ----------------------------------------------------------------- input
    @staticmethod
    def _flatten(poses) -> tuple[np.ndarray, tuple[int, ...]]:
        p = np.asarray(poses, dtype=float)
        if p.shape[-1:] != (3,):
            raise ValueError(f"poses must have shape [..., 3], got {p.shape}")
        return p.reshape(-1, 3), p.shape[:-1]

    @staticmethod
    def _motions(poses_nk3) -> np.ndarray:
        p = np.asarray(poses_nk3, dtype=float)
        if p.ndim != 3 or p.shape[-1] != 3:
            raise ValueError(f"poses_nk3 must have shape [N, K, 3], got {p.shape}")
        return p

    # ----------------------------------------------------------------- the staged queries
    def prefilter_verdicts(
        self, poses, poses_per_motion: int = 0, *, prefix: bool = False
    ) -> np.ndarray:
        """Verdicts int8 [N] of stages 1-2 (FREE / OUTSIDE / HIT / UNDECIDED / SKIPPED) for poses
        [N, 3]; the stats do not count them.

        poses_per_motion K > 0: the poses are N / K motions of K consecutive poses in driving
        order, and a pose whose motion already has an outside or hitting pose is dropped from the
        later stages (SKIPPED): the motion collides whatever it says (most connection shots
        collide, and usually an early stage sees it). With prefix only the poses after a
        motion's first known hit are dropped: the free prefix before it still matters.
        """
        flat, _ = self._flatten(poses)
        verdict, _ = self._core.prefilter(flat, poses_per_motion, prefix)
        return verdict

    def collides(self, poses) -> np.ndarray:
        """bool [...]: does the footprint at poses [..., 3] meet an obstacle or leave the bounds.

        Stages 1-2 decide most poses; the exact test the rest. Equal to ``collides_fcl`` away
        from touching contact (fcl's tolerance), the tests check it.
        """
        flat, shape = self._flatten(poses)
        out, counts = self._core.collides(flat)
        self.stats.add(counts)
        return out.reshape(shape)

    def motion_collides(self, poses_nk3) -> np.ndarray:
        """bool [N]: does any of the K poses of each of N motions [N, K, 3] collide.

        Same answer as ``collides(poses).any(-1)``; the exact test runs only for motions that no
        pose decides, and stops at a motion's first colliding pose.
        """
        p = self._motions(poses_nk3)
        first, counts = self._core.first_hits(p, False)
        self.stats.add(counts)
        return first < p.shape[1]

    def free_prefix(self, poses_nk3) -> np.ndarray:
        """int [N]: how many leading poses of each of N motions [N, K, 3] are collision-free (K
        for a free motion), i.e. the index of each motion's first colliding pose.

        Equal to the first True of ``collides(poses)`` along each motion; the exact test runs
        only for undecided poses before a motion's first known hit, in order, and stops at the
        first that collides. A motion cut short there is the planners' shortened primitive.
        """
        first, counts = self._core.first_hits(self._motions(poses_nk3), True)
        self.stats.add(counts)
        return first

    def clearance_lower_bound(self, poses) -> np.ndarray:
        """float [...]: cheap lower bound (m, >= 0) of ``clearance`` from the distance field.

        Every footprint point lies in a circle of radius r about some centre c, so its distance to
        the obstacles is at least f(c) - r >= f(g) - |c - g| - r; the one circle about the
        footprint centre gives another bound, the tighter one where the nearest obstacle is off
        the car's ends. The better of the two, less ``_LOWER_BOUND_SLACK_M``.
        """
        flat, shape = self._flatten(poses)
        return self._core.clearance_lower_bound(flat, _LOWER_BOUND_SLACK_M).reshape(shape)

    # ----------------------------------------------------------------- python-fcl: the reference
    @cached_property
    def _fcl(self) -> _FclScene:
        return _FclScene(self)

    def collides_fcl(self, poses) -> np.ndarray:
        """bool [...]: fcl alone against obstacles and walls, one call per pose; the reference.

        A footprint wholly beyond the (thick) walls is not seen by fcl; ``collides`` says colliding.
        """
        flat, shape = self._flatten(poses)
        _check_finite(flat, "poses")
        return self._fcl.collides(flat).reshape(shape)

    def clearance(self, poses) -> np.ndarray:
        """float [...]: exact distance (m, fcl) from the footprint to the nearest obstacle or bound
        wall; 0 where it collides."""
        flat, shape = self._flatten(poses)
        out = np.zeros(len(flat))
        free = np.flatnonzero(~self.collides(flat))
        if free.size:
            out[free] = np.maximum(self._fcl.distances(flat[free]), 0.0)
        return out.reshape(shape)


def _check_finite(flat: np.ndarray, name: str) -> None:
    bad = np.flatnonzero(~np.isfinite(flat).all(axis=1))
    if bad.size:
        raise ValueError(
            f"{name} must be finite poses (x_m, y_m, yaw_rad); pose {bad[0]} is "
            f"{tuple(flat[bad[0]].tolist())}"
        )


class _FclScene:
    """python-fcl's view of a world: one BVH for all obstacles plus the walls, the car as a box
    (collisions) and as a closed mesh (distances)."""

    def __init__(self, world: CollisionWorld) -> None:
        # One BVH for obstacles + walls: one fcl call per pose. Measured 2x faster than a
        # DynamicAABBTreeCollisionManager of one BVH per obstacle, whose broad phase calls back
        # into Python for every candidate pair.
        obstacle_tris = [triangulate_polygon(v) for v in world._polygons]
        world_tris = np.concatenate(
            [*(t for t in obstacle_tris if len(t)), _wall_triangles(world.scenario)]
        )
        self._world_obj = fcl.CollisionObject(_bvh(world_tris))
        self._centre_offset_m = world.centre_offset_m
        length_m, width_m = world.length_m, world.width_m
        self._car_box = fcl.CollisionObject(fcl.Box(length_m, width_m, _BOX_HEIGHT_M))
        self._car_mesh = fcl.CollisionObject(_box_mesh(length_m, width_m, _BOX_HEIGHT_M))
        self._collision_request = fcl.CollisionRequest()
        self._distance_request = fcl.DistanceRequest()

    def _transforms(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """fcl placements of the car for poses [M, 3]: quaternions wxyz [M, 4], centres [M, 3].

        fcl's box is centred on the footprint centre, not on the rear axle.
        """
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        centre = np.zeros((len(poses), 3))
        centre[:, 0] = poses[:, 0] + self._centre_offset_m * c
        centre[:, 1] = poses[:, 1] + self._centre_offset_m * s
        quat_wxyz = np.zeros((len(poses), 4))
        quat_wxyz[:, 0] = np.cos(0.5 * poses[:, 2])
        quat_wxyz[:, 3] = np.sin(0.5 * poses[:, 2])
        return quat_wxyz, centre

    def collides(self, poses: np.ndarray) -> np.ndarray:
        out = np.zeros(len(poses), dtype=bool)
        car, request = self._car_box, self._collision_request
        result = fcl.CollisionResult()
        quat_wxyz, centre = self._transforms(poses)
        for i in range(len(poses)):
            # Two setters beat building an fcl.Transform per pose (0.8 vs 1.5 us).
            car.setQuatRotation(quat_wxyz[i])
            car.setTranslation(centre[i])
            out[i] = fcl.collide(car, self._world_obj, request, result) > 0
            result.contacts.clear()  # the result object is reused; it would keep every contact
        return out

    def distances(self, poses: np.ndarray) -> np.ndarray:
        out = np.empty(len(poses))
        car, request = self._car_mesh, self._distance_request
        quat_wxyz, centre = self._transforms(poses)
        for i in range(len(poses)):
            car.setQuatRotation(quat_wxyz[i])
            car.setTranslation(centre[i])
            out[i] = fcl.distance(car, self._world_obj, request, fcl.DistanceResult())
        return out
