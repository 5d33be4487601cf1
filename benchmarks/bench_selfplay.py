"""Self-play and learner throughput on this machine: episodes/min and MCTS simulations/s with 1 and 2
Ray workers, and learner samples/s.

    .venv/bin/python benchmarks/bench_selfplay.py [--tasks 6] [--episodes-per-task 4]
        [--learner-steps 60] [--out DIR] [TRAIN_OVERRIDE ...]

Self-play draws the train config's cells (train.layouts x kinds x levels) as its tasks do.
"""

from __future__ import annotations

import json

import harness
import numpy as np
import ray
import torch

from parkzero.cli.config import compose_plain
from parkzero.distributed import local_ray
from parkzero.distributed.actors import SelfPlayWorker
from parkzero.distributed.setup import training_setup
from parkzero.learning.learner import Learner
from parkzero.learning.net import PolicyValueNet
from parkzero.learning.replay import ReplayReader
from parkzero.scenario.sets import random_round_robin


def selfplay(setup, workers: int, n_tasks: int, per_task: int, replay_dir: str) -> dict:
    ctx = setup.ctx
    model = PolicyValueNet(
        ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net
    )
    box = [ray.put({k: v for k, v in model.state_dict().items()})]
    actors = [SelfPlayWorker.remote(f"b{i}", replay_dir, ctx) for i in range(workers)]
    ray.get([a.identity.remote() for a in actors])  # started and warm before the clock
    rng = np.random.default_rng(0)
    train, size = setup.train, ctx.generator.split_size("train")
    specs = [
        random_round_robin(train.kinds, train.levels, "train", per_task, size, rng, train.layouts)
        for _ in range(n_tasks)
    ]
    wall, stats = harness.timed(
        lambda: ray.get(
            [actors[i % workers].play.remote(0, box, s, [0, i]) for i, s in enumerate(specs)]
        )
    )
    for a in actors:
        ray.kill(a)
    episodes = sum(s["episodes"] for s in stats)
    expansions = sum(s["expansions"] for s in stats)
    return {
        "workers": workers,
        "tasks": n_tasks,
        "episodes": episodes,
        "wall_s": round(wall, 2),
        "episodes_per_min": round(episodes / wall * 60, 1),
        "simulations_per_s": round(expansions / wall, 1),
        "samples_per_s": round(sum(s["samples"] for s in stats) / wall, 1),
    }


def learner_rate(setup, replay_dir: str, steps: int) -> dict:
    torch.set_num_threads(1)
    ctx = setup.ctx
    window = ReplayReader(replay_dir).read_window(20_000)
    model = PolicyValueNet(
        ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net
    )
    learner = Learner(model, ctx.features, setup.learner)
    learner.train_steps(window, 3)
    wall, _ = harness.timed(lambda: learner.train_steps(window, steps))
    return {
        "learner_steps": steps,
        "batch": setup.learner.batch_size,
        "window_rows": len(window),
        "learner_samples_per_s": round(steps * setup.learner.batch_size / wall, 1),
    }


def main() -> None:
    parser = harness.parser(__doc__, "overrides of conf/train.yaml")
    parser.add_argument("--tasks", type=int, default=6)
    parser.add_argument("--episodes-per-task", type=int, default=4)
    parser.add_argument("--learner-steps", type=int, default=60)
    parser.add_argument("--out", default="/tmp/parkzero-bench-selfplay")
    args = parser.parse_args()
    setup = training_setup(compose_plain("train", args.overrides))
    local_ray.start(num_cpus=2)  # loopback only
    rows = [
        selfplay(setup, w, args.tasks, args.episodes_per_task, f"{args.out}/replay-{w}")
        for w in (1, 2)
    ]
    local_ray.stop()
    rows.append(learner_rate(setup, f"{args.out}/replay-2", args.learner_steps))
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
