import dataclasses
import math

import numpy as np
import pytest
from features_reference import ReferenceRenderer, reference_rasterise
from learning_helpers import make_scenario, square

from parkzero import _core
from parkzero.learning.features import (
    CHANNEL_NAMES,
    ROUTE_CHANNELS,
    FeatureConfig,
    FeatureRenderer,
    rasterise_scenario,
)
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.scenario import Bounds, Obstacle, ObstacleKind, ParkingKind, Pose, Scenario
from parkzero.scenario.generator import generate
from parkzero.vehicle import VehicleParams, footprint_corners

CH = {name: i for i, name in enumerate(CHANNEL_NAMES + ROUTE_CHANNELS)}


def _batch(scenes, scene_index, pose, parent=None, target=None, gear=None, steer=None):
    pose = np.asarray(pose, float).reshape(-1, 3)
    b = len(pose)
    parent = pose if parent is None else np.asarray(parent, float).reshape(-1, 3)
    target = pose if target is None else np.asarray(target, float).reshape(-1, 3)
    gear = np.ones(b) if gear is None else np.asarray(gear, float)
    steer = np.zeros(b) if steer is None else np.asarray(steer, float)
    return NodeBatch(
        tuple(scenes), np.asarray(scene_index), pose, parent, target, gear, steer, -gear, -steer
    )


def _cell_centres_world(renderer, pose):
    """World (x, y) [H, W] of the crop's cell centres, by a plain loop (reference)."""
    cfg = renderer.config
    n, r = cfg.grid_size, cfg.resolution_m
    out = np.empty((n, n, 2))
    x, y, yaw = pose
    for i in range(n):
        for j in range(n):
            ex, ey = (n / 2 - i - 0.5) * r, (n / 2 - j - 0.5) * r
            out[i, j] = (
                x + math.cos(yaw) * ex - math.sin(yaw) * ey,
                y + math.sin(yaw) * ex + math.cos(yaw) * ey,
            )
    return out


def _inside_rect(points, corners):
    """bool [...]: points [..., 2] inside the convex quadrilateral corners [4, 2] (CCW)."""
    inside = np.ones(points.shape[:-1], bool)
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        cross = (b[0] - a[0]) * (points[..., 1] - a[1]) - (b[1] - a[1]) * (points[..., 0] - a[0])
        inside &= cross >= -1e-9
    return inside


def test_config_is_validated_with_the_field_named():
    with pytest.raises(ValueError, match="features.grid_size must be"):
        FeatureConfig(grid_size=0)
    with pytest.raises(ValueError, match="features.resolution_m must be .* got -1"):
        FeatureConfig(resolution_m=-1.0)
    with pytest.raises(ValueError, match="features.static_resolution_m"):
        FeatureConfig(resolution_m=0.2, static_resolution_m=0.5)


def test_shapes_channels_and_dtype(open_scenario, cluttered_scenario):
    renderer = FeatureRenderer(FeatureConfig(grid_size=32))
    batch = _batch(
        [open_scenario, cluttered_scenario], [0, 1, 1], [[0, 0, 0], [1, 2, 0.5], [3, -1, 2]]
    )
    x = renderer.render(batch)
    names = CHANNEL_NAMES + ROUTE_CHANNELS
    assert x.shape == (3, len(names), 32, 32) == (3, *renderer.shape)
    assert x.dtype == np.float32 and renderer.channel_names == names
    assert len(names) == len(set(names)) == renderer.num_channels == 19
    # A model from before the route planes: 17 channels, the same ones first.
    old = FeatureConfig.from_dict(
        {k: v for k, v in FeatureConfig().to_dict().items() if k != "route"}
    )
    assert not old.route and old.num_channels == 17 and old.channel_names == CHANNEL_NAMES
    assert np.array_equal(
        FeatureRenderer(FeatureConfig(grid_size=32, route=False)).render(batch), x[:, :17]
    )
    assert [c for c in CHANNEL_NAMES if c.startswith("obstacle_")] == [
        f"obstacle_{k.value}" for k in ObstacleKind
    ]
    assert np.all(x >= -1) and np.all(x <= 1)
    assert x[0, : CH["obstacle_generic"] + 1].sum() == 0  # the open scene has no obstacles


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5])
def test_footprint_layers_light_exactly_the_cells_under_the_car(open_scenario, yaw):
    renderer = FeatureRenderer(
        FeatureConfig(grid_size=48, resolution_m=0.25, static_resolution_m=0.25)
    )
    pose = np.array([2.0, 1.0, yaw])
    parent = np.array([1.2, 0.4, yaw - 0.3])
    target = np.array([4.0, -1.5, 1.0])
    x = renderer.render(_batch([open_scenario], [0], pose, parent, target))[0]
    centres = _cell_centres_world(renderer, pose)
    vehicle = VehicleParams()
    for name, p in (
        ("footprint_current", pose),
        ("footprint_parent", parent),
        ("footprint_target", target),
    ):
        expected = _inside_rect(centres, footprint_corners(p, vehicle))
        assert expected.sum() > 50  # the car covers many cells at 0.25 m
        np.testing.assert_array_equal(x[CH[name]] > 0.5, expected, err_msg=name)


