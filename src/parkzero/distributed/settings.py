"""Training-service settings: the run (``train.*``, with its evaluation ``train.eval.*``) and the Ray
cluster it runs on (``cluster.*``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from parkzero.composition.scenarios import ALL_KINDS, ScenarioSet, check_split
from parkzero.scenario import Level, ParkingKind, SceneLayout


def _positive_int(owner: str, name: str, value, minimum: int = 1) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{owner}.{name} must be an integer >= {minimum}, got {value!r}")


def _scenario_cells(owner: str, kinds, levels) -> None:
    """kinds and levels: values of the scenario generator's (checked here for a direct caller;
    a config gets them checked as enums on the way in)."""
    for name, values, enum_type in (("kinds", kinds, ParkingKind), ("levels", levels, Level)):
        if not values:
            raise ValueError(f"{owner}.{name} must not be empty")
        for value in values:
            try:
                enum_type(value)
            except ValueError:
                allowed = [m.value for m in enum_type]
                raise ValueError(
                    f"{owner}.{name}: unknown value {value!r}; one of {allowed}"
                ) from None


def _positive(owner: str, name: str, value, allow_zero: bool = False) -> None:
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not allow_zero):
        raise ValueError(
            f"{owner}.{name} must be a number > {'= ' if allow_zero else ''}0, got {value!r}"
        )


ALL_LAYOUTS = tuple(SceneLayout)
ALL_LEVELS = tuple(Level)
# The Hybrid A* baselines an evaluation can take its quality target from (composition.planners).
EVAL_BASELINES = ("hybrid_astar", "hybrid_astar_tuned")
# The evaluation groups a model is chosen by (evaluation.eval_groups): hard = the hard tier.
BEST_GROUPS = ("hard", "all", "aisle", "lot")


@dataclass(frozen=True, slots=True)
class EvalConfig:
    """Fixed scenarios: MCTS with the weights of one learner step against the Hybrid A* baselines
    (computed once per run, cached), every K steps, by the benchmark's protocol
    (composition.protocol). Its calls run on the self-play workers beside self-play.

    best.pt is chosen by these rows, so they come from the test split: the benchmark reports the
    val split (README, Results), which no choice made in training has seen."""

    every_steps: int = 500
    # Round-robin over layouts x kinds x levels, so any prefix is balanced: 72 = 4 of each of
    # the 18 cells, 60 of them in the hard tier (every lot scene, aisle complex and extreme).
    num_scenarios: int = 72
    layouts: tuple[SceneLayout, ...] = ALL_LAYOUTS
    kinds: tuple[ParkingKind, ...] = ALL_KINDS
    levels: tuple[Level, ...] = ALL_LEVELS
    split: str = "test"
    start_index: int = 0
    # MCTS's target is the best path these found (protocol.best_reference). The tuned one alone
    # by default: the paper's 0.1 m / 0.01 rad baseline takes up to its 10 s limit per lot scene.
    baselines: tuple[str, ...] = ("hybrid_astar_tuned",)
    epsilon: float = 0.05  # MCTS meets the quality when its C_path <= (1 + epsilon) x the target's
    # The evaluation's one time limit, MCTS's and the baselines' (distributed/setup.py gives it
    # to the `mcts` and baseline blocks, whose own time_limit_s it replaces): a miss counts at it.
    time_limit_s: float = 5.0
    # While an evaluation runs, at most this share of the workers' task slots (at least one)
    # run its calls; the others go on with self-play, so the learner keeps getting new rows.
    worker_share: float = 0.5
    # best.pt: the evaluation with the lowest censored median MCTS time in this group (hard: the
    # hard tier; a group without scenarios falls back to all), ties broken by success rate.
    best_group: str = "hard"
    plots: int = 3  # plans drawn per evaluation

    def __post_init__(self) -> None:
        _positive_int("train.eval", "every_steps", self.every_steps)
        _positive_int("train.eval", "num_scenarios", self.num_scenarios)
        _positive_int("train.eval", "plots", self.plots, 0)
        _positive_int("train.eval", "start_index", self.start_index, 0)
        _positive("train.eval", "epsilon", self.epsilon, allow_zero=True)
        _positive("train.eval", "time_limit_s", self.time_limit_s)
        _positive("train.eval", "worker_share", self.worker_share)
        if self.worker_share > 1:
            raise ValueError(f"train.eval.worker_share must be <= 1, got {self.worker_share!r}")
        if not self.baselines or len(set(self.baselines)) != len(self.baselines):
            raise ValueError(
                f"train.eval.baselines must name distinct baselines, got {list(self.baselines)}"
            )
        for name in self.baselines:
            if name not in EVAL_BASELINES:
                raise ValueError(
                    f"train.eval.baselines: unknown baseline {name!r}; one of {list(EVAL_BASELINES)}"
                )
        if self.best_group not in BEST_GROUPS:
            raise ValueError(
                f"train.eval.best_group must be one of {list(BEST_GROUPS)}, got {self.best_group!r}"
            )
        check_split("train.eval.", self.split)
        if not self.layouts:
            raise ValueError("train.eval.layouts must not be empty")
        _scenario_cells("train.eval", self.kinds, self.levels)

    @property
    def scenarios(self) -> ScenarioSet:
        return ScenarioSet(
            self.kinds, self.levels, self.split, self.num_scenarios, self.start_index, self.layouts
        )


CURRICULUM_INPUTS = ("eval", "selfplay")
EVAL_FAILURES = ("quality", "censored_time")


@dataclass(frozen=True, slots=True)
class CurriculumConfig:
    """How self-play's mix of (layout, level) cells follows what the current model fails
    (``train.curriculum.*``; distributed/curriculum.py). Kinds stay round-robin in each cell.

    A cell's failure is the mean of its inputs: `eval`, the latest evaluation's (1 - the share of
    its scenarios where MCTS met the quality, or its censored median over the time limit), and
    `selfplay`, 1 - self-play's path rate over the cell's last `window_episodes` episodes. Its
    share is floor + (1 - cells x floor) x failure^power / sum of failure^power."""

    enabled: bool = True  # off: every cell gets the same share
    inputs: tuple[str, ...] = ("eval", "selfplay")
    eval_failure: str = "quality"  # quality: 1 - quality rate; censored_time: median / limit
    floor: float = 0.05  # the least share of any cell, so no cell is starved
    power: float = 1.0  # > 1 leans harder on the cells failed most; 0 is uniform
    every_steps: int = 100  # learner steps between updates (each evaluation updates it too)
    window_episodes: int = 64  # self-play episodes per cell the path rate is taken over

    def __post_init__(self) -> None:
        if not self.inputs or len(set(self.inputs)) != len(self.inputs):
            raise ValueError(
                f"train.curriculum.inputs must name distinct inputs, got {list(self.inputs)}"
            )
        for name in self.inputs:
            if name not in CURRICULUM_INPUTS:
                raise ValueError(
                    f"train.curriculum.inputs: unknown input {name!r}; one of "
                    f"{list(CURRICULUM_INPUTS)}"
                )
        if self.eval_failure not in EVAL_FAILURES:
            raise ValueError(
                f"train.curriculum.eval_failure must be one of {list(EVAL_FAILURES)}, got "
                f"{self.eval_failure!r}"
            )
        _positive("train.curriculum", "floor", self.floor, allow_zero=True)
        _positive("train.curriculum", "power", self.power, allow_zero=True)
        _positive_int("train.curriculum", "every_steps", self.every_steps)
        _positive_int("train.curriculum", "window_episodes", self.window_episodes)


@dataclass(frozen=True, slots=True)
class LayoutBudgets:
    """Self-play's node budget per episode by layout (``train.selfplay_max_expansions.*``);
    None: the `selfplay` block's max_expansions. Lot episodes start 5-45 m from the slot."""

    aisle: int | None = None
    lot: int | None = None

    def __post_init__(self) -> None:
        for name in ("aisle", "lot"):
            if getattr(self, name) is not None:
                _positive_int("train.selfplay_max_expansions", name, getattr(self, name))

    def of(self, layout: SceneLayout | str) -> int | None:
        return getattr(self, SceneLayout(layout).value)


