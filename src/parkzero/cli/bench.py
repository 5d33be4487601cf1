"""parkzero-bench: every planner on the same generated scenarios -> results.json, summary.md, figures."""

from __future__ import annotations

import json
import os
import platform
import sys
import time

from omegaconf import DictConfig
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from parkzero.atomic import atomic_write_text
from parkzero.bench.runner import run
from parkzero.bench.summary import markdown, summarise
from parkzero.cli.config import entry_point, plain
from parkzero.composition.evaluator import model_label
from parkzero.composition.jobs import bench_job
from parkzero.viz.bench_figures import plot_bench, plot_kept


def bench(cfg: DictConfig) -> int:
    root = plain(cfg)
    job = bench_job(root)
    out = job.out
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    kept: list[dict] = []
    t0 = time.perf_counter()
    columns = (
        TextColumn("[bold]bench"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.description}"),
    )
    with Progress(*columns, transient=False, console=None) as progress:
        task = progress.add_task("", total=len(job.specs))
        for _, case_rows, case_kept in run(job):
            rows.extend(case_rows)
            if case_kept:
                kept.append(case_kept)
            solved = sum(r["found"] for r in rows)
            progress.update(task, advance=1, description=f"{solved}/{len(rows)} runs found a path")
    summary = summarise(rows, job.epsilon)
    checkpoint = (
        model_label(job.model) if job.mcts_cfg is not None and job.model is not None else None
    )
    meta = {
        "command": "parkzero-bench " + " ".join(sys.argv[1:]),
        "planners": list(job.planners),
        "split": job.options.split,
        "n": job.options.n,
        "workers": job.workers,
        "checkpoint": checkpoint or "none (uniform evaluator)",
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor(),
            "cpus": os.cpu_count(),
        },
        "wall_time_s": time.perf_counter() - t0,
        "config": root,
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
