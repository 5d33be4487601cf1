"""A fingerprint of the planners' search decisions, to show that a speed-up changed none of them.

    .venv/bin/python benchmarks/fingerprint_search.py [--n 40] [--out fp.json] [--compare old.json]
                  [--planners hybrid_astar,hybrid_astar_tuned] [--ha-expansions 2000]
                  [BENCH_OVERRIDE ...]

Plans the first --n scenarios of the benchmark (conf/bench.yaml: its round-robin over kinds and
levels, val, normal and complex; e.g. layouts=[aisle,lot] levels=[normal,complex,extreme] for
every cell) with its two Hybrid A*s (the paper's and the tuned one, with a budget of
--ha-expansions expansions) and its MCTS in planning mode (the shipped model, a budget of
expansions instead of time; testing the selected leaf only, and also its most probable children
as conf/planner/mcts.yaml does), and with self-play's MCTS (conf/train.yaml's `selfplay`:
Dirichlet noise at the root, several paths), and records per scenario and planner: found,
expansions, stop reason, the path's cost and pose count. --planners keeps some of them. Overrides
of the bench config (e.g. mcts.c_puct=2) go after the options.
Time plays no part, so two versions of the code that make the same decisions give the same file,
whatever the machine's load. Search terms that end on the 10 s time limit are marked and skipped
in the comparison: where they stop depends on speed.

Run it on the old commit (e.g. in a `git worktree`, with PYTHONPATH=that/src) and on the new one,
then --compare: it prints every difference and exits 1 if there is one.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import replace

import harness
import torch

from parkzero.cli.config import compose_plain
from parkzero.collision import CollisionWorld
from parkzero.composition.evaluator import evaluator_from
from parkzero.composition.planners import make_planner, planner_config, shared_settings
from parkzero.scenario.generator import generate_spec

# A guard only: the budget is the expansion count, and searches that end on it are skipped.
_TIME_LIMIT_S = 10.0


def _record(result) -> dict:
    return {
        "found": bool(result.found),
        "expansions": int(result.expansions),
        "stop_reason": result.stop_reason,
        "cost": None if result.cost is None else round(float(result.cost.total), 9),
        "poses": int(len(result.path)),
    }


PLANNERS = (
    "hybrid_astar",
    "hybrid_astar_tuned",
    "mcts_planning",
    "mcts_planning_children",
    "mcts_training",
)


def fingerprint(
    n: int,
    expansions: int,
    overrides: Sequence[str] = (),
    planners: Sequence[str] = PLANNERS,
    ha_expansions: int = 1_000_000,
) -> dict[str, dict]:
    torch.set_num_threads(1)
    hybrids = ("hybrid_astar", "hybrid_astar_tuned")
    limits = [f"{name}.time_limit_s={_TIME_LIMIT_S}" for name in (*hybrids, "mcts")]
    limits += [f"{name}.max_expansions={ha_expansions}" for name in hybrids]
    job = harness.job(
        ["planners=[hybrid_astar,hybrid_astar_tuned,mcts]", f"n={n}", *limits, *overrides]
    )
    children = replace(job.mcts_cfg, max_expansions=expansions)
    planning = replace(children, connect_children=0)
    train = compose_plain("train")
    selfplay = planner_config(train["selfplay"], shared_settings(train), "selfplay", "mcts")
    training = replace(selfplay, max_expansions=expansions, time_limit_s=_TIME_LIMIT_S)
    evaluator = evaluator_from(job.model, job.mcts_cfg.actions)
    configs = {
        "hybrid_astar": (job.hybrid_cfg, None),
        "hybrid_astar_tuned": (job.tuned_cfg, None),
        "mcts_planning": (planning, evaluator),
        "mcts_planning_children": (children, evaluator),
        "mcts_training": (training, evaluator),
    }
    chosen = {name: make_planner(*configs[name]) for name in planners}
    out: dict[str, dict] = {}
    for spec in job.specs:
        scenario = generate_spec(spec, job.generator)
        world = CollisionWorld(scenario, job.collision)
        out[scenario.name] = {name: _record(plan(scenario, world)) for name, plan in chosen.items()}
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
    parser = harness.parser(__doc__, harness.BENCH_OVERRIDES)
    parser.add_argument("--n", type=int, default=40)
    parser.add_argument("--expansions", type=int, default=300, help="MCTS expansion budget")
    parser.add_argument("--out", default="fingerprint.json")
    parser.add_argument("--compare", help="a fingerprint of the code before the change")
    parser.add_argument(
        "--planners", default=",".join(PLANNERS), help=f"comma-separated, of {PLANNERS}"
    )
    parser.add_argument(
        "--ha-expansions",
        type=int,
        default=2000,
        help="Hybrid A* expansion budget (searches ending on it compare; on the clock, not)",
    )
    args = parser.parse_args()
    planners = [p for p in args.planners.split(",") if p]
    unknown = sorted(set(planners) - set(PLANNERS))
    if unknown or not planners:
        parser.error(f"--planners: unknown {unknown}; known: {list(PLANNERS)}")
    if args.ha_expansions < 1:
        parser.error(f"--ha-expansions must be >= 1, got {args.ha_expansions}")
    result = fingerprint(args.n, args.expansions, args.overrides, planners, args.ha_expansions)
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
