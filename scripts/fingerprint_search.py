"""A fingerprint of the planners' search decisions, to show that a speed-up changed none of them.

    .venv/bin/python scripts/fingerprint_search.py [--n 40] [--out fp.json] [--compare old.json]

Plans the first --n val scenarios (the benchmark's round-robin order over kinds, normal and complex)
with Hybrid A* and with MCTS in planning mode (from the spot out, the shipped model, a budget of
expansions instead of time; testing the selected leaf only, and also its 3 most probable children
as `parkzero-plan` does) and in training mode (Dirichlet noise at the root, several paths), and
records per scenario and planner: found, expansions, stop reason, the path's cost and pose count.
Time plays no part, so two versions of the code that make the same decisions give the same file,
whatever the machine's load. Search terms that end on the 10 s time limit are marked and skipped
in the comparison: where they stop depends on speed.

Run it on the old commit (e.g. in a `git worktree`, with PYTHONPATH=that/src) and on the new one,
then --compare: it prints every difference and exits 1 if there is one.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace

import numpy as np
import torch

from parkzero.bench.runner import cases
from parkzero.cli.factory import make_evaluator
from parkzero.collision import CollisionWorld
from parkzero.planning import hybrid_astar
from parkzero.planning.common import Direction
from parkzero.planning.mcts import MCTSConfig, SearchMode, plan
from parkzero.scenario.generator import generate

_TIME_LIMIT_S = 10.0


def _record(result) -> dict:
    return {
        "found": bool(result.found),
        "expansions": int(result.expansions),
        "stop_reason": result.stop_reason,
        "cost": None if result.cost is None else round(float(result.cost.total), 9),
        "poses": int(len(result.path)),
    }


def fingerprint(n: int, expansions: int) -> dict[str, dict]:
    torch.set_num_threads(1)
    evaluator, _ = make_evaluator("default", 14)
    planning = MCTSConfig(
        direction=Direction.FROM_GOAL, max_expansions=expansions, time_limit_s=_TIME_LIMIT_S
    )
    children = replace(
        planning, connect_children=3
    )  # the planning default (conf/planner/mcts.yaml)
    training = replace(planning, mode=SearchMode.TRAINING, num_paths=8)
    ha_cfg = hybrid_astar.HybridAStarConfig(
        direction=Direction.FROM_GOAL, time_limit_s=_TIME_LIMIT_S
    )
    out: dict[str, dict] = {}
    for case in cases(["parallel", "perpendicular", "diagonal"], ["normal", "complex"], "val", n):
        scenario = generate(case.kind, case.level, case.split, case.index)
        world = CollisionWorld(scenario)
        out[scenario.name] = {
            "hybrid_astar": _record(hybrid_astar.plan(scenario, world, ha_cfg)),
            "mcts_planning": _record(
                plan(scenario, world, planning, evaluator, np.random.default_rng(0))
            ),
            "mcts_planning_children": _record(
                plan(scenario, world, children, evaluator, np.random.default_rng(0))
            ),
            "mcts_training": _record(
                plan(scenario, world, training, evaluator, np.random.default_rng(0))
            ),
        }
    return out


def compare(old: dict, new: dict) -> list[str]:
    """Differences between two fingerprints, ignoring searches that hit the time limit."""
    problems = []
    for name in sorted(set(old) | set(new)):
        if name not in old or name not in new:
            problems.append(f"{name}: in only one of the two files")
            continue
        for planner, before in old[name].items():
            after = new[name].get(planner)
            timed_out = "time_limit" in (before["stop_reason"], (after or {}).get("stop_reason"))
            if after != before and not timed_out:
                problems.append(f"{name} {planner}: {before} -> {after}")
    return problems


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=40)
    parser.add_argument("--expansions", type=int, default=300, help="MCTS expansion budget")
    parser.add_argument("--out", default="fingerprint.json")
    parser.add_argument("--compare", help="a fingerprint of the code before the change")
    args = parser.parse_args()
    result = fingerprint(args.n, args.expansions)
    with open(args.out, "w") as fh:
        json.dump(result, fh, indent=1, sort_keys=True)
    runs = sum(len(v) for v in result.values())
    print(f"{runs} searches on {len(result)} scenarios -> {args.out}")
    if args.compare:
        with open(args.compare) as fh:
            problems = compare(json.load(fh), result)
        for line in problems:
            print(line)
        print(f"{len(problems)} differences against {args.compare}")
        sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
