"""One generated scenario's coordinates, checked once for every layout, and what each layout
derives from them the same way: the scenario's name and meta, its random stream, and the loop that
redraws a layout until it passes its checks."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from parkzero.scenario.config import KINDS, LEVELS, GeneratorConfig
from parkzero.scenario.layouts.draft import Retry
from parkzero.scenario.model import Level, ParkingKind, ScenarioMeta
from parkzero.scenario.sets import SPLITS, ScenarioSpec, as_kind, as_level, as_split

MAX_ATTEMPTS = 100  # layouts drawn for one scenario before the generator gives up

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class Cell:
    """Scenario `index` of the (kind, level) cell of a split, under a config."""

    kind: ParkingKind
    level: Level
    split: str
    index: int
    config: GeneratorConfig

    @staticmethod
    def checked(
        kind: str | ParkingKind, level: str | Level, split: str, index: int, config: GeneratorConfig
    ) -> Cell:
        """The cell of the public functions' arguments; a ValueError names a bad one."""
        kind, level, split = as_kind(kind), as_level(level), as_split(split)
        if not isinstance(config, GeneratorConfig):
            raise ValueError(f"config must be a GeneratorConfig, got {type(config).__name__}")
        size = config.split_size(split)
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
            raise ValueError(f"index must be an integer, got {index!r}")
        if not 0 <= index < size:
            raise ValueError(
                f"index {index} outside the {split} split's [0, {size}) "
                f"(size_per_cell {config.size_per_cell})"
            )
        return Cell(kind, level, split, int(index), config)

    def name(self, layout: str) -> str:
        return ScenarioSpec(self.kind.value, self.level.value, self.split, self.index, layout).key

    def meta(self, layout: str) -> ScenarioMeta:
        c = self
        return ScenarioMeta(c.kind.value, c.level.value, c.split, c.index, c.config.seed, layout)

    def rng(self, *stream: int) -> np.random.Generator:
        """The scenario's only source of randomness: seeded by [seed, split id, kind id, level id,
        index], then the layout's own stream words (none for aisle, which came first)."""
        ids = [
            self.config.seed,
            SPLITS.index(self.split),
            KINDS.index(self.kind),
            LEVELS.index(self.level),
            self.index,
            *stream,
        ]
        return np.random.default_rng(ids)


def redraw(name: str, draw: Callable[[int], T]) -> T:
    """draw(attempt) for attempt 1, 2, ... until one raises no `Retry` (every draw continues the
    same random stream); a RuntimeError after MAX_ATTEMPTS failures."""
    for attempt in range(1, MAX_ATTEMPTS + 1):
        try:
            return draw(attempt)
        except Retry:
            continue
    raise RuntimeError(f"{name}: no valid layout in {MAX_ATTEMPTS} draws")


__all__ = ["MAX_ATTEMPTS", "Cell", "redraw"]
