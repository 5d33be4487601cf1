"""The compiled prefilter, clearance bound and distance-field build (parkzero.collision._kernels)
against their numpy references in world.py and distance_field.py: the same verdicts, bounds and
field values bit for bit, on hundreds of thousands of poses over hand-made and generated scenes
(aisle and lot), and the same answers from every query."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from parkzero.collision import (
    CollisionConfig,
    CollisionWorld,
    _kernels,  # no skip when it is missing: make setup builds it
    build_distance_field,
)
from parkzero.collision import compiled as compiled_module
from parkzero.collision.compiled import KERNELS_ENV
from parkzero.collision.world import SKIPPED, UNDECIDED
from parkzero.scenario.generator import generate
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


def _hand_made():
    return [make() for make in scenes.SCENARIOS.values()]


@pytest.fixture(scope="module", params=[g[0] + "-" + "-".join(map(str, g[1:])) for g in GENERATED])
def pair(request):
    """(compiled world, numpy world) of one generated scene."""
    layout, kind, level, index = request.param.split("-")
    scenario = generate(kind, level, "val", int(index), layout=layout)
    return CollisionWorld(scenario), CollisionWorld(scenario, kernels="numpy")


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
        rng.uniform(-4.0, 4.0, n - m),  # yaws beyond (-pi, pi] too: the kernels must not care
    ])  # fmt: skip
    return np.concatenate([uniform, near])


def _motions(rng, world: CollisionWorld, n: int, length_m=(0.3, 3.0)) -> np.ndarray:
    """Arcs [N, K, 3] from poses near obstacles: consecutive poses, as the planners check them."""
    starts = _poses(rng, world, n)
    kappa = rng.uniform(-1, 1, n) * world.scenario.vehicle.max_curvature_per_m
    dist = rng.choice([-1.0, 1.0], n) * rng.uniform(*length_m, n)
    return arc_samples(starts, kappa, dist, max_spacing_m=0.1)


def _verdicts(world: CollisionWorld, poses: np.ndarray, k: int, prefix: bool) -> np.ndarray:
    return world._prefilter_compiled(poses, k, prefix=prefix).verdict


# ---------------------------------------------------------------------------- verdicts


def test_verdicts_equal_the_reference_on_generated_scenes(pair, rng):
    compiled, numpy_ = pair
    poses = _poses(rng, compiled, 60_000)
    reference = numpy_._prefilter(poses)
    assert np.array_equal(_verdicts(compiled, poses, 0, False), reference)
    # every stage decides some poses here, and some are left to fcl
    assert set(np.unique(reference).tolist()) >= {0, 1, 2, UNDECIDED}


@pytest.mark.parametrize("prefix", [False, True])
def test_motion_verdicts_equal_the_reference_on_generated_scenes(pair, rng, prefix):
    """With the motion skipping: a pose whose motion is already condemned (or, with prefix, past
    its first known hit) is SKIPPED in both, stage by stage."""
    compiled, numpy_ = pair
    motions = _motions(rng, compiled, 4_000)  # ~ 4,000 x 16 poses
    n, k = motions.shape[:2]
    flat = motions.reshape(-1, 3)
    reference = numpy_._prefilter(flat, np.repeat(np.arange(n), k), prefix=prefix)
    assert np.array_equal(_verdicts(compiled, flat, k, prefix), reference)
    assert np.any(reference == SKIPPED)


def test_verdicts_equal_the_reference_on_hand_made_scenes_and_configs(rng):
    """The world tests' scenes (concave, thin, empty), and other circle counts and margins."""
    for scenario in _hand_made():
        for config in (
            CollisionConfig(),
            CollisionConfig(num_circles=1),
            CollisionConfig(num_circles=8, safety_margin_m=0.2, grid_resolution_m=0.25),
        ):
            compiled = CollisionWorld(scenario, config)
            numpy_ = CollisionWorld(scenario, config, kernels="numpy")
            poses = _poses(rng, compiled, 20_000)
            assert np.array_equal(_verdicts(compiled, poses, 0, False), numpy_._prefilter(poses))
            motions = _motions(rng, compiled, 1_000)
            n, k = motions.shape[:2]
            flat, ids = motions.reshape(-1, 3), np.repeat(np.arange(n), k)
            for prefix in (False, True):
                assert np.array_equal(
                    _verdicts(compiled, flat, k, prefix), numpy_._prefilter(flat, ids, prefix)
                ), (scenario.name, config, prefix)


def test_non_finite_and_extreme_poses_get_the_reference_verdicts():
    scenario = generate("parallel", "complex", "val", 0, layout="lot")
    compiled, numpy_ = CollisionWorld(scenario), CollisionWorld(scenario, kernels="numpy")
    poses = np.array([
        [np.nan, 0.0, 0.0], [0.0, np.inf, 0.0], [0.0, 0.0, np.nan], [1e300, -1e300, 1.0],
        [-1e-300, 0.0, 1e6], [scenario.goal.x_m, scenario.goal.y_m, scenario.goal.yaw_rad],
    ])  # fmt: skip
    poses = np.vstack([poses, [[0.0, 0.0, np.inf]]])
    with np.errstate(invalid="ignore", over="ignore"):  # cos(inf) in both; 1e300 squared
        assert np.array_equal(_verdicts(compiled, poses, 0, False), numpy_._prefilter(poses))
        expected = numpy_.clearance_lower_bound(poses)
    # the compiled bound needs no errstate: it warns of nothing
    assert np.array_equal(compiled.clearance_lower_bound(poses), expected)
    assert expected[[0, 1, 2, 6]].tolist() == [0.0] * 4


