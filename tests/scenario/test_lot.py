"""The lot layout: validity, determinism, documented bands, goal among neighbours, starts and
extras (its pinned bytes are in test_golden.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenario_helpers import KINDS, LEVELS, SMALL, V, car_centre, car_corners, inside_bounds, wrap
from shapely.geometry import Polygon

from parkzero.collision import CollisionConfig, CollisionWorld
from parkzero.scenario import Level, ObstacleKind, ParkingKind, dumps, loads
from parkzero.scenario.config import GeneratorConfig
from parkzero.scenario.generator import describe, generate, generate_many, iter_split
from parkzero.scenario.layouts.cell import Cell
from parkzero.scenario.layouts.lot import LOT_STREAM, lot_level_ranges
from parkzero.scenario.sets import SPLITS

# A coarse distance field: the prefilter decides fewer poses, fcl the rest; verdicts are exact.
COARSE = CollisionConfig(grid_resolution_m=0.5)


def _sample(n_per_cell: int = 2, split: str = "train", config=SMALL):
    for kind in KINDS:
        for level in LEVELS:
            for index in range(n_per_cell):
                yield generate(kind, level, split, index, config, layout="lot")


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("level", LEVELS)
def test_every_cell_and_split_generates_valid_scenarios(kind: str, level: str) -> None:
    for split in SPLITS:
        s = generate(kind, level, split, 1, SMALL, layout="lot")
        assert s.name == f"lot-{kind}-{level}-{split}-000001"
        meta = s.meta
        assert (meta.layout, meta.parking_kind, meta.level, meta.split) == (
            "lot",
            kind,
            level,
            split,
        )
        assert (meta.index, meta.seed) == (1, SMALL.seed)
        # the loader's own validation passes, and the round trip is exact
        assert loads(dumps(s)) == s
        b = s.bounds
        assert (b.x_min_m, b.y_min_m) == (0.0, 0.0)
        assert 25.0 <= b.width_m <= 60.0 and 25.0 <= b.height_m <= 60.0
        shapes = [Polygon(o.polygon) for o in s.obstacles]
        assert all(p.is_valid and p.area > 0 for p in shapes)
        assert all(inside_bounds(np.asarray(o.polygon), b) for o in s.obstacles)
        # start and goal are free: by shapely on footprints written out here ...
        for pose in (s.start, s.goal):
            corners = car_corners(pose)
            assert inside_bounds(corners, b)
            body = Polygon(corners)
            hits = [i for i, p in enumerate(shapes) if body.intersects(p)]
            assert hits == [], f"{s.name}: footprint overlaps obstacles {hits}"
        # ... and by the planners' collision world
        world = CollisionWorld(s, COARSE)
        poses = np.array([s.start.as_array(), s.goal.as_array()])
        assert not world.collides(poses).any()
        assert not world.collides_fcl(poses).any()
        # the start is 5-45 m from the goal (footprint centres) and clear of every obstacle
        distance = float(np.hypot(*(car_centre(s.start) - car_centre(s.goal))))
        assert 5.0 - 1e-3 <= distance <= 45.0 + 1e-3
        start = Polygon(car_corners(s.start))
        assert min(start.distance(p) for p in shapes) >= 0.25 - 1e-3


def test_lot_stream_is_apart_from_the_aisle_stream() -> None:
    cell = Cell.checked(ParkingKind.PARALLEL, Level.NORMAL, "val", 0, SMALL)
    lot = cell.rng(LOT_STREAM).random(8)
    aisle = cell.rng().random(8)
    assert not np.allclose(lot, aisle)
    assert LOT_STREAM != 0  # a trailing zero word would not change the seed sequence
    a = generate("parallel", "normal", "val", 0, SMALL)
    b = generate("parallel", "normal", "val", 0, SMALL, layout="lot")
    assert a.name != b.name and a.obstacles != b.obstacles


def test_index_split_and_seed_change_the_scene() -> None:
    base = generate("perpendicular", "normal", "train", 0, SMALL, layout="lot")
    others = [
        generate("perpendicular", "normal", "train", 1, SMALL, layout="lot"),
        generate("perpendicular", "normal", "val", 0, SMALL, layout="lot"),
        generate(
            "perpendicular", "normal", "train", 0, GeneratorConfig(size_per_cell=20, seed=8),
            layout="lot",
        ),
    ]  # fmt: skip
    for other in others:
        assert other.goal != base.goal and other.obstacles != base.obstacles


@pytest.mark.parametrize("kind", KINDS)
def test_level_bands_are_documented_and_monotone(kind: str) -> None:
    L, W = V.length_m, V.width_m
    bands = {lv: lot_level_ranges(kind, lv) for lv in LEVELS}
    key = "slot_length_m" if kind == "parallel" else "bay_width_m"
    if kind == "parallel":
        assert bands["normal"][key] == pytest.approx((L + 1.2, L + 1.6))
        assert bands["extreme"][key] == pytest.approx((L + 0.5, L + 0.7))
    else:
        assert bands["normal"][key] == pytest.approx((W + 0.9, W + 1.2))
        assert bands["extreme"][key] == pytest.approx((W + 0.4, W + 0.6))
    for k in (key, "aisle_width_m", "cross_aisle_width_m", "neck_width_m"):
        n, c, e = (bands[lv][k] for lv in LEVELS)
        assert n[0] >= c[0] >= e[0] and n[1] >= c[1] >= e[1], k
        if k != "aisle_width_m" or kind != "diagonal":  # the diagonal band slides with the angle
            assert n[0] >= c[1] - 1e-9 and c[0] >= e[1] - 1e-9, k  # no overlap: draw by draw
    assert bands["extreme"]["aisle_width_m"][0] >= 3.5 - 1e-9
    assert bands["normal"]["aisle_width_m"][1] <= 6.5 + 1e-9
    # every draw is inside its level's bands
    for level in LEVELS:
        for index in range(4):
            d = describe(kind, level, "train", index, SMALL, layout="lot")
            lo, hi = bands[level][key]
            assert lo - 1e-4 <= d[key] <= hi + 1e-4
            lo, hi = bands[level]["aisle_width_m"]
            assert lo - 1e-4 <= d["goal_aisle_width_m"] <= hi + 1e-4
            lo, hi = bands[level]["cross_aisle_width_m"]
            assert all(lo - 1e-4 <= w <= hi + 1e-4 for w in d["cross_aisle_widths_m"])
            assert all(3.5 - 1e-4 <= w <= 6.5 + 1e-4 for w in d["aisle_widths_m"])
            if d["neck_width_m"] is not None:
                lo, hi = bands[level]["neck_width_m"]
                assert lo - 1e-4 <= d["neck_width_m"] <= hi + 1e-4


def _in_goal_frame(s, polygon) -> np.ndarray:
    """Vertices [N, 2] as (along the goal's heading, to its left) from the goal footprint centre."""
    c = car_centre(s.goal)
    u = np.array([math.cos(s.goal.yaw_rad), math.sin(s.goal.yaw_rad)])
    n = np.array([-u[1], u[0]])
    p = np.asarray(polygon, dtype=float) - c
    return np.column_stack([p @ u, p @ n])


def _parallel_to_goal(car: np.ndarray, tolerance_deg: float = 15.0) -> bool:
    """Whether a rectangle (in the goal frame) has its long side along the goal's heading."""
    e1, e2 = car[1] - car[0], car[2] - car[1]
    long_side = e1 if np.hypot(*e1) >= np.hypot(*e2) else e2
    angle = abs(math.degrees(math.atan2(long_side[1], long_side[0])))
    return min(angle, 180.0 - angle) < tolerance_deg


@pytest.mark.parametrize("kind", KINDS)
def test_goal_is_in_a_slot_of_its_kind_between_two_parked_cars(kind: str) -> None:
    half_l, half_w = V.length_m / 2, V.width_m / 2
    for level in LEVELS:
        for index in range(4):
            s = generate(kind, level, "train", index, SMALL, layout="lot")
            d = describe(kind, level, "train", index, SMALL, layout="lot")
            cars = [_in_goal_frame(s, o.polygon) for o in s.obstacles_of(ObstacleKind.VEHICLE)]
            axis = d["goal_aisle_yaw_rad"]
            off = abs(wrap(s.goal.yaw_rad - axis))
            off = min(off, math.pi - off)  # angle between the heading and the aisle's line
            if kind == "parallel":
                assert off < 1e-5  # along the kerb
                beside = [c for c in cars if c[:, 1].min() < half_w and c[:, 1].max() > -half_w]
                ahead = min(c[:, 0].min() for c in beside if c[:, 0].min() > 0)
                behind = max(c[:, 0].max() for c in beside if c[:, 0].max() < 0)
                # the slot is the gap between the two neighbours' bumpers
                assert ahead - behind == pytest.approx(d["slot_length_m"], abs=2e-3)
                assert ahead > half_l and behind < -half_l
            else:
                expect = 90.0 if kind == "perpendicular" else d["bay_angle_deg"]
                assert math.degrees(off) == pytest.approx(expect, abs=1e-3)
                assert 45.0 - 1e-6 <= expect <= 90.0
                # cars of the same row: parallel to the goal, beside it (a car of the
                # row behind, across the kerb, can overlap the goal's length but points elsewhere)
                beside = [
                    c for c in cars if _parallel_to_goal(c) and abs(c[:, 0].mean()) < V.length_m
                ]
                left = min(c[:, 1].min() for c in beside if c[:, 1].min() > 0)
                right = max(c[:, 1].max() for c in beside if c[:, 1].max() < 0)
                # both neighbours stand in their own bays, which are the next ones: a car two
                # bays away would be more than a bay's width from the goal's side
                assert left - right >= d["bay_width_m"] - 2e-3
                assert max(left, -right) - half_w < d["bay_width_m"]


def test_scenes_hold_every_obstacle_kind_and_concave_polygons() -> None:
    kinds: set[ObstacleKind] = set()
    concave = 0
    for s in _sample(2):
        for o in s.obstacles:
            kinds.add(o.kind)
            p = Polygon(o.polygon)
            assert p.is_valid and p.exterior.is_simple
            if p.convex_hull.area - p.area > 1e-3:
                concave += 1
    assert kinds == set(ObstacleKind)
    assert concave >= 10


def test_starts_vary_in_place_and_heading() -> None:
    rows = [
        describe(k, lv, "train", i, SMALL, layout="lot")
        for k in KINDS
        for lv in LEVELS
        for i in range(3)
    ]
    regions = {r["start_region"] for r in rows}
    assert {"goal_aisle", "other_aisle", "cross_aisle"} <= regions
    away = np.mean([r["start_facing_away"] for r in rows])
    assert 0.2 < away < 0.8
    distances = [r["start_distance_m"] for r in rows]
    assert min(distances) >= 5.0 - 1e-3 and max(distances) <= 45.0 + 1e-3
    assert max(distances) - min(distances) > 15.0
    assert len({r["symmetry"] for r in rows}) >= 4
    assert {r["style"] for r in rows} == {"garage", "surface"}
    assert any(r["dead_ends"] for r in rows) and not all(r["dead_ends"] for r in rows)
    assert any(r["neck_width_m"] is not None for r in rows)


def test_extras_keep_away_from_start_and_goal() -> None:
    for kind in KINDS:
        for index in range(3):
            s = generate(kind, "extreme", "train", index, SMALL, layout="lot")
            d = describe(kind, "extreme", "train", index, SMALL, layout="lot")
            n = d["num_extra_obstacles"]
            assert n >= 1
            start, goal = Polygon(car_corners(s.start)), Polygon(car_corners(s.goal))
            for o in s.obstacles[len(s.obstacles) - n :]:
                shape = Polygon(o.polygon)
                assert shape.distance(start) >= 1.0 - 1e-3
                assert shape.distance(goal) >= 0.5 - 1e-3


def test_clutter_rises_with_the_level() -> None:
    def mean(key: str, level: str) -> float:
        return float(
            np.mean([describe(k, level, "train", i, SMALL, layout="lot")[key]
                     for k in KINDS for i in range(4)])
        )  # fmt: skip

    extras = [mean("num_extra_obstacles", lv) for lv in LEVELS]
    aisles = [mean("goal_aisle_width_m", lv) for lv in LEVELS]
    assert extras[0] < extras[1] < extras[2]
    assert aisles[0] > aisles[1] > aisles[2]


def test_many_and_iter_split_follow_the_layout() -> None:
    many = generate_many("diagonal", "normal", "val", 2, SMALL, layout="lot")
    assert [s.name for s in many] == [
        "lot-diagonal-normal-val-000000",
        "lot-diagonal-normal-val-000001",
    ]
    stream = iter_split(
        "val", SMALL, kinds=["parallel"], levels=["normal", "extreme"], layout="lot"
    )
    got = [next(stream) for _ in range(3)]
    assert [s.name for s in got] == [
        "lot-parallel-normal-val-000000",
        "lot-parallel-extreme-val-000000",
        "lot-parallel-normal-val-000001",
    ]
    assert dumps(got[1]) == dumps(generate("parallel", "extreme", "val", 0, SMALL, layout="lot"))


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda: generate("parallel", "normal", "val", 0, SMALL, layout="garage"), "'garage'"),
        (lambda: describe("parallel", "normal", "val", 0, SMALL, layout="Lot"), "'Lot'"),
        (lambda: generate_many("parallel", "normal", "val", 0, SMALL, layout="x"), "'x'"),
        (lambda: next(iter_split("val", SMALL, layout=None)), "None"),  # type: ignore[arg-type]
    ],
)
def test_unknown_layout_names_the_allowed_ones(call, needle: str) -> None:
    with pytest.raises(ValueError) as err:
        call()
    assert needle in str(err.value) and "['aisle', 'lot']" in str(err.value)


