"""How much of each planner's time is spent in the code both planners share.

    .venv/bin/python scripts/profile_shared.py [--n 210] [--split val] [--checkpoint default]

Both planners call the same collision checker (`CollisionWorld`: prefilter, distance field, fcl)
and the same goal connector (`GoalConnector`: Reeds–Shepp words, sampling, checking). A speed-up
of that code speeds up both, so it moves the MCTS / Hybrid A* ratio only as far as the two spend
different shares of their time there. This script measures those shares per scenario, on the
benchmark's scenarios and settings: Hybrid A* first, then MCTS with Hybrid A*'s cost x 1.05 as its
target (it stops when it meets it, so its planning time is its time-to-quality where met, plus
building the result). One process, so the figures come from a quieter machine than the
benchmark's two workers.

It prints, over the scenarios where MCTS met the target:
- each planner's median time, and the median share of it spent in shared code;
- the ratio of medians as measured, and as it would be if the shared code cost nothing: the
  floor that any speed-up of the shared code alone can reach;
- MCTS's time in the network (the evaluator: feature planes and forward pass), and the ratio with
  that free as well: what is left is the tree search's own Python.
The timers (outermost shared call only, so nested calls count once) add about a microsecond a call.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
import torch

from parkzero.bench.runner import cases
from parkzero.cli.factory import make_evaluator
from parkzero.collision.world import CollisionWorld
from parkzero.planning import hybrid_astar
from parkzero.planning.common import Direction
from parkzero.planning.connection import GoalConnector
from parkzero.planning.mcts import MCTSConfig, plan
from parkzero.scenario.generator import generate

SHARED = [
    (CollisionWorld, "motion_collides"),
    (CollisionWorld, "collides"),
    (CollisionWorld, "clearance_lower_bound"),
    (GoalConnector, "connect_many"),
]


class SharedTimer:
    """Seconds spent inside the given methods since the last `take` (outermost calls only, so a
    shared call made from another counts once). A context manager: the methods are wrapped on
    entry and restored on exit."""

    def __init__(self, targets=SHARED, clock=time.perf_counter) -> None:
        self.targets = list(targets)
        self.clock = clock
        self.seconds = 0.0
        self._depth = 0
        self._saved: list[tuple[object, str, object]] = []

    def __enter__(self) -> SharedTimer:
        for owner, name in self.targets:
            inner = owner.__dict__[name]
            self._saved.append((owner, name, inner))
            setattr(owner, name, self._wrap(inner))
        return self

    def __exit__(self, *exc) -> None:
        for owner, name, inner in reversed(self._saved):
            setattr(owner, name, inner)
        self._saved.clear()

    def _wrap(self, inner):
        def wrapper(*args, **kwargs):
            self._depth += 1
            t0 = self.clock()
            try:
                return inner(*args, **kwargs)
            finally:
                self._depth -= 1
                if self._depth == 0:
                    self.seconds += self.clock() - t0

        return wrapper

    def take(self) -> float:
        seconds, self.seconds = self.seconds, 0.0
        return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=210)
    parser.add_argument("--split", default="val")
    parser.add_argument("--checkpoint", default="default")
    parser.add_argument("--epsilon", type=float, default=0.05)
    args = parser.parse_args()
    torch.set_num_threads(1)
    evaluator, source = make_evaluator(args.checkpoint, 14)
    network = SharedTimer([(type(evaluator), "evaluate")])
    with SharedTimer() as timer, network:
        rows = _measure(args, evaluator, timer, network)
    if not rows:
        raise SystemExit("MCTS met Hybrid A*'s quality on none of the scenarios")
    _report(rows, args, source)


def _measure(args, evaluator, timer: SharedTimer, network: SharedTimer) -> list[tuple]:
    """Per scenario where MCTS met the target: (HA* s, HA* shared s, MCTS s, MCTS shared s,
    MCTS network s)."""
    # The benchmark's settings (conf/planner/*.yaml): both from the spot out, child tests on.
    ha_cfg = hybrid_astar.HybridAStarConfig(direction=Direction.FROM_GOAL)
    mcts_cfg = MCTSConfig(direction=Direction.FROM_GOAL, connect_children=3)
    rows = []
    for case in cases(
        ["parallel", "perpendicular", "diagonal"], ["normal", "complex"], args.split, args.n
    ):
        scenario = generate(case.kind, case.level, case.split, case.index)
        world = CollisionWorld(scenario)
        timer.take()
        ref = hybrid_astar.plan(scenario, world, ha_cfg)
        ha_shared = timer.take()
        if not ref.found:
            continue
        target = ref.cost.total * (1 + args.epsilon)
        cfg = replace(mcts_cfg, target_cost=target, num_paths=10**6)
        network.take()
        result = plan(scenario, world, cfg, evaluator, np.random.default_rng(cfg.seed))
        mcts_shared, mcts_network = timer.take(), network.take()
        if result.found and result.time_to_cost(target) is not None:
            rows.append(
                (ref.planning_time_s, ha_shared, result.planning_time_s, mcts_shared, mcts_network)
            )
    return rows


def summarise(rows) -> dict[str, float]:
    """Medians and ratios of rows (HA* s, HA* shared s, MCTS s, MCTS shared s, MCTS network s);
    'free' and 'x{k}' are the ratio of medians with the shared code free or k times faster,
    'free_and_network' with the network free as well."""
    ha, ha_sh, mc, mc_sh, mc_net = np.asarray(rows, dtype=float).T
    out = {
        "hybrid_astar_median_s": float(np.median(ha)),
        "mcts_median_s": float(np.median(mc)),
        "hybrid_astar_shared_share": float(np.median(ha_sh / ha)),
        "mcts_shared_share": float(np.median(mc_sh / mc)),
        "hybrid_astar_outside_s": float(np.median(ha - ha_sh)),
        "mcts_outside_s": float(np.median(mc - mc_sh)),
        "measured": float(np.median(mc) / np.median(ha)),
        "free": float(np.median(mc - mc_sh) / np.median(ha - ha_sh)),
        "mcts_network_s": float(np.median(mc_net)),
        "free_and_network": float(np.median(mc - mc_sh - mc_net) / np.median(ha - ha_sh)),
    }
    for k in (2, 5, 10):
        faster = 1 - 1 / k
        out[f"x{k}"] = float(np.median(mc - mc_sh * faster) / np.median(ha - ha_sh * faster))
    return out


def _report(rows, args, source: str) -> None:
    s = summarise(rows)
    print(f"model: {source}; {args.split}, {args.n} scenarios, MCTS met the target on {len(rows)}")
    print(f"{'':>34} {'Hybrid A*':>10} {'MCTS':>8}")
    for label, key, scale in (
        ("median planning time, ms", "median_s", 1e3),
        ("median share in shared code", "shared_share", 1.0),
        ("median time outside it, ms", "outside_s", 1e3),
    ):
        ha, mc = scale * s[f"hybrid_astar_{key}"], scale * s[f"mcts_{key}"]
        print(f"{label:>34} {ha:>10.2f} {mc:>8.2f}")
    print(f"ratio of medians, measured: {s['measured']:.3f}")
    print(f"ratio of medians with the shared code free: {s['free']:.3f}")
    for k in (2, 5, 10):
        print(f"  ... with it {k}x faster: {s[f'x{k}']:.3f}")
    print(
        f"MCTS's median time in the network (features + forward pass): {1e3 * s['mcts_network_s']:.2f} ms"
    )
    print(
        f"ratio of medians with the shared code and the network free: {s['free_and_network']:.3f}"
    )


if __name__ == "__main__":
    main()
