"""The compiled collision core (parkzero._core.CollisionCore, min_polygons_signed_distance) against
its numpy oracles (oracles.py: the same verdicts, bounds and field values bit for bit) and its
exact stage against python-fcl and shapely, on hundreds of thousands of poses over hand-made and
generated scenes (aisle and lot)."""

from __future__ import annotations

import math

import numpy as np
import oracles  # tests/collision/oracles.py (pytest puts this directory on the path)
import pytest
import shapely

import field_reference  # tests/field_reference.py
from parkzero import _core
from parkzero.collision import CollisionConfig, CollisionWorld, build_distance_field
from parkzero.collision.world import SKIPPED, UNDECIDED
from parkzero.scenario.generator import generate
from parkzero.scenario.model import Bounds
from parkzero.vehicle import arc_samples

# Generated scenes: every lot slot kind and level, and the aisle layout's tightest.
GENERATED = [
    ("lot", "parallel", "normal", 0),
    ("lot", "perpendicular", "complex", 1),
    ("lot", "diagonal", "extreme", 2),
    ("lot", "parallel", "extreme", 3),
    ("aisle", "parallel", "extreme", 0),
    ("aisle", "perpendicular", "complex", 1),
]

# fcl's collision test is exact only up to a tolerance: where it and the exact test disagree, the
# footprint must touch an obstacle to within this (shapely's distance or overlap says which).
_CONTACT_M = 1e-6


def _hand_made():
    from test_world import SCENARIOS

    return [make() for make in SCENARIOS.values()]


@pytest.fixture(scope="module", params=[g[0] + "-" + "-".join(map(str, g[1:])) for g in GENERATED])
def world(request) -> CollisionWorld:
    layout, kind, level, index = request.param.split("-")
    return CollisionWorld(generate(kind, level, "val", int(index), layout=layout))


def _poses(rng, world: CollisionWorld, n: int) -> np.ndarray:
    """Half uniform over (and a little beyond) the bounds, half near obstacle outlines, where the
    stages disagree most about who decides."""
    b = world.scenario.bounds
    m = n // 2
    uniform = np.column_stack([
        rng.uniform(b.x_min_m - 2.0, b.x_max_m + 2.0, m),
        rng.uniform(b.y_min_m - 2.0, b.y_max_m + 2.0, m),
        rng.uniform(-math.pi, math.pi, m),
    ])  # fmt: skip
    vertices = np.concatenate(
        [np.asarray(o.vertices, dtype=float) for o in world.scenario.obstacles]
        or [np.zeros((1, 2))]
    )
    anchor = vertices[rng.integers(0, len(vertices), n - m)]
    near = np.column_stack([
        anchor + rng.normal(0.0, 1.5, (n - m, 2)),
        rng.uniform(-4.0, 4.0, n - m),  # yaws beyond (-pi, pi] too: the core must not care
    ])  # fmt: skip
    return np.concatenate([uniform, near])


def _motions(rng, world: CollisionWorld, n: int, length_m=(0.3, 3.0)) -> np.ndarray:
    """Arcs [N, K, 3] from poses near obstacles: consecutive poses, as the planners check them."""
    starts = _poses(rng, world, n)
    kappa = rng.uniform(-1, 1, n) * world.scenario.vehicle.max_curvature_per_m
    dist = rng.choice([-1.0, 1.0], n) * rng.uniform(*length_m, n)
    return arc_samples(starts, kappa, dist, max_spacing_m=0.1)


# ---------------------------------------------------------------------------- stages 1-2


def test_verdicts_equal_the_oracle_on_generated_scenes(world, rng):
    poses = _poses(rng, world, 60_000)
    reference = oracles.prefilter(world, poses)
    assert np.array_equal(world.prefilter_verdicts(poses), reference)
    # every stage decides some poses here, and some are left to the exact test
    assert set(np.unique(reference).tolist()) >= {0, 1, 2, UNDECIDED}


@pytest.mark.parametrize("prefix", [False, True])
def test_motion_verdicts_equal_the_oracle_on_generated_scenes(world, rng, prefix):
    """With the motion skipping: a pose whose motion is already condemned (or, with prefix, past
    its first known hit) is SKIPPED in both, stage by stage."""
    motions = _motions(rng, world, 4_000)  # ~ 4,000 x 16 poses
    k = motions.shape[1]
    flat = motions.reshape(-1, 3)
    reference = oracles.prefilter(world, flat, k, prefix)
    assert np.array_equal(world.prefilter_verdicts(flat, k, prefix=prefix), reference)
    assert np.any(reference == SKIPPED)


