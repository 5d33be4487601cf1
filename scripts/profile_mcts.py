"""Where one MCTS planning iteration spends its time, phase by phase.

    .venv/bin/python scripts/profile_mcts.py [--n 210] [--iterations 10] [--checkpoint default]
                                             [--connect-children 3]

Runs the first --iterations iterations of planning-mode MCTS (from the spot out, the shipped model
by default) on the first --n val scenarios of the benchmark's round-robin order, with a timer around
each phase, and prints milliseconds per iteration. The timers add a few microseconds per call.
Early iterations are what a median time-to-quality consists of (about 7 iterations on val).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np
import torch

from parkzero.bench.runner import cases
from parkzero.cli.factory import make_evaluator
from parkzero.collision import CollisionWorld
from parkzero.collision.world import CollisionWorld as _World
from parkzero.learning.features import FeatureRenderer
from parkzero.planning.common import Direction
from parkzero.planning.connection import GoalConnector
from parkzero.planning.mcts import MCTSConfig, plan
from parkzero.planning.mcts.search import Search
from parkzero.scenario.generator import generate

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
        "--connect-children", type=int, default=3, help="mcts.connect_children (planning default 3)"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    evaluator, source = make_evaluator(args.checkpoint, 14)
    phases = [
        (Search, "select", "1) selection"),
        (Search, "_test_connections", "2.1) connection tests (leaf + children)"),
        (GoalConnector, "_check", "    sampling + collision + safety"),
        (Search, "_expand", "2) expansion (14 arcs, whole)"),
        (_World, "motion_collides", "    any motion_collides call"),
        (type(evaluator), "evaluate", "3) evaluation (whole)"),
        (FeatureRenderer, "render", "    feature render"),
        (Search, "set_priors", "4) priors"),
        (Search, "backpropagate", "   backpropagation"),
    ]
    for owner, name, label in phases:
        _timed(owner, name, label)
    config = MCTSConfig(
        direction=Direction.FROM_GOAL,
        max_expansions=args.iterations,
        connect_children=args.connect_children,
    )
    total_s, iterations = 0.0, 0
    for case in cases(
        ["parallel", "perpendicular", "diagonal"], ["normal", "complex"], "val", args.n
    ):
        scenario = generate(case.kind, case.level, case.split, case.index)
        world = CollisionWorld(scenario)
        result = plan(scenario, world, config, evaluator, np.random.default_rng(0))
        total_s += result.planning_time_s
        iterations += result.expansions
    print(f"model: {source}; {args.n} scenarios x <= {args.iterations} iterations = {iterations}")
    print(f"{'all of an iteration':>38}: {1e3 * total_s / iterations:.3f} ms")
    for _, _, label in phases:
        print(f"{label:>38}: {1e3 * TOTALS[label] / iterations:.3f} ms")


if __name__ == "__main__":
    main()
