"""The one evaluation protocol: Hybrid A*, then MCTS to (1 + epsilon) of its cost, one row each."""

import numpy as np
import pytest

from parkzero.collision import CollisionWorld
from parkzero.composition.planners import SharedSettings, planner_config
from parkzero.composition.protocol import (
    NO_PATH_LIMIT,
    best_reference,
    quality_target,
    result_row,
    run_reference,
    run_to_quality,
    to_quality,
)
from parkzero.errors import ConfigError
from parkzero.planning.common import Direction, PlanResult
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import MCTSConfig, UniformEvaluator
from parkzero.scenario.generator import generate_spec
from parkzero.scenario.sets import round_robin

SPEC = round_robin(["perpendicular"], ["normal"], "val", 1)[0]


@pytest.fixture(scope="module")
def scene():
    scenario = generate_spec(SPEC)
    return scenario, CollisionWorld(scenario)


def test_the_target_is_epsilon_above_a_found_reference_only():
    assert quality_target({"found": True, "cost": 20.0}, 0.05) == pytest.approx(21.0)
    assert quality_target({"found": False, "cost": 20.0}, 0.05) is None
    assert quality_target(None, 0.05) is None
    cfg = MCTSConfig()
    assert to_quality(cfg, None) is cfg
    run = to_quality(cfg, 21.0)
    assert run.target_cost == 21.0 and run.num_paths == NO_PATH_LIMIT


def test_mcts_runs_to_the_reference_quality_and_rows_say_when(scene):
    scenario, world = scene
    ha = run_reference(SPEC, scenario, world, HybridAStarConfig(direction=Direction.FROM_GOAL))
    assert ha.row["found"] and ha.row["key"] == scenario.name == SPEC.key
    assert ha.row["time_to_quality_s"] is None and ha.row["target_cost"] is None
    mcts_cfg = MCTSConfig(direction=Direction.FROM_GOAL, max_expansions=3000, time_limit_s=30.0)
    mcts = run_to_quality(SPEC, scenario, world, mcts_cfg, UniformEvaluator(14), ha.row, 0.05)
    assert mcts.row["target_cost"] == pytest.approx(ha.row["cost"] * 1.05)
    if mcts.row["time_to_quality_s"] is not None:
        # It stopped at the quality: the path it reports meets it, found when it did.
        assert mcts.result.stop_reason == "target_cost"
        assert mcts.row["cost"] <= mcts.row["target_cost"] + 1e-9
        assert mcts.row["time_to_quality_s"] <= mcts.row["planning_time_s"]
    else:
        assert mcts.result.stop_reason != "target_cost"
    # The first path is the first of the improvements, and the reported one no dearer.
    for run in (ha, mcts) if mcts.row["found"] else (ha,):
        assert run.row["first_cost"] == run.result.improvements[0][1] >= run.row["cost"] - 1e-9
    assert set(ha.row) == set(mcts.row)


def test_a_path_that_fails_the_independent_check_is_not_found(scene):
    scenario, world = scene
    bad = np.array([[0.0, 0.0, 0.0, 1], [5.0, 0.0, 0.0, 1]])  # 5 m jumps, far from the start
    result = PlanResult(True, "mcts", 0.1, 3, bad, improvements=((0.05, 1.0, 2),))
    row = result_row(SPEC, scenario, world, "mcts", MCTSConfig(), result, target=2.0)
    assert row["found"] is False and row["path_ok"] is False and row["path_problems"]
    assert row["time_to_quality_s"] is None and row["first_cost"] is None


def test_the_target_comes_from_the_best_path_either_baseline_found():
    paper = {"planner": "hybrid_astar", "found": True, "cost": 30.0}
    tuned = {"planner": "hybrid_astar_tuned", "found": True, "cost": 25.0}
    missed = {"planner": "hybrid_astar", "found": False, "cost": None}
    assert best_reference([paper, tuned]) is tuned
    assert best_reference([missed, tuned]) is tuned
    assert best_reference([paper, {**tuned, "cost": 30.0}]) is paper  # ties: the first
    assert best_reference([missed]) is None and best_reference([]) is None


def test_only_the_tuned_baseline_sets_its_own_cells():
    shared = SharedSettings()
    tuned = planner_config(
        {"name": "hybrid_astar_tuned", "discretisation": {"xy_m": 0.5, "yaw_rad": 0.0873}},
        shared,
        "hybrid_astar_tuned",
    )
    assert tuned.discretisation.xy_m == 0.5 and tuned.actions == shared.actions
    with pytest.raises(ConfigError, match="hybrid_astar.discretisation"):
        planner_config(
            {"name": "hybrid_astar", "discretisation": {"xy_m": 0.5}}, shared, "hybrid_astar"
        )
    with pytest.raises(ConfigError, match="hybrid_astar_tuned.actions"):
        planner_config(
            {"name": "hybrid_astar_tuned", "actions": {"num_steer": 5}},
            shared,
            "hybrid_astar_tuned",
        )
