"""Run planners over generated scenarios and collect one row per (scenario, planner, discretisation).

Each scenario runs the one evaluation protocol (composition.protocol): the Hybrid A* baselines
first (the paper's, and the tuned one), then MCTS until its path meets the quality of the best
path they found (C_path at most (1 + epsilon) times it).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

from parkzero.collision import CollisionWorld
from parkzero.composition.evaluator import evaluator_from
from parkzero.composition.jobs import BenchJob
from parkzero.composition.protocol import best_reference, run_reference, run_to_quality
from parkzero.planning.mcts import Evaluator
from parkzero.scenario.generator import generate_spec
from parkzero.scenario.sets import ScenarioSpec

# The evaluator of this worker process, loaded once by the pool's initializer: a loaded network
# cannot travel to the worker with each case, and loading it costs more than most cases.
_worker_evaluator: Evaluator | None = None


def job_evaluator(job: BenchJob) -> Evaluator | None:
    """The job's MCTS evaluator (None when MCTS does not run)."""
    if job.mcts_cfg is None:
        return None
    return evaluator_from(job.model, job.mcts_cfg.actions)


def run_case(
    job: BenchJob, spec: ScenarioSpec, evaluator: Evaluator | None, keep: bool = False
) -> tuple[list[dict], dict | None]:
    """All planners and discretisations on one scenario; returns rows and (optionally) results."""
    scenario = generate_spec(spec, job.generator)
    world = CollisionWorld(scenario, job.collision)
    rows, kept = [], {"scenario": scenario, "results": {}} if keep else None
    # The tuned baseline plans at its own cells, once, whatever the discretisations swept.
    tuned = None
    if job.tuned_cfg is not None:
        tuned = run_reference(spec, scenario, world, job.tuned_cfg, "hybrid_astar_tuned")
        rows.append(tuned.row)
        if kept is not None:
            kept["results"][("hybrid_astar_tuned", tuned.row["discretisation"])] = tuned.result
    for disc in job.discretisations:
        refs = [] if tuned is None else [tuned.row]
        if job.hybrid_cfg is not None:
            cfg = replace(job.hybrid_cfg, discretisation=disc)
            ha = run_reference(spec, scenario, world, cfg)
            rows.append(ha.row)
            refs.append(ha.row)
            if kept is not None:
                kept["results"][("hybrid_astar", disc.label)] = ha.result
        reference = best_reference(refs)
        if job.mcts_cfg is not None:
            assert evaluator is not None
            cfg = replace(job.mcts_cfg, discretisation=disc)
            mcts = run_to_quality(spec, scenario, world, cfg, evaluator, reference, job.epsilon)
            rows.append(mcts.row)
            if kept is not None:
                kept["results"][("mcts", disc.label)] = mcts.result
    return rows, kept


def _init_worker(job: BenchJob) -> None:
    global _worker_evaluator
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if job.mcts_cfg is not None and job.model is not None:
        # Only a network evaluator needs torch, whose import takes about 3 s on this machine
        # (python -X importtime -c 'import torch'): Hybrid A* and untrained MCTS do without it.
        import torch

        torch.set_num_threads(1)
    _worker_evaluator = job_evaluator(job)


def _run_remote(args: tuple[BenchJob, ScenarioSpec]) -> list[dict]:
    job, spec = args
    return run_case(job, spec, _worker_evaluator)[0]


def run(job: BenchJob) -> Iterator[tuple[int, list[dict], dict | None]]:
    """Yield (case number, rows, kept results) as cases finish; the first keep_paths run
    in-process (with their paths kept for figures), the rest on job.workers processes."""
    specs = list(job.specs)
    evaluator = job_evaluator(job) if job.keep_paths or job.workers <= 1 else None
    for i, spec in enumerate(specs[: job.keep_paths]):
        rows, kept = run_case(job, spec, evaluator, keep=True)
        yield i, rows, kept
    rest = list(enumerate(specs))[job.keep_paths :]
    if job.workers <= 1:
        for i, spec in rest:
            yield i, run_case(job, spec, evaluator)[0], None
        return
    with ProcessPoolExecutor(
        max_workers=job.workers, initializer=_init_worker, initargs=(job,)
    ) as pool:
        for (i, _), rows in zip(
            rest, pool.map(_run_remote, [(job, s) for _, s in rest]), strict=True
        ):
            yield i, rows, None


__all__ = ["job_evaluator", "run", "run_case"]