def test_obstacle_and_bounds_layers_are_where_the_world_puts_them(cluttered_scenario):
    renderer = FeatureRenderer(FeatureConfig(grid_size=64, resolution_m=0.5))
    pose = np.array([3.0, 1.0, 0.4])
    x = renderer.render(_batch([cluttered_scenario], [0], pose))[0]
    centres = _cell_centres_world(renderer, pose)
    b = cluttered_scenario.bounds
    outside = ~(
        (centres[..., 0] >= b.x_min_m)
        & (centres[..., 0] <= b.x_max_m)
        & (centres[..., 1] >= b.y_min_m)
        & (centres[..., 1] <= b.y_max_m)
    )
    np.testing.assert_array_equal(x[CH["out_of_bounds"]] > 0.5, outside)
    for obstacle in cluttered_scenario.obstacles:
        layer = x[CH[f"obstacle_{obstacle.kind.value}"]] > 0.5
        v = obstacle.vertices
        lo, hi = v.min(axis=0), v.max(axis=0)
        in_box = np.all((centres >= lo) & (centres <= hi), axis=-1)
        near = np.all((centres >= lo - 1.0) & (centres <= hi + 1.0), axis=-1)
        # Every lit cell is near the obstacle, and the obstacle lights at least one cell -- the
        # 0.15 m thin curb included.
        assert layer.any(), obstacle.kind
        assert not (layer & ~near).any(), obstacle.kind
        if obstacle.kind == ObstacleKind.PILLAR:  # a convex square: its inner cells are all lit
            assert (layer | ~in_box).all()


def test_egocentric_crop_is_invariant_to_moving_the_whole_world():
    pillar = Obstacle(ObstacleKind.PILLAR, square(5.0, 2.0, 0.6))
    a = make_scenario("a", obstacles=[pillar])
    shift = np.array([2.5, -1.0])  # multiples of the raster's 0.25 m keep cells aligned
    moved = Obstacle(ObstacleKind.PILLAR, square(5.0 + shift[0], 2.0 + shift[1], 0.6))
    b = make_scenario("b", obstacles=[moved], goal=(8.0 + shift[0], shift[1], 0.0))
    from dataclasses import replace

    from parkzero.scenario import Bounds

    bb = a.bounds
    b = replace(
        b,
        bounds=Bounds(
            bb.x_min_m + shift[0],
            bb.x_max_m + shift[0],
            bb.y_min_m + shift[1],
            bb.y_max_m + shift[1],
        ),
    )
    renderer = FeatureRenderer()
    pose = np.array([1.0, 0.5, 0.3])
    moved_pose = pose + [shift[0], shift[1], 0.0]
    target = np.array([8.0, 0.0, 0.0])
    xa = renderer.render(_batch([a], [0], pose, pose, target))
    xb = renderer.render(_batch([b], [0], moved_pose, moved_pose, target + [*shift, 0]))
    mismatch = np.mean(np.abs(xa - xb) > 1e-4)
    assert mismatch < 1e-3


