"""A training run's settings, composed from a config mapping: the typed TrainingSetup the driver
takes (cli/ and scripts/ both build it here)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

from parkzero.composition.build import build
from parkzero.composition.planners import (
    PlannerConfig,
    SharedSettings,
    planner_config,
    shared_settings,
)
from parkzero.distributed.settings import ClusterConfig, EvalConfig, TrainConfig
from parkzero.distributed.tasks import TaskContext
from parkzero.errors import ConfigError
from parkzero.learning.features import FeatureConfig
from parkzero.learning.learner import LearnerConfig
from parkzero.learning.net import NetConfig
from parkzero.learning.samples import SampleConfig
from parkzero.planning.mcts import MCTSConfig, SearchMode
from parkzero.tracking import TrackingConfig, local_store


@dataclass(frozen=True, slots=True)
class TrainingSetup:
    """Built, validated configs for one run, plus the composed config as plain data (for logging)."""

    train: TrainConfig
    ctx: TaskContext
    learner: LearnerConfig
    composed: dict  # the whole config, resolved
    experiment: str = "parkzero"
    tracking_uri: str = ""
    artifact_uri: str | None = None
    cluster_address: str | None = None
    num_cpus: int | None = None
    temp_dir: str | None = None


def _left_at_default(
    cfg: PlannerConfig, path: str, name: str, why: str, earlier: tuple = ()
) -> None:
    """Refuse a planner setting the training run replaces or cannot use: one that differs from
    the planner's default was set by the user, and would be dropped without a word. `earlier`:
    defaults of earlier versions, which the config.yaml of a run made then records (its resume
    must not be refused for them)."""
    value, default = getattr(cfg, name), getattr(type(cfg)(), name)
    if value != default and value not in earlier:
        raise ConfigError(f"{path}.{name} is {value!r}, but {why}; leave it at {default!r}")


def _eval_planner(
    root: Mapping, shared: SharedSettings, name: str, limit_s: float
) -> PlannerConfig:
    """An evaluation planner (MCTS, a baseline) with the evaluation's one time limit."""
    cfg = planner_config(root.get(name), shared, name, name)
    _left_at_default(
        cfg,
        name,
        "time_limit_s",
        f"the evaluation plans MCTS and its baselines with one time limit, "
        f"train.eval.time_limit_s ({limit_s}): set that",
    )
    return replace(cfg, time_limit_s=limit_s)


def _demonstrator(root: Mapping, shared, block: str, selfplay: MCTSConfig):
    """A demonstrator's planner block (a tuned Hybrid A*), searching in self-play's direction."""
    cfg = planner_config(root.get(block), shared, block, "hybrid_astar_tuned")
    if cfg.direction != selfplay.direction:
        raise ConfigError(
            f"{block}.direction must be self-play's ({selfplay.direction.value}): its "
            f"path teaches the search's moves in the search's own order"
        )
    return cfg


def training_setup(root: Mapping, composed: dict | None = None) -> TrainingSetup:
    """The run a training config describes. composed (default: root) is what gets logged."""
    shared = shared_settings(root)
    train = build(TrainConfig, root.get("train"), "train")
    selfplay = planner_config(root.get("selfplay"), shared, "selfplay", "mcts")
    if not isinstance(selfplay, MCTSConfig) or selfplay.mode != SearchMode.TRAINING:
        raise ConfigError(f"selfplay.mode must be 'training', got {selfplay.mode.value!r}")
    _left_at_default(
        selfplay,
        "selfplay",
        "leaf_batch",
        "it batches one search's leaves in planning mode only; self-play batches across its "
        "searches in lockstep instead (train.episodes_per_task)",
        earlier=(8,),  # MCTSConfig's default before plans ran their loop in the core
    )
    e: EvalConfig = train.eval
    eval_mcts = _eval_planner(root, shared, "mcts", e.time_limit_s)
    # the baselines the evaluation's target comes from
    baselines = [(name, _eval_planner(root, shared, name, e.time_limit_s)) for name in e.baselines]
    if eval_mcts.mode != SearchMode.PLANNING:
        raise ConfigError(f"mcts.mode must be 'planning', got {eval_mcts.mode.value!r}")
    samples = build(SampleConfig, root.get("samples"), "samples")
    demonstrator = forward_demonstrator = None
    if samples.demonstrations:
        demonstrator = _demonstrator(root, shared, "demonstrator", selfplay)
        if samples.asks_forward_demonstration(1.0):  # a path all reversed would be shown it
            forward_demonstrator = _demonstrator(root, shared, "forward_demonstrator", selfplay)
    by_layout = tuple(
        (layout.value, replace(selfplay, max_expansions=budget))
        for layout in train.layouts
        if (budget := train.selfplay_max_expansions.of(layout)) is not None
        and budget != selfplay.max_expansions
    )
    ctx = TaskContext(
        generator=shared.generator,
        collision=shared.collision,
        selfplay_mcts=selfplay,
        eval_mcts=eval_mcts,  # type: ignore[arg-type]
        baselines=tuple(baselines),  # type: ignore[arg-type]
        samples=samples,
        features=build(FeatureConfig, root.get("features"), "features"),
        net=build(NetConfig, root.get("net"), "net"),
        selfplay_by_layout=by_layout,
        demonstrator=demonstrator,  # type: ignore[arg-type]
        forward_demonstrator=forward_demonstrator,  # type: ignore[arg-type]
    )
    cluster = build(ClusterConfig, root.get("cluster"), "cluster")
    tracking = build(TrackingConfig, root.get("tracking"), "tracking")
    uri, artifacts = tracking.uri, None
    if not uri:
        store = local_store("runs")
        uri, artifacts = store.tracking_uri, store.artifact_uri
    return TrainingSetup(
        train=train,
        ctx=ctx,
        learner=build(LearnerConfig, root.get("learner"), "learner"),
        composed=dict(root) if composed is None else composed,
        experiment=tracking.experiment,
        tracking_uri=uri,
        artifact_uri=artifacts,
        cluster_address=cluster.address,
        num_cpus=cluster.num_cpus,
        temp_dir=cluster.temp_dir,
    )


__all__ = ["TrainingSetup", "training_setup"]
