"""Procedural parking scenarios: parallel, perpendicular and diagonal, at three difficulty levels,
in one of two layouts (``layout=``):

- ``aisle`` (the default): one slot row beside a clear aisle, the car a few metres from the slot
  (`layouts.aisle`, whose docstring gives the conventions, ranges and levels);
- ``lot``: car parks of aisles, rows, islands and dead ends, the start far away (`layouts.lot`).

This module is the public API over both: a scenario is named by (kind, level, split, index) and a
`GeneratorConfig`, and is the same, to the byte of its JSON, on every machine.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np

from parkzero.scenario.config import KINDS, LEVELS, SPLIT_FRACTIONS, GeneratorConfig
from parkzero.scenario.layouts.aisle import AisleLayout, build_aisle
from parkzero.scenario.layouts.aisle_start import EXTRA_OBSTACLES
from parkzero.scenario.layouts.cell import Cell
from parkzero.scenario.layouts.levels import level_ranges
from parkzero.scenario.layouts.lot import LotLayout, build_lot
from parkzero.scenario.model import Level, ParkingKind, Scenario
from parkzero.scenario.sets import LAYOUTS, SPLITS, ScenarioSpec, as_split, cells, round_robin

LayoutNumbers = AisleLayout | LotLayout  # what a build returns beside the scenario
_BUILDERS: dict[str, Callable[[Cell], tuple[Scenario, LayoutNumbers]]] = {
    "aisle": build_aisle,
    "lot": build_lot,
}


def builder(layout: str) -> Callable[..., tuple[Scenario, LayoutNumbers]]:
    """The layout's build function: (kind, level, split, index, config) -> (scenario, the numbers
    behind it, which `describe` returns as a dict); bad arguments raise a ValueError naming them."""
    if not isinstance(layout, str) or layout not in _BUILDERS:
        raise ValueError(f"unknown layout {layout!r}; one of {list(LAYOUTS)}")
    build = _BUILDERS[layout]

    def checked(
        kind: str | ParkingKind, level: str | Level, split: str, index: int, config: GeneratorConfig
    ) -> tuple[Scenario, LayoutNumbers]:
        return build(Cell.checked(kind, level, split, index, config))

    return checked


def generate(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    index: int,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008 - frozen, so a shared default is safe
    *,
    layout: str = "aisle",
) -> Scenario:
    """Scenario `index` of the (kind, level) cell of a split; the same on every machine."""
    return builder(layout)(kind, level, split, index, config)[0]


def describe(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    index: int,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008
    *,
    layout: str = "aisle",
) -> dict[str, Any]:
    """The layout numbers sampled for the scenario `generate` returns with the same arguments."""
    return builder(layout)(kind, level, split, index, config)[1].as_dict()


def generate_many(
    kind: str | ParkingKind,
    level: str | Level,
    split: str,
    n: int,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008
    start_index: int = 0,
    *,
    layout: str = "aisle",
) -> list[Scenario]:
    """Scenarios start_index .. start_index + n - 1 of one cell."""
    build = builder(layout)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be an integer >= 0, got {n!r}")
    return [build(kind, level, split, i, config)[0] for i in range(start_index, start_index + n)]


def generate_spec(
    spec: ScenarioSpec,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008
) -> Scenario:
    """The scenario a ScenarioSpec names."""
    return generate(spec.kind, spec.level, spec.split, spec.index, config, layout=spec.layout)


def iter_split(
    split: str,
    config: GeneratorConfig = GeneratorConfig(),  # noqa: B008
    kinds: Iterable[str | ParkingKind] | None = None,
    levels: Iterable[str | Level] | None = None,
    *,
    layout: str = "aisle",
) -> Iterator[Scenario]:
    """Every scenario of a split in the one round-robin order (`sets.round_robin`): index 0 of
    every kind x level cell first."""
    builder(layout)  # an unknown layout fails here, not at the first scenario
    kinds_ = KINDS if kinds is None else tuple(kinds)
    levels_ = LEVELS if levels is None else tuple(levels)
    total = len(cells(kinds_, levels_)) * config.split_size(as_split(split))
    for spec in round_robin(kinds_, levels_, split, total, layouts=(layout,)):
        yield generate_spec(spec, config)


__all__ = [
    "EXTRA_OBSTACLES",
    "KINDS",
    "LAYOUTS",
    "LEVELS",
    "SPLITS",
    "SPLIT_FRACTIONS",
    "AisleLayout",
    "GeneratorConfig",
    "LayoutNumbers",
    "LotLayout",
    "builder",
    "describe",
    "generate",
    "generate_many",
    "generate_spec",
    "iter_split",
    "level_ranges",
]