def test_verdicts_equal_the_oracle_on_hand_made_scenes_and_configs(rng):
    """The world tests' scenes (concave, thin, empty), and other circle counts and margins."""
    for scenario in _hand_made():
        for config in (
            CollisionConfig(),
            CollisionConfig(num_circles=1),
            CollisionConfig(num_circles=8, safety_margin_m=0.2, grid_resolution_m=0.25),
        ):
            world = CollisionWorld(scenario, config)
            poses = _poses(rng, world, 20_000)
            assert np.array_equal(world.prefilter_verdicts(poses), oracles.prefilter(world, poses))
            motions = _motions(rng, world, 1_000)
            k = motions.shape[1]
            flat = motions.reshape(-1, 3)
            for prefix in (False, True):
                assert np.array_equal(
                    world.prefilter_verdicts(flat, k, prefix=prefix),
                    oracles.prefilter(world, flat, k, prefix),
                ), (scenario.name, config, prefix)


def test_clearance_bound_equals_the_oracle_bit_for_bit(world, rng):
    poses = _poses(rng, world, 100_000)
    got, expected = world.clearance_lower_bound(poses), oracles.clearance_lower_bound(world, poses)
    # the same operations in the same order, no contraction: no ulp apart, not even one
    assert np.array_equal(got.view(np.int64), expected.view(np.int64))
    assert np.count_nonzero(expected > 0.1) > 1_000  # not a vacuous comparison of zeros


# ---------------------------------------------------------------------------- the exact stage


def _footprints(world: CollisionWorld, poses: np.ndarray):
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    lx, ly = world._local_corners[:, 0], world._local_corners[:, 1]
    x = poses[:, 0, None] + c[:, None] * lx - s[:, None] * ly
    y = poses[:, 1, None] + s[:, None] * lx + c[:, None] * ly
    return shapely.polygons(np.stack([x, y], axis=-1))


def exact_against_fcl(world: CollisionWorld, poses: np.ndarray) -> dict:
    """The exact stage (bounds and polygons, no prefilter) against fcl: how many poses each says
    colliding alone, and how deep (shapely) the footprint is in, or how far from, the obstacles
    and walls there (m; > 0 apart, < 0 overlapping by at least that much)."""
    exact, fcl = world._core.collides_exact(poses), world.collides_fcl(poses)
    differ = np.flatnonzero(exact != fcl)
    b = world.scenario.bounds
    area = shapely.box(b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m)
    obstacles = shapely.union_all([shapely.Polygon(o.polygon) for o in world.scenario.obstacles])
    fp = _footprints(world, poses[differ])
    depth = np.minimum(shapely.distance(fp, obstacles), shapely.distance(fp, area.exterior))
    overlapping = shapely.intersects(fp, obstacles) | ~shapely.covers(area, fp)
    # overlapping: some point of the footprint is in; the shrunk footprint tells how far
    inner = shapely.buffer(fp, -_CONTACT_M, join_style="mitre")
    deep = shapely.intersects(inner, obstacles) | ~shapely.covers(area, inner)
    return {
        "poses": len(poses),
        "colliding": int(np.count_nonzero(fcl)),
        "only_exact": int(np.count_nonzero(exact[differ])),
        "only_fcl": int(np.count_nonzero(fcl[differ])),
        "max_gap_m": float(np.max(np.where(overlapping, 0.0, depth), initial=0.0)),
        "deeper_than_contact": int(np.count_nonzero(deep)),
        "exact_says_free_where_overlapping": int(np.count_nonzero(~exact[differ] & overlapping)),
    }


def test_exact_stage_equals_fcl_away_from_contact(world, rng):
    """100k poses: every pose fcl and the exact test disagree on touches to within _CONTACT_M, and
    the exact test never calls free a footprint that overlaps (zero false negatives)."""
    poses = _poses(rng, world, 100_000)
    report = exact_against_fcl(world, poses)
    assert report["colliding"] > 10_000 and report["poses"] - report["colliding"] > 2_000
    assert report["exact_says_free_where_overlapping"] == 0, report
    assert report["deeper_than_contact"] == 0, report
    assert report["max_gap_m"] < _CONTACT_M, report
    # the prefilter never contradicts the exact stage
    assert np.array_equal(world.collides(poses), world._core.collides_exact(poses))


def test_exact_stage_on_concave_and_thin_obstacles(rng):
    """The hand-made scenes (L, U, star, a notched curb, a deep corridor) against shapely,
    poses moved to 1e-3 m of touching included."""
    for scenario in _hand_made():
        world = CollisionWorld(scenario)
        poses = _poses(rng, world, 20_000)
        report = exact_against_fcl(world, poses)
        assert report["exact_says_free_where_overlapping"] == 0, (scenario.name, report)
        assert report["deeper_than_contact"] == 0 and report["max_gap_m"] < _CONTACT_M


# ---------------------------------------------------------------------------- the queries