def test_numeric_planes_are_constant_and_normalised(open_scenario):
    renderer = FeatureRenderer(FeatureConfig(grid_size=16))
    x = renderer.render(
        _batch(
            [open_scenario],
            [0, 0],
            [[0, 0, 0], [1, 0, np.pi / 2]],
            target=[[10, 5, 0], [1, 0, np.pi / 2]],
            gear=[1, -1],
            steer=[0.375, -0.75],
        )
    )
    assert np.all(x[:, CH["gear"]] == np.array([1, -1])[:, None, None])
    np.testing.assert_allclose(x[:, CH["steer"], 0, 0], [0.5, -1.0])
    np.testing.assert_allclose(x[:, CH["parent_steer"], 3, 3], [-0.5, 1.0])
    np.testing.assert_allclose(x[0, CH["target_dx"]], 0.5)  # 10 m / 20 m
    np.testing.assert_allclose(x[0, CH["target_dy"]], 0.25)
    np.testing.assert_allclose(
        x[1, [CH["target_dx"], CH["target_dy"], CH["target_sin"]]], 0.0, atol=1e-7
    )
    np.testing.assert_allclose(x[1, CH["target_cos"]], 1.0)


def test_static_layers_are_cached_per_scenario_name(open_scenario, cluttered_scenario):
    renderer = FeatureRenderer(FeatureConfig(grid_size=16))
    renderer.render(_batch([cluttered_scenario], [0], [0, 0, 0]))
    renderer.render(_batch([cluttered_scenario, open_scenario], [0, 1], [[0, 0, 0], [1, 1, 1]]))
    assert renderer.cache_misses == 2
    renderer.render(_batch([cluttered_scenario], [0], [2, 0, 0]))
    assert renderer.cache_misses == 2
    # Another scene under a cached name is not served the old raster.
    impostor = make_scenario("cluttered-000")
    x = renderer.render(_batch([impostor], [0], [5, 4, 0]))
    assert renderer.cache_misses == 3 and x[0, : CH["obstacle_generic"] + 1].sum() == 0


def test_rasteriser_keeps_thin_obstacles_and_non_convex_shapes():
    l_shape = ((0.0, 0.0), (4.0, 0.0), (4.0, 1.0), (1.0, 1.0), (1.0, 4.0), (0.0, 4.0))
    thin = ((0.0, -3.0), (6.0, -3.0), (6.0, -2.95), (0.0, -2.95))  # 5 cm wide
    sc = make_scenario(
        "shapes",
        obstacles=[Obstacle(ObstacleKind.WALL, l_shape), Obstacle(ObstacleKind.CURB, thin)],
    )
    raster = rasterise_scenario(sc, 0.25)
    mask = raster.mask_yx
    b = sc.bounds

    def cell(x, y):
        return mask[int((y - b.y_min_m) / 0.25), int((x - b.x_min_m) / 0.25)]

    wall, curb = 1 << 2, 1 << 1
    assert cell(0.5, 3.0) & wall and cell(3.0, 0.5) & wall
    assert not cell(2.5, 2.5) & wall  # the L's notch stays free
    assert all(cell(x, -2.97) & curb for x in np.arange(0.1, 6.0, 0.25))
    assert not cell(3.0, -3.6) & curb


def _reference_raster(scenario, r):
    """Cell by cell: centre inside a polygon (even-odd) or an edge point (half-cell steps) in it."""
    b = scenario.bounds
    nx, ny = math.ceil(b.width_m / r), math.ceil(b.height_m / r)
    mask = np.zeros((ny, nx), dtype=np.uint8)
    for ob in scenario.obstacles:
        bit = 1 << list(ObstacleKind).index(ob.kind)
        v = np.asarray(ob.vertices, float)
        for i in range(ny):
            for j in range(nx):
                px, py = b.x_min_m + (j + 0.5) * r, b.y_min_m + (i + 0.5) * r
                inside = False
                for (ax, ay), (bx, by) in zip(v, np.roll(v, -1, axis=0), strict=True):
                    if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
                        inside = not inside
                if inside:
                    mask[i, j] |= bit
        for a, e in zip(v, np.roll(v, -1, axis=0), strict=True):
            n = max(2, math.ceil(np.linalg.norm(e - a) / (0.5 * r)) + 1)
            for t in np.linspace(0.0, 1.0, n):
                x, y = a + t * (e - a)
                j, i = math.floor((x - b.x_min_m) / r), math.floor((y - b.y_min_m) / r)
                if 0 <= j < nx and 0 <= i < ny:
                    mask[i, j] |= bit
    return mask


