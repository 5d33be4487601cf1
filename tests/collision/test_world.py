"""Properties of the staged collision world: it agrees with fcl alone, with shapely, with itself."""

from __future__ import annotations

import math

import numpy as np
import oracles  # tests/collision/oracles.py (pytest puts this directory on the path)
import pytest
import shapely
from scenes import L_SHAPE, SCENARIOS, U_SHAPE, bays, corridor, empty, lot, rect, star

import field_reference  # tests/field_reference.py
from parkzero.collision import (
    CollisionConfig,
    CollisionWorld,
    build_distance_field,
    ear_clip_triangles,
    point_polygon_signed_distance,
    triangulate_polygon,
)
from parkzero.collision import world as world_module
from parkzero.collision.distance_field import wall_signed_distance
from parkzero.collision.world import FREE, HIT, OUTSIDE
from parkzero.scenario import (
    Bounds,
)
from parkzero.vehicle import arc_samples, footprint_corners

# The hand-made scenes are tests/collision/scenes.py's.


@pytest.fixture(scope="module", params=list(SCENARIOS))
def world(request) -> CollisionWorld:
    return CollisionWorld(SCENARIOS[request.param]())


# ---------------------------------------------------------------------------- references


def _random_poses(rng, bounds: Bounds, n, beyond_m=2.0):
    return np.column_stack([
        rng.uniform(bounds.x_min_m - beyond_m, bounds.x_max_m + beyond_m, n),
        rng.uniform(bounds.y_min_m - beyond_m, bounds.y_max_m + beyond_m, n),
        rng.uniform(-math.pi, math.pi, n),
    ])  # fmt: skip


def _shapely_footprints(scenario, poses, margin_m=0.0):
    """Footprints from the vehicle module, grown with shapely: independent of the world's own."""
    polys = shapely.polygons(footprint_corners(poses, scenario.vehicle))
    if margin_m > 0:
        polys = shapely.buffer(polys, margin_m, join_style="mitre")
    return polys


def _shapely_obstacles(scenario):
    return shapely.union_all([shapely.Polygon(o.polygon) for o in scenario.obstacles])


def _shapely_collides(scenario, poses, margin_m=0.0):
    b = scenario.bounds
    area = shapely.box(b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m)
    fp = _shapely_footprints(scenario, poses, margin_m)
    out = ~shapely.covers(area, fp)
    if scenario.obstacles:
        out |= shapely.intersects(fp, _shapely_obstacles(scenario))
    return out


def _shapely_clearance(scenario, poses, margin_m=0.0):
    b = scenario.bounds
    area = shapely.box(b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m)
    fp = _shapely_footprints(scenario, poses, margin_m)
    d = shapely.distance(fp, area.exterior)
    if scenario.obstacles:
        d = np.minimum(d, shapely.distance(fp, _shapely_obstacles(scenario)))
    return np.where(_shapely_collides(scenario, poses, margin_m), 0.0, d)


# ---------------------------------------------------------------------------- config


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"num_circles": 0}, "collision.num_circles must be >= 1, got 0"),
        ({"num_circles": 2.5}, "collision.num_circles must be an integer, got 2.5"),
        ({"num_circles": True}, "collision.num_circles must be an integer, got True"),
        (
            {"grid_resolution_m": 0.0},
            "collision.grid_resolution_m must be a finite number > 0, got 0.0",
        ),
        (
            {"grid_resolution_m": math.nan},
            "collision.grid_resolution_m must be a finite number > 0",
        ),
        (
            {"safety_margin_m": -0.1},
            "collision.safety_margin_m must be a finite number >= 0, got -0.1",
        ),
        ({"safety_margin_m": math.inf}, "collision.safety_margin_m must be a finite number >= 0"),
    ],
)
def test_config_rejects_bad_values_naming_the_field(kwargs, message):
    with pytest.raises(ValueError) as err:
        CollisionConfig(**kwargs)
    assert str(err.value).startswith(message)


# ---------------------------------------------------------------------------- staged == fcl


