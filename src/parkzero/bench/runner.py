"""Run planners over generated scenarios and collect one row per (scenario, planner, discretisation).

MCTS is timed until its path first meets Hybrid A*'s quality on the same scenario: C_path at most
(1 + epsilon) times Hybrid A*'s (DESIGN.md), so Hybrid A* runs first and sets MCTS's target cost.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from parkzero.collision import CollisionConfig, CollisionWorld
from parkzero.planning.common import Discretisation
from parkzero.planning.paths import check_path
from parkzero.scenario import Scenario
from parkzero.scenario.generator import GeneratorConfig, generate


@dataclass(frozen=True, slots=True)
class BenchCase:
    kind: str
    level: str
    split: str
    index: int


def cases(kinds, levels, split: str, n: int, start_index: int = 0) -> list[BenchCase]:
    """n scenarios round-robin over kinds x levels, so any prefix is balanced across cells."""
    cells = [(k, lv) for lv in levels for k in kinds]
    return [
        BenchCase(*cells[i % len(cells)], split, start_index + i // len(cells)) for i in range(n)
    ]


@dataclass(frozen=True, slots=True)
class BenchSetup:
    planners: tuple[str, ...]
    hybrid_cfg: object | None
    mcts_cfg: object | None
    collision: CollisionConfig
    generator: GeneratorConfig
    discretisations: tuple[Discretisation, ...]
    epsilon: float
    checkpoint: str | None
    keep_paths: int = 0  # keep paths (and visited poses) of the first few cases for figures


_EVALUATOR = None


def _evaluator(setup: BenchSetup):
    global _EVALUATOR
    if _EVALUATOR is None:
        from parkzero.cli.factory import make_evaluator

        _EVALUATOR = make_evaluator(setup.checkpoint, setup.mcts_cfg.actions.num_actions)[0]
    return _EVALUATOR


def _row(
    case: BenchCase, scenario: Scenario, planner: str, disc: Discretisation, result, world
) -> dict:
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
    return {
        "scenario": scenario.name,
        "kind": case.kind,
        "level": case.level,
        "index": case.index,
        "planner": planner,
        "discretisation": disc.label,
        "found": bool(result.found and check.ok),
        "path_ok": None if check is None else check.ok,
        "path_problems": [] if check is None else list(check.problems),
        "planning_time_s": result.planning_time_s,
        "time_to_first_s": result.time_to_first_s,
        "time_to_quality_s": None,
        "cost": None if result.cost is None else result.cost.total,
        "length_m": result.length_m,
        "gear_changes": result.gear_changes,
        "expansions": result.expansions,
        "stop_reason": result.stop_reason,
    }


def run_case(
    setup: BenchSetup, case: BenchCase, keep: bool = False
) -> tuple[list[dict], dict | None]:
    """All planners and discretisations on one scenario; returns rows and (optionally) paths."""
    from parkzero.planning import hybrid_astar
    from parkzero.planning.mcts import plan as mcts_plan

    scenario = generate(case.kind, case.level, case.split, case.index, setup.generator)
    world = CollisionWorld(scenario, setup.collision)
    rows, kept = [], {"scenario": scenario, "results": {}} if keep else None
    for disc in setup.discretisations:
        reference_cost = None
        if "hybrid_astar" in setup.planners:
            cfg = replace(setup.hybrid_cfg, discretisation=disc)
            result = hybrid_astar.plan(scenario, world, cfg)
            row = _row(case, scenario, "hybrid_astar", disc, result, world)
            rows.append(row)
            if row["found"]:
                reference_cost = row["cost"]
            if kept is not None:
                kept["results"][("hybrid_astar", disc.label)] = result
        if "mcts" in setup.planners:
            cfg = replace(setup.mcts_cfg, discretisation=disc)
            target = None if reference_cost is None else reference_cost * (1 + setup.epsilon)
            if target is not None:
                cfg = replace(cfg, target_cost=target, num_paths=10**6)
            result = mcts_plan(
                scenario, world, cfg, _evaluator(setup), np.random.default_rng(cfg.seed)
            )
            row = _row(case, scenario, "mcts", disc, result, world)
            if target is not None and row["found"]:
                row["time_to_quality_s"] = result.time_to_cost(target)
            rows.append(row)
            if kept is not None:
                kept["results"][("mcts", disc.label)] = result
    return rows, kept


def _init_worker() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover
        pass


def _run_remote(args):
    setup, case = args
    return run_case(setup, case)[0]


def run(
    setup: BenchSetup, all_cases: list[BenchCase], workers: int = 1
) -> Iterator[tuple[int, list[dict], dict | None]]:
    """Yield (case number, rows, kept paths) as cases finish; the first keep_paths run in-process."""
    for i, case in enumerate(all_cases[: setup.keep_paths]):
        rows, kept = run_case(setup, case, keep=True)
        yield i, rows, kept
    rest = list(enumerate(all_cases))[setup.keep_paths :]
    if workers <= 1:
        for i, case in rest:
            yield i, run_case(setup, case)[0], None
        return
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker) as pool:
        for (i, _), rows in zip(
            rest, pool.map(_run_remote, [(setup, c) for _, c in rest]), strict=True
        ):
            yield i, rows, None


__all__ = ["BenchCase", "BenchSetup", "cases", "run", "run_case"]