def test_rasteriser_equals_the_cell_by_cell_reference_with_overlaps_and_many_polygons():
    rng = np.random.default_rng(3)
    obstacles = [
        # Same-kind overlaps must OR, not cancel (the even-odd rule runs per polygon).
        Obstacle(ObstacleKind.VEHICLE, square(2.0, 2.0, 1.0)),
        Obstacle(ObstacleKind.VEHICLE, square(2.5, 2.5, 1.0)),
        Obstacle(ObstacleKind.WALL, ((-8.0, -4.0), (-2.0, -4.0), (-2.0, -3.0), (-7.0, -3.0),
                                     (-7.0, 1.0), (-8.0, 1.0))),
    ]  # fmt: skip
    # More than 64 polygons: the scanline words hold 64 polygons each.
    for _ in range(70):
        cx, cy = rng.uniform(-9, 13), rng.uniform(-6, 6)
        kind = list(ObstacleKind)[int(rng.integers(len(ObstacleKind)))]
        k = int(rng.integers(3, 7))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        rad = rng.uniform(0.1, 0.8, k)
        obstacles.append(
            Obstacle(kind, tuple(zip(cx + rad * np.cos(ang), cy + rad * np.sin(ang), strict=True)))
        )
    sc = make_scenario("many", obstacles=obstacles)
    for r in (0.25, 0.5):
        assert np.array_equal(rasterise_scenario(sc, r).mask_yx, _reference_raster(sc, r))


@pytest.mark.parametrize("r", [0.25, 0.3])
def test_rasteriser_equals_the_reference_where_edges_meet_cell_centres_and_leave_the_bounds(r):
    """Rectangle sides on cell centres, one ulp either side of them and on cell borders, and
    polygons past every side of the bounds: where a cell index worked out from the spacing (the
    rasteriser's) and the reference's search and floor could part by one."""
    b = make_scenario().bounds
    rng = np.random.default_rng(11)
    obstacles = [
        Obstacle(ObstacleKind.CURB, ((-12.0, -9.0), (22.0, -9.0), (22.0, -7.5), (-12.0, -7.5))),
        Obstacle(ObstacleKind.PILLAR, ((19.5, -3.0), (23.0, -3.0), (23.0, 9.5), (19.5, 9.5))),
        Obstacle(ObstacleKind.GENERIC, ((-11.0, 7.0), (0.0, 7.0), (-11.0, 12.0))),
    ]
    for n in range(24):
        j, i = rng.integers(2, int(b.width_m / r) - 12), rng.integers(2, int(b.height_m / r) - 12)
        offset = (0.5, 0.0)[n % 2]  # a centre, or a border
        x0, y0 = b.x_min_m + (j + offset) * r, b.y_min_m + (i + offset) * r
        x1, y1 = x0 + int(rng.integers(2, 9)) * r, y0 + int(rng.integers(2, 9)) * r
        nudge = (-np.inf, 0.0, np.inf)[n % 3]  # one ulp below, on, one ulp above
        if nudge:
            x0, y0, x1, y1 = (float(np.nextafter(v, nudge)) for v in (x0, y0, x1, y1))
        kind = list(ObstacleKind)[n % len(ObstacleKind)]
        obstacles.append(Obstacle(kind, ((x0, y0), (x1, y0), (x1, y1), (x0, y1))))
    sc = make_scenario("on-the-grid", obstacles=obstacles)
    for grow in (0, 1):
        got, want = rasterise_scenario(sc, r, grow), reference_rasterise(sc, r, grow)
        assert np.array_equal(got.padded_yx, want.padded_yx), grow
    assert np.array_equal(rasterise_scenario(sc, r).mask_yx, _reference_raster(sc, r))


