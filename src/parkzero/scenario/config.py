"""The generated data set's shape, shared by every layout: how many scenarios a (kind, level) cell
holds, the seed, the splits' shares, and the order of kinds and levels whose positions are the
words of every scenario's seed (so reordering them would change every scene)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parkzero.scenario.model import Level, ParkingKind
from parkzero.scenario.sets import as_split

SPLIT_FRACTIONS = {"train": 0.70, "test": 0.15, "val": 0.15}

KINDS = tuple(ParkingKind)
LEVELS = tuple(Level)


@dataclass(frozen=True, slots=True)
class GeneratorConfig:
    """How many scenarios each (kind, level) cell holds and the seed of the whole data set."""

    size_per_cell: int = 1000  # over all splits; the splits get 70 / 15 / 15 % of it
    seed: int = 0

    def __post_init__(self) -> None:
        for name, minimum in (("size_per_cell", 20), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"generator.{name} must be an integer, got {value!r}")
            if value < minimum:
                raise ValueError(f"generator.{name} must be >= {minimum}, got {value!r}")

    def split_size(self, split: str) -> int:
        """Scenarios per (kind, level) in this split; the three sizes add up to size_per_cell."""
        split = as_split(split)
        test = round(self.size_per_cell * SPLIT_FRACTIONS["test"])
        val = round(self.size_per_cell * SPLIT_FRACTIONS["val"])
        return {"train": self.size_per_cell - test - val, "test": test, "val": val}[split]


__all__ = ["KINDS", "LEVELS", "SPLIT_FRACTIONS", "GeneratorConfig"]
