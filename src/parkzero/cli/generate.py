"""parkzero-generate: write one JSON per generated scenario and an overview PNG grid."""

from __future__ import annotations

import json

from omegaconf import DictConfig

from parkzero.cli.config import entry_point, plain
from parkzero.composition.jobs import generate_job
from parkzero.errors import ConfigError
from parkzero.scenario import save
from parkzero.scenario.generator import generate_spec
from parkzero.viz import plot_overview

OVERVIEW_MAX = 60  # scenarios drawn in overview.png


def generate_files(cfg: DictConfig) -> int:
    job = generate_job(plain(cfg))
    written, scenarios = [], []
    for spec in job.specs:
        try:
            scenario = generate_spec(spec, job.generator)
        except ValueError as err:
            raise ConfigError(str(err)) from None
        path = job.out / f"{scenario.name}.json"
        save(scenario, path)
        written.append(str(path))
        scenarios.append(scenario)
    overview = None
    if job.overview:
        overview = job.out / "overview.png"
        plot_overview(scenarios[:OVERVIEW_MAX], overview)
    print(
        json.dumps(
            {
                "written": len(written),
                "out": str(job.out),
                "overview": None if overview is None else str(overview),
            }
        )
    )
    return 0


main = entry_point("parkzero-generate", "generate", generate_files)


if __name__ == "__main__":
    main()
