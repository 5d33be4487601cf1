"""What actors do, as pure functions: self-play episodes, reference planning, evaluation.

No Ray here, so the logic is testable in one process; `actors.py` wraps these in Ray actors.
Reference planning and evaluation are the benchmark's protocol (composition.protocol).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from parkzero.collision import CollisionConfig, CollisionWorld
from parkzero.composition.protocol import run_reference, run_to_quality
from parkzero.learning.episodes import Demonstrator, run_episodes
from parkzero.learning.features import FeatureConfig
from parkzero.learning.net import NetConfig
from parkzero.learning.samples import SampleConfig, SampleSet
from parkzero.planning import hybrid_astar
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import Evaluator, MCTSConfig
from parkzero.scenario import Level, ParkingKind, Scenario, SceneLayout
from parkzero.scenario.generator import GeneratorConfig, generate_spec
from parkzero.scenario.sets import ScenarioSpec, random_round_robin


def cell_key(layout: str | SceneLayout, level: str | Level) -> str:
    """The curriculum's name of a (layout, level) cell, e.g. ``lot-extreme``."""
    return f"{SceneLayout(layout).value}-{Level(level).value}"


def selfplay_specs(
    kinds: Iterable[str | ParkingKind],
    levels: Iterable[str | Level],
    count: int,
    rng: np.random.Generator,
    gen: GeneratorConfig,
    layouts: Iterable[str | SceneLayout] = ("aisle",),
) -> list[ScenarioSpec]:
    """count random train-split scenarios, cycling layouts x kinds x levels."""
    return random_round_robin(kinds, levels, "train", count, gen.split_size("train"), rng, layouts)


@dataclass(frozen=True, slots=True)
class TaskContext:
    """Everything a worker needs besides the weights (pickled once into each actor)."""

    generator: GeneratorConfig
    collision: CollisionConfig
    selfplay_mcts: MCTSConfig  # mode TRAINING
    eval_mcts: MCTSConfig  # mode PLANNING, the evaluation's time limit
    # The evaluation's baselines by planner name (hybrid_astar, hybrid_astar_tuned), each with
    # the evaluation's time limit; MCTS's target is the best path they found.
    baselines: tuple[tuple[str, HybridAStarConfig], ...]
    samples: SampleConfig
    features: FeatureConfig
    net: NetConfig
    # The tuned Hybrid A* whose path completes a self-play search that found none
    # (samples.demonstrations); None: no demonstrations.
    demonstrator: HybridAStarConfig | None = None
    # The unweighted one, shown where the best path so far backs down
    # (samples.forward_demonstration_above); None: never.
    forward_demonstrator: HybridAStarConfig | None = None

    # Self-play's MCTS by layout where it differs from selfplay_mcts (a layout's own budget).
    selfplay_by_layout: tuple[tuple[str, MCTSConfig], ...] = ()

    def selfplay_for(self, layout: str) -> MCTSConfig:
        return dict(self.selfplay_by_layout).get(layout, self.selfplay_mcts)

    def baseline(self, name: str) -> HybridAStarConfig:
        for known, cfg in self.baselines:
            if known == name:
                return cfg
        raise ValueError(
            f"no baseline {name!r} in this run; it has {[n for n, _ in self.baselines]}"
        )


def build_case(spec: ScenarioSpec, ctx: TaskContext) -> tuple[Scenario, CollisionWorld]:
    """A scenario and its collision world, built as a benchmark case builds them."""
    scenario = generate_spec(spec, ctx.generator)
    return scenario, CollisionWorld(scenario, ctx.collision)


class WorldCache:
    """Self-play's collision worlds are built once per scenario and reused across tasks."""

    def __init__(self, ctx: TaskContext, max_items: int = 64) -> None:
        self.ctx, self.max_items = ctx, max_items
        self._items: dict[str, tuple[Scenario, CollisionWorld]] = {}

    def get(self, spec: ScenarioSpec) -> tuple[Scenario, CollisionWorld]:
        hit = self._items.get(spec.key)
        if hit is None:
            hit = build_case(spec, self.ctx)
            if len(self._items) >= self.max_items:
                self._items.pop(next(iter(self._items)))
            self._items[spec.key] = hit
        return hit