def _direct_shot_free(s, world) -> bool:
    """Whether any Reeds-Shepp word from the start reaches the goal without a collision."""
    from parkzero.planning import reeds_shepp

    start, goal = s.start.as_array(), s.goal.as_array()
    for path in reeds_shepp.all_paths(start, goal, s.vehicle.min_turning_radius_m):
        if not world.collides(reeds_shepp.sample_path(start, path, 0.1).poses).any():
            return True
    return False


def test_some_starts_have_a_direct_reeds_shepp_shot_and_most_do_not() -> None:
    """Entry starts are one Reeds-Shepp word from the goal; starts anywhere are mostly behind
    rows of parked cars."""
    entry, anywhere = [], []
    for kind in ("perpendicular", "diagonal"):
        for index in range(14):
            d = describe(kind, "normal", "train", index, SMALL, layout="lot")
            if d["start_draw"] == "entry" and len(entry) < 2:
                entry.append((kind, index))
            elif d["start_draw"] == "anywhere" and len(anywhere) < 4:
                anywhere.append((kind, index))
    assert len(entry) == 2 and len(anywhere) == 4
    shots = {}
    for kind, index in entry + anywhere:
        s = generate(kind, "normal", "train", index, SMALL, layout="lot")
        shots[kind, index] = _direct_shot_free(s, CollisionWorld(s, COARSE))
    assert all(shots[c] for c in entry)
    assert sum(not shots[c] for c in anywhere) >= 3