@pytest.mark.parametrize("layout", ["aisle", "lot"])
def test_compiled_rasteriser_equals_the_numpy_one_on_generated_scenes(layout):
    """Every level and kind, at the raster's default 0.25 m and at cells that do not divide the
    bounds, with and without growth."""
    for level in ("normal", "complex", "extreme"):
        for kind in ParkingKind:
            sc = generate(kind, level, "val", 1, layout=layout)
            for r, grow in ((0.25, 1), (0.3, 0), (0.5, 2)):
                got, want = rasterise_scenario(sc, r, grow), reference_rasterise(sc, r, grow)
                assert got.padded_yx.dtype == np.uint8
                assert np.array_equal(got.padded_yx, want.padded_yx), (sc.name, r, grow)
                assert got.mask_yx.any()  # the scene's obstacles show


def test_rasteriser_refuses_bad_polygons_with_the_field_named():
    b = (0.0, 10.0, 0.0, 5.0)
    with pytest.raises(ValueError, match=r"polygons\[1\] must be an array of vertices"):
        _core.rasterise_obstacles(b, 0.25, [np.zeros((3, 2)), np.zeros((3, 3))], [1, 2], 1)
    with pytest.raises(ValueError, match=r"bits\[0\] must be in \[1, 255\], got 0"):
        _core.rasterise_obstacles(b, 0.25, [np.zeros((3, 2))], [0], 1)
    with pytest.raises(ValueError, match="bits must hold one bit per polygon"):
        _core.rasterise_obstacles(b, 0.25, [np.zeros((3, 2))], [], 1)
    with pytest.raises(ValueError, match="bounds must be finite"):
        _core.rasterise_obstacles((0.0, -1.0, 0.0, 5.0), 0.25, [], [], 1)


def test_route_planes_point_downhill_round_obstacles_to_the_target():
    """A wall between the car and the target: straight ahead is nearer as the crow flies but
    farther by the route round the wall's end; route_delta says so, and route_to_go is the node's
    own obstacle-aware distance."""
    wall = Obstacle(ObstacleKind.WALL, ((5.7, -8.0), (6.3, -8.0), (6.3, 8.0), (5.7, 8.0)))
    scene = Scenario(
        "wall-000", VehicleParams(), Pose(12.0, 0.0, 0.0), Pose(0.0, 0.0, 0.0),
        Bounds(-10.0, 30.0, -15.0, 15.0), (wall,),
    )  # fmt: skip
    cfg = FeatureConfig(grid_size=32, resolution_m=1.0)
    renderer = FeatureRenderer(cfg)
    pose, target = np.array([0.0, 0.0, 0.0]), np.array([12.0, 0.0, 0.0])
    x = renderer.render(_batch([scene], [0], pose, target=target))[0]
    delta, to_go = x[CH["route_delta"]], x[CH["route_to_go"]]
    grid = renderer.route_grid(scene, target[:2])
    d_node = float(grid.lookup(pose[None, :2])[0])
    assert d_node > 12.0 + 4.0  # round the wall's end, not through it
    assert np.allclose(to_go, min(1.0, d_node / (2 * cfg.route_scale_m)))
    world = _cell_centres_world(renderer, pose)
    expected = np.clip((grid.lookup(world) - d_node) / cfg.route_scale_m, -1, 1)
    finite = np.isfinite(grid.lookup(world))
    assert np.allclose(delta[finite], expected[finite], atol=1e-5)
    assert np.all(delta[~finite] == 1.0)  # inside the wall: no route
    # Row 0 is straight ahead, column 0 to the left: the cells at the wall's ends (8 m to
    # either side) are downhill, the cell just before the wall is not.
    i_ahead, j_mid = 16 - 5 - 1, 16  # about 5 m ahead, on the axis
    assert delta[i_ahead, j_mid] > -0.1
    assert delta[16 - 6, 4] < -0.1 and delta[16 - 6, 27] < -0.1  # (5.5, +-11.5) m
    # Cached: the same scene and target build one grid.
    assert renderer.route_grid(scene, target[:2]) is grid


# ---------------------------------------------------------------------------- the compiled render
# The shipped model's input (conf/train.yaml: 32 x 32 at 1 m), the default one (64 x 64 at 0.5 m),
# and one with supersampling, no dilation and no route planes.
CONFIGS = {
    "shipped": FeatureConfig(grid_size=32, resolution_m=1.0),
    "default": FeatureConfig(),
    "supersampled": FeatureConfig(
        grid_size=16, resolution_m=0.75, supersample=3, dilate_cells=0, route=False
    ),
}


