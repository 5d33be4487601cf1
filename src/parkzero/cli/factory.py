"""Build planners, evaluators and scenarios from a composed config (shared by all CLIs)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from parkzero.cli.config import ConfigError, build, without
from parkzero.collision import CollisionConfig, CollisionWorld
from parkzero.planning.common import ActionSet, Discretisation, PlanResult
from parkzero.planning.costs import CostWeights
from parkzero.scenario import Scenario, load
from parkzero.scenario.generator import GeneratorConfig, generate

PLANNERS = ("hybrid_astar", "mcts")
DEFAULT_MODEL = Path(__file__).resolve().parents[1] / "models" / "parkzero-default.pt"


def shared(cfg: Mapping) -> dict:
    """The action set, discretisation and cost weights both planners use."""
    return {
        "actions": build(ActionSet, cfg["actions"], "actions"),
        "discretisation": build(Discretisation, cfg["discretisation"], "discretisation"),
        "cost": build(CostWeights, cfg["cost"], "cost"),
    }


def collision_config(cfg: Mapping) -> CollisionConfig:
    return build(CollisionConfig, cfg["collision"], "collision")


def generator_config(cfg: Mapping) -> GeneratorConfig:
    return build(GeneratorConfig, cfg["generator"], "generator")


def planner_config(name: str, node: Mapping, cfg: Mapping, path: str, **overrides):
    """The planner's dataclass: its own block plus the shared action set / discretisation / cost."""
    common = shared(cfg)
    common.update(overrides)
    settings = without(node, "name")
    if name == "hybrid_astar":
        from parkzero.planning.hybrid_astar import HybridAStarConfig

        return build(HybridAStarConfig, settings, path, **common)
    if name == "mcts":
        from parkzero.planning.mcts import MCTSConfig

        return build(MCTSConfig, settings, path, **common)
    raise ConfigError(f"{path}.name must be one of {list(PLANNERS)}, got {name!r}")


def resolve_checkpoint(checkpoint: str | None) -> Path | None:
    """`default` = the shipped model (uniform when none is shipped), `none` = uniform, else a path."""
    if checkpoint is None or str(checkpoint).lower() in ("none", "null", "uniform"):
        return None
    if str(checkpoint) == "default":
        return DEFAULT_MODEL if DEFAULT_MODEL.exists() else None
    path = Path(str(checkpoint)).expanduser()
    if not path.exists():
        raise ConfigError(f"checkpoint: file not found: {path}")
    return path


def make_evaluator(checkpoint: str | None, num_actions: int):
    from parkzero.planning.mcts import UniformEvaluator

    path = resolve_checkpoint(checkpoint)
    if path is None:
        return UniformEvaluator(num_actions), "uniform"
    from parkzero.learning.checkpoint import load_evaluator

    evaluator = load_evaluator(path)
    evaluator.warmup()
    if evaluator.num_actions != num_actions:
        raise ConfigError(
            f"checkpoint {path} predicts {evaluator.num_actions} actions but the action set has "
            f"{num_actions} (actions.num_steer={num_actions // 2})"
        )
    return evaluator, str(path)


Planner = Callable[[Scenario, CollisionWorld], PlanResult]


def make_planner(name: str, planner_cfg, evaluator=None) -> Planner:
    if name == "hybrid_astar":
        from parkzero.planning import hybrid_astar

        return lambda scenario, world: hybrid_astar.plan(scenario, world, planner_cfg)
    from parkzero.planning.mcts import plan as mcts_plan

    def run(scenario: Scenario, world: CollisionWorld) -> PlanResult:
        cfg = planner_cfg
        return mcts_plan(scenario, world, cfg, evaluator, np.random.default_rng(cfg.seed))

    return run


def scenario_from(node: Mapping, split: str, gen: GeneratorConfig) -> Scenario:
    """A scenario file (`scenario=FILE`) or a generated one (`scenario.kind/level/index`, `split`)."""
    node = dict(node)
    if node.get("file"):
        return load(node["file"])
    try:
        return generate(node["kind"], node["level"], split, int(node["index"]), gen)
    except ValueError as err:
        raise ConfigError(f"scenario: {err}") from None
