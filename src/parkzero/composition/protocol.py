"""The one evaluation protocol: the Hybrid A* baselines first (the paper's and/or the tuned one),
then MCTS until its path meets their quality, i.e. C_path <= (1 + epsilon) x the best path either
found on the same scenario (docs/design.md), and the fields of the row each run reports. The
benchmark, the in-training evaluation and the profiling scripts all run it through here; what
their tables make of the rows is composition.statistics.

Every row carries a censored time, `censored_time_s`: the planner's time where it succeeded
(MCTS: its time to the quality, or to its first path where no baseline found one), its time limit
where it did not. Medians of it cannot look better by dropping failures.

Every returned path is re-checked on its own (`paths.check_path`: endpoints, spacing, gear,
curvature, fcl collisions); one that fails counts as not found.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from parkzero.collision import CollisionWorld
from parkzero.planning import hybrid_astar
from parkzero.planning.common import PlanResult
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import Evaluator, MCTSConfig
from parkzero.planning.mcts import plan as mcts_plan
from parkzero.planning.paths import check_path
from parkzero.scenario import Scenario
from parkzero.scenario.sets import ScenarioSpec

# With a target cost MCTS stops when its best path meets it, not after a number of paths.
NO_PATH_LIMIT = 10**6


def quality_target(reference: Mapping | None, epsilon: float) -> float | None:
    """The cost MCTS must reach: (1 + epsilon) x the reference's, if Hybrid A* found a path."""
    if not reference or not reference.get("found") or reference.get("cost") is None:
        return None
    return float(reference["cost"]) * (1 + epsilon)


def best_reference(rows: list[Mapping]) -> Mapping | None:
    """Of the baselines' rows on one scenario, the one with the cheapest valid path (the first of
    equal ones), None when none found one: MCTS's quality comes from the best path either found."""
    found = [r for r in rows if r.get("found") and r.get("cost") is not None]
    return min(found, key=lambda r: float(r["cost"])) if found else None


def to_quality(cfg: MCTSConfig, target: float | None) -> MCTSConfig:
    """MCTS that runs until its path costs at most target (or a limit); unchanged without one."""
    return cfg if target is None else replace(cfg, target_cost=target, num_paths=NO_PATH_LIMIT)


def result_row(
    spec: ScenarioSpec,
    scenario: Scenario,
    world: CollisionWorld,
    planner: str,
    cfg: HybridAStarConfig | MCTSConfig,
    result: PlanResult,
    target: float | None = None,
) -> dict:
    """The fields every run reports; `found` only for a path that passes the independent check,
    time_to_quality_s when it met the target."""
    check = (
        check_path(
            result.path,
            world,
            scenario.vehicle,
            scenario.start.as_array(),
            scenario.goal.as_array(),
        )
        if result.found
        else None
    )
    found = bool(result.found and check is not None and check.ok)
    time_to_quality = result.time_to_cost(target) if (found and target is not None) else None
    if target is not None:
        done_s = time_to_quality
    else:
        done_s = (result.time_to_first_s or result.planning_time_s) if found else None
    return {
        "key": spec.key,
        "scenario": scenario.name,
        "layout": spec.layout,
        "kind": spec.kind,
        "level": spec.level,
        "split": spec.split,
        "index": spec.index,
        "planner": planner,
        "discretisation": cfg.discretisation.label,
        "found": found,
        "path_ok": None if check is None else check.ok,
        "path_problems": [] if check is None else list(check.problems),
        "planning_time_s": result.planning_time_s,
        "time_to_first_s": result.time_to_first_s,
        # C_path of the first path found (MCTS's after its shortcut): with cost, how far the
        # search refined it, and with target_cost, how far the first path was from the quality
        "first_cost": result.improvements[0][1] if (found and result.improvements) else None,
        "target_cost": target,
        "time_to_quality_s": time_to_quality,
        # MCTS iterations (Hybrid A* expansions) done when the path met the target
        "expansions_to_quality": result.expansions_to_cost(target)
        if (time_to_quality is not None and target is not None)
        else None,
        "time_limit_s": cfg.time_limit_s,
        "target_from": None,  # MCTS: the baseline whose path set the target
        "censored_time_s": cfg.time_limit_s if done_s is None else min(done_s, cfg.time_limit_s),
        "cost": None if result.cost is None else result.cost.total,
        "length_m": result.length_m,
        "gear_changes": result.gear_changes,
        # metres driven in reverse: how a path approaches a spot (a whole aisle backwards or not)
        "reverse_length_m": None if result.cost is None else result.cost.reverse_length_m,
        "expansions": result.expansions,
        "stop_reason": result.stop_reason,
    }


@dataclass(frozen=True, slots=True)
class Run:
    """One planner on one scenario: what it returned and its row."""

    result: PlanResult
    row: dict


def plan_reference(scenario: Scenario, world: CollisionWorld, cfg: HybridAStarConfig) -> PlanResult:
    """1) Hybrid A*: its path (if valid) sets the quality MCTS must meet."""
    return hybrid_astar.plan(scenario, world, cfg)


def plan_to_quality(
    scenario: Scenario,
    world: CollisionWorld,
    cfg: MCTSConfig,
    evaluator: Evaluator,
    target: float | None,
) -> PlanResult:
    """2) MCTS until its best path costs at most target (its own stop rule without one), its
    random generator seeded by cfg.seed."""
    run_cfg = to_quality(cfg, target)
    return mcts_plan(scenario, world, run_cfg, evaluator, np.random.default_rng(run_cfg.seed))


def run_reference(
    spec: ScenarioSpec,
    scenario: Scenario,
    world: CollisionWorld,
    cfg: HybridAStarConfig,
    name: str = "hybrid_astar",
) -> Run:
    """plan_reference and its row (planner `name`: hybrid_astar or hybrid_astar_tuned)."""
    result = plan_reference(scenario, world, cfg)
    return Run(result, result_row(spec, scenario, world, name, cfg, result))


def run_to_quality(
    spec: ScenarioSpec,
    scenario: Scenario,
    world: CollisionWorld,
    cfg: MCTSConfig,
    evaluator: Evaluator,
    reference: Mapping | None,
    epsilon: float,
) -> Run:
    """plan_to_quality with the reference row's target, and its row (which says whose path set
    the target, `target_from`)."""
    target = quality_target(reference, epsilon)
    result = plan_to_quality(scenario, world, cfg, evaluator, target)
    row = result_row(spec, scenario, world, "mcts", cfg, result, target)
    row["target_from"] = None if target is None or reference is None else reference["planner"]
    return Run(result, row)


__all__ = [
    "NO_PATH_LIMIT",
    "Run",
    "best_reference",
    "plan_reference",
    "plan_to_quality",
    "quality_target",
    "result_row",
    "run_reference",
    "run_to_quality",
    "to_quality",
]
