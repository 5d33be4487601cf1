"""A one-process policy-iteration loop (Fig. 1 / Fig. 4), for development and tests.

Each round: train-split scenarios -> training-mode MCTS episodes, several searches in lockstep with
the current NetworkEvaluator (policy improvement) -> FPS samples and labels -> one replay shard ->
learner steps on the replay window (policy evaluation) -> a checkpoint, new weights -> next round.

The pieces are pure functions (``run_episodes``, ``train_scenarios``) so Ray actors can wrap them;
``run_policy_iteration`` is the single-process driver around them. Everything it needs to continue
is on disk under run_dir (replay/, checkpoints/): run it again with resume=True and it goes on.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from parkzero.learning.features import FeatureConfig
from parkzero.learning.learner import Learner, LearnerConfig, latest_checkpoint
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet
from parkzero.learning.replay import ReplayReader, ReplayWriter
from parkzero.learning.samples import SampleConfig, SampleSet, episode_samples, split_nodes
from parkzero.planning.mcts import Evaluator, MCTSConfig, Search, SearchMode, run_lockstep
from parkzero.scenario import Scenario


def _default_mcts() -> MCTSConfig:
    # A training search goes on past its first path (K = 32) so a tree holds good *and* bad nodes;
    # the time limit is only a guard: in lockstep every search's clock includes the others' work.
    return MCTSConfig(
        mode=SearchMode.TRAINING, max_expansions=600, num_paths=32, time_limit_s=120.0
    )


@dataclass(frozen=True, slots=True)
class LoopConfig:
    """The development loop's settings (``loop.*``)."""

    rounds: int = 3
    episodes_per_round: int = 6
    lockstep: int = 6  # searches advanced together, one batched evaluator call per iteration
    kinds: tuple[str, ...] = ("parallel", "perpendicular", "diagonal")
    levels: tuple[str, ...] = ("normal",)
    window_rows: int = 50_000  # the learner trains on the newest this many replay rows
    torch_threads: int | None = 2
    seed: int = 0
    mcts: MCTSConfig = field(default_factory=_default_mcts)
    samples: SampleConfig = field(default_factory=SampleConfig)
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    net: NetConfig = field(default_factory=NetConfig)
    features: FeatureConfig = field(default_factory=FeatureConfig)

    def __post_init__(self) -> None:
        for name in ("rounds", "episodes_per_round", "lockstep", "window_rows"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"loop.{name} must be an integer >= 1, got {v!r}")
        if self.mcts.mode != SearchMode.TRAINING:
            raise ValueError(f"loop.mcts.mode must be 'training', got {self.mcts.mode.value!r}")
        if not self.kinds or not self.levels:
            raise ValueError("loop.kinds and loop.levels must not be empty")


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


def run_episodes(
    scenarios: Sequence[Scenario],
    evaluator: Evaluator,
    mcts_cfg: MCTSConfig,
    sample_cfg: SampleConfig,
    rng: np.random.Generator,
    *,
    lockstep: int | None = None,
    weights_version: int = -1,
    world_factory: Callable[[Scenario], object] | None = None,
) -> list[EpisodeResult]:
    """Training-mode MCTS on each scenario (lockstep groups of `lockstep`, default all at once),
    then FPS samples from each finished tree. Randomness: one child generator per search / episode.
    """
    if world_factory is None:
        from parkzero.collision import CollisionWorld

        world_factory = CollisionWorld
    scenarios = list(scenarios)
    group = len(scenarios) if lockstep is None else max(1, int(lockstep))
    search_rngs = rng.spawn(len(scenarios))
    sample_rngs = rng.spawn(len(scenarios))
    results: list[EpisodeResult] = []
    for lo in range(0, len(scenarios), group):
        chunk = range(lo, min(lo + group, len(scenarios)))
        searches = [
            Search(scenarios[i], world_factory(scenarios[i]), mcts_cfg, search_rngs[i])
            for i in chunk
        ]
        t0 = time.perf_counter()
        run_lockstep(searches, evaluator)
        elapsed = time.perf_counter() - t0
        for i, search in zip(chunk, searches, strict=True):
            split = split_nodes(search, sample_cfg.mask_trimmed)
            samples = episode_samples(search, sample_cfg, sample_rngs[i], weights_version)
            best = search.best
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
                )
            )
    return results


