"""Where one MCTS planning iteration spends its time, phase by phase.

    .venv/bin/python benchmarks/profile_mcts.py [--n 210] [--iterations 10] [--checkpoint default]
                                             [--connect-children 3] [BENCH_OVERRIDE ...]

Runs the first --iterations iterations of the benchmark's planning-mode MCTS (conf/bench.yaml and
conf/planner/mcts.yaml: from the spot out; the shipped model by default) on the first --n val
scenarios of its round-robin order, with a timer around each phase (harness.PhaseTimer, every
call counted), and prints milliseconds per iteration. The phases are timed in the Python round
(search.run_lockstep, as self-play runs it): a plan (Search.run) runs the same collect,
evaluation and finish in the core, without the NodeBatch arrays and the Python between them.
Early iterations are what a median time-to-quality consists of (about 7 iterations on val).
"""

from __future__ import annotations

import harness
import numpy as np
import torch

from parkzero.collision import CollisionWorld
from parkzero.composition.evaluator import evaluator_from, model_label
from parkzero.learning.features import FeatureRenderer
from parkzero.planning.mcts import search as search_module
from parkzero.planning.mcts.search import Search, run_lockstep
from parkzero.scenario.generator import generate_spec


def phases(evaluator) -> list[harness.Phase]:
    """The phases of one planning round; indented labels are parts of the phase above. Selection,
    the goal shots, expansion and backup run inside the core's collect and finish."""
    return [
        ("1), 2.1), 2) collect (in the core)", Search, "collect", False),
        ("3) NodeBatch arrays (batch_of)", search_module, "batch_of", False),
        ("3) evaluation (whole)", type(evaluator), "evaluate", False),
        ("    feature render", FeatureRenderer, "render_into", False),
        ("4) finish: priors, backup, children's shots", Search, "finish", False),
    ]


def main() -> None:
    parser = harness.parser(__doc__, harness.BENCH_OVERRIDES)
    parser.add_argument("--n", type=int, default=210)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--checkpoint", default="default")
    parser.add_argument(
        "--connect-children", type=int, default=None, help="mcts.connect_children (default: conf's)"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    children = (
        [] if args.connect_children is None else [f"mcts.connect_children={args.connect_children}"]
    )
    job = harness.job(
        [
            "planners=[mcts]",
            f"n={args.n}",
            f"checkpoint={args.checkpoint}",
            f"mcts.max_expansions={args.iterations}",
            *children,
            *args.overrides,
        ]
    )
    evaluator = evaluator_from(job.model, job.mcts_cfg.actions)
    total_s, iterations = 0.0, 0
    with harness.PhaseTimer(phases(evaluator)) as timer:
        for spec in job.specs:
            scenario = generate_spec(spec, job.generator)
            search = Search(
                scenario,
                CollisionWorld(scenario, job.collision),
                job.mcts_cfg,
                np.random.default_rng(job.mcts_cfg.seed),
            )
            run_lockstep([search], evaluator)
            total_s += search.elapsed_s()
            iterations += search.expansions
    print(
        f"model: {model_label(job.model)}; {args.n} scenarios x <= {args.iterations} iterations"
        f" = {iterations}"
    )
    print(f"{'all of an iteration':>38}: {1e3 * total_s / iterations:.3f} ms")
    for label, *_ in timer.phases:
        print(f"{label:>38}: {1e3 * timer.seconds[label] / iterations:.3f} ms")


if __name__ == "__main__":
    main()
