"""Planner settings: what both planners share, each planner's config block, a ready planner."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields

import numpy as np

from parkzero.collision import CollisionConfig, CollisionWorld
from parkzero.composition.build import build, pick, without
from parkzero.errors import ConfigError
from parkzero.planning import hybrid_astar
from parkzero.planning.common import ActionSet, Discretisation, PlanResult
from parkzero.planning.costs import CostWeights
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import Evaluator, MCTSConfig
from parkzero.planning.mcts import plan as mcts_plan
from parkzero.scenario import Scenario
from parkzero.scenario.generator import GeneratorConfig

# hybrid_astar is the paper's baseline (admissible, the shared 0.1 m / 0.01 rad cells);
# hybrid_astar_tuned the same planner tuned for speed and success (conf/planner/).
PLANNERS = ("hybrid_astar", "hybrid_astar_tuned", "mcts")
HYBRID_PLANNERS = ("hybrid_astar", "hybrid_astar_tuned")
PLANNER_CONFIGS: dict[str, type[HybridAStarConfig] | type[MCTSConfig]] = {
    "hybrid_astar": HybridAStarConfig,
    "hybrid_astar_tuned": HybridAStarConfig,
    "mcts": MCTSConfig,
}
# A planner's own block holds everything but these, which come from the root of the config.
SHARED_PLANNER_FIELDS = ("actions", "discretisation", "cost")
# ... except that these planners' blocks may set their own cells: the tuned baseline's coarser
# cells are part of its tuning. Every planner shares the action set and the C_path weights, so
# their paths' costs compare.
OWN_DISCRETISATION = ("hybrid_astar_tuned",)


@dataclass(frozen=True, slots=True)
class SharedSettings:
    """The root of every tool's config: what both planners share, so that their timings compare
    like with like, and how scenarios and their collision worlds are built."""

    actions: ActionSet = ActionSet()
    discretisation: Discretisation = Discretisation()
    cost: CostWeights = CostWeights()
    collision: CollisionConfig = CollisionConfig()
    generator: GeneratorConfig = GeneratorConfig()

    def planner_fields(self) -> dict:
        return {name: getattr(self, name) for name in SHARED_PLANNER_FIELDS}


SHARED_KEYS = tuple(f.name for f in fields(SharedSettings))


def shared_settings(root: Mapping) -> SharedSettings:
    """The shared settings of a root config (its other keys are left to the tool)."""
    return build(SharedSettings, pick(root, SharedSettings), "")


PlannerConfig = HybridAStarConfig | MCTSConfig


def planner_config(
    node: Mapping | None, shared: SharedSettings, path: str, name: str | None = None
) -> PlannerConfig:
    """A planner's dataclass from its config block plus the shared action set, discretisation and
    cost. The planner is `name`, else the block's own `name` key."""
    node = {} if node is None else node
    chosen = name if name is not None else node.get("name")
    if chosen not in PLANNER_CONFIGS:
        raise ConfigError(f"{path}.name must be one of {list(PLANNERS)}, got {chosen!r}")
    if node.get("name", chosen) != chosen:
        raise ConfigError(f"{path}.name must be {chosen!r} here, got {node['name']!r}")
    fixed = shared.planner_fields()
    for key in SHARED_PLANNER_FIELDS:
        if key not in node:
            continue
        if key == "discretisation" and chosen in OWN_DISCRETISATION:
            del fixed[key]  # the block's own cells
            continue
        raise ConfigError(f"{path}.{key}: set the shared `{key}` at the root, not per planner")
    return build(PLANNER_CONFIGS[chosen], without(node, "name"), path, **fixed)


Planner = Callable[[Scenario, CollisionWorld], PlanResult]


def make_planner(cfg: PlannerConfig, evaluator: Evaluator | None = None) -> Planner:
    """plan(scenario, world) with this config; MCTS draws from a generator seeded by cfg.seed."""
    if isinstance(cfg, HybridAStarConfig):
        return lambda scenario, world: hybrid_astar.plan(scenario, world, cfg)
    if evaluator is None:
        raise ValueError("MCTS needs an evaluator")

    def run(scenario: Scenario, world: CollisionWorld) -> PlanResult:
        return mcts_plan(scenario, world, cfg, evaluator, np.random.default_rng(cfg.seed))

    return run


__all__ = [
    "HYBRID_PLANNERS",
    "OWN_DISCRETISATION",
    "PLANNERS",
    "PlannerConfig",
    "SharedSettings",
    "make_planner",
    "planner_config",
    "shared_settings",
]