# ---------------------------------------------------------------------------- clearance bound


def test_clearance_bound_equals_the_reference_bit_for_bit(pair, rng):
    compiled, numpy_ = pair
    poses = _poses(rng, compiled, 100_000)
    got, expected = compiled.clearance_lower_bound(poses), numpy_.clearance_lower_bound(poses)
    # the same operations in the same order, no contraction: no ulp apart, not even one
    assert np.array_equal(got.view(np.int64), expected.view(np.int64))
    assert np.count_nonzero(expected > 0.1) > 1_000  # not a vacuous comparison of zeros


# ---------------------------------------------------------------------------- the queries


def test_every_query_answers_as_the_reference_with_the_same_counts(pair, rng):
    compiled, numpy_ = pair
    poses = _poses(rng, compiled, 20_000)
    motions = _motions(rng, compiled, 1_500)
    short = _motions(rng, compiled, 1_500, length_m=(0.05, 0.5))  # the planners' 0.5 m steps
    for world in (compiled, numpy_):
        world.stats.reset()
    for query, args in (
        ("collides", (poses,)),
        ("collides", (poses.reshape(100, 200, 3),)),
        ("motion_collides", (motions,)),
        ("free_prefix", (motions,)),
        ("motion_collides", (short,)),
        ("free_prefix", (short,)),
        ("clearance_lower_bound", (poses[::3],)),  # a strided view
        ("motion_collides", (motions[:, ::5],)),  # the connector's coarse pass
        ("motion_collides", (np.zeros((0, 5, 3)),)),
    ):
        a, b = getattr(compiled, query)(*args), getattr(numpy_, query)(*args)
        assert a.dtype == b.dtype and a.shape == b.shape, query
        assert np.array_equal(a, b), query
    assert compiled.stats == numpy_.stats
    assert compiled.stats.sent_to_fcl > 0 and compiled.stats.skipped > 0


def test_compiled_collides_equals_fcl_on_generated_scenes(pair, rng):
    compiled, _ = pair
    poses = _poses(rng, compiled, 30_000)
    assert np.array_equal(compiled.collides(poses), compiled.collides_fcl(poses))
    motions = _motions(rng, compiled, 1_000)
    hits = compiled.collides_fcl(motions)
    expected = np.where(hits.any(axis=1), hits.argmax(axis=1), motions.shape[1])
    assert np.array_equal(compiled.free_prefix(motions), expected)
    assert np.array_equal(compiled.motion_collides(motions), hits.any(axis=1))


# ---------------------------------------------------------------------------- choosing and building


def test_the_implementation_is_chosen_by_argument_then_environment(monkeypatch):
    scenario = generate("perpendicular", "normal", "val", 0)
    monkeypatch.delenv(KERNELS_ENV, raising=False)
    assert CollisionWorld(scenario).kernels == "compiled"
    monkeypatch.setenv(KERNELS_ENV, "numpy")
    assert CollisionWorld(scenario).kernels == "numpy"
    assert CollisionWorld(scenario, kernels="compiled").kernels == "compiled"
    monkeypatch.setenv(KERNELS_ENV, "fortran")
    with pytest.raises(ValueError, match=f"^{KERNELS_ENV} must be one of"):
        CollisionWorld(scenario)
    with pytest.raises(ValueError, match="^kernels must be one of"):
        CollisionWorld(scenario, kernels="fast")


def test_a_missing_or_stale_build_fails_loudly(monkeypatch):
    """No silent fallback to numpy: the error says how to build it, or how to choose numpy."""
    scenario = generate("perpendicular", "normal", "val", 0)
    monkeypatch.delenv(KERNELS_ENV, raising=False)
    monkeypatch.setattr(compiled_module, "_kernels", None)
    monkeypatch.setattr(compiled_module, "_KERNELS_IMPORT_ERROR", ImportError("no module named x"))
    with pytest.raises(ImportError, match="does not load .*make setup.*=numpy"):
        CollisionWorld(scenario)
    assert CollisionWorld(scenario, kernels="numpy").collides(np.zeros((1, 3))).shape == (1,)

    class Stale:
        KERNEL_VERSION = 0

    monkeypatch.setattr(compiled_module, "_kernels", Stale)
    with pytest.raises(ImportError, match="stale build"):
        CollisionWorld(scenario)


