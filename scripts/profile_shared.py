"""How much of each planner's time is spent in the code both planners share.

    .venv/bin/python scripts/profile_shared.py [--n 210] [--split val] [--checkpoint default]
                                               [BENCH_OVERRIDE ...]

Both planners call the same collision checker (`CollisionWorld`: prefilter, distance field, fcl)
and the same goal connector (`GoalConnector`: Reeds–Shepp words, sampling, checking). A speed-up
of that code speeds up both, so it moves the MCTS / Hybrid A* ratio only as far as the two spend
different shares of their time there. This script measures those shares per scenario, on the
benchmark's scenarios and settings (conf/bench.yaml, overrides after the options) and by its
protocol (composition.protocol): Hybrid A* first, then MCTS with Hybrid A*'s cost x (1 + epsilon)
as its target (it stops when it meets it, so its planning time is its time-to-quality where met,
plus building the result). One process, so the figures come from a quieter machine than the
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

import numpy as np
import torch

from parkzero.cli.config import compose_plain
from parkzero.collision.world import CollisionWorld
from parkzero.composition.evaluator import evaluator_from, model_label
from parkzero.composition.jobs import BenchJob, bench_job
from parkzero.composition.protocol import (
    plan_reference,
    plan_to_quality,
    quality_target,
    result_row,
)
from parkzero.planning.connection import GoalConnector
from parkzero.scenario.generator import generate_spec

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
    parser.add_argument("overrides", nargs="*", help="overrides of conf/bench.yaml")
    args = parser.parse_args()
    torch.set_num_threads(1)
    job = bench_job(
        compose_plain(
            "bench",
            [
                "planners=[hybrid_astar,mcts]",
                f"n={args.n}",
                f"split={args.split}",
                f"checkpoint={args.checkpoint}",
                f"epsilon={args.epsilon}",
                *args.overrides,
            ],
        )
    )
    evaluator = evaluator_from(job.model, job.mcts_cfg.actions)
    network = SharedTimer([(type(evaluator), "evaluate")])
    with SharedTimer() as timer, network:
        rows = _measure(job, evaluator, timer, network)
    if not rows:
        raise SystemExit("MCTS met Hybrid A*'s quality on none of the scenarios")
    _report(rows, args, model_label(job.model))


def _measure(job: BenchJob, evaluator, timer: SharedTimer, network: SharedTimer) -> list[tuple]:
    """Per scenario where MCTS met the target: (HA* s, HA* shared s, MCTS s, MCTS shared s,
    MCTS network s). Only planning is timed: the protocol's path check runs between the timers."""
    rows = []
    for spec in job.specs:
        scenario = generate_spec(spec, job.generator)
        world = CollisionWorld(scenario, job.collision)
        timer.take()
        ref = plan_reference(scenario, world, job.hybrid_cfg)
        ha_shared = timer.take()
        ref_row = result_row(spec, scenario, world, "hybrid_astar", job.hybrid_cfg, ref)
        target = quality_target(ref_row, job.epsilon)
        if target is None:
            continue
        timer.take()
        network.take()
        result = plan_to_quality(scenario, world, job.mcts_cfg, evaluator, target)
        mcts_shared, mcts_network = timer.take(), network.take()
        row = result_row(spec, scenario, world, "mcts", job.mcts_cfg, result, target)
        if row["time_to_quality_s"] is not None:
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
