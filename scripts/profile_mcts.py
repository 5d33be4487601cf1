"""Where one MCTS planning iteration spends its time, phase by phase.

    .venv/bin/python scripts/profile_mcts.py [--n 210] [--iterations 10] [--checkpoint default]
                                             [--connect-children 3] [BENCH_OVERRIDE ...]

Runs the first --iterations iterations of the benchmark's planning-mode MCTS (conf/bench.yaml and
conf/planner/mcts.yaml: from the spot out; the shipped model by default) on the first --n val
scenarios of its round-robin order, with a timer around each phase, and prints milliseconds per
iteration. The timers add a few microseconds per call.
Early iterations are what a median time-to-quality consists of (about 7 iterations on val).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import torch

from parkzero.cli.config import compose_plain
from parkzero.collision import CollisionWorld
from parkzero.composition.evaluator import evaluator_from, model_label
from parkzero.composition.jobs import bench_job
from parkzero.composition.planners import make_planner
from parkzero.learning.features import FeatureRenderer
from parkzero.planning.connection import GoalConnector
from parkzero.planning.mcts.search import Search
from parkzero.scenario.generator import generate_spec

TOTALS: dict[str, float] = defaultdict(float)


def _timed(owner, name: str, label: str) -> None:
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            TOTALS[label] += time.perf_counter() - t0

    setattr(owner, name, wrapper)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=210)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--checkpoint", default="default")
    parser.add_argument(
        "--connect-children", type=int, default=None, help="mcts.connect_children (default: conf's)"
    )
    parser.add_argument("overrides", nargs="*", help="overrides of conf/bench.yaml")
    args = parser.parse_args()
    torch.set_num_threads(1)
    children = (
        [] if args.connect_children is None else [f"mcts.connect_children={args.connect_children}"]
    )
    job = bench_job(
        compose_plain(
            "bench",
            [
                "planners=[mcts]",
                f"n={args.n}",
                f"checkpoint={args.checkpoint}",
                f"mcts.max_expansions={args.iterations}",
                *children,
                *args.overrides,
            ],
        )
    )
    evaluator = evaluator_from(job.model, job.mcts_cfg.actions)
    source = model_label(job.model)
    phases = [
        (Search, "select", "1) selection"),
        (Search, "_test_connections", "2.1) connection tests (leaf + children)"),
        (GoalConnector, "_check", "    sampling + collision + safety"),
        (Search, "_expand", "2) expansion (14 arcs, whole)"),
        (CollisionWorld, "motion_collides", "    any motion_collides call"),
        (type(evaluator), "evaluate", "3) evaluation (whole)"),
        (FeatureRenderer, "render", "    feature render"),
        (Search, "set_priors", "4) priors"),
        (Search, "backpropagate", "   backpropagation"),
    ]
    for owner, name, label in phases:
        _timed(owner, name, label)
    plan = make_planner(job.mcts_cfg, evaluator)
    total_s, iterations = 0.0, 0
    for spec in job.specs:
        scenario = generate_spec(spec, job.generator)
        result = plan(scenario, CollisionWorld(scenario, job.collision))
        total_s += result.planning_time_s
        iterations += result.expansions
    print(f"model: {source}; {args.n} scenarios x <= {args.iterations} iterations = {iterations}")
    print(f"{'all of an iteration':>38}: {1e3 * total_s / iterations:.3f} ms")
    for _, _, label in phases:
        print(f"{label:>38}: {1e3 * TOTALS[label] / iterations:.3f} ms")


if __name__ == "__main__":
    main()
