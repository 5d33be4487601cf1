"""What actors do, as pure functions: self-play episodes, reference planning, evaluation.

No Ray here, so the logic is testable in one process; `actors.py` wraps these in Ray actors.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from parkzero.collision import CollisionConfig, CollisionWorld
from parkzero.planning.paths import check_path
from parkzero.scenario.generator import GeneratorConfig, generate


def _valid(result, scenario, world) -> bool:
    """Found, and passes the independent path check (a path that fails it counts as not found)."""
    return (
        bool(result.found)
        and check_path(
            result.path,
            world,
            scenario.vehicle,
            scenario.start.as_array(),
            scenario.goal.as_array(),
        ).ok
    )


@dataclass(frozen=True, slots=True)
class ScenarioSpec:
    kind: str
    level: str
    split: str
    index: int

    @property
    def key(self) -> str:
        return f"{self.kind}-{self.level}-{self.split}-{self.index:06d}"


def selfplay_specs(
    kinds, levels, count: int, rng: np.random.Generator, gen: GeneratorConfig
) -> list[ScenarioSpec]:
    """count random train-split scenarios, cycling kinds x levels."""
    size = gen.split_size("train")
    cells = [(k, lv) for lv in levels for k in kinds]
    start = int(rng.integers(len(cells)))
    return [
        ScenarioSpec(*cells[(start + i) % len(cells)], "train", int(rng.integers(size)))
        for i in range(count)
    ]


def eval_specs(kinds, levels, split: str, n: int, start_index: int = 0) -> list[ScenarioSpec]:
    """The fixed evaluation subset: the benchmark's round-robin over kinds x levels."""
    from parkzero.bench.runner import cases

    return [
        ScenarioSpec(c.kind, c.level, c.split, c.index)
        for c in cases(kinds, levels, split, n, start_index)
    ]


@dataclass(frozen=True, slots=True)
class TaskContext:
    """Everything a worker needs besides the weights (pickled once into each actor)."""

    generator: GeneratorConfig
    collision: CollisionConfig
    selfplay_mcts: object  # MCTSConfig, mode TRAINING
    eval_mcts: object  # MCTSConfig, mode PLANNING
    hybrid: object  # HybridAStarConfig
    samples: object  # SampleConfig
    features: object  # FeatureConfig
    net: object  # NetConfig


class WorldCache:
    """Collision worlds are built once per scenario and reused across tasks."""

    def __init__(self, ctx: TaskContext, max_items: int = 64) -> None:
        self.ctx, self.max_items = ctx, max_items
        self._items: dict[str, tuple] = {}

    def get(self, spec: ScenarioSpec):
        hit = self._items.get(spec.key)
        if hit is None:
            scenario = generate(spec.kind, spec.level, spec.split, spec.index, self.ctx.generator)
            hit = (scenario, CollisionWorld(scenario, self.ctx.collision))
            if len(self._items) >= self.max_items:
                self._items.pop(next(iter(self._items)))
            self._items[spec.key] = hit
        return hit


def play(
    specs: list[ScenarioSpec],
    evaluator,
    ctx: TaskContext,
    worlds: WorldCache,
    rng: np.random.Generator,
    weights_version: int,
):
    """Training-mode MCTS on the specs in lockstep; returns (SampleSet or None, stats dict)."""
    from parkzero.learning.episodes import run_episodes
    from parkzero.learning.samples import SampleSet

    pairs = [worlds.get(s) for s in specs]
    by_name = {sc.name: w for sc, w in pairs}
    t0 = time.perf_counter()
    results = run_episodes(
        [sc for sc, _ in pairs],
        evaluator,
        ctx.selfplay_mcts,
        ctx.samples,
        rng,
        weights_version=weights_version,
        world_factory=lambda sc: by_name[sc.name],
    )
    elapsed = time.perf_counter() - t0
    sets = [r.samples for r in results if len(r.samples)]
    samples = SampleSet.concat(sets) if sets else None
    stats = {
        "episodes": len(results),
        "episodes_with_path": sum(r.found for r in results),
        "paths": sum(r.num_paths for r in results),
        "expansions": sum(r.expansions for r in results),
        "samples": 0 if samples is None else len(samples),
        "search_s": elapsed,
        "weights_version": weights_version,
    }
    return samples, stats