def test_staged_equals_fcl_on_100k_random_poses(world, rng):
    poses = _random_poses(rng, world.scenario.bounds, 100_000)
    world.stats.reset()
    staged = world.collides(poses)
    reference = world.collides_fcl(poses)
    false_free = int(np.count_nonzero(~staged & reference))
    false_hit = int(np.count_nonzero(staged & ~reference))
    assert (false_free, false_hit) == (0, 0)
    st = world.stats
    assert st.poses_checked == 100_000
    assert (
        st.outside_bounds + st.free_by_prefilter + st.colliding_by_prefilter + st.sent_to_exact
        == st.poses_checked
    )
    # The prefilter is worth having: it decides the clear majority of the poses inside the bounds.
    assert st.sent_to_exact < 0.2 * (st.poses_checked - st.outside_bounds)


def test_prefilter_verdicts_are_each_right(world, rng):
    """FREE => fcl free (no false negatives), HIT => fcl colliding, OUTSIDE => leaves the bounds."""
    poses = _random_poses(rng, world.scenario.bounds, 100_000)
    verdict = world.prefilter_verdicts(poses)
    free = poses[verdict == FREE]
    assert len(free) > 10_000
    assert int(np.count_nonzero(world.collides_fcl(free))) == 0
    hit = poses[verdict == HIT]
    assert np.all(world.collides_fcl(hit))
    corners = footprint_corners(poses[verdict == OUTSIDE], world.scenario.vehicle)
    assert not np.any(np.all(world.scenario.bounds.contains(corners), axis=-1))
    inside = footprint_corners(poses[verdict != OUTSIDE], world.scenario.vehicle)
    assert np.all(world.scenario.bounds.contains(inside))


def test_staged_equals_fcl_and_shapely_when_just_touching(world, rng):
    """Poses moved to within 1e-6 .. 1e-2 m of touching (or overlapping) an obstacle."""
    scenario = world.scenario
    if not scenario.obstacles:
        pytest.skip("no obstacle to touch")
    poses = _random_poses(rng, scenario.bounds, 20_000, beyond_m=0.0)
    poses = poses[~world.collides(poses)][:1500]
    fp = _shapely_footprints(scenario, poses)
    line = shapely.shortest_line(fp, _shapely_obstacles(scenario))
    ends = shapely.get_coordinates(line).reshape(-1, 2, 2)
    step = ends[:, 1] - ends[:, 0]
    dist = np.linalg.norm(step, axis=1)
    unit = step / dist[:, None]
    moved = []
    for target_m in (1e-2, 1e-4, 1e-6, -1e-6, -1e-4, -1e-2):
        p = poses.copy()
        p[:, :2] += unit * (dist - target_m)[:, None]
        moved.append(p)
    moved = np.concatenate(moved)
    staged, reference = world.collides(moved), world.collides_fcl(moved)
    assert int(np.count_nonzero(staged != reference)) == 0
    assert int(np.count_nonzero(reference != _shapely_collides(scenario, moved))) == 0


def test_collides_matches_shapely_on_random_poses(world, rng):
    poses = _random_poses(rng, world.scenario.bounds, 20_000)
    expected = _shapely_collides(world.scenario, poses)
    assert 0.05 < expected.mean() < 0.95
    assert int(np.count_nonzero(world.collides(poses) != expected)) == 0


def test_safety_margin_grows_the_footprint(rng):
    scenario = lot()
    world = CollisionWorld(scenario, CollisionConfig(safety_margin_m=0.3))
    poses = _random_poses(rng, scenario.bounds, 20_000)
    staged = world.collides(poses)
    assert np.array_equal(staged, _shapely_collides(scenario, poses, margin_m=0.3))
    assert np.array_equal(staged, world.collides_fcl(poses))
    # Strictly more collisions than without the margin, never fewer.
    plain = CollisionWorld(scenario).collides(poses)
    assert np.all(staged >= plain) and staged.sum() > plain.sum()


def test_triangulation_fallback_world_agrees(monkeypatch, rng):
    """The same world with ear clipping instead of shapely's triangulation answers the same."""
    scenario = corridor()

    def ear_clip_only(vertices):
        return triangulate_polygon(vertices, use_shapely=False)

    monkeypatch.setattr(world_module, "triangulate_polygon", ear_clip_only)
    world = CollisionWorld(scenario)
    poses = _random_poses(rng, scenario.bounds, 10_000)
    assert np.array_equal(world.collides_fcl(poses), _shapely_collides(scenario, poses))


