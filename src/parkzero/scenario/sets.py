"""Which scenarios: the kinds, levels and splits of the generated data set, a scenario's id, and
the one round-robin over kinds x levels that every benchmark, evaluation and self-play set uses."""

from __future__ import annotations

import enum
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from parkzero.scenario.model import Level, ParkingKind, SceneLayout

SPLITS = ("train", "test", "val")
LAYOUTS = tuple(layout.value for layout in SceneLayout)


_E = TypeVar("_E", bound=enum.Enum)


def _member(cls: type[_E], value: object, what: str) -> _E:
    """cls(value), or a ValueError naming the value and the allowed ones."""
    try:
        return cls(value)
    except ValueError:
        names = [m.value for m in cls]
        raise ValueError(f"unknown {what} {value!r}; one of {names}") from None


def as_kind(kind: str | ParkingKind) -> ParkingKind:
    return _member(ParkingKind, kind, "parking kind")


def as_level(level: str | Level) -> Level:
    return _member(Level, level, "level")


def as_layout(layout: str | SceneLayout) -> str:
    return _member(SceneLayout, layout, "layout").value


def as_split(split: str) -> str:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; one of {list(SPLITS)}")
    return split


@dataclass(frozen=True, slots=True)
class ScenarioSpec:
    """One generated scenario: scenario `index` of the (kind, level) cell of a split, in a layout
    (`aisle`, the first generator, or `lot`, car parks)."""

    kind: str
    level: str
    split: str
    index: int
    layout: str = "aisle"

    @property
    def key(self) -> str:
        """The generated scenario's name, e.g. ``parallel-normal-val-000003`` (aisle) or
        ``lot-parallel-normal-val-000003``."""
        name = f"{self.kind}-{self.level}-{self.split}-{self.index:06d}"
        return name if self.layout == "aisle" else f"{self.layout}-{name}"


def cells(
    kinds: Iterable[str | ParkingKind], levels: Iterable[str | Level]
) -> list[tuple[str, str]]:
    """(kind, level) cells in round-robin order: every kind of the first level, then the next."""
    kinds_ = [as_kind(k).value for k in kinds]
    levels_ = [as_level(lv).value for lv in levels]
    if not kinds_ or not levels_:
        raise ValueError("a scenario set needs at least one kind and one level")
    return [(k, lv) for lv in levels_ for k in kinds_]


def layout_cells(
    kinds: Iterable[str | ParkingKind],
    levels: Iterable[str | Level],
    layouts: Iterable[str | SceneLayout] = ("aisle",),
) -> list[tuple[str, str, str]]:
    """(layout, kind, level) cells in round-robin order: the kind x level cells of the first
    layout, then the next."""
    layouts_ = [as_layout(layout) for layout in layouts]
    if not layouts_:
        raise ValueError("a scenario set needs at least one layout")
    cs = cells(kinds, levels)
    return [(layout, k, lv) for layout in layouts_ for k, lv in cs]


def round_robin(
    kinds: Iterable[str | ParkingKind],
    levels: Iterable[str | Level],
    split: str,
    n: int,
    start_index: int = 0,
    layouts: Iterable[str | SceneLayout] = ("aisle",),
) -> list[ScenarioSpec]:
    """n scenarios round-robin over the (layout, kind, level) cells, so any prefix is balanced
    across them: index start_index of every cell first, then start_index + 1, ..."""
    cs, split = layout_cells(kinds, levels, layouts), as_split(split)
    return [
        ScenarioSpec(k, lv, split, start_index + i // len(cs), layout)
        for i, (layout, k, lv) in ((i, cs[i % len(cs)]) for i in range(n))
    ]


def random_round_robin(
    kinds: Iterable[str | ParkingKind],
    levels: Iterable[str | Level],
    split: str,
    n: int,
    split_size: int,
    rng: np.random.Generator,
    layouts: Iterable[str | SceneLayout] = ("aisle",),
) -> list[ScenarioSpec]:
    """n scenarios cycling through the (layout, kind, level) cells from a random one, each at a
    random index of the split (split_size scenarios per cell), as self-play draws them."""
    cs, split = layout_cells(kinds, levels, layouts), as_split(split)
    start = int(rng.integers(len(cs)))
    out = []
    for i in range(n):
        layout, kind, level = cs[(start + i) % len(cs)]
        out.append(ScenarioSpec(kind, level, split, int(rng.integers(split_size)), layout))
    return out


__all__ = [
    "LAYOUTS",
    "SPLITS",
    "ScenarioSpec",
    "as_kind",
    "as_layout",
    "as_level",
    "as_split",
    "cells",
    "layout_cells",
    "random_round_robin",
    "round_robin",
]
