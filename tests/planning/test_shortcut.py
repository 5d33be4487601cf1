"""paths.shortcut (the core's path_shortcut, which MCTS's planning mode runs on its paths): on real
tree paths of car-park scenes it never raises a path's cost, keeps it valid (fcl, spacing,
curvature, endpoints), reports the cost cost_of gives it, makes the search's paths cheaper
without changing the search's decisions; wider passes first make them cheaper still, and a met
target stops it."""

from dataclasses import replace

import numpy as np
import pytest

from parkzero.collision import CollisionWorld
from parkzero.planning.common import Direction
from parkzero.planning.connection import GoalConnector
from parkzero.planning.mcts import MCTSConfig, UniformEvaluator, plan
from parkzero.planning.paths import check_path, cost_of, shortcut
from parkzero.scenario.generator import generate


def _connector(world, scenario, cfg: MCTSConfig, direction=Direction.FORWARD) -> GoalConnector:
    a = cfg.actions.num_actions
    return GoalConnector(
        world=world,
        vehicle=scenario.vehicle,
        cost=cfg.cost,
        direction=direction,
        connector=cfg.connector,
        drive_gear=np.ones(a),
        steer_rad=np.zeros(a),
        max_words=cfg.max_connect_words,
        max_length_m=cfg.max_connect_length_m,
    )


@pytest.fixture(scope="module")
def tree_paths():
    """Untrained MCTS's first paths (no shortcut) on car-park scenes: each (scenario, world, path,
    its cost)."""
    cfg = MCTSConfig(shortcut_tries=0, time_limit_s=1e6, max_expansions=3000)
    out = []
    for kind, level, index in (("perpendicular", "normal", 1), ("diagonal", "normal", 0),
                               ("parallel", "complex", 2), ("perpendicular", "complex", 3),
                               ("diagonal", "normal", 4), ("diagonal", "complex", 4)):  # fmt: skip
        scenario = generate(kind, level, "val", index, layout="lot")
        world = CollisionWorld(scenario)
        result = plan(scenario, world, cfg, UniformEvaluator(cfg.actions.num_actions))
        if result.found:
            out.append((scenario, world, result.path, result.cost.total))
    assert len(out) == 6
    return out


def test_a_shortcut_path_is_valid_no_costlier_and_costed_as_cost_of(tree_paths):
    cfg = MCTSConfig()
    cheaper = 0
    for scenario, world, path, cost in tree_paths:
        out, new_cost, tries = shortcut(
            path, cost, world, scenario.vehicle, cfg.cost, _connector(world, scenario, cfg), 200, 20
        )
        assert 0 < tries <= 200
        assert new_cost <= cost
        assert new_cost == pytest.approx(cost_of(out, world, scenario.vehicle, cfg.cost).total,
                                         rel=0, abs=1e-9)  # fmt: skip
        check = check_path(out, world, scenario.vehicle, path[0, :3], path[-1, :3])
        assert check.ok, check.problems
        np.testing.assert_array_equal(out[0, :3], path[0, :3])
        np.testing.assert_array_equal(out[-1, :3], path[-1, :3])
        if new_cost < cost:
            cheaper += 1
            assert len(out) != len(path) or not np.array_equal(out, path)
        else:
            np.testing.assert_array_equal(out, path)
    assert cheaper >= 1  # tree paths weave: some stretch of one has a cheaper word


def test_no_words_leave_the_path_as_it_is(tree_paths):
    cfg = MCTSConfig()
    scenario, world, path, cost = tree_paths[0]
    out, new_cost, tries = shortcut(
        path, cost, world, scenario.vehicle, cfg.cost, _connector(world, scenario, cfg), 0, 20
    )
    assert tries == 0 and new_cost == cost
    np.testing.assert_array_equal(out, path)