# ---------------------------------------------------------------------------- bounds


def test_pose_straddling_the_bounds_collides():
    scenario = empty()
    world = CollisionWorld(scenario)
    b, v = scenario.bounds, scenario.vehicle
    c = v.centre_offset_m
    straddling = np.array([
        [b.x_min_m - c, 0.0, 0.0],  # footprint centre on the left wall, along x
        [b.x_max_m - c, 0.0, 0.0],
        [1.0, b.y_min_m, 0.0],  # along the bottom wall, half of the width outside
        [1.0, b.y_max_m, math.pi],
        [b.x_max_m - v.wheelbase_m - v.front_overhang_m + 0.01, 0.0, 0.0],  # nose 1 cm out
    ])  # fmt: skip
    assert np.all(world.collides(straddling))
    assert np.all(world.collides_fcl(straddling))
    assert np.all(world.clearance(straddling) == 0.0)
    # Nose 1 cm inside: free, and its clearance is that 1 cm.
    inside = np.array([[b.x_max_m - v.wheelbase_m - v.front_overhang_m - 0.01, 0.0, 0.0]])
    assert not world.collides(inside)[0] and not world.collides_fcl(inside)[0]
    assert world.clearance(inside)[0] == pytest.approx(0.01, abs=1e-9)


def test_pose_wholly_outside_collides(world):
    b = world.scenario.bounds
    far = np.array([[b.x_max_m + 5.0, b.y_max_m + 5.0, 0.3], [b.x_min_m - 20.0, 0.0, 1.0]])
    assert np.all(world.collides(far))


# ---------------------------------------------------------------------------- clearance


@pytest.mark.parametrize("margin_m", [0.0, 0.25])
def test_clearance_matches_shapely(margin_m, rng):
    for make in SCENARIOS.values():
        scenario = make()
        world = CollisionWorld(scenario, CollisionConfig(safety_margin_m=margin_m))
        poses = _random_poses(rng, scenario.bounds, 1500, beyond_m=0.5)
        got = world.clearance(poses)
        expected = _shapely_clearance(scenario, poses, margin_m)
        assert np.max(np.abs(got - expected)) < 1e-6, scenario.name
        assert np.count_nonzero(got > 0) > 100


def test_clearance_lower_bound_is_below_clearance_and_not_vacuous(world, rng):
    poses = _random_poses(rng, world.scenario.bounds, 20_000)
    exact = world.clearance(poses)
    bound = world.clearance_lower_bound(poses)
    assert np.all(bound >= 0.0)
    assert np.all(bound <= exact), float(np.max(bound - exact))
    assert np.all(bound[exact == 0.0] == 0.0)
    # Loose by at most how far the circles stick out of the footprint, plus twice the grid gap
    slice_m = world.length_m / world.config.num_circles
    overhang_m = world.circle_radius_m - min(slice_m, world.width_m) / 2.0
    # (the nearest node is within h = resolution / sqrt(2), and counts twice: f(g) >= f(c) - h)
    slack_m = overhang_m + 2.0 * world.grid_resolution_m / math.sqrt(2.0) + 1e-6
    assert np.all(exact - bound <= slack_m), float(np.max(exact - bound))


# ---------------------------------------------------------------------------- motions, shapes


def test_motion_collides_equals_any_of_its_poses(rng):
    world = CollisionWorld(bays())
    n = 3000
    starts = _random_poses(rng, world.scenario.bounds, n, beyond_m=0.0)
    kappa = rng.uniform(-1, 1, n) * world.scenario.vehicle.max_curvature_per_m
    dist = rng.choice([-1.0, 1.0], n) * rng.uniform(0.5, 3.0, n)
    motions = arc_samples(starts, kappa, dist, max_spacing_m=0.1)  # [N, K, 3]
    world.stats.reset()
    got = world.motion_collides(motions)
    assert np.array_equal(got, world.collides_fcl(motions).any(axis=1))
    assert 0.05 < got.mean() < 0.95
    st = world.stats
    assert st.poses_checked == motions.shape[0] * motions.shape[1]
    assert st.skipped > 0  # poses of a motion another pose already condemns are never looked at
    assert (
        st.outside_bounds + st.free_by_prefilter + st.colliding_by_prefilter + st.sent_to_exact
        + st.skipped
        == st.poses_checked
    )  # fmt: skip