def test_every_query_answers_as_the_exact_test_with_the_oracle_counts(world, rng):
    poses = _poses(rng, world, 20_000)
    exact = world._core.collides_exact(poses)
    world.stats.reset()
    assert np.array_equal(world.collides(poses), exact)
    verdict = oracles.prefilter(world, poses)
    st = world.stats
    assert st.free_by_prefilter == np.count_nonzero(verdict == 0)
    assert st.outside_bounds == np.count_nonzero(verdict == 1)
    assert st.colliding_by_prefilter == np.count_nonzero(verdict == 2)
    assert st.sent_to_exact == np.count_nonzero(verdict == UNDECIDED) > 0
    for motions in (_motions(rng, world, 1_500), _motions(rng, world, 1_500, (0.05, 0.5))):
        n, k = motions.shape[:2]
        hits = world._core.collides_exact(motions.reshape(-1, 3)).reshape(n, k)
        first = np.where(hits.any(axis=1), hits.argmax(axis=1), k)
        world.stats.reset()
        assert np.array_equal(world.free_prefix(motions), first)
        assert np.array_equal(world.motion_collides(motions), hits.any(axis=1))
        assert np.array_equal(world.motion_collides(motions[:, ::5]), hits[:, ::5].any(axis=1))
        st = world.stats
        assert st.skipped > 0 and st.sent_to_exact > 0
        assert (
            st.outside_bounds + st.free_by_prefilter + st.colliding_by_prefilter
            + st.sent_to_exact + st.skipped
            == st.poses_checked
            == n * k * 2 + n * len(range(0, k, 5))
        )  # fmt: skip
    assert world.motion_collides(np.zeros((0, 5, 3))).shape == (0,)
    assert world.free_prefix(np.zeros((3, 0, 3))).tolist() == [0, 0, 0]
    strided = poses[::3]  # not contiguous: the facade hands the core a copy
    assert np.array_equal(
        world.clearance_lower_bound(strided), oracles.clearance_lower_bound(world, strided)
    )


# ---------------------------------------------------------------------------- bad input


def test_bad_poses_are_errors_naming_the_argument():
    world = CollisionWorld(generate("parallel", "normal", "val", 0, layout="lot"))
    nan = np.array([[0.0, 0.0, 0.0], [1.0, np.nan, 0.0]])
    for query in (world.collides, world.clearance_lower_bound, world.collides_fcl, world.clearance):
        with pytest.raises(
            ValueError, match=r"^poses must be finite poses .*pose 1 is \(1\.0*, nan"
        ):
            query(nan)
        with pytest.raises(ValueError, match=r"^poses must have shape \[\.\.\., 3\], got \(4, 2\)"):
            query(np.zeros((4, 2)))
    for query in (world.motion_collides, world.free_prefix):
        with pytest.raises(
            ValueError, match=r"^poses_nk3 must be finite poses .*pose 3 is \(0.0*, 0.0*, inf"
        ):
            query(np.array([[[0.0, 0.0, 0.0]] * 2, [[0.0, 0.0, 0.0], [0.0, 0.0, np.inf]]]))
        with pytest.raises(
            ValueError, match=r"^poses_nk3 must have shape \[N, K, 3\], got \(4, 3\)"
        ):
            query(np.zeros((4, 3)))
    with pytest.raises(TypeError, match="^poses must be a float array"):
        world._core.collides([["a", "b", "c"]])
    with pytest.raises(ValueError, match="^poses_per_motion must divide the number of poses"):
        world._core.prefilter(np.zeros((6, 3)), 4)


def _core_args(world: CollisionWorld) -> dict:
    f, b = world.field, world.scenario.bounds
    return dict(
        grid=f.signed_distance_yx_m, origin_x_m=f.origin_x_m, origin_y_m=f.origin_y_m,
        resolution_m=f.resolution_m, bounds=(b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m),
        length_m=world.length_m, width_m=world.width_m, centre_offset_m=world.centre_offset_m,
        bounding_radius_m=world.bounding_radius_m, circle_radius_m=world.circle_radius_m,
        circle_offsets_m=world.circle_offsets_m, corners=world._local_corners,
        edge_points=world._edge_points, tol_m=1e-5, obstacles=world._polygons,
    )  # fmt: skip