def reference(
    spec: ScenarioSpec, ctx: TaskContext, worlds: WorldCache, time_limit_s: float
) -> dict:
    """Hybrid A* on one evaluation scenario (cached by the driver for the whole run)."""
    from parkzero.planning import hybrid_astar

    scenario, world = worlds.get(spec)
    result = hybrid_astar.plan(scenario, world, replace(ctx.hybrid, time_limit_s=time_limit_s))
    ok = _valid(result, scenario, world)
    return {
        "key": spec.key,
        "scenario": scenario.name,
        "kind": spec.kind,
        "level": spec.level,
        "found": bool(ok),
        "planning_time_s": result.planning_time_s,
        "cost": None if result.cost is None else result.cost.total,
        "expansions": result.expansions,
    }


def evaluate(
    spec: ScenarioSpec,
    reference_row: dict,
    evaluator,
    ctx: TaskContext,
    worlds: WorldCache,
    epsilon: float,
    time_limit_s: float,
    keep_path: bool = False,
) -> dict:
    """MCTS in planning mode until it meets Hybrid A*'s quality (or its time limit)."""
    from parkzero.planning.mcts import plan as mcts_plan

    scenario, world = worlds.get(spec)
    cfg = replace(ctx.eval_mcts, time_limit_s=time_limit_s)
    target = None
    if reference_row.get("found"):
        target = reference_row["cost"] * (1 + epsilon)
        cfg = replace(cfg, target_cost=target, num_paths=10**6)
    result = mcts_plan(scenario, world, cfg, evaluator, np.random.default_rng(cfg.seed))
    ok = _valid(result, scenario, world)
    row = {
        "key": spec.key,
        "found": bool(ok),
        "planning_time_s": result.planning_time_s,
        "time_to_first_s": result.time_to_first_s,
        "time_to_quality_s": result.time_to_cost(target) if (ok and target is not None) else None,
        "cost": None if result.cost is None else result.cost.total,
        "expansions": result.expansions,
    }
    if keep_path and ok:
        row["path"] = result.path.tolist()
        row["visited"] = result.visited_poses[:: max(1, len(result.visited_poses) // 1500)].tolist()
    return row


def eval_metrics(refs: dict[str, dict], rows: list[dict], time_limit_s: float) -> dict[str, float]:
    """Fig. 5a numbers. A scenario where MCTS never met the quality counts at its time limit (a
    censored time), so the median cannot look better by dropping failures."""
    times, ratios, cost_ratios, ha_times = [], [], [], []
    met = 0
    for row in rows:
        ref = refs[row["key"]]
        t = (
            row["time_to_quality_s"]
            if row["time_to_quality_s"] is not None
            else (row["planning_time_s"] if (row["found"] and not ref["found"]) else time_limit_s)
        )
        times.append(t)
        if ref["found"]:
            ha_times.append(ref["planning_time_s"])
            ratios.append(t / ref["planning_time_s"])
            if row["found"] and row["cost"] is not None:
                cost_ratios.append(row["cost"] / ref["cost"])
        met += row["time_to_quality_s"] is not None
    out = {
        "eval/mcts_time_median_s": float(np.median(times)),
        "eval/mcts_time_p10_s": float(np.percentile(times, 10)),
        "eval/mcts_time_p90_s": float(np.percentile(times, 90)),
        "eval/mcts_success_rate": float(np.mean([r["found"] for r in rows])),
        "eval/mcts_quality_rate": met / len(rows),
        "eval/hybrid_time_median_s": float(np.median(ha_times)) if ha_times else None,
        "eval/hybrid_success_rate": float(np.mean([refs[r["key"]]["found"] for r in rows])),
        "eval/time_ratio_median": float(np.median(ratios)) if ratios else None,
        "eval/cost_ratio_mean": float(np.mean(cost_ratios)) if cost_ratios else None,
    }
    if ha_times:
        out["eval/ratio_of_medians"] = (
            out["eval/mcts_time_median_s"] / out["eval/hybrid_time_median_s"]
        )
    return out
