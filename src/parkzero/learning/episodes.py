"""Self-play episodes (Fig. 1 / Fig. 4, policy improvement): training-mode MCTS on several scenarios in
lockstep with the current evaluator, then FPS samples and labels from each finished tree.

A pure function, so the Ray actors (``distributed/tasks.py``) wrap it and tests run it alone.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from parkzero.collision import CollisionWorld
from parkzero.learning.samples import (
    SampleConfig,
    SampleSet,
    demonstrated_episode_samples,
    episode_samples,
    split_nodes,
)
from parkzero.planning.common import PlanResult
from parkzero.planning.mcts import Evaluator, MCTSConfig, Search, run_lockstep
from parkzero.planning.paths import cost_of
from parkzero.scenario import Scenario


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    """One finished training-mode search: what it found and the samples drawn from its tree."""

    scenario_name: str
    found: bool
    num_paths: int  # candidates (connected nodes) found
    best_cost: float | None
    expansions: int
    tree_size: int
    elapsed_s: float
    stop_reason: str
    num_good: int  # good / bad nodes with a policy target, before FPS
    num_bad: int
    samples: SampleSet
    # the good samples are a demonstration's: no path found, or a costlier one than it
    demonstrated: bool = False
    # ... and that demonstration is the forward demonstrator's (samples.forward_demonstration_above)
    forward_demonstrated: bool = False


Demonstrator = Callable[[Scenario, object], PlanResult]


def _demonstration(
    search: Search,
    sample_cfg: SampleConfig,
    demonstrator: Demonstrator | None,
    forward_demonstrator: Demonstrator | None,
) -> tuple[np.ndarray | None, bool]:
    """The lineage that teaches a finished search instead of its own good nodes (None: its own
    teach it), and whether it is the forward demonstrator's. The demonstrator is asked when the
    search found nothing or could be taught a cheaper path; the forward one after it, when the
    cheapest path so far backs down for most of its length."""
    best = search.best
    cost = None if best is None else float(best.cost)
    if demonstrator is None or not sample_cfg.asks_demonstration(cost):
        return None, False

    def teaches(shown: PlanResult) -> bool:
        # A lineage of one node (a shot straight from the root) has no move to teach.
        return (
            shown.found
            and shown.lineage is not None
            and len(shown.lineage) >= 2
            and sample_cfg.teaches(shown.cost.total, cost)
        )

    lineage, share = None, None
    shown = demonstrator(search.scenario, search.world)
    if teaches(shown):
        lineage, cost, share = shown.lineage, shown.cost.total, shown.cost.reversed_share
    if forward_demonstrator is None:
        return lineage, False
    if lineage is None and best is not None:  # the tree's best is the cheapest so far
        share = cost_of(best.path, search.world, search.vehicle, search.config.cost).reversed_share
    if sample_cfg.asks_forward_demonstration(share):
        forward = forward_demonstrator(search.scenario, search.world)
        if teaches(forward):
            return forward.lineage, True
    return lineage, False


def run_episodes(
    scenarios: Sequence[Scenario],
    evaluator: Evaluator,
    mcts_cfg: MCTSConfig | Sequence[MCTSConfig],
    sample_cfg: SampleConfig,
    rng: np.random.Generator,
    *,
    lockstep: int | None = None,
    weights_version: int = -1,
    world_factory: Callable[[Scenario], object] | None = None,
    demonstrator: Demonstrator | None = None,
    forward_demonstrator: Demonstrator | None = None,
) -> list[EpisodeResult]:
    """Training-mode MCTS on each scenario (lockstep groups of `lockstep`, default all at once),
    then FPS samples from each finished tree. mcts_cfg: one config for all, or one per scenario
    (a layout's own node budget). Randomness: one child generator per search / episode.

    demonstrator (with sample_cfg.demonstrations): a planner over the same action set and search
    direction whose path completes a search that found none, or replaces the tree's good nodes
    when it is cheaper by sample_cfg.demonstrate_cheaper_by (`demonstrated_episode_samples`).
    forward_demonstrator: one asked as well when the best path so far reverses for more than
    sample_cfg.forward_demonstration_above of its length, which teaches when cheaper still.
    """
    if world_factory is None:
        world_factory = CollisionWorld
    scenarios = list(scenarios)
    cfgs = [mcts_cfg] * len(scenarios) if isinstance(mcts_cfg, MCTSConfig) else list(mcts_cfg)
    if len(cfgs) != len(scenarios):
        raise ValueError(f"run_episodes: {len(cfgs)} MCTS configs for {len(scenarios)} scenarios")
    group = len(scenarios) if lockstep is None else max(1, int(lockstep))
    search_rngs = rng.spawn(len(scenarios))
    sample_rngs = rng.spawn(len(scenarios))
    results: list[EpisodeResult] = []
    for lo in range(0, len(scenarios), group):
        chunk = range(lo, min(lo + group, len(scenarios)))
        searches = [
            Search(scenarios[i], world_factory(scenarios[i]), cfgs[i], search_rngs[i])
            for i in chunk
        ]
        t0 = time.perf_counter()
        run_lockstep(searches, evaluator)
        elapsed = time.perf_counter() - t0
        for i, search in zip(chunk, searches, strict=True):
            split = split_nodes(search, sample_cfg.mask_trimmed)
            best = search.best
            demo, forward = _demonstration(search, sample_cfg, demonstrator, forward_demonstrator)
            if demo is not None:
                samples = demonstrated_episode_samples(
                    search, demo, sample_cfg, sample_rngs[i], weights_version
                )
            else:
                samples = episode_samples(search, sample_cfg, sample_rngs[i], weights_version)
            results.append(
                EpisodeResult(
                    scenario_name=search.scenario.name,
                    found=best is not None,
                    num_paths=len(search.candidates),
                    best_cost=None if best is None else float(best.cost),
                    expansions=int(search.expansions),
                    tree_size=int(search.tree.size),
                    elapsed_s=elapsed,  # the lockstep group's wall time, shared
                    stop_reason=search.stop_reason,
                    num_good=len(split.good),
                    num_bad=len(split.bad),
                    samples=samples,
                    demonstrated=demo is not None,
                    forward_demonstrated=forward,
                )
            )
    return results


__all__ = ["Demonstrator", "EpisodeResult", "run_episodes"]
