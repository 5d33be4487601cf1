"""Procedural scenario generator: validity, determinism, disjoint splits, monotone levels."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenario_helpers import KINDS, LEVELS, SMALL, car_corners, inside_bounds, wrap
from shapely.geometry import Polygon, box

from parkzero.scenario import Level, ObstacleKind, ParkingKind, dumps, load, loads, save
from parkzero.scenario.generator import (
    EXTRA_OBSTACLES,
    SPLIT_FRACTIONS,
    SPLITS,
    GeneratorConfig,
    describe,
    generate,
    generate_many,
    iter_split,
    level_ranges,
)
from parkzero.scenario.sets import random_round_robin, round_robin


def _geometry_key(s) -> tuple:
    return (s.start, s.goal, s.bounds, tuple((o.kind, o.polygon) for o in s.obstacles))


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("level", LEVELS)
def test_every_cell_generates_valid_scenarios(kind: str, level: str) -> None:
    for index in range(4):
        s = generate(kind, level, "train", index, SMALL)
        assert s.name == f"{kind}-{level}-train-{index:06d}"
        assert (s.meta.parking_kind, s.meta.level, s.meta.split) == (kind, level, "train")
        assert (s.meta.index, s.meta.seed) == (index, SMALL.seed)
        # the JSON round trip is exact and passes the loader's own validation
        assert loads(dumps(s)) == s
        # independent check: start and goal are free and well inside the bounds
        shapes = [Polygon(o.polygon) for o in s.obstacles]
        assert all(p.is_valid and p.area > 0 for p in shapes)
        for o in s.obstacles:
            assert inside_bounds(np.asarray(o.polygon), s.bounds)
        for pose in (s.start, s.goal):
            corners = car_corners(pose, s.vehicle)
            assert inside_bounds(corners, s.bounds, margin=0.1)
            body = Polygon(corners)
            hits = [i for i, p in enumerate(shapes) if body.intersects(p)]
            assert hits == [], f"{s.name}: footprint overlaps obstacles {hits}"
        # the start is in the aisle, not in the slot row: well away from the goal
        assert s.start_goal_distance_m > 2.0


@pytest.mark.parametrize("kind", KINDS)
def test_poses_follow_the_documented_conventions(kind: str) -> None:
    for index in range(5):
        for level in LEVELS:
            s = generate(kind, level, "train", index, SMALL)
            layout = describe(kind, level, "train", index, SMALL)
            travel = math.pi if layout["mirrored"] else 0.0
            # start heads along the aisle within the level's 10 / 15 / 20 degrees
            max_yaw = math.radians({"normal": 10.0, "complex": 15.0, "extreme": 20.0}[level])
            assert abs(wrap(s.start.yaw_rad - travel)) <= max_yaw + 1e-6
            # ... and its offset along the aisle is measured in the direction of travel
            goal_cx = s.goal.x_m + s.vehicle.centre_offset_m * math.cos(s.goal.yaw_rad)
            start_cx = s.start.x_m + s.vehicle.centre_offset_m * math.cos(s.start.yaw_rad)
            along = (start_cx - goal_cx) * math.cos(travel)
            assert along == pytest.approx(layout["start_offset_m"], abs=1e-3)
            if level == "normal":  # normal starts where the manoeuvre naturally begins
                natural = -along if kind == "diagonal" else along
                assert 2.0 - 1e-3 <= natural <= 10.0 + 1e-3
            goal_yaw = s.goal.yaw_rad
            if kind == "parallel":  # along the curb, the same way as the start
                assert abs(wrap(goal_yaw - travel)) < math.radians(3.0)
            elif kind == "perpendicular":  # backed in: faces the aisle (+y)
                assert abs(wrap(goal_yaw - math.pi / 2)) < 1e-6
                assert s.goal.y_m < s.start.y_m
            else:  # forward in, 45..60 degrees off the travel direction, pointing into the row
                off = abs(wrap(goal_yaw - travel))
                assert math.radians(45.0) - 1e-6 <= off <= math.radians(60.0) + 1e-6
                assert math.sin(goal_yaw) < 0


@pytest.mark.parametrize("layout", ["aisle", "lot"])
def test_same_arguments_give_identical_bytes_and_survive_save_load(tmp_path, layout: str) -> None:
    for kind in KINDS:
        for level in LEVELS:
            a = dumps(generate(kind, level, "test", 2, SMALL, layout=layout))
            again = GeneratorConfig(size_per_cell=20, seed=7)
            b = dumps(generate(kind, level, "test", 2, again, layout=layout))
            assert a == b
            path = tmp_path / f"{kind}-{level}.json"
            save(loads(a), path)
            assert path.read_text(encoding="utf-8") == a
            assert dumps(load(path)) == a


@pytest.mark.parametrize("layout", ["aisle", "lot"])
def test_json_is_on_the_file_grid(layout: str) -> None:
    s = generate("diagonal", "complex", "train", 3, SMALL, layout=layout)
    for o in s.obstacles:
        for x, y in o.polygon:
            assert round(x, 4) == x and round(y, 4) == y
    for pose in (s.start, s.goal):
        assert round(pose.x_m, 4) == pose.x_m and round(pose.y_m, 4) == pose.y_m
        assert abs(round(pose.yaw_rad, 6) - pose.yaw_rad) < 1e-12
        assert -math.pi < pose.yaw_rad <= math.pi


def test_index_split_and_seed_change_the_scenario() -> None:
    base = generate("perpendicular", "normal", "train", 0, SMALL)
    others = [
        generate("perpendicular", "normal", "train", 1, SMALL),
        generate("perpendicular", "normal", "test", 0, SMALL),
        generate("perpendicular", "normal", "val", 0, SMALL),
        generate("perpendicular", "normal", "train", 0, GeneratorConfig(size_per_cell=20, seed=8)),
    ]
    for other in others:
        assert _geometry_key(other) != _geometry_key(base)
        assert other.start != base.start and other.goal != base.goal


def test_splits_are_disjoint_in_names_and_geometry() -> None:
    for kind in KINDS:
        names: dict[str, set] = {}
        geometry: dict[str, set] = {}
        for split in SPLITS:
            scenarios = generate_many(kind, "complex", split, SMALL.split_size(split), SMALL)
            names[split] = {s.name for s in scenarios}
            geometry[split] = {_geometry_key(s) for s in scenarios}
            assert len(geometry[split]) == len(scenarios)  # no repeats inside a split either
        for a, b in (("train", "test"), ("train", "val"), ("test", "val")):
            assert not names[a] & names[b]
            assert not geometry[a] & geometry[b]


def test_split_sizes() -> None:
    assert SPLITS == ("train", "test", "val")
    assert SPLIT_FRACTIONS == {"train": 0.70, "test": 0.15, "val": 0.15}
    cfg = GeneratorConfig()
    assert [cfg.split_size(s) for s in SPLITS] == [700, 150, 150]
    for n in (20, 21, 33, 101):
        c = GeneratorConfig(size_per_cell=n)
        sizes = [c.split_size(s) for s in SPLITS]
        assert sum(sizes) == n and all(x >= 1 for x in sizes)
        assert abs(sizes[0] - 0.7 * n) <= 1


@pytest.mark.parametrize("kind", KINDS)
def test_levels_are_monotone(kind: str) -> None:
    key = "slot_length_m" if kind == "parallel" else "bay_width_m"
    means: dict[str, dict[str, float]] = {}
    for level in LEVELS:
        rows = [describe(kind, level, "train", i, SMALL) for i in range(8)]
        ranges = level_ranges(kind, level)
        for r in rows:  # every draw is inside its level's band
            lo, hi = ranges[key]
            assert lo - 1e-4 <= r[key] <= hi + 1e-4
            lo, hi = ranges["aisle_width_m"]
            assert lo - 1e-4 <= r["aisle_width_m"] <= hi + 1e-4
        means[level] = {k: float(np.mean([r[k] for r in rows])) for k in (key, "aisle_width_m")}
    for k in (key, "aisle_width_m"):
        assert means["normal"][k] > means["complex"][k] > means["extreme"][k]
    # the bands do not overlap, so monotone holds draw by draw, not only on average
    for k in (key, "aisle_width_m"):
        if kind == "diagonal" and k == "aisle_width_m":
            continue  # the diagonal band slides with the bay angle
        bands = [level_ranges(kind, lv)[k] for lv in LEVELS]
        assert bands[0][0] >= bands[1][1] - 1e-9 and bands[1][0] >= bands[2][1] - 1e-9


def test_level_ranges_span_the_documented_extremes() -> None:
    from parkzero.vehicle import VehicleParams

    v = VehicleParams()
    slot = [level_ranges("parallel", lv)["slot_length_m"] for lv in ("normal", "extreme")]
    assert slot[0][1] == pytest.approx(1.25 * v.length_m + 0.5)
    assert slot[1][0] == pytest.approx(v.length_m + 0.6)
    bay = [level_ranges("perpendicular", lv)["bay_width_m"] for lv in ("normal", "extreme")]
    assert bay[0][1] == pytest.approx(v.width_m + 1.2)
    assert bay[1][0] == pytest.approx(v.width_m + 0.4)
    assert level_ranges("parallel", "normal")["aisle_width_m"][1] == pytest.approx(7.0)
    assert level_ranges("parallel", "extreme")["aisle_width_m"][0] == pytest.approx(3.5)


@pytest.mark.parametrize("level", LEVELS)
def test_extra_obstacle_counts_per_level(level: str) -> None:
    expected = {"normal": 3, "complex": 5, "extreme": 8}[level]
    assert EXTRA_OBSTACLES[Level(level)] == expected
    for kind in KINDS:
        for index in range(3):
            s = generate(kind, level, "val", index, SMALL)
            layout = describe(kind, level, "val", index, SMALL)
            assert layout["num_extra_obstacles"] == expected
            assert len(s.obstacles) == layout["num_layout_obstacles"] + expected
            # the layout holds parked neighbours and a curb or wall
            assert layout["num_neighbours"] >= (2 if kind == "parallel" else 1)
            assert len(s.obstacles_of(ObstacleKind.VEHICLE)) >= layout["num_neighbours"]
            assert s.obstacles_of(ObstacleKind.CURB) or s.obstacles_of(ObstacleKind.WALL)


def test_extras_keep_away_from_start_and_goal() -> None:
    for kind in KINDS:
        for index in range(3):
            s = generate(kind, "extreme", "train", index, SMALL)
            layout = describe(kind, "extreme", "train", index, SMALL)
            start = Polygon(car_corners(s.start, s.vehicle))
            goal = Polygon(car_corners(s.goal, s.vehicle))
            for o in s.obstacles[layout["num_layout_obstacles"] :]:
                shape = Polygon(o.polygon)
                assert shape.distance(start) >= 1.0 - 1e-3
                assert shape.distance(goal) >= 0.5 - 1e-3


def test_aisle_between_start_and_goal_is_clear() -> None:
    """No obstacle enters the aisle strip between the start and the goal slot."""
    for kind in KINDS:
        for level in LEVELS:
            for index in range(3):
                s = generate(kind, level, "train", index, SMALL)
                layout = describe(kind, level, "train", index, SMALL)
                lo, hi = layout["aisle_y_min_m"], layout["aisle_y_max_m"]
                assert hi - lo == pytest.approx(layout["aisle_width_m"])
                # the goal is in the row beside the aisle, the start inside the aisle
                assert car_corners(s.goal, s.vehicle)[:, 1].max() <= lo + 1e-6
                start = car_corners(s.start, s.vehicle)
                assert lo < start[:, 1].min() and start[:, 1].max() < hi
                xs = np.concatenate([start[:, 0], car_corners(s.goal, s.vehicle)[:, 0]])
                strip = box(xs.min(), lo + 1e-3, xs.max(), hi - 1e-3)
                for o in s.obstacles:
                    assert not Polygon(o.polygon).intersects(strip), (s.name, o.kind)


def test_iter_split_round_robin() -> None:
    kinds, levels = ["parallel", "diagonal"], ["normal", "extreme"]
    got = list(iter_split("val", SMALL, kinds=kinds, levels=levels))
    assert len(got) == 4 * SMALL.split_size("val")
    # The one round-robin: every kind of a level, then the next level, index 0 of each cell first.
    assert [s.name for s in got[:5]] == [
        "parallel-normal-val-000000",
        "diagonal-normal-val-000000",
        "parallel-extreme-val-000000",
        "diagonal-extreme-val-000000",
        "parallel-normal-val-000001",
    ]
    specs = round_robin(kinds, levels, "val", len(got))
    assert [s.name for s in got] == [spec.key for spec in specs]
    assert len({s.name for s in got}) == len(got)
    assert dumps(got[2]) == dumps(generate("parallel", "extreme", "val", 0, SMALL))


def test_round_robin_prefixes_are_balanced_and_random_round_robin_cycles() -> None:
    kinds, levels = ["parallel", "perpendicular"], ["normal", "complex"]
    specs = round_robin(kinds, levels, "test", 10, 3)
    for k in range(1, len(specs) + 1):  # every prefix is balanced across the four cells
        counts = [
            sum(s.kind == kd and s.level == lv for s in specs[:k]) for kd in kinds for lv in levels
        ]
        assert max(counts) - min(counts) <= 1
    assert all(s.index == 3 + i // 4 and s.split == "test" for i, s in enumerate(specs))
    drawn = random_round_robin(
        ["parallel", "diagonal"], ["normal"], "train", 6, 14, np.random.default_rng(0)
    )
    assert [s.kind for s in drawn[::2]] == [drawn[0].kind] * 3  # alternates from a random cell
    assert {s.kind for s in drawn} == {"parallel", "diagonal"}
    assert all(s.split == "train" and 0 <= s.index < 14 for s in drawn)
    with pytest.raises(ValueError, match="unknown parking kind"):
        round_robin(["angled"], ["normal"], "val", 1)
    with pytest.raises(ValueError, match="unknown split"):
        round_robin(["parallel"], ["normal"], "holdout", 1)


def test_iter_split_defaults_cover_every_cell() -> None:
    stream = iter_split("test", SMALL)
    names = [next(stream).name for _ in range(9)]
    assert names[0] == "parallel-normal-test-000000"
    assert len({n.rsplit("-", 2)[0] for n in names}) == 9


def test_enums_are_accepted() -> None:
    a = generate(ParkingKind.DIAGONAL, Level.NORMAL, "train", 0, SMALL)
    b = generate("diagonal", "normal", "train", 0, SMALL)
    assert dumps(a) == dumps(b)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("triangle", "normal", "train", 0), "triangle"),
        (("parallel", "insane", "train", 0), "insane"),
        (("parallel", "normal", "holdout", 0), "holdout"),
        (("parallel", "normal", "train", -1), "-1"),
        (("parallel", "normal", "test", 3), "3"),  # test holds 3 of 20: indices 0..2
        (("parallel", "normal", "train", 1.5), "1.5"),
    ],
)
@pytest.mark.parametrize("layout", ["aisle", "lot"])
def test_bad_arguments_raise_value_error_naming_the_problem(args, needle: str, layout: str) -> None:
    with pytest.raises(ValueError) as err:
        generate(*args, SMALL, layout=layout)
    assert needle in str(err.value)


@pytest.mark.parametrize("layout", ["aisle", "lot"])
def test_a_config_that_is_not_one_is_named(layout: str) -> None:
    with pytest.raises(ValueError, match="config must be a GeneratorConfig, got dict"):
        generate("parallel", "normal", "train", 0, {"seed": 0}, layout=layout)  # type: ignore[arg-type]


def test_describe_and_many_validate_too() -> None:
    with pytest.raises(ValueError, match="triangle"):
        describe("triangle", "normal", "train", 0, SMALL)
    with pytest.raises(ValueError, match="n must be"):
        generate_many("parallel", "normal", "train", -2, SMALL)
    with pytest.raises(ValueError, match="outside"):
        generate_many("parallel", "normal", "val", 2, SMALL, start_index=2)
    with pytest.raises(ValueError, match="holdout"):
        next(iter_split("holdout", SMALL))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"size_per_cell": 3}, "generator.size_per_cell must be >= 20, got 3"),
        ({"size_per_cell": 50.0}, "generator.size_per_cell must be an integer, got 50.0"),
        ({"seed": -1}, "generator.seed must be >= 0, got -1"),
        ({"seed": True}, "generator.seed must be an integer, got True"),
    ],
)
def test_config_validation(kwargs, message: str) -> None:
    with pytest.raises(ValueError) as err:
        GeneratorConfig(**kwargs)
    assert str(err.value) == message


def test_split_size_rejects_unknown_split() -> None:
    with pytest.raises(ValueError, match="holdout"):
        SMALL.split_size("holdout")
