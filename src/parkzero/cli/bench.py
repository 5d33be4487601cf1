"""parkzero-bench: every planner on the same generated scenarios -> results.json, summary.md, figures."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from parkzero.bench.runner import BenchSetup, cases, run
from parkzero.bench.summary import markdown, summarise
from parkzero.cli.config import ConfigError, entry_point
from parkzero.cli.factory import (
    PLANNERS,
    collision_config,
    generator_config,
    planner_config,
    resolve_checkpoint,
)
from parkzero.planning.common import Discretisation
from parkzero.scenario.io import atomic_write_text


def _discretisations(cfg: DictConfig, default: Discretisation) -> tuple[Discretisation, ...]:
    if cfg.discretisations is None:
        return (default,)
    out = []
    for i, pair in enumerate(OmegaConf.to_container(cfg.discretisations)):
        if not (isinstance(pair, list) and len(pair) == 2):
            raise ConfigError(f"discretisations[{i}] must be [xy_m, yaw_rad], got {pair!r}")
        try:
            out.append(Discretisation(float(pair[0]), float(pair[1])))
        except ValueError as err:
            raise ConfigError(f"discretisations[{i}]: {err}") from None
    return tuple(out)


def bench(cfg: DictConfig) -> int:
    planners = tuple(cfg.planners)
    for p in planners:
        if p not in PLANNERS:
            raise ConfigError(f"planners: unknown planner {p!r}; known: {list(PLANNERS)}")
    if not (isinstance(cfg.n, int) and cfg.n >= 1):
        raise ConfigError(f"n must be an integer >= 1, got {cfg.n!r}")
    hybrid_cfg = (
        planner_config("hybrid_astar", cfg.hybrid_astar, cfg, "hybrid_astar")
        if "hybrid_astar" in planners
        else None
    )
    mcts_cfg = planner_config("mcts", cfg.mcts, cfg, "mcts") if "mcts" in planners else None
    default_disc = (hybrid_cfg or mcts_cfg).discretisation
    checkpoint = resolve_checkpoint(cfg.checkpoint) if "mcts" in planners else None
    setup = BenchSetup(
        planners=planners,
        hybrid_cfg=hybrid_cfg,
        mcts_cfg=mcts_cfg,
        collision=collision_config(cfg),
        generator=generator_config(cfg),
        discretisations=_discretisations(cfg, default_disc),
        epsilon=float(cfg.epsilon),
        checkpoint=None if checkpoint is None else str(checkpoint),
        keep_paths=int(cfg.figures),
    )
    all_cases = cases(list(cfg.kinds), list(cfg.levels), cfg.split, cfg.n, cfg.start_index)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    kept: list[dict] = []
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    t0 = time.perf_counter()
    columns = (
        TextColumn("[bold]bench"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.description}"),
    )
    with Progress(*columns, transient=False, console=None) as progress:
        task = progress.add_task("", total=len(all_cases))
        for _, case_rows, case_kept in run(setup, all_cases, workers=int(cfg.workers)):
            rows.extend(case_rows)
            if case_kept:
                kept.append(case_kept)
            solved = sum(r["found"] for r in rows)
            progress.update(task, advance=1, description=f"{solved}/{len(rows)} runs found a path")
    summary = summarise(rows, setup.epsilon)
    meta = {
        "command": "parkzero-bench " + " ".join(sys.argv[1:]),
        "planners": list(planners),
        "split": cfg.split,
        "n": cfg.n,
        "workers": cfg.workers,
        "checkpoint": setup.checkpoint or "none (uniform evaluator)",
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor(),
            "cpus": os.cpu_count(),
        },
        "wall_time_s": time.perf_counter() - t0,
        "config": OmegaConf.to_container(cfg, resolve=True),
    }
    atomic_write_text(
        out / "results.json",
        json.dumps({"meta": meta, "scenarios": rows, "summary": summary}, indent=1) + "\n",
    )
    atomic_write_text(
        out / "summary.md",
        markdown(
            summary, f"# parkzero-bench\n\n`{meta['command']}`\n\ncheckpoint: {meta['checkpoint']}"
        ),
    )
    from parkzero.viz.bench_figures import plot_bench, plot_kept

    plot_bench(rows, out / "planning_times.png")
    for item in kept:
        plot_kept(item, out)
    print(
        json.dumps(
            {
                "out": str(out),
                "runs": len(rows),
                "ratio": summary["ratio"],
                "invalid_paths": summary["invalid_paths"],
            }
        )
    )
    return 0


main = entry_point("parkzero-bench", "bench", bench)


if __name__ == "__main__":
    main()
