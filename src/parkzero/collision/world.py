"""The collision world of one scenario: staged, batched pose checks and clearance.

Checking a batch of poses goes in stages, each exact or conservative, so the answer is fcl's:

1) bounds (exact, vectorised): a footprint corner outside the bounds is a collision;
2) distance-field prefilter (conservative both ways, vectorised; see ``distance_field``):
   2.1) one circle holding the footprint is certainly clear, or the centre certainly inside;
   2.2) k circles along the axis covering the footprint are all certainly clear, or one of their
        centres is certainly inside an obstacle;
   2.3) a corner, then a point along an edge, is certainly inside an obstacle;
3) python-fcl, one pose at a time, only for the poses neither stage decided.

"Certainly" is with ``_DECISION_TOL_M`` to spare, so stage 2 never contradicts fcl: ``collides``
equals ``collides_fcl`` pose for pose, the tests check it on hundreds of thousands of poses.

Stages 1-2 and ``clearance_lower_bound`` run compiled (``_kernels.c``, built by ``make setup``): a few
dozen numpy calls on tens of poses cost far more than their arithmetic. The numpy code here is their
reference, kept beside them: the compiled verdicts and bounds equal it bit for bit, the tests check
it. ``CollisionWorld(..., kernels="numpy")``, or ``PARKZERO_COLLISION_KERNELS=numpy`` in the
environment, runs the reference instead (benchmarks and decision fingerprints compare the two).

fcl sees the plane as the slab z = 0: obstacles are flat triangles there, the car a box of height
``_BOX_HEIGHT_M`` centred on it, the bound walls four thick rectangles just outside the bounds (flat
triangles too, so that distances to them are mesh-to-mesh; see ``_box_mesh``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import fcl
import numpy as np

from parkzero.collision.compiled import compiled_kernels, kernels_choice
from parkzero.collision.config import CollisionConfig
from parkzero.collision.distance_field import DistanceField, build_distance_field
from parkzero.collision.geometry import triangulate_polygon
from parkzero.scenario.model import Scenario
from parkzero.vehicle.footprint import body_corners

# The world is planar; any height works as long as the flat triangles at z = 0 lie inside the box.
_BOX_HEIGHT_M = 1.0

# The prefilter decides only with this much to spare. fcl's GJK tests are exact only up to a
# tolerance, so a pose touching an obstacle to within it goes to fcl, whose answer is the reference.
_DECISION_TOL_M = 1e-5

# Keeps the field's lower bound below fcl's clearance despite rounding in either computation.
_LOWER_BOUND_SLACK_M = 1e-9

# Spacing of the outline points of stage 2.3: on cramped generated scenarios 0.5 m halves the
# poses left for fcl at a quarter of an fcl call's cost; closer points gain little more.
_EDGE_POINT_SPACING_M = 0.5

# Verdicts of stages 1-2: certainly free (0), outside the bounds (1), certainly colliding (2),
# left for fcl (3), or not looked at because another pose of its motion already collides.
FREE, OUTSIDE, HIT, UNDECIDED, SKIPPED = 0, 1, 2, 3, 4


@dataclass(slots=True)
class CollisionStats:
    """Where the staged checks decided each pose; ``collides``, ``motion_collides`` and
    ``clearance`` (through ``collides``) add to it, ``collides_fcl`` does not.

    poses_checked = outside_bounds + free_by_prefilter + colliding_by_prefilter + sent_to_fcl
    + skipped (poses of a motion already known to collide, never looked at by fcl).
    """

    poses_checked: int = 0
    outside_bounds: int = 0
    free_by_prefilter: int = 0
    colliding_by_prefilter: int = 0
    sent_to_fcl: int = 0
    skipped: int = 0

    def reset(self) -> None:
        for f in fields(self):
            setattr(self, f.name, 0)


class _Prefiltered(NamedTuple):
    """What the compiled stages 1-2 return for N poses."""

    verdict: np.ndarray  # int8 [N]
    blocked: np.ndarray | None  # bool [N]: outside or hit
    first: np.ndarray | None  # int64 [M]: each motion's first blocked pose (K: none)
    undecided: np.ndarray  # int64 [U]: the poses left for fcl, in order
    counts: tuple[int, int, int, int, int]  # poses per verdict FREE .. SKIPPED


def _verdict_counts(verdict: np.ndarray) -> tuple[int, ...]:
    """Poses per verdict FREE .. SKIPPED, as the compiled prefilter counts them."""
    return tuple(int(n) for n in np.bincount(verdict.ravel(), minlength=SKIPPED + 1))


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

    Build once per scenario (triangulation, fcl BVHs, distance field); every query is batched over
    poses [..., 3] of the rear-axle centre. ``kernels``: "compiled" (stages 1-2 and the clearance
    bound in C) or "numpy" (their reference); None: ``PARKZERO_COLLISION_KERNELS``, else compiled.
    """

    def __init__(
        self,
        scenario: Scenario,
        config: CollisionConfig | None = None,
        *,
        kernels: str | None = None,
    ) -> None:
        self.kernels = kernels_choice(kernels)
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

        polygons = [o.vertices for o in scenario.obstacles]
        self.field: DistanceField = build_distance_field(
            scenario.bounds, polygons, self.config.grid_resolution_m, kernels=self.kernels
        )

        # One BVH for all obstacles, one for obstacles + walls: one fcl call per pose. Measured 2x
        # faster than a DynamicAABBTreeCollisionManager of one BVH per obstacle, whose broad
        # phase calls back into Python for every candidate pair.
        obstacle_tris = [triangulate_polygon(v) for v in polygons]
        obstacle_tris = [t for t in obstacle_tris if len(t)]
        self._num_obstacle_triangles = sum(len(t) for t in obstacle_tris)
        self._obstacles_obj = (
            fcl.CollisionObject(_bvh(np.concatenate(obstacle_tris))) if obstacle_tris else None
        )
        world_tris = np.concatenate([*obstacle_tris, _wall_triangles(scenario)])
        self._world_obj = fcl.CollisionObject(_bvh(world_tris))
        self._car_box = fcl.CollisionObject(fcl.Box(self.length_m, self.width_m, _BOX_HEIGHT_M))
        self._car_mesh = fcl.CollisionObject(_box_mesh(self.length_m, self.width_m, _BOX_HEIGHT_M))
        self._collision_request = fcl.CollisionRequest()
        self._distance_request = fcl.DistanceRequest()

        self._kernel = None
        if self.kernels == "compiled":
            b = scenario.bounds
            self._kernel = compiled_kernels().Kernel(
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
                np.ascontiguousarray(self.circle_offsets_m, dtype=float),
                np.ascontiguousarray(self._local_corners, dtype=float),
                np.ascontiguousarray(self._edge_points, dtype=float),
                _DECISION_TOL_M,
            )

    # ----------------------------------------------------------------- geometry of poses
    def footprint_corners(self, poses: np.ndarray) -> np.ndarray:
        """Corners [..., 4, 2] of the checked (margin-grown) footprint."""
        p = np.asarray(poses, dtype=float)
        c, s = np.cos(p[..., 2])[..., None], np.sin(p[..., 2])[..., None]
        lx, ly = self._local_corners[:, 0], self._local_corners[:, 1]
        x = p[..., 0, None] + c * lx - s * ly
        y = p[..., 1, None] + s * lx + c * ly
        return np.stack([x, y], axis=-1)

    def circle_centres(self, poses: np.ndarray) -> np.ndarray:
        """Centres [..., k, 2] of the circles covering the footprint (radius circle_radius_m)."""
        p = np.asarray(poses, dtype=float)
        c, s = np.cos(p[..., 2])[..., None], np.sin(p[..., 2])[..., None]
        x = p[..., 0, None] + c * self.circle_offsets_m
        y = p[..., 1, None] + s * self.circle_offsets_m
        return np.stack([x, y], axis=-1)

    # ----------------------------------------------------------------- stages 1 and 2
    def _prefilter(
        self, poses: np.ndarray, motion: np.ndarray | None = None, prefix: bool = False
    ) -> np.ndarray:
        """Verdict int8 [N] (FREE / OUTSIDE / HIT / UNDECIDED / SKIPPED) of stages 1-2 for poses
        [N, 3].

        With motion ids [N] (0 .. M - 1, each motion's poses consecutive and in driving order), a
        pose whose motion already has an outside or hitting pose is dropped from the later stages
        (SKIPPED): the motion collides whatever it says. Most connection shots collide, and usually
        an early stage sees it. With prefix=True only the poses after a motion's first known hit
        are dropped: the free prefix before it still matters (`free_prefix`).
        """
        verdict = np.full(len(poses), OUTSIDE, dtype=np.int8)
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        # 1) bounds, from the footprint's axis-aligned box: the footprint and the bounds are convex,
        #    so it is inside iff its corners are, i.e. iff this box is (equal up to rounding).
        half_x = 0.5 * (self.length_m * np.abs(c) + self.width_m * np.abs(s))
        half_y = 0.5 * (self.length_m * np.abs(s) + self.width_m * np.abs(c))
        mid_x = poses[:, 0] + self.centre_offset_m * c
        mid_y = poses[:, 1] + self.centre_offset_m * s
        b = self.scenario.bounds
        inside = (
            (mid_x - half_x >= b.x_min_m)
            & (mid_x + half_x <= b.x_max_m)
            & (mid_y - half_y >= b.y_min_m)
            & (mid_y + half_y <= b.y_max_m)
        )
        num_motions = int(motion[-1]) + 1 if motion is not None and len(motion) else 0
        # Per motion, the position (pose index) of its first known colliding pose; with
        # prefix=False any hit drops the whole motion, so a hit sets it to -1.
        cut = np.full(num_motions, len(poses), dtype=np.int64)

        def survivors(idx, hit, keep):
            """keep, less the open poses their motion's known hits make irrelevant (SKIPPED)."""
            if motion is None:
                return keep
            if prefix:
                np.minimum.at(cut, motion[idx[hit]], idx[hit])
                alive = keep & (idx < cut[motion[idx]])
            else:
                cut[motion[idx[hit]]] = -1
                alive = keep & (cut[motion[idx]] >= 0)
            verdict[idx[keep & ~alive]] = SKIPPED
            return alive

        every = np.arange(len(poses))
        idx = every[survivors(every, ~inside, inside)]
        field, tol = self.field, _DECISION_TOL_M
        # 2) distance field, cheapest test first; each step looks only at what is still open.
        # 2.1) one circle about the footprint centre holding the whole footprint, or its centre
        #      certainly inside an obstacle: one lookup decides most poses away from obstacles.
        value, gap = field.nearest_node_xy(mid_x[idx], mid_y[idx])
        free = value - gap > self.bounding_radius_m + tol
        verdict[idx[free]] = FREE
        hit = value + gap < -tol
        verdict[idx[hit]] = HIT
        idx = idx[survivors(idx, hit, ~free & ~hit)]
        if idx.size == 0:
            return verdict
        # 2.2) k circles along the axis: free if every circle's clearance lower bound exceeds its
        #      radius; hit if a centre is certainly inside an obstacle.
        x, y = poses[idx, 0, None], poses[idx, 1, None]
        c, s = c[idx, None], s[idx, None]
        k_m = self.circle_offsets_m
        value, gap = field.nearest_node_xy(x + c * k_m, y + s * k_m)
        free = np.all(value - gap > self.circle_radius_m + tol, axis=1)
        hit = np.any(value + gap < -tol, axis=1)
        verdict[idx[free]] = FREE
        verdict[idx[hit]] = HIT
        open_ = survivors(idx, hit, ~free & ~hit)
        idx, x, y, c, s = idx[open_], x[open_], y[open_], c[open_], s[open_]
        # 2.3) a point of the outline certainly inside an obstacle (a boundary point strictly
        #      inside means the areas overlap): the corners, then points along the edges, which
        #      catch thin walls and curbs crossing the car that no axis point or corner is in.
        for local in (self._local_corners, self._edge_points):
            if idx.size == 0:
                break
            lx, ly = local[:, 0], local[:, 1]
            value, gap = field.nearest_node_xy(x + c * lx - s * ly, y + s * lx + c * ly)
            hit = np.any(value + gap < -tol, axis=1)
            verdict[idx[hit]] = HIT
            keep = survivors(idx, hit, ~hit)
            idx, x, y, c, s = idx[keep], x[keep], y[keep], c[keep], s[keep]
        verdict[idx] = UNDECIDED
        return verdict

    def _prefilter_compiled(
        self,
        poses: np.ndarray,
        poses_per_motion: int,
        *,
        prefix: bool,
        blocked: bool = False,
        first: bool = False,
    ) -> _Prefiltered:
        """`_prefilter` in C for poses [N, 3]: the same verdicts (motions of poses_per_motion
        consecutive poses; 0: none), with what the queries need from them in the same pass."""
        flat = np.ascontiguousarray(poses, dtype=float)
        n = len(flat)
        yaw = flat[:, 2]
        c, s = np.cos(yaw), np.sin(yaw)  # numpy's, as the reference's
        verdict = np.empty(n, dtype=np.int8)
        blocked_out = np.empty(n, dtype=bool) if blocked else None
        first_out = np.empty(n // poses_per_motion, dtype=np.int64) if first else None
        undecided = np.empty(n, dtype=np.int64)
        assert self._kernel is not None
        counts = self._kernel.prefilter(
            flat, c, s, poses_per_motion, prefix, verdict, blocked_out, first_out, undecided
        )
        return _Prefiltered(verdict, blocked_out, first_out, undecided[: counts[UNDECIDED]], counts)

    # ----------------------------------------------------------------- stage 3: fcl
    def _transforms(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """fcl placements of the car box for poses [M, 3]: quaternions wxyz [M, 4], centres [M, 3].

        fcl's box is centred on the footprint centre, not on the rear axle.
        """
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        centre = np.zeros((len(poses), 3))
        centre[:, 0] = poses[:, 0] + self.centre_offset_m * c
        centre[:, 1] = poses[:, 1] + self.centre_offset_m * s
        quat_wxyz = np.zeros((len(poses), 4))
        quat_wxyz[:, 0] = np.cos(0.5 * poses[:, 2])
        quat_wxyz[:, 3] = np.sin(0.5 * poses[:, 2])
        return quat_wxyz, centre

    def _fcl_collides(self, poses: np.ndarray, target: fcl.CollisionObject | None) -> np.ndarray:
        out = np.zeros(len(poses), dtype=bool)
        if target is None:
            return out
        car, request = self._car_box, self._collision_request
        result = fcl.CollisionResult()
        quat_wxyz, centre = self._transforms(poses)
        for i in range(len(poses)):
            # Two setters beat building an fcl.Transform per pose (0.8 vs 1.5 us).
            car.setQuatRotation(quat_wxyz[i])
            car.setTranslation(centre[i])
            out[i] = fcl.collide(car, target, request, result) > 0
            result.contacts.clear()  # the result object is reused; it would keep every contact
        return out

    def _fcl_first_hit_per_motion(
        self, poses: np.ndarray, motion: np.ndarray, num_motions: int
    ) -> tuple[np.ndarray, int]:
        """Index (into poses) of each motion's first pose colliding in fcl, -1 for none, and how
        many fcl calls that took.

        poses [U, 3] grouped by motion (motion [U], non-decreasing, in 0 .. num_motions - 1); the
        placements are computed once for all, and each motion stops at its first colliding pose.
        """
        hit = np.full(num_motions, -1, dtype=np.int64)
        target = self._obstacles_obj
        if target is None or len(poses) == 0:
            return hit, 0
        car, request = self._car_box, self._collision_request
        result = fcl.CollisionResult()
        quat_wxyz, centre = self._transforms(poses)
        sent = 0
        skip = -1  # motion already found colliding
        for i, m in enumerate(motion.tolist()):
            if m == skip:
                continue
            car.setQuatRotation(quat_wxyz[i])
            car.setTranslation(centre[i])
            sent += 1
            if fcl.collide(car, target, request, result) > 0:
                hit[m] = i
                skip = m
                result.contacts.clear()
        return hit, sent

    def _fcl_distances(self, poses: np.ndarray) -> np.ndarray:
        out = np.empty(len(poses))
        car, request = self._car_mesh, self._distance_request
        quat_wxyz, centre = self._transforms(poses)
        for i in range(len(poses)):
            car.setQuatRotation(quat_wxyz[i])
            car.setTranslation(centre[i])
            out[i] = fcl.distance(car, self._world_obj, request, fcl.DistanceResult())
        return out

    # ----------------------------------------------------------------- public queries
    @staticmethod
    def _flatten(poses) -> tuple[np.ndarray, tuple[int, ...]]:
        p = np.asarray(poses, dtype=float)
        if p.shape[-1:] != (3,):
            raise ValueError(f"poses must have shape [..., 3], got {p.shape}")
        return p.reshape(-1, 3), p.shape[:-1]

    def collides(self, poses) -> np.ndarray:
        """bool [...]: does the footprint at poses [..., 3] hit an obstacle or leave the bounds.

        Equal to ``collides_fcl``; stages 1-2 decide most poses without fcl.
        """
        flat, shape = self._flatten(poses)
        if self._kernel is None:
            verdict = self._prefilter(flat)
            out = (verdict == OUTSIDE) | (verdict == HIT)
            undecided = np.flatnonzero(verdict == UNDECIDED)
            counts = _verdict_counts(verdict)
        else:
            pre = self._prefilter_compiled(flat, 0, prefix=False, blocked=True)
            out, undecided, counts = pre.blocked, pre.undecided, pre.counts
        if undecided.size:
            # The footprint is inside the bounds here, so the walls cannot be hit: obstacles only.
            out[undecided] = self._fcl_collides(flat[undecided], self._obstacles_obj)
        self._add_counts(counts)
        return out.reshape(shape)

    def collides_fcl(self, poses) -> np.ndarray:
        """bool [...]: fcl alone against obstacles and walls, one call per pose; the reference.

        A footprint wholly beyond the (thick) walls is not seen by fcl; ``collides`` says colliding.
        """
        flat, shape = self._flatten(poses)
        return self._fcl_collides(flat, self._world_obj).reshape(shape)

    @staticmethod
    def _motions(poses_nk3) -> np.ndarray:
        p = np.asarray(poses_nk3, dtype=float)
        if p.ndim != 3 or p.shape[-1] != 3:
            raise ValueError(f"poses_nk3 must have shape [N, K, 3], got {p.shape}")
        return p

    def motion_collides(self, poses_nk3) -> np.ndarray:
        """bool [N]: does any of the K poses of each of N motions [N, K, 3] collide.

        Same answer as ``collides(poses).any(-1)``; fcl runs only for motions that no pose decides,
        and stops at a motion's first colliding pose.
        """
        p = self._motions(poses_nk3)
        k = p.shape[1]
        if self._kernel is None or k == 0:
            return self._motion_collides_numpy(p)
        # A motion with an undecided pose has no blocked one (its other poses were skipped once
        # one was found), so fcl looks only at the motions no pose has decided yet.
        blocked, _, first_hit = self._compiled_motions(p, prefix=False)
        return (blocked < k) | (first_hit >= 0)

    def _compiled_motions(
        self, p: np.ndarray, *, prefix: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Compiled stages 1-2 for N motions [N, K, 3], then 3) fcl for the undecided poses, each
        motion up to its first colliding one: each motion's first blocked pose (K: none), the
        flat indices of the undecided poses, and the index into those of each motion's first fcl
        hit (-1: none)."""
        n, k = p.shape[:2]
        flat = p.reshape(-1, 3)
        pre = self._prefilter_compiled(flat, k, prefix=prefix, first=True)
        assert pre.first is not None
        undecided = pre.undecided
        first_hit, sent = self._fcl_first_hit_per_motion(flat[undecided], undecided // k, n)
        self._add_counts(pre.counts, sent)
        return pre.first, undecided, first_hit

    def _motion_collides_numpy(self, p: np.ndarray) -> np.ndarray:
        n, k = p.shape[:2]
        flat = p.reshape(-1, 3)
        verdict = self._prefilter(flat, np.repeat(np.arange(n), k)).reshape(n, k)
        out = np.any((verdict == OUTSIDE) | (verdict == HIT), axis=1)
        # 3) fcl, only for the motions no pose has decided yet.
        todo = np.flatnonzero(~out & np.any(verdict == UNDECIDED, axis=1))
        rows, cols = np.nonzero(verdict[todo] == UNDECIDED)  # row-major: grouped by motion
        first, sent = self._fcl_first_hit_per_motion(p[todo[rows], cols], rows, len(todo))
        out[todo] = first >= 0
        self._add_counts(_verdict_counts(verdict), sent)
        return out

    def free_prefix(self, poses_nk3) -> np.ndarray:
        """int [N]: how many leading poses of each of N motions [N, K, 3] are collision-free (K
        for a free motion), i.e. the index of each motion's first colliding pose.

        Equal to the first True of ``collides(poses)`` along each motion; fcl runs only for
        undecided poses before a motion's first known hit, in order, and stops at the first that
        collides. A motion cut short there is the planners' shortened primitive.
        """
        p = self._motions(poses_nk3)
        k = p.shape[1]
        if self._kernel is None or k == 0:
            return self._free_prefix_numpy(p)
        # The undecided poses all lie before their motion's first known hit.
        prefix, undecided, first_hit = self._compiled_motions(p, prefix=True)
        hit = np.flatnonzero(first_hit >= 0)
        prefix[hit] = undecided[first_hit[hit]] - hit * k
        return prefix

    def _free_prefix_numpy(self, p: np.ndarray) -> np.ndarray:
        n, k = p.shape[:2]
        flat = p.reshape(-1, 3)
        verdict = self._prefilter(flat, np.repeat(np.arange(n), k), prefix=True).reshape(n, k)
        blocked = (verdict == OUTSIDE) | (verdict == HIT)
        prefix = np.where(blocked.any(axis=1), blocked.argmax(axis=1), k)
        # 3) fcl for the undecided poses before each motion's first known hit.
        rows, cols = np.nonzero((verdict == UNDECIDED) & (np.arange(k) < prefix[:, None]))
        motions, local = np.unique(rows, return_inverse=True)
        first, sent = self._fcl_first_hit_per_motion(p[rows, cols], local, len(motions))
        hit = first >= 0
        prefix[motions[hit]] = cols[first[hit]]
        self._add_counts(_verdict_counts(verdict), sent)
        return prefix

    def clearance(self, poses) -> np.ndarray:
        """float [...]: exact distance (m, fcl) from the footprint to the nearest obstacle or bound
        wall; 0 where it collides."""
        flat, shape = self._flatten(poses)
        out = np.zeros(len(flat))
        free = np.flatnonzero(~self.collides(flat))
        if free.size:
            out[free] = np.maximum(self._fcl_distances(flat[free]), 0.0)
        return out.reshape(shape)

    def clearance_lower_bound(self, poses) -> np.ndarray:
        """float [...]: cheap lower bound (m, >= 0) of ``clearance`` from the distance field.

        Every footprint point lies in a circle of radius r about some centre c, so its distance to
        the obstacles is at least f(c) - r >= f(g) - |c - g| - r.
        """
        flat, shape = self._flatten(poses)
        if self._kernel is None:
            return self._clearance_lower_bound_numpy(flat).reshape(shape)
        flat = np.ascontiguousarray(flat)
        yaw = flat[:, 2]
        with np.errstate(invalid="ignore"):  # a non-finite yaw: the kernel gives its pose 0
            c, s = np.cos(yaw), np.sin(yaw)
        out = np.empty(len(flat))
        self._kernel.clearance_lower_bound(flat, c, s, _LOWER_BOUND_SLACK_M, out)
        return out.reshape(shape)

    def _clearance_lower_bound_numpy(self, flat: np.ndarray) -> np.ndarray:
        finite = np.isfinite(flat).all(axis=1)
        flat = np.where(finite[:, None], flat, 0.0)  # a NaN would index the grid at random
        lower, _ = self.field.bounds_at(self.circle_centres(flat))
        bound = lower.min(axis=1) - self.circle_radius_m
        # The one circle about the footprint centre holding the whole footprint gives another
        # valid bound; it is the tighter one where the nearest obstacle is off the car's ends.
        c, s = np.cos(flat[:, 2]), np.sin(flat[:, 2])
        mid_x = flat[:, 0] + self.centre_offset_m * c
        mid_y = flat[:, 1] + self.centre_offset_m * s
        value, gap = self.field.nearest_node_xy(mid_x, mid_y)
        bound = np.maximum(bound, value - gap - self.bounding_radius_m)
        bound = np.where(finite, bound - _LOWER_BOUND_SLACK_M, 0.0)
        return np.maximum(bound, 0.0)

    def _add_counts(self, counts: tuple[int, ...], sent: int | None = None) -> None:
        """Add the poses of a query, counted per verdict FREE .. SKIPPED, to the stats; sent of
        its UNDECIDED poses went to fcl (None: all), the rest were skipped with the SKIPPED ones."""
        st = self.stats
        sent = counts[UNDECIDED] if sent is None else sent
        st.poses_checked += sum(counts)
        st.free_by_prefilter += counts[FREE]
        st.sent_to_fcl += sent
        st.skipped += counts[UNDECIDED] - sent + counts[SKIPPED]
        st.outside_bounds += counts[OUTSIDE]
        st.colliding_by_prefilter += counts[HIT]
