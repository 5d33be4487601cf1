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


@dataclass(frozen=True, slots=True)
class EvalConfig:
    """Fixed validation subset: trained MCTS vs Hybrid A* (computed once, cached) every K steps,
    by the benchmark's protocol (composition.protocol)."""

    every_steps: int = 200
    num_scenarios: int = 12  # round-robin over layouts x kinds x levels, as the benchmark's
    layouts: tuple[SceneLayout, ...] = (SceneLayout.AISLE,)
    kinds: tuple[ParkingKind, ...] = ALL_KINDS
    levels: tuple[Level, ...] = (Level.NORMAL,)
    split: str = "val"
    start_index: int = 0
    epsilon: float = 0.05  # MCTS meets Hybrid A*'s quality when its C_path <= (1 + epsilon) HA*'s
    # The evaluation's time limits: the `mcts` and `hybrid_astar` blocks of the training config
    # must plan with these (conf/train.yaml sets them so); a miss counts at mcts_time_limit_s.
    mcts_time_limit_s: float = 5.0
    hybrid_time_limit_s: float = 10.0
    plots: int = 3  # plans drawn per evaluation

    def __post_init__(self) -> None:
        _positive_int("train.eval", "every_steps", self.every_steps)
        _positive_int("train.eval", "num_scenarios", self.num_scenarios)
        _positive_int("train.eval", "plots", self.plots, 0)
        _positive_int("train.eval", "start_index", self.start_index, 0)
        _positive("train.eval", "epsilon", self.epsilon, allow_zero=True)
        _positive("train.eval", "mcts_time_limit_s", self.mcts_time_limit_s)
        _positive("train.eval", "hybrid_time_limit_s", self.hybrid_time_limit_s)
        check_split("train.eval.", self.split)
        _scenario_cells("train.eval", self.kinds, self.levels)

    @property
    def scenarios(self) -> ScenarioSet:
        return ScenarioSet(
            self.kinds, self.levels, self.split, self.num_scenarios, self.start_index, self.layouts
        )


@dataclass(frozen=True, slots=True)
class TrainConfig:
    max_learner_steps: int = 3000
    time_budget_s: float = 1800.0  # the run ends (cleanly, with a final evaluation) after this
    num_workers: int = 2
    episodes_per_task: int = 4  # searches one task advances in lockstep (batched evaluation)
    inflight_per_worker: int = 1
    # self-play's train-split scenarios: round-robin over layouts x kinds x levels
    layouts: tuple[SceneLayout, ...] = (SceneLayout.AISLE,)
    kinds: tuple[ParkingKind, ...] = ALL_KINDS
    levels: tuple[Level, ...] = (Level.NORMAL, Level.COMPLEX)
    # KataGo's "train bucket": at most this many rows trained per row produced, so the learner
    # cannot overfit stale data while actors are slow.
    train_ratio: float = 4.0
    min_replay_rows: int = 256
    window_rows: int = 20_000
    steps_per_update: int = 10
    checkpoint_every_steps: int = 100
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
        _scenario_cells("train", self.kinds, self.levels)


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
