"""What each tool is asked to do: its own settings (the root of its config, beside the shared
ones) as dataclasses, and the typed, validated job built from a whole config mapping."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from parkzero.collision import CollisionConfig
from parkzero.composition.build import build, pick
from parkzero.composition.evaluator import resolve_checkpoint
from parkzero.composition.planners import (
    PLANNERS,
    PlannerConfig,
    SharedSettings,
    planner_config,
    shared_settings,
)
from parkzero.composition.scenarios import ALL_KINDS, ScenarioChoice, ScenarioSet, check_split
from parkzero.errors import ConfigError
from parkzero.planning.common import Discretisation
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import MCTSConfig
from parkzero.scenario import Level, ParkingKind, Scenario, SceneLayout
from parkzero.scenario.generator import GeneratorConfig
from parkzero.scenario.sets import ScenarioSpec


def _choices(value: str | tuple[str, ...], allowed: list[str], name: str) -> list[str]:
    values = allowed if value == "all" else ([value] if isinstance(value, str) else list(value))
    for v in values:
        if v not in allowed:
            raise ValueError(f"{name} must be one of {allowed} or 'all', got {v!r}")
    return values


# ---------------------------------------------------------------------------- parkzero-generate
@dataclass(frozen=True, slots=True)
class GenerateOptions:
    """parkzero-generate: every index of each kind x level cell asked for."""

    split: str = "val"
    layout: str | tuple[str, ...] = "aisle"  # aisle (the first generator), lot (car parks), or all
    kind: str | tuple[str, ...] = "perpendicular"  # a kind, a list of kinds, or all
    level: str | tuple[str, ...] = "normal"  # a level, a list of levels, or all
    n: int = 10
    start_index: int = 0
    seed: int | None = None  # the data set's seed; None: generator.seed
    out: str = "scenarios"
    overview: bool = True  # also an overview.png grid of the first 60

    def __post_init__(self) -> None:
        check_split("", self.split)
        _choices(self.layout, [lay.value for lay in SceneLayout], "layout")
        _choices(self.kind, [k.value for k in ParkingKind], "kind")
        _choices(self.level, [lv.value for lv in Level], "level")
        if self.n < 1:
            raise ValueError(f"n must be an integer >= 1, got {self.n!r}")
        if self.start_index < 0:
            raise ValueError(f"start_index must be >= 0, got {self.start_index!r}")


@dataclass(frozen=True, slots=True)
class GenerateJob:
    specs: tuple[ScenarioSpec, ...]  # cell by cell, index by index
    generator: GeneratorConfig
    out: Path
    overview: bool


def generate_job(root: Mapping) -> GenerateJob:
    shared = shared_settings(root)
    o = build(GenerateOptions, pick(root, GenerateOptions), "")
    generator = shared.generator
    if o.seed is not None and o.seed != generator.seed:
        generator = replace(generator, seed=o.seed)
    layouts = _choices(o.layout, [lay.value for lay in SceneLayout], "layout")
    kinds = _choices(o.kind, [k.value for k in ParkingKind], "kind")
    levels = _choices(o.level, [lv.value for lv in Level], "level")
    specs = tuple(
        ScenarioSpec(kind, level, o.split, index, layout)
        for layout in layouts
        for kind in kinds
        for level in levels
        for index in range(o.start_index, o.start_index + o.n)
    )
    return GenerateJob(specs, generator, Path(o.out), o.overview)


# ---------------------------------------------------------------------------- parkzero-plan
@dataclass(frozen=True, slots=True)
class PlanOptions:
    """parkzero-plan: one scenario, one planner (the `planner` block)."""

    scenario: ScenarioChoice = ScenarioChoice()
    split: str = "val"
    out: str | None = None  # DIR for plan.json and plan.png; None: print the line only
    checkpoint: str = "default"  # mcts only: default = the shipped model, none = uniform, or a path
    figure: bool = True

    def __post_init__(self) -> None:
        check_split("", self.split)


@dataclass(frozen=True, slots=True)
class PlanJob:
    scenario: Scenario
    planner: str
    planner_cfg: PlannerConfig
    collision: CollisionConfig
    model: Path | None  # the evaluator's model (mcts); None: uniform
    out: Path | None
    figure: bool


def plan_job(root: Mapping) -> PlanJob:
    shared = shared_settings(root)
    o = build(PlanOptions, pick(root, PlanOptions), "")
    node = root.get("planner")
    planner_cfg = planner_config(node, shared, "planner")
    name = str((node or {}).get("name"))
    scenario = o.scenario.scenario(o.split, shared.generator)
    model = resolve_checkpoint(o.checkpoint) if name == "mcts" else None
    out = None if o.out is None else Path(o.out)
    return PlanJob(scenario, name, planner_cfg, shared.collision, model, out, o.figure)


# ---------------------------------------------------------------------------- parkzero-bench
@dataclass(frozen=True, slots=True)
class BenchOptions:
    """parkzero-bench: the planners on the same generated scenarios, MCTS after the Hybrid A*
    baselines (the paper's, and the tuned one), to the quality of the best path they found."""

    planners: tuple[str, ...] = ("hybrid_astar",)
    split: str = "val"
    n: int = 60  # scenarios, round-robin over layouts x kinds x levels
    layouts: tuple[SceneLayout, ...] = (SceneLayout.AISLE,)  # aisle, lot (car parks) or both
    kinds: tuple[ParkingKind, ...] = ALL_KINDS
    levels: tuple[Level, ...] = (Level.NORMAL, Level.COMPLEX)
    start_index: int = 0
    checkpoint: str = "default"  # MCTS's evaluator, as in parkzero-plan
    # MCTS meets Hybrid A*'s quality when its C_path <= (1 + epsilon) x the best baseline path's
    epsilon: float = 0.05
    # e.g. [[0.1,0.01],[0.3,0.05],[0.5,0.1]] for Fig. 5b; None: the shared discretisation
    discretisations: tuple[tuple[float, float], ...] | None = None
    figures: int = 6  # plan figures drawn for the first few scenarios
    workers: int = 1  # processes; timings stay per process
    out: str = "bench-out"

    def __post_init__(self) -> None:
        check_split("", self.split)
        if self.n < 1:
            raise ValueError(f"n must be an integer >= 1, got {self.n!r}")
        if self.start_index < 0:
            raise ValueError(f"start_index must be >= 0, got {self.start_index!r}")
        if not self.kinds or not self.levels or not self.layouts:
            raise ValueError("layouts, kinds and levels must each name at least one")
        for p in self.planners:
            if p not in PLANNERS:
                raise ValueError(f"planners: unknown planner {p!r}; known: {list(PLANNERS)}")
        if not self.planners:
            raise ValueError("planners must name at least one planner")
        if not (self.epsilon >= 0):
            raise ValueError(f"epsilon must be >= 0, got {self.epsilon!r}")
        for name in ("figures", "workers"):
            if getattr(self, name) < (1 if name == "workers" else 0):
                raise ValueError(f"{name} has an invalid value {getattr(self, name)!r}")

    @property
    def scenarios(self) -> ScenarioSet:
        return ScenarioSet(
            self.kinds, self.levels, self.split, self.n, self.start_index, self.layouts
        )


@dataclass(frozen=True, slots=True)
class BenchJob:
    """Everything a benchmark process needs (pickled into each worker)."""

    options: BenchOptions
    hybrid_cfg: HybridAStarConfig | None  # the paper's baseline
    tuned_cfg: HybridAStarConfig | None  # the baseline tuned for speed and success
    mcts_cfg: MCTSConfig | None
    collision: CollisionConfig
    generator: GeneratorConfig
    discretisations: tuple[Discretisation, ...]
    model: Path | None  # MCTS's evaluator (resolved once, loaded once per process); None: uniform
    specs: tuple[ScenarioSpec, ...]

    @property
    def planners(self) -> tuple[str, ...]:
        return self.options.planners

    @property
    def epsilon(self) -> float:
        return self.options.epsilon

    @property
    def keep_paths(self) -> int:
        """Cases whose paths (and visited poses) are kept for figures: the first few."""
        return self.options.figures

    @property
    def workers(self) -> int:
        return self.options.workers

    @property
    def out(self) -> Path:
        return Path(self.options.out)


def _discretisations(
    pairs: tuple[tuple[float, float], ...] | None, default: Discretisation
) -> tuple[Discretisation, ...]:
    if pairs is None:
        return (default,)
    out = []
    for i, (xy_m, yaw_rad) in enumerate(pairs):
        try:
            out.append(Discretisation(float(xy_m), float(yaw_rad)))
        except ValueError as err:
            raise ConfigError(f"discretisations[{i}]: {err}") from None
    return tuple(out)


def bench_job(root: Mapping) -> BenchJob:
    shared = shared_settings(root)
    o = build(BenchOptions, pick(root, BenchOptions), "")
    configs = {
        name: planner_config(root.get(name), shared, name, name)
        for name in PLANNERS
        if name in o.planners
    }
    return BenchJob(
        options=o,
        hybrid_cfg=configs.get("hybrid_astar"),  # type: ignore[arg-type]
        tuned_cfg=configs.get("hybrid_astar_tuned"),  # type: ignore[arg-type]
        mcts_cfg=configs.get("mcts"),  # type: ignore[arg-type]
        collision=shared.collision,
        generator=shared.generator,
        discretisations=_discretisations(o.discretisations, shared.discretisation),
        model=resolve_checkpoint(o.checkpoint) if "mcts" in configs else None,
        specs=tuple(o.scenarios.specs()),
    )


# ---------------------------------------------------------------------------- parkzero-train
@dataclass(frozen=True, slots=True)
class TrainOptions:
    """parkzero-train's own settings (the run itself is composed in distributed/setup.py)."""

    run_dir: str | None = None  # default: runs/<date-time>
    resume: str | None = None  # a run directory to continue
    display: bool = True  # the live terminal display


__all__ = [
    "BenchJob",
    "BenchOptions",
    "GenerateJob",
    "GenerateOptions",
    "PlanJob",
    "PlanOptions",
    "SharedSettings",
    "TrainOptions",
    "bench_job",
    "generate_job",
    "plan_job",
]