@dataclass(frozen=True, slots=True)
class TrainConfig:
    # more steps than fit the time budget on 2 cores: the budget ends a run
    max_learner_steps: int = 6000
    time_budget_s: float = 1800.0  # the run ends (cleanly, with a final evaluation) after this
    num_workers: int = 2
    episodes_per_task: int = 4  # searches one task advances in lockstep (batched evaluation)
    inflight_per_worker: int = 1
    # self-play's train-split scenarios: (layout, level) cells as the curriculum mixes them,
    # kinds round-robin in each
    layouts: tuple[SceneLayout, ...] = ALL_LAYOUTS
    kinds: tuple[ParkingKind, ...] = ALL_KINDS
    levels: tuple[Level, ...] = ALL_LEVELS
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    selfplay_max_expansions: LayoutBudgets = field(default_factory=LayoutBudgets)
    # KataGo's "train bucket": at most this many rows trained per row produced, so the learner
    # cannot overfit stale data while actors are slow.
    train_ratio: float = 4.0
    min_replay_rows: int = 256
    window_rows: int = 20_000
    steps_per_update: int = 10
    # a crash loses at most this many steps; each checkpoint stalls training
    checkpoint_every_steps: int = 250
    seed: int = 0
    worker_torch_threads: int = 1
    learner_torch_threads: int = 1
    learner_device: str = "auto"  # auto: the driver's GPU when it has one, else cpu; or cpu, cuda:0
    eval: EvalConfig = field(default_factory=EvalConfig)

    def __post_init__(self) -> None:
        for name in (
            "max_learner_steps",
            "num_workers",
            "episodes_per_task",
            "inflight_per_worker",
            "min_replay_rows",
            "window_rows",
            "steps_per_update",
            "checkpoint_every_steps",
            "worker_torch_threads",
            "learner_torch_threads",
        ):
            _positive_int("train", name, getattr(self, name))
        _positive("train", "time_budget_s", self.time_budget_s)
        if not (
            self.learner_device in ("auto", "cpu", "cuda")
            or self.learner_device.startswith("cuda:")
        ):
            raise ValueError(
                f"train.learner_device must be auto, cpu, cuda or cuda:N, got {self.learner_device!r}"
            )
        _positive("train", "train_ratio", self.train_ratio)
        if not self.layouts:
            raise ValueError("train.layouts must not be empty")
        _scenario_cells("train", self.kinds, self.levels)
        cells = len(set(self.layouts)) * len(set(self.levels))
        if self.curriculum.floor * cells > 1 + 1e-9:
            raise ValueError(
                f"train.curriculum.floor x cells must be <= 1: {self.curriculum.floor} x {cells} "
                f"(layouts x levels) = {self.curriculum.floor * cells:g}"
            )


@dataclass(frozen=True, slots=True)
class ClusterConfig:
    """The Ray cluster a run starts or joins (``cluster.*``)."""

    # None: start a local Ray instance on 127.0.0.1; "auto", "HOST:PORT" or ray://... to join one
    address: str | None = None
    num_cpus: int | None = None  # local instance only; None: all CPUs of this machine
    temp_dir: str | None = None  # local instance only; Ray's session/log directory (/tmp/ray)

    def __post_init__(self) -> None:
        if self.num_cpus is not None:
            _positive_int("cluster", "num_cpus", self.num_cpus)
