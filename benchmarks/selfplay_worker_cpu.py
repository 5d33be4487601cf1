"""Self-play's own cost: replay rows and episodes per CPU-second of one warm self-play worker.

    PYTHONPATH=TREE/src .venv/bin/python benchmarks/selfplay_worker_cpu.py [--tasks 6]
        [--episodes-per-task 4] [--seed 0] [--out DIR] [TRAIN_OVERRIDE ...]

One SelfPlayWorker Ray actor (local Ray, loopback only) with a freshly initialised network plays
--tasks tasks of --episodes-per-task random train-split scenarios each, drawn as self-play draws
them (train.layouts x kinds x levels, round-robin). The clock is the worker process's own CPU
time (user + system, psutil) around the measured tasks only: the actor's start-up and one warm-up
task on other scenarios come before it, and the driver's work is not in it. Prints one JSON line
(episodes, replay rows, MCTS expansions, CPU and wall seconds, and the rates).

It uses only what every tree since the compiled core's baseline has (the train config,
training_setup, SelfPlayWorker.play and .identity, random_round_robin), so bench_nodes.py runs it
unchanged under an old tree's src/ to compare self-play at equal settings.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

import numpy as np
import psutil
import ray
import torch

from parkzero.cli.config import compose_plain
from parkzero.distributed import local_ray
from parkzero.distributed.actors import SelfPlayWorker
from parkzero.distributed.setup import training_setup
from parkzero.learning.net import PolicyValueNet
from parkzero.scenario.sets import random_round_robin


def _cpu_s(proc: psutil.Process) -> float:
    t = proc.cpu_times()
    return t.user + t.system


def measure(setup, n_tasks: int, per_task: int, seed: int, replay_dir: str) -> dict:
    ctx, train = setup.ctx, setup.train
    torch.manual_seed(seed)
    model = PolicyValueNet(
        ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net
    )
    box = [ray.put(dict(model.state_dict().items()))]
    size = ctx.generator.split_size("train")
    rng = np.random.default_rng(seed)

    def specs(count: int) -> list:
        return random_round_robin(
            train.kinds, train.levels, "train", count, size, rng, train.layouts
        )

    actor = SelfPlayWorker.remote("cpu0", replay_dir, ctx)
    worker = psutil.Process(ray.get(actor.identity.remote())["pid"])
    ray.get(actor.play.remote(0, box, specs(2), [seed, 10_000]))  # warm: weights, imports, caches
    tasks = [specs(per_task) for _ in range(n_tasks)]
    cpu0, wall0 = _cpu_s(worker), time.perf_counter()
    stats = [ray.get(actor.play.remote(0, box, s, [seed, i])) for i, s in enumerate(tasks)]
    cpu, wall = _cpu_s(worker) - cpu0, time.perf_counter() - wall0
    ray.kill(actor)
    episodes = sum(s["episodes"] for s in stats)
    rows = sum(s["samples"] for s in stats)
    return {
        "tasks": n_tasks,
        "episodes": episodes,
        "replay_rows": rows,
        "expansions": sum(s["expansions"] for s in stats),
        "worker_cpu_s": cpu,
        "wall_s": wall,
        "episodes_per_cpu_s": episodes / cpu,
        "rows_per_cpu_s": rows / cpu,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--tasks", type=int, default=6)
    parser.add_argument("--episodes-per-task", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="the replay shards' folder (default: a temp)")
    parser.add_argument("overrides", nargs="*", help="overrides of conf/train.yaml")
    args = parser.parse_args()
    if args.tasks < 1 or args.episodes_per_task < 1:
        parser.error(
            f"--tasks and --episodes-per-task must be >= 1, got {args.tasks}, "
            f"{args.episodes_per_task}"
        )
    setup = training_setup(compose_plain("train", args.overrides))  # a bad value: refused here
    with tempfile.TemporaryDirectory(prefix="selfplay-cpu-") as tmp:
        local_ray.start(num_cpus=1)  # loopback only
        try:
            row = measure(setup, args.tasks, args.episodes_per_task, args.seed, args.out or tmp)
        finally:
            local_ray.stop()
    print(json.dumps({"overrides": args.overrides, **row}))


if __name__ == "__main__":
    main()