def test_free_prefix_is_the_first_colliding_pose_of_each_motion(rng):
    """The shortened primitive's length: for every motion, the index of its first pose that fcl
    says collides (K when none does); poses after it are never sent to fcl."""
    for make in (bays, corridor):
        world = CollisionWorld(make())
        n = 3000
        starts = _random_poses(rng, world.scenario.bounds, n, beyond_m=0.0)
        kappa = rng.uniform(-1, 1, n) * world.scenario.vehicle.max_curvature_per_m
        dist = rng.choice([-1.0, 1.0], n) * rng.uniform(0.3, 3.0, n)
        motions = arc_samples(starts, kappa, dist, max_spacing_m=0.1)  # [N, K, 3]
        k = motions.shape[1]
        world.stats.reset()
        got = world.free_prefix(motions)
        hits = world.collides_fcl(motions)
        expected = np.where(hits.any(axis=1), hits.argmax(axis=1), k)
        assert np.array_equal(got, expected), make.__name__
        # every kind of answer occurs: free, colliding at once, cut part-way
        assert np.any(got == k) and np.any(got == 0) and np.any((got > 0) & (got < k))
        assert np.array_equal(got < k, world.motion_collides(motions))
        st = world.stats
        assert (
            st.outside_bounds + st.free_by_prefilter + st.colliding_by_prefilter
            + st.sent_to_exact + st.skipped
            == st.poses_checked
        )  # fmt: skip


def test_batch_shapes(rng):
    world = CollisionWorld(lot())
    poses = _random_poses(rng, world.scenario.bounds, 24).reshape(2, 3, 4, 3)
    for query in (world.collides, world.collides_fcl, world.clearance, world.clearance_lower_bound):
        out = query(poses)
        assert out.shape == (2, 3, 4)
        assert np.array_equal(out.ravel(), query(poses.reshape(-1, 3)))
        assert query(poses[0, 0, 0]).shape == ()
    with pytest.raises(ValueError, match=r"\[\.\.\., 3\]"):
        world.collides(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"\[N, K, 3\]"):
        world.motion_collides(np.zeros((4, 3)))


# ---------------------------------------------------------------------------- geometry pieces


def test_circles_cover_the_footprint(rng):
    for k in (1, 2, 5, 9):
        world = CollisionWorld(empty(), CollisionConfig(num_circles=k, safety_margin_m=0.1))
        local = world._local_corners
        u = rng.uniform(size=(20_000, 2))
        pts = np.column_stack([
            local[0, 0] + u[:, 0] * (local[1, 0] - local[0, 0]),
            local[0, 1] + u[:, 1] * (local[2, 1] - local[0, 1]),
        ])  # fmt: skip
        pts = np.concatenate([pts, local])  # the corners too: they lie on the end circles
        centres = np.column_stack([world.circle_offsets_m, np.zeros(k)])
        d = np.linalg.norm(pts[:, None, :] - centres[None], axis=-1).min(axis=1)
        assert np.all(d <= world.circle_radius_m + 1e-12)
        mid = np.array([world.centre_offset_m, 0.0])
        assert np.all(np.linalg.norm(pts - mid, axis=1) <= world.bounding_radius_m + 1e-12)