def test_the_core_refuses_malformed_construction():
    world = CollisionWorld(generate("parallel", "normal", "val", 0, layout="lot"))
    args = _core_args(world)
    assert _core.CollisionCore(**args).shape_yx == world.field.shape_yx
    bad = [
        ({"grid": np.zeros(5)}, r"^grid must have shape \[ny, nx\], got \(5,\)"),
        ({"grid": np.zeros((0, 3))}, "^grid must not be empty"),
        ({"resolution_m": 0.0}, "^resolution_m must be finite and > 0"),
        ({"origin_x_m": math.inf}, "^origin_x_m must be finite"),
        ({"circle_offsets_m": np.zeros(0)}, "^circle_offsets_m must not be empty"),
        ({"corners": np.zeros((3, 2))}, r"^corners must have shape \[4, 2\], got \(3, 2\)"),
        ({"edge_points": np.zeros((3, 3))}, r"^edge_points must have shape \[P, 2\]"),
        ({"obstacles": [np.zeros((4, 2)), np.zeros((4, 3))]}, r"^obstacles\[1\] must have shape"),
        ({"obstacles": [np.zeros((0, 2))]}, r"^obstacles\[0\] must have at least one vertex"),
        ({"obstacles": [np.full((3, 2), np.nan)]}, r"^obstacles\[0\] must be finite"),
    ]
    for change, message in bad:
        with pytest.raises(ValueError, match=message):
            _core.CollisionCore(**{**args, **change})
    with pytest.raises(TypeError, match="^obstacles must be a sequence"):
        _core.CollisionCore(**{**args, "obstacles": 5})


# ---------------------------------------------------------------------------- the field's build


def _fields(scenario, resolution_m):
    polygons = [o.vertices for o in scenario.obstacles]
    got = build_distance_field(scenario.bounds, polygons, resolution_m).signed_distance_yx_m
    return got, field_reference.build_distance_field(scenario.bounds, polygons, resolution_m)


@pytest.mark.parametrize("resolution_m", [1.0, 0.25, 0.2])
def test_field_equals_the_oracle(resolution_m):
    """Every node's value, on the generated scenes (lot and aisle) and the hand-made ones, at the
    route planes' 1 m, the collision world's 0.25 m and Hybrid A*'s 0.2 m."""
    scenes = [generate(k, lv, "val", int(i), layout=lay) for lay, k, lv, i in GENERATED]
    for scenario in scenes + _hand_made():
        got, reference = _fields(scenario, resolution_m)
        # array_equal: 0.0 and -0.0 are one value (a node exactly on an edge)
        assert np.array_equal(got, reference), scenario.name
        assert not got.flags.writeable


def test_field_equals_the_oracle_on_random_polygons(rng):
    """Concave, clockwise, overlapping, with a repeated vertex (a zero-length edge) and vertices
    exactly on grid nodes."""
    bounds = Bounds(0.0, 20.0, 0.0, 12.0)
    polygons = []
    for _ in range(40):
        k = int(rng.integers(3, 9))
        angles = np.sort(rng.uniform(0, 2 * math.pi, k))
        radius = rng.uniform(0.3, 3.0, k)
        centre = rng.uniform([0.0, 0.0], [20.0, 12.0])
        v = centre + np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
        if rng.random() < 0.3:
            v = v[::-1]  # clockwise
        if rng.random() < 0.3:
            v = np.insert(v, 1, v[1], axis=0)  # a zero-length edge
        if rng.random() < 0.3:
            v = np.round(v * 2.0) / 2.0  # vertices on the 0.5 m nodes
        polygons.append(v)
    for resolution_m in (0.5, 0.3):
        got = build_distance_field(bounds, polygons, resolution_m).signed_distance_yx_m
        assert np.array_equal(
            got, field_reference.build_distance_field(bounds, polygons, resolution_m)
        )
    empty = build_distance_field(bounds, [], 0.5).signed_distance_yx_m
    assert np.array_equal(empty, field_reference.build_distance_field(bounds, [], 0.5))


def test_the_field_build_refuses_malformed_input():
    xs, ys = np.arange(4.0), np.arange(3.0)
    square = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])
    run = _core.min_polygons_signed_distance
    field = np.full((3, 4), 9.0)
    out = run(field, xs, ys, [square])
    assert out[1, 1] == -0.5 and out[0, 3] == pytest.approx(math.hypot(1.5, 0.5))
    assert np.all(field == 9.0)  # a new array: the input is left as it was
    bad = [
        ((np.zeros((3, 3)), xs, ys, [square]), r"^field must have shape \[len\(ys\), len\(xs\)\]"),
        ((np.zeros((4, 3)), xs, ys, [square]), r"^field must have shape .*got \(4, 3\)"),
        ((np.zeros((3, 4)), np.zeros((4, 1)), ys, [square]), r"^xs must have shape \[nx\]"),
        ((np.zeros((3, 4)), xs, ys, [square[:, :1].copy()]), r"^polygons\[0\] must have shape"),
        ((np.zeros((3, 4)), xs, ys, [np.zeros((0, 2))]), r"^polygons\[0\] must have at least"),
    ]
    for args, message in bad:
        with pytest.raises(ValueError, match=message):
            run(*args)
    with pytest.raises(TypeError, match="^polygons must be a sequence"):
        run(np.zeros((3, 4)), xs, ys, 5)