def _scene_nodes(scenes, n: int, rng) -> NodeBatch:
    """n nodes over scenes: poses anywhere in and up to 4 m beyond the bounds (crops that leave
    them), parents near them, targets the goal or the start (often off the crop), roots (gear 0,
    the parent the node itself) among them."""
    index = rng.integers(0, len(scenes), n)
    pose, target = np.empty((n, 3)), np.empty((n, 3))
    for i, k in enumerate(index):
        sc = scenes[k]
        b = sc.bounds
        pose[i] = (
            rng.uniform(b.x_min_m - 4, b.x_max_m + 4),
            rng.uniform(b.y_min_m - 4, b.y_max_m + 4),
            rng.uniform(-4, 4),
        )
        end = sc.goal if rng.random() < 0.6 else sc.start
        target[i] = (end.x_m, end.y_m, end.yaw_rad)
    parent = pose + rng.normal(0, 1.0, pose.shape)
    gear = rng.choice([-1, 0, 1], n)
    parent[gear == 0] = pose[gear == 0]
    return NodeBatch(
        tuple(scenes),
        index,
        pose,
        parent,
        target,
        gear.astype(np.int8),
        rng.uniform(-1.0, 1.0, n).astype(np.float32),  # beyond max_steer: clipped
        rng.choice([-1, 1], n).astype(np.int8),
        rng.uniform(-0.75, 0.75, n),
    )


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))


def test_core_channel_order_is_the_python_one():
    assert _core.FEATURE_CHANNELS == CHANNEL_NAMES + ROUTE_CHANNELS


@pytest.mark.parametrize("layout", ["aisle", "lot"])
@pytest.mark.parametrize("config", list(CONFIGS))
def test_compiled_render_equals_the_numpy_oracle_bit_for_bit(layout, config):
    cfg = CONFIGS[config]
    scenes = [
        generate(kind, level, "val", 0, layout=layout)
        for kind in ParkingKind
        for level in ("normal", "complex", "extreme")
    ]
    rng = np.random.default_rng(7)
    renderer, oracle = FeatureRenderer(cfg), ReferenceRenderer(cfg)
    batch = _scene_nodes(scenes, 48, rng)
    x, y = renderer.render(batch), oracle.render(batch)
    assert _same_bits(x, y)
    # The nodes cover what the planes must get right: obstacles, both sides of the bounds,
    # roots, distinct targets per scene (several route grids), and targets off the crop.
    assert x[:, : len(ObstacleKind)].any() and x[:, CH["out_of_bounds"]].any()
    assert not x[:, CH["out_of_bounds"]].all()
    assert (np.asarray(batch.gear) == 0).any()
    assert not x[:, CH["footprint_target"]].any(axis=(1, 2)).all()
    # One node at a time (the planning search's batch) gives the same planes.
    per_node = [f.name for f in dataclasses.fields(NodeBatch)][1:]  # all but scenes
    for i in range(3):
        one = NodeBatch(batch.scenes, *(getattr(batch, name)[i : i + 1] for name in per_node))
        assert _same_bits(renderer.render(one), x[i : i + 1])


def test_route_planes_of_a_scene_with_several_targets_use_each_target_grid(cluttered_scenario):
    cfg = CONFIGS["shipped"]
    renderer, oracle = FeatureRenderer(cfg), ReferenceRenderer(cfg)
    pose = np.array([[0.0, 0.0, 0.0]] * 3)
    target = np.array([[8.0, 0.0, 0.0], [-8.0, 6.0, 0.0], [8.00001, 0.0, 0.0]])
    batch = _batch([cluttered_scenario], [0, 0, 0], pose, target=target)
    x = renderer.render(batch)
    assert _same_bits(x, oracle.render(batch))
    delta = x[:, CH["route_delta"]]
    assert not np.array_equal(delta[0], delta[1])  # another target, another slope
    assert np.array_equal(delta[0], delta[2])  # within the 0.1 mm key: the same grid


