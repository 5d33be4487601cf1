"""Self-play per (layout, level) cell: how often training-mode MCTS finds a path within its node
budget, and how many good / bad nodes and samples an episode yields (what the learner gets).

Runs the training's own self-play tasks (the Ray workers, the train config's `selfplay` block) with
the untrained network, or a checkpoint's weights, on each cell in turn; kinds round-robin.

    .venv/bin/python scripts/selfplay_cells.py --episodes 16 --budgets 400 1200 \\
        train.layouts=[aisle,lot] train.levels=[normal,complex,extreme]

One JSON line per budget and cell, then a table.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np
import ray
import torch

from parkzero.cli.config import compose_plain
from parkzero.distributed import local_ray
from parkzero.distributed.actors import SelfPlayWorker
from parkzero.distributed.setup import training_setup
from parkzero.learning.learner import Learner
from parkzero.learning.net import PolicyValueNet
from parkzero.scenario.sets import ScenarioSpec, layout_cells


def _weights(setup, checkpoint: str | None) -> dict:
    ctx = setup.ctx
    if checkpoint:
        return Learner.from_checkpoint(checkpoint).export_weights()
    torch.manual_seed(setup.train.seed)  # the driver's untrained network: the same seed
    model = PolicyValueNet(
        ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net
    )
    return dict(model.state_dict())


def _cell_tasks(setup, layout: str, level: str, episodes: int, per_task: int, rng) -> list:
    """episodes train-split specs of one (layout, level) cell, kinds round-robin, in tasks."""
    kinds = [k for lay, k, lv in layout_cells(setup.train.kinds, [level], [layout])]
    size = setup.ctx.generator.split_size("train")
    specs = [
        ScenarioSpec(kinds[i % len(kinds)], level, "train", int(rng.integers(size)), layout)
        for i in range(episodes)
    ]
    return [specs[i : i + per_task] for i in range(0, len(specs), per_task)]


def run_budget(setup, budget: int, episodes: int, workers: int, replay_dir: str, box) -> list:
    ctx = setup.ctx
    ctx = replace(ctx, selfplay_mcts=replace(ctx.selfplay_mcts, max_expansions=budget))
    actors = [SelfPlayWorker.remote(f"c{i}", replay_dir, ctx) for i in range(workers)]
    ray.get([a.identity.remote() for a in actors])
    rng = np.random.default_rng(setup.train.seed)
    out = []
    try:
        for layout, level in [
            (lay, lv) for lay in setup.train.layouts for lv in setup.train.levels
        ]:
            groups = _cell_tasks(
                setup, layout.value, level.value, episodes, setup.train.episodes_per_task, rng
            )
            t0 = time.perf_counter()
            refs = [
                actors[i % workers].play.remote(0, box, g, [setup.train.seed, budget, i])
                for i, g in enumerate(groups)
            ]
            stats = ray.get(refs)
            wall = time.perf_counter() - t0
            eps = [e for s in stats for e in s["per_episode"]]
            stops: dict[str, int] = {}
            for e in eps:
                stops[e["stop_reason"]] = stops.get(e["stop_reason"], 0) + 1
            out.append(
                {
                    "max_expansions": budget,
                    "cell": f"{layout.value}-{level.value}",
                    "episodes": len(eps),
                    "path_rate": float(np.mean([e["found"] for e in eps])),
                    "good_per_episode": float(np.mean([e["good"] for e in eps])),
                    "bad_per_episode": float(np.mean([e["bad"] for e in eps])),
                    "samples_per_episode": float(np.mean([e["samples"] for e in eps])),
                    "expansions_per_episode": float(np.mean([e["expansions"] for e in eps])),
                    "episodes_per_min": round(len(eps) / wall * 60, 1),
                    # per second a worker spent searching (load on the machine shows here)
                    "expansions_per_search_s": round(
                        sum(e["expansions"] for e in eps) / sum(s["search_s"] for s in stats), 1
                    ),
                    "samples_per_search_min": round(
                        60 * sum(e["samples"] for e in eps) / sum(s["search_s"] for s in stats), 1
                    ),
                    "stop_reasons": stops,
                }
            )
            print(json.dumps(out[-1]), flush=True)
    finally:
        for a in actors:
            ray.kill(a)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=16, help="per cell and budget")
    parser.add_argument("--budgets", type=int, nargs="+", default=[400])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--checkpoint", default=None, help="a checkpoint's weights (default: untrained)"
    )
    parser.add_argument("--out", default="/tmp/parkzero-selfplay-cells")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides of the train config")
    args = parser.parse_args()
    setup = training_setup(compose_plain("train", args.overrides))
    local_ray.start(num_cpus=args.workers)  # loopback only
    try:
        box = [ray.put(_weights(setup, args.checkpoint))]
        rows = [
            row
            for budget in args.budgets
            for row in run_budget(setup, budget, args.episodes, args.workers, args.out, box)
        ]
    finally:
        local_ray.stop()
    print(
        "| max_expansions | cell | episodes | path rate | good / bad nodes | samples | episodes/min |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['max_expansions']} | {r['cell']} | {r['episodes']} | {r['path_rate']:.2f} | "
            f"{r['good_per_episode']:.1f} / {r['bad_per_episode']:.1f} | "
            f"{r['samples_per_episode']:.1f} | {r['episodes_per_min']} |"
        )


if __name__ == "__main__":
    main()