def _planner(cfg: HybridAStarConfig | None) -> Demonstrator | None:
    """A demonstrator's plan function (None: no such demonstrator)."""
    return None if cfg is None else (lambda sc, w: hybrid_astar.plan(sc, w, cfg))


def play(
    specs: list[ScenarioSpec],
    evaluator: Evaluator,
    ctx: TaskContext,
    worlds: WorldCache,
    rng: np.random.Generator,
    weights_version: int,
) -> tuple[SampleSet | None, dict]:
    """Training-mode MCTS on the specs in lockstep; returns (SampleSet or None, stats dict)."""
    pairs = [worlds.get(s) for s in specs]
    by_name = {sc.name: w for sc, w in pairs}
    t0 = time.perf_counter()
    results = run_episodes(
        [sc for sc, _ in pairs],
        evaluator,
        [ctx.selfplay_for(s.layout) for s in specs],
        ctx.samples,
        rng,
        weights_version=weights_version,
        world_factory=lambda sc: by_name[sc.name],
        demonstrator=_planner(ctx.demonstrator),
        forward_demonstrator=_planner(ctx.forward_demonstrator),
    )
    elapsed = time.perf_counter() - t0
    sets = [r.samples for r in results if len(r.samples)]
    samples = SampleSet.concat(sets) if sets else None
    # One line per episode, with its (layout, level) cell: what the curriculum's path rates and
    # the self-play budget check (scripts/selfplay_cells.py) read.
    per_episode = [
        {
            "cell": cell_key(spec.layout, spec.level),
            "kind": spec.kind,
            "found": bool(r.found),
            "good": r.num_good,
            "bad": r.num_bad,
            "samples": len(r.samples),
            "expansions": r.expansions,
            "stop_reason": r.stop_reason,
        }
        for spec, r in zip(specs, results, strict=True)
    ]
    stats = {
        "episodes": len(results),
        "episodes_with_path": sum(r.found for r in results),
        "paths": sum(r.num_paths for r in results),
        "demonstrated": sum(r.demonstrated for r in results),
        "forward_demonstrated": sum(r.forward_demonstrated for r in results),
        "expansions": sum(r.expansions for r in results),
        "samples": 0 if samples is None else len(samples),
        "search_s": elapsed,
        "weights_version": weights_version,
        "per_episode": per_episode,
    }
    return samples, stats


def reference(spec: ScenarioSpec, ctx: TaskContext, baseline: str = "hybrid_astar_tuned") -> dict:
    """One Hybrid A* baseline on one evaluation scenario (cached by the driver for the whole
    run): its row."""
    scenario, world = build_case(spec, ctx)
    return run_reference(spec, scenario, world, ctx.baseline(baseline), baseline).row


def evaluate(
    spec: ScenarioSpec,
    reference_row: dict | None,
    new_evaluator: Callable[[], Evaluator],
    ctx: TaskContext,
    epsilon: float,
    keep_path: bool = False,
) -> dict:
    """MCTS in planning mode until it meets the reference's quality (the best baseline path, or
    its time limit): its row, with the path and some visited poses for a figure if keep_path.

    Every call plans from nothing, as a benchmark case does: a world built for it, and an
    evaluator from new_evaluator() whose caches (a scene's feature raster, its route grids)
    start empty, so building them counts in the planning time; an evaluation round that reused
    the last round's would time a warm search that no real plan gets."""
    scenario, world = build_case(spec, ctx)
    evaluator = new_evaluator()
    run = run_to_quality(spec, scenario, world, ctx.eval_mcts, evaluator, reference_row, epsilon)
    row = run.row
    if keep_path and row["found"]:
        visited = run.result.visited_poses
        row["path"] = run.result.path.tolist()
        row["visited"] = visited[:: max(1, len(visited) // 1500)].tolist()
    return row
