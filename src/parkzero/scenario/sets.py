"""Which scenarios: the kinds, levels and splits of the generated data set, a scenario's id, and
the one round-robin over kinds x levels that every benchmark, evaluation and self-play set uses."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from parkzero.scenario.model import Level, ParkingKind

SPLITS = ("train", "test", "val")


def as_kind(kind: str | ParkingKind) -> ParkingKind:
    try:
        return ParkingKind(kind)
    except ValueError:
        names = [k.value for k in ParkingKind]
        raise ValueError(f"unknown parking kind {kind!r}; one of {names}") from None


def as_level(level: str | Level) -> Level:
    try:
        return Level(level)
    except ValueError:
        names = [lv.value for lv in Level]
        raise ValueError(f"unknown level {level!r}; one of {names}") from None


def as_split(split: str) -> str:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; one of {list(SPLITS)}")
    return split


@dataclass(frozen=True, slots=True)
class ScenarioSpec:
    """One generated scenario: scenario `index` of the (kind, level) cell of a split."""

    kind: str
    level: str
    split: str
    index: int

    @property
    def key(self) -> str:
        """The generated scenario's name, e.g. ``parallel-normal-val-000003``."""
        return f"{self.kind}-{self.level}-{self.split}-{self.index:06d}"


def cells(
    kinds: Iterable[str | ParkingKind], levels: Iterable[str | Level]
) -> list[tuple[str, str]]:
    """(kind, level) cells in round-robin order: every kind of the first level, then the next."""
    kinds_ = [as_kind(k).value for k in kinds]
    levels_ = [as_level(lv).value for lv in levels]
    if not kinds_ or not levels_:
        raise ValueError("a scenario set needs at least one kind and one level")
    return [(k, lv) for lv in levels_ for k in kinds_]


def round_robin(
    kinds: Iterable[str | ParkingKind],
    levels: Iterable[str | Level],
    split: str,
    n: int,
    start_index: int = 0,
) -> list[ScenarioSpec]:
    """n scenarios round-robin over the cells, so any prefix is balanced across them: index
    start_index of every cell first, then start_index + 1, ..."""
    cs, split = cells(kinds, levels), as_split(split)
    return [ScenarioSpec(*cs[i % len(cs)], split, start_index + i // len(cs)) for i in range(n)]


def random_round_robin(
    kinds: Iterable[str | ParkingKind],
    levels: Iterable[str | Level],
    split: str,
    n: int,
    split_size: int,
    rng: np.random.Generator,
) -> list[ScenarioSpec]:
    """n scenarios cycling through the cells from a random one, each at a random index of the
    split (split_size scenarios per cell), as self-play draws them."""
    cs, split = cells(kinds, levels), as_split(split)
    start = int(rng.integers(len(cs)))
    return [
        ScenarioSpec(*cs[(start + i) % len(cs)], split, int(rng.integers(split_size)))
        for i in range(n)
    ]


__all__ = [
    "SPLITS",
    "ScenarioSpec",
    "as_kind",
    "as_level",
    "as_split",
    "cells",
    "random_round_robin",
    "round_robin",
]
