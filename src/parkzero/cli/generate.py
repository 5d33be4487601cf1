"""parkzero-generate: write one JSON per generated scenario and an overview PNG grid."""

from __future__ import annotations

import json
from pathlib import Path

from omegaconf import DictConfig

from parkzero.cli.config import ConfigError, entry_point
from parkzero.cli.factory import generator_config
from parkzero.scenario import Level, ParkingKind, save
from parkzero.scenario.generator import generate


def _choices(value, enum_type, name: str) -> list[str]:
    allowed = [m.value for m in enum_type]
    values = allowed if value == "all" else ([value] if isinstance(value, str) else list(value))
    for v in values:
        if v not in allowed:
            raise ConfigError(f"{name} must be one of {allowed} or 'all', got {v!r}")
    return values


def generate_files(cfg: DictConfig) -> int:
    gen = generator_config(cfg)
    if cfg.seed != gen.seed:
        gen = type(gen)(size_per_cell=gen.size_per_cell, seed=int(cfg.seed))
    kinds = _choices(cfg.kind, ParkingKind, "kind")
    levels = _choices(cfg.level, Level, "level")
    if not (isinstance(cfg.n, int) and cfg.n >= 1):
        raise ConfigError(f"n must be an integer >= 1, got {cfg.n!r}")
    out = Path(cfg.out)
    written, scenarios = [], []
    for kind in kinds:
        for level in levels:
            for index in range(cfg.start_index, cfg.start_index + cfg.n):
                try:
                    scenario = generate(kind, level, cfg.split, index, gen)
                except ValueError as err:
                    raise ConfigError(str(err)) from None
                path = out / f"{scenario.name}.json"
                save(scenario, path)
                written.append(str(path))
                scenarios.append(scenario)
    overview = None
    if cfg.overview:
        from parkzero.viz import plot_overview

        overview = out / "overview.png"
        plot_overview(scenarios[:60], overview)
    print(
        json.dumps(
            {
                "written": len(written),
                "out": str(out),
                "overview": None if overview is None else str(overview),
            }
        )
    )
    return 0


main = entry_point("parkzero-generate", "generate", generate_files)


if __name__ == "__main__":
    main()