def test_bad_arguments_are_refused_by_name(tree_paths):
    cfg = MCTSConfig()
    scenario, world, path, cost = tree_paths[0]
    conn = _connector(world, scenario, cfg)
    backwards = _connector(world, scenario, cfg, Direction.FROM_GOAL)
    with pytest.raises(ValueError, match="searching forwards"):
        shortcut(path, cost, world, scenario.vehicle, cfg.cost, backwards, 10, 20)
    with pytest.raises(ValueError, match=r"path must be \[K, 4\]"):
        shortcut(path[:, :3], cost, world, scenario.vehicle, cfg.cost, conn, 10, 20)
    with pytest.raises(ValueError, match="max_tries|shortcut_tries"):
        shortcut(path, cost, world, scenario.vehicle, cfg.cost, conn, -1, 20)
    with pytest.raises(ValueError, match="anchor_every"):
        shortcut(path, cost, world, scenario.vehicle, cfg.cost, conn, 10, 0)
    bad = path.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        shortcut(bad, cost, world, scenario.vehicle, cfg.cost, conn, 10, 20)
    with pytest.raises(ValueError, match="mcts.shortcut_tries"):
        MCTSConfig(shortcut_tries=-1)
    with pytest.raises(ValueError, match="mcts.shortcut_anchor_m"):
        MCTSConfig(shortcut_anchor_m=0.0)
    for scales in [(0.9,), (), (2.0, float("nan"))]:
        with pytest.raises(ValueError, match="radius_scales"):
            shortcut(path, cost, world, scenario.vehicle, cfg.cost, conn, 10, 20, scales)
        with pytest.raises(ValueError, match="mcts.shortcut_radius_scales"):
            MCTSConfig(shortcut_radius_scales=scales)
    with pytest.raises(ValueError, match="mcts.shortcut_radius_scales"):
        MCTSConfig(shortcut_radius_scales=(True,))


def test_wider_passes_first_make_the_paths_cheaper_than_tight_words_alone(tree_paths):
    # A word at the car's tightest radius steers by its full lock at every junction of its
    # arcs; passes at 2 and 1.5 times the radius, then the tight one, steer less where there is
    # room. Each result is a valid path no costlier than its input, with no arc tighter than
    # the car turns (check_path's curvature).
    cfg = MCTSConfig()
    tight, wide = [], []
    for scenario, world, path, cost in tree_paths:
        conn = _connector(world, scenario, cfg)
        for scales, out in (((1.0,), tight), ((2.0, 1.5, 1.0), wide)):
            smoothed, new_cost, tries = shortcut(
                path, cost, world, scenario.vehicle, cfg.cost, conn, 5000, 20, scales
            )
            assert 0 < tries <= 5000 and new_cost <= cost
            check = check_path(smoothed, world, scenario.vehicle, path[0, :3], path[-1, :3])
            assert check.ok, check.problems
            out.append(new_cost)
    assert sum(wide) < sum(tight)
    assert sum(w < t - 1e-9 for w, t in zip(wide, tight, strict=True)) >= len(tight) // 2


def test_a_met_target_cost_stops_the_smoothing(tree_paths):
    # The passes go as without a target until the path costs at most the target, then stop:
    # a target between the input's cost and the full smoothing's is met, with fewer words.
    cfg = MCTSConfig()
    fewer = 0
    for scenario, world, path, cost in tree_paths:
        conn = _connector(world, scenario, cfg)
        args = (world, scenario.vehicle, cfg.cost, conn, 5000, 20, (2.0, 1.0))
        _, full_cost, full_tries = shortcut(path, cost, *args)
        if not full_cost < cost - 1.0:
            continue
        target = cost - 0.3 * (cost - full_cost)
        out, met_cost, tries = shortcut(path, cost, *args, target_cost=target)
        assert full_cost <= met_cost <= target
        assert tries <= full_tries
        fewer += tries < full_tries
    assert fewer >= 2


def test_the_search_shortcuts_its_paths_and_decides_as_without(tree_paths):
    # Same search with and without the shortcut: the same iterations to its first path (the
    # tree values its own path), a valid path, and one no costlier.
    base = MCTSConfig(shortcut_tries=0, time_limit_s=1e6, max_expansions=3000)
    cheaper = 0
    for scenario, world, _, _ in tree_paths:
        ev = UniformEvaluator(base.actions.num_actions)
        without = plan(scenario, world, base, ev)
        with_ = plan(scenario, world, replace(base, shortcut_tries=100), ev)
        assert with_.expansions == without.expansions
        assert with_.cost.total <= without.cost.total
        cheaper += with_.cost.total < without.cost.total
        check = check_path(with_.path, world, scenario.vehicle, scenario.start.as_array(),
                           scenario.goal.as_array())  # fmt: skip
        assert check.ok, check.problems
    assert cheaper >= 1