def test_distance_field_equals_scalar_reference_and_shapely(rng):
    scenario = lot()
    world = CollisionWorld(scenario, CollisionConfig(grid_resolution_m=0.25))
    grid = world.signed_distance_grid
    assert not grid.flags.writeable
    x0, y0 = world.grid_origin_xy_m
    b = scenario.bounds
    assert (x0, y0) == (b.x_min_m, b.y_min_m)
    ny, nx = grid.shape
    assert x0 + (nx - 1) * 0.25 >= b.x_max_m - 1e-9 and y0 + (ny - 1) * 0.25 >= b.y_max_m - 1e-9
    iy, ix = rng.integers(0, ny, 400), rng.integers(0, nx, 400)
    obstacles = _shapely_obstacles(scenario)
    walls = shapely.box(b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m).exterior
    for j, i in zip(iy, ix, strict=True):
        p = (x0 + 0.25 * i, y0 + 0.25 * j)
        wall = min(p[0] - b.x_min_m, b.x_max_m - p[0], p[1] - b.y_min_m, b.y_max_m - p[1])
        ref = min(
            [wall] + [point_polygon_signed_distance(p, o.polygon) for o in scenario.obstacles]
        )
        assert grid[j, i] == pytest.approx(ref, abs=1e-9)
        point = shapely.Point(p)
        if not obstacles.covers(point):
            # In the free space the field is the exact distance to the nearest obstacle or wall.
            exact = min(point.distance(obstacles), point.distance(walls))
            assert grid[j, i] == pytest.approx(exact, abs=1e-9)
        else:
            assert grid[j, i] <= 1e-12


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_windowed_field_build_equals_the_full_computation(name):
    """The build skips nodes too far from a polygon to change; the result must not show it."""
    scenario = SCENARIOS[name]()
    field = build_distance_field(scenario.bounds, [o.vertices for o in scenario.obstacles], 0.1)
    xs, ys = field.node_coordinates()
    full = wall_signed_distance(xs, ys, scenario.bounds)
    for o in scenario.obstacles:
        full = np.minimum(full, field_reference.polygon_signed_distance(xs, ys, o.vertices))
    assert np.array_equal(field.signed_distance_yx_m, full)


def test_field_bounds_hold_anywhere_even_off_the_grid(rng):
    scenario = corridor()
    field = build_distance_field(scenario.bounds, [o.vertices for o in scenario.obstacles], 0.1)
    b = scenario.bounds
    pts = np.column_stack([rng.uniform(b.x_min_m - 5, b.x_max_m + 5, 3000),
                           rng.uniform(b.y_min_m - 5, b.y_max_m + 5, 3000)])  # fmt: skip
    lower, upper = oracles.bounds_at(field, pts)
    for p, lo, hi in zip(pts, lower, upper, strict=True):
        wall = min(p[0] - b.x_min_m, b.x_max_m - p[0], p[1] - b.y_min_m, b.y_max_m - p[1])
        exact = min(
            [wall] + [point_polygon_signed_distance(p, o.polygon) for o in scenario.obstacles]
        )
        assert lo - 1e-12 <= exact <= hi + 1e-12


@pytest.mark.parametrize(
    "polygon",
    [L_SHAPE, U_SHAPE, star(0, 0, 3, 1, 7), rect(1, 2, 4.7, 1.9, 0.3),
     [(0, 0), (2, 0), (4, 0), (4, 2), (2, 2), (2, 1), (0, 1)]],  # collinear vertices
)  # fmt: skip
@pytest.mark.parametrize("use_shapely", [True, False])
def test_triangulation_covers_the_polygon_exactly(polygon, use_shapely):
    for vertices in (np.asarray(polygon, float), np.asarray(polygon, float)[::-1]):
        tris = triangulate_polygon(vertices, use_shapely=use_shapely)
        shape = shapely.Polygon(vertices)
        pieces = shapely.polygons(tris)
        assert sum(shapely.area(pieces)) == pytest.approx(shape.area, abs=1e-9)
        assert shapely.union_all(pieces).symmetric_difference(shape).area < 1e-9
        assert np.all(shapely.covers(shape.buffer(1e-9), pieces))


def test_ear_clipping_random_simple_polygons(rng):
    """Star-shaped polygons with random radii: simple, usually far from convex."""
    for _ in range(40):
        n = int(rng.integers(5, 25))
        angles = np.sort(rng.uniform(0, 2 * math.pi, n))
        radii = rng.uniform(0.3, 3.0, n)
        vertices = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        shape = shapely.Polygon(vertices)
        if not shape.is_valid:
            continue
        idx = ear_clip_triangles(vertices)
        pieces = shapely.polygons(vertices[idx])
        assert sum(shapely.area(pieces)) == pytest.approx(shape.area, rel=1e-9)
        assert shapely.union_all(pieces).symmetric_difference(shape).area < 1e-9