def train_scenarios(
    round_index: int,
    count: int,
    kinds: Sequence[str],
    levels: Sequence[str],
    rng: np.random.Generator,
) -> list[Scenario]:
    """count train-split scenarios, round-robin over kinds x levels, random indices of the split."""
    from parkzero.scenario.generator import GeneratorConfig, generate

    size = GeneratorConfig().split_size("train")
    cells = [(k, lv) for k in kinds for lv in levels]
    out = []
    for j in range(count):
        kind, level = cells[(round_index * count + j) % len(cells)]
        out.append(generate(kind, level, "train", int(rng.integers(size))))
    return out


@dataclass(frozen=True, slots=True)
class RoundStats:
    round: int
    episodes: int
    paths_found: int  # episodes with at least one path
    paths_per_episode: float  # candidates per episode, mean
    samples: int  # new samples this round
    samples_per_episode: float
    window_rows: int
    weights_version: int  # learner step after the round
    losses: dict[str, float]
    search_s: float
    train_s: float
    checkpoint: str


def run_policy_iteration(
    run_dir: str | Path,
    cfg: LoopConfig,
    *,
    resume: bool = True,
    log: Callable[[str], None] | None = print,
) -> list[RoundStats]:
    """cfg.rounds rounds of episodes -> shard -> learner steps -> checkpoint, under run_dir."""
    if cfg.torch_threads is not None:
        torch.set_num_threads(cfg.torch_threads)
    run_dir = Path(run_dir)
    replay_dir, ckpt_dir = run_dir / "replay", run_dir / "checkpoints"
    torch.manual_seed(cfg.seed)
    num_actions = cfg.mcts.actions.num_actions
    model = PolicyValueNet(cfg.features.num_channels, num_actions, cfg.net)
    learner = Learner(model, cfg.features, cfg.learner, "cpu", np.random.default_rng(cfg.seed))
    latest = latest_checkpoint(ckpt_dir) if resume else None
    reader = ReplayReader(replay_dir)
    if latest is not None:
        reader.cursor = learner.load_checkpoint(latest)
    writer = ReplayWriter(replay_dir, "loop")
    # The actor's copy of the weights, reloaded each round as a Ray actor would.
    actor = PolicyValueNet(cfg.features.num_channels, num_actions, cfg.net)
    evaluator = NetworkEvaluator(actor, cfg.features)
    stats: list[RoundStats] = []
    first = int(learner.meta.get("rounds_done", 0))
    for r in range(first, first + cfg.rounds):
        round_rng = np.random.default_rng([cfg.seed, r])
        actor.load_state_dict(learner.export_weights())
        scenarios = train_scenarios(r, cfg.episodes_per_round, cfg.kinds, cfg.levels, round_rng)
        t0 = time.perf_counter()
        mcts_cfg = replace(cfg.mcts, seed=cfg.seed + r)
        episodes = run_episodes(
            scenarios,
            evaluator,
            mcts_cfg,
            cfg.samples,
            round_rng,
            lockstep=cfg.lockstep,
            weights_version=learner.step,
        )
        search_s = time.perf_counter() - t0
        new = [e.samples for e in episodes if len(e.samples)]
        n_new = sum(len(s) for s in new)
        if new:
            writer.write_shard(new, extra={"round": r, "weights_version": learner.step})
        window = reader.read_window(cfg.window_rows)
        learner.cursor = reader.cursor
        t1 = time.perf_counter()
        losses = learner.train_steps(window) if len(window) >= 2 else {}
        train_s = time.perf_counter() - t1
        learner.meta["rounds_done"] = r + 1
        ckpt = learner.save_checkpoint(ckpt_dir)
        n = len(episodes)
        row = RoundStats(
            round=r,
            episodes=n,
            paths_found=sum(e.found for e in episodes),
            paths_per_episode=sum(e.num_paths for e in episodes) / n,
            samples=n_new,
            samples_per_episode=n_new / n,
            window_rows=len(window),
            weights_version=learner.step,
            losses=losses,
            search_s=search_s,
            train_s=train_s,
            checkpoint=ckpt.name,
        )
        stats.append(row)
        if log is not None:
            per = ", ".join(f"{e.num_paths}p/{len(e.samples)}s" for e in episodes)
            loss = ", ".join(
                f"{k} {v:.4f}"
                for k, v in losses.items()
                if k in ("loss", "policy_ce", "policy_kl", "value_mse") and math.isfinite(v)
            )
            log(
                f"round {r}: found {row.paths_found}/{n}, paths/samples per episode [{per}], "
                f"window {row.window_rows}, {loss}, search {search_s:.1f}s, train {train_s:.1f}s"
            )
    return stats


__all__ = [
    "EpisodeResult",
    "LoopConfig",
    "RoundStats",
    "run_episodes",
    "run_policy_iteration",
    "train_scenarios",
]