def test_render_into_fills_the_callers_buffer_in_place(open_scenario, cluttered_scenario):
    renderer = FeatureRenderer(CONFIGS["shipped"])
    batch = _batch(
        [open_scenario, cluttered_scenario], [1, 0, 1], [[0, 0, 0], [1, 2, 0.5], [3, -1, 2]]
    )
    out = np.full((3, *renderer.shape), np.nan, dtype=np.float32)
    address = out.ctypes.data
    renderer.render_into(batch, out)
    assert out.ctypes.data == address and not np.isnan(out).any()
    assert _same_bits(out, renderer.render(batch))
    assert _same_bits(out, ReferenceRenderer(CONFIGS["shipped"]).render(batch))
    empty = renderer.render(_batch([open_scenario], [], np.zeros((0, 3))))
    assert empty.shape == (0, *renderer.shape)


@pytest.mark.parametrize(
    ("make", "error", "message"),
    [
        (lambda s: np.zeros(s, np.float64), TypeError, "out must be a float32 array, got dtype float64"),
        (lambda s: np.zeros((s[0], 17, *s[2:]), np.float32), ValueError, r"out must have shape \[N, 19, H, H\]"),
        (lambda s: np.zeros((*s[:3], s[3] + 2), np.float32), ValueError, "out must have shape"),
        (lambda s: np.zeros(s[1:], np.float32), ValueError, "out must have shape"),
        (lambda s: np.zeros((*s[:3], 2 * s[3]), np.float32)[..., ::2], ValueError, "out must be C-contiguous"),
        (lambda s: np.asfortranarray(np.zeros(s, np.float32)), ValueError, "out must be C-contiguous"),
    ],
)  # fmt: skip
def test_malformed_buffers_are_refused_with_the_reason(open_scenario, make, error, message):
    renderer = FeatureRenderer(CONFIGS["shipped"])
    batch = _batch([open_scenario], [0, 0], [[0, 0, 0], [1, 0, 0]])
    out = make((2, *renderer.shape))
    with pytest.raises(error, match=message):
        renderer.render_into(batch, out)
    # More rows than nodes is a shape error too, and a read-only buffer is refused.
    with pytest.raises(ValueError, match=r"out must have shape \[N, 19, H, H\] with N = 2 nodes"):
        renderer.render_into(batch, np.zeros((3, *renderer.shape), np.float32))
    read_only = np.zeros((2, *renderer.shape), np.float32)
    read_only.flags.writeable = False
    with pytest.raises(ValueError, match="out must be writeable"):
        renderer.render_into(batch, read_only)


def test_bad_node_and_scene_inputs_name_the_field(open_scenario):
    renderer = FeatureRenderer(CONFIGS["shipped"])
    out = np.zeros((1, *renderer.shape), np.float32)
    with pytest.raises(ValueError, match=r"pose must be finite; element 1 holds nan"):
        renderer.render_into(_batch([open_scenario], [0], [0, np.nan, 0], target=[8, 0, 0]), out)
    with pytest.raises(ValueError, match=r"target_pose must have shape \[1, 3\]"):
        renderer.render_into(
            NodeBatch((open_scenario,), np.zeros(1), np.zeros((1, 3)), np.zeros((1, 3)),
                      np.zeros((2, 3)), np.ones(1), np.zeros(1), np.ones(1), np.zeros(1)),
            out,
        )  # fmt: skip
    scene = renderer._scene_entry(open_scenario)[2]
    nodes = [np.zeros((1, 3))] * 3 + [np.zeros(1)] * 4
    keywords = dict(resolution_m=1.0, supersample=1, target_scale_m=20.0)
    small = np.zeros((1, 17, 32, 32), np.float32)
    with pytest.raises(ValueError, match=r"scene_index\[0\] = 1 is not in \[0, 1\)"):
        _core.render_features(small, [scene], np.ones(1), *nodes, **keywords)
    bad = (*scene[:4], (0.0, 1.0, 0.0, np.inf), scene[5])
    with pytest.raises(ValueError, match=r"scenes\[0\] y_max_m must be finite"):
        _core.render_features(small, [bad], np.zeros(1), *nodes, **keywords)
    with pytest.raises(ValueError, match="supersample must be >= 1"):
        _core.render_features(small, [scene], np.zeros(1), *nodes, **{**keywords, "supersample": 0})