def test_the_kernel_refuses_malformed_buffers():
    """Wrong dtype, length or layout is a ValueError naming the argument, never a crash."""
    world = CollisionWorld(generate("parallel", "normal", "val", 0, layout="lot"))
    kernel = world._kernel
    poses = np.zeros((6, 3))
    c, s = np.ones(6), np.zeros(6)
    verdict = np.empty(6, dtype=np.int8)
    ok = (poses, c, s, 0, False, verdict, None, None, None)
    assert sum(kernel.prefilter(*ok)) == 6
    assert world._kernel is not None and _kernels.KERNEL_VERSION == compiled_module.KERNEL_VERSION
    bad = [
        ((poses.astype(np.float32),) + ok[1:], "poses"),
        ((np.zeros((6, 2)),) + ok[1:], "poses"),
        ((poses, c[:5]) + ok[2:], "cos"),
        (ok[:5] + (np.empty(6, dtype=np.int64),) + ok[6:], "verdict"),
        (ok[:5] + (verdict[:5],) + ok[6:], "verdict"),
        (ok[:3] + (4,) + ok[4:], "poses_per_motion"),
        (ok[:7] + (np.empty(6, dtype=np.int64),) + ok[8:], "first needs"),
        (ok[:3] + (3, False, verdict, None, np.empty(3, dtype=np.int64), None), "first"),
        (ok[:6] + (np.empty(6, dtype=np.int8),) + ok[7:], "blocked"),
        ((np.zeros((12, 3))[::2],) + ok[1:], "poses"),  # not C-contiguous
    ]
    for args, name in bad:
        with pytest.raises(ValueError, match=name):
            kernel.prefilter(*args)
    readonly = np.empty(6, dtype=np.int8)
    readonly.setflags(write=False)
    with pytest.raises(ValueError, match="verdict"):
        kernel.prefilter(poses, c, s, 0, False, readonly, None, None, None)
    with pytest.raises(ValueError, match="out"):
        kernel.clearance_lower_bound(poses, c, s, 0.0, np.empty(5))


# ---------------------------------------------------------------------------- the field's build


def _field(scenario, resolution_m, kernels):
    polygons = [o.vertices for o in scenario.obstacles]
    return build_distance_field(scenario.bounds, polygons, resolution_m, kernels=kernels)


@pytest.mark.parametrize("resolution_m", [1.0, 0.25, 0.2])
def test_compiled_field_equals_the_numpy_reference(resolution_m):
    """Every node's value, on the generated scenes (lot and aisle) and the hand-made ones, at the
    route planes' 1 m, the collision world's 0.25 m and Hybrid A*'s 0.2 m."""
    scenes = [generate(k, lv, "val", int(i), layout=lay) for lay, k, lv, i in GENERATED]
    for scenario in scenes + _hand_made():
        compiled = _field(scenario, resolution_m, "compiled").signed_distance_yx_m
        reference = _field(scenario, resolution_m, "numpy").signed_distance_yx_m
        # array_equal: 0.0 and -0.0 are one value (a node exactly on an edge)
        assert np.array_equal(compiled, reference), scenario.name
        assert not compiled.flags.writeable


def test_compiled_field_equals_the_reference_on_random_polygons(rng):
    """Concave, clockwise, overlapping, with a repeated vertex (a zero-length edge) and vertices
    exactly on grid nodes."""
    from parkzero.scenario.model import Bounds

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
        got = build_distance_field(bounds, polygons, resolution_m, kernels="compiled")
        ref = build_distance_field(bounds, polygons, resolution_m, kernels="numpy")
        assert np.array_equal(got.signed_distance_yx_m, ref.signed_distance_yx_m)
    empty = build_distance_field(bounds, [], 0.5, kernels="compiled").signed_distance_yx_m
    assert np.array_equal(
        empty, build_distance_field(bounds, [], 0.5, kernels="numpy").signed_distance_yx_m
    )


def test_the_field_kernel_refuses_malformed_buffers():
    xs, ys = np.arange(4.0), np.arange(3.0)
    square = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])
    run = _kernels.min_polygons_signed_distance
    field = np.full((3, 4), 9.0)
    run(field, xs, ys, [square])
    assert field[1, 1] == -0.5 and field[0, 3] == pytest.approx(math.hypot(1.5, 0.5))
    readonly = np.zeros((3, 4))
    readonly.setflags(write=False)
    bad = [
        ((np.zeros((3, 3)), xs, ys, [square]), "field"),
        ((np.zeros((4, 3)), xs, ys, [square]), "field: expected shape"),
        ((readonly, xs, ys, [square]), "field"),
        ((np.zeros((3, 4), dtype=np.float32), xs, ys, [square]), "field"),
        ((np.zeros((3, 4)), xs.astype(np.float32), ys, [square]), "xs"),
        ((np.zeros((3, 4)), xs, ys, [square[:, :1].copy()]), "polygon 0"),
        ((np.zeros((3, 4)), xs, ys, [square, square.astype(np.float32)]), "polygon"),
        ((np.zeros((3, 4)), xs, ys, [np.zeros((0, 2))]), "polygon 0"),
    ]
    for args, name in bad:
        with pytest.raises(ValueError, match=name):
            run(*args)
    with pytest.raises(TypeError, match="polygons"):
        run(np.zeros((3, 4)), xs, ys, 5)
