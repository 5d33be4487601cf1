"""Scenario settings: one scenario to plan (a file or a generated one), and the scenario sets
that benchmarks and evaluations run (the one kinds x levels round-robin)."""

from __future__ import annotations

from dataclasses import dataclass

from parkzero.errors import ConfigError
from parkzero.scenario import Level, ParkingKind, Scenario, SceneLayout, load
from parkzero.scenario.generator import GeneratorConfig, generate
from parkzero.scenario.sets import SPLITS, ScenarioSpec, round_robin

ALL_KINDS = tuple(ParkingKind)


def check_split(owner: str, split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"{owner}split must be one of {list(SPLITS)}, got {split!r}")


@dataclass(frozen=True, slots=True)
class ScenarioChoice:
    """`scenario=FILE`, or the generated `scenario.kind / level / index` of the split."""

    file: str | None = None
    kind: ParkingKind = ParkingKind.PERPENDICULAR
    level: Level = Level.NORMAL
    index: int = 0
    layout: SceneLayout = SceneLayout.AISLE

    def scenario(self, split: str, generator: GeneratorConfig) -> Scenario:
        if self.file:
            return load(self.file)
        try:
            return generate(
                self.kind, self.level, split, self.index, generator, layout=self.layout.value
            )
        except ValueError as err:
            raise ConfigError(f"scenario: {err}") from None


@dataclass(frozen=True, slots=True)
class ScenarioSet:
    """n generated scenarios of a split, round-robin over layouts x kinds x levels from
    start_index."""

    kinds: tuple[ParkingKind, ...] = ALL_KINDS
    levels: tuple[Level, ...] = (Level.NORMAL, Level.COMPLEX)
    split: str = "val"
    n: int = 60
    start_index: int = 0
    layouts: tuple[SceneLayout, ...] = (SceneLayout.AISLE,)

    def __post_init__(self) -> None:
        # The owners (bench options, train.eval) check these under their own names first.
        if not self.kinds or not self.levels or not self.layouts:
            raise ValueError(f"a scenario set needs layouts, kinds and levels, got {self!r}")
        check_split("", self.split)
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 1:
            raise ValueError(f"a scenario set needs n >= 1, got {self.n!r}")
        if self.start_index < 0:
            raise ValueError(f"a scenario set needs start_index >= 0, got {self.start_index!r}")

    def specs(self) -> list[ScenarioSpec]:
        return round_robin(
            self.kinds, self.levels, self.split, self.n, self.start_index, self.layouts
        )


__all__ = ["ALL_KINDS", "ScenarioChoice", "ScenarioSet", "check_split"]
