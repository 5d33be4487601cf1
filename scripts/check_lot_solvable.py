"""Are lot scenes drivable? Today's Hybrid A* with relaxed settings on every kind x level cell.

    .venv/bin/python scripts/check_lot_solvable.py [--n 20] [--split val] [--kinds all]
        [--levels all] [--jsonl FILE] [HYDRA_OVERRIDES ...]

The planner is `conf/`'s Hybrid A* (composed like `parkzero-plan`: from the spot out, the shared
action set and costs) with the relaxed settings below as overrides, which the command line can
override again. Where it finds nothing, other opinions run in turn, each only if those before
it found nothing:
- the paper's finer cells (0.1 m / 0.01 rad, same weight and budget): 0.3 m cells merge the short
  back-and-forth states that leave a tight parallel slot, and the search is then exhausted with
  a path there;
- planning forwards from the start (0.3 m cells): from the spot out, the weighted search can
  flood a junction on a long route that it crosses at once the other way round.
None runs after a search exhausted at its first expansion: no motion leaves the goal at all
(extreme parallel slots with today's 0.5 m motions), so none can reach it either.
A scene is solvable when any of them finds a path; the rest are candidate generator defects,
listed with their stop reasons. Every path found is re-checked on its own (`paths.check_path`: endpoints, spacing,
gear, curvature, fcl collisions).

Besides solvability it reports, per cell, the share of scenes whose start has a collision-free
Reeds-Shepp curve straight to the goal (every word tried, sampled every 0.1 m, checked with the
collision world): the lot layout is meant to put most starts behind obstacles, where there is none.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from parkzero.cli.factory import collision_config, planner_config

from parkzero.cli.config import conf_dir
from parkzero.collision import CollisionWorld
from parkzero.planning import hybrid_astar, reeds_shepp
from parkzero.planning.paths import check_path
from parkzero.scenario.generator import GeneratorConfig, describe, generate

KINDS = ("parallel", "perpendicular", "diagonal")
LEVELS = ("normal", "complex", "extreme")
# Relaxed against the benchmark's 0.1 m / 0.01 rad, admissible, 10 s: this asks whether a path
# exists, not how fast the paper's baseline finds it.
RELAXED = [
    "discretisation.xy_m=0.3",
    "discretisation.yaw_rad=0.05",
    "++planner.heuristic_weight=2.0",
    "++planner.time_limit_s=30",
    "++planner.direction=from_goal",
]
OPINIONS = {
    "relaxed": [],
    "fine cells": ["discretisation.xy_m=0.1", "discretisation.yaw_rad=0.01"],
    "forward": ["++planner.direction=forward"],
}


def direct_shot_free(scenario, world: CollisionWorld) -> bool:
    """Whether any Reeds-Shepp word from the start reaches the goal without a collision."""
    start, goal = scenario.start.as_array(), scenario.goal.as_array()
    radius = scenario.vehicle.min_turning_radius_m
    for path in sorted(reeds_shepp.all_paths(start, goal, radius), key=lambda p: p.length_m):
        poses = reeds_shepp.sample_path(start, path, 0.1).poses
        if not np.any(world.collides(poses)):
            return True
    return False


def _percentile(values, q: float) -> float:
    return float(np.percentile(values, q)) if len(values) else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20, help="scenarios per kind x level")
    parser.add_argument("--split", default="val")
    parser.add_argument("--kinds", default="all")
    parser.add_argument("--levels", default="all")
    parser.add_argument("--start-index", type=int, default=0)
    parser.add_argument("--jsonl", default=None, help="also write one JSON line per scene here")
    parser.add_argument("--only-relaxed", action="store_true", help="no other opinions")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides of the plan config")
    args = parser.parse_args()
    kinds = KINDS if args.kinds == "all" else tuple(args.kinds.split(","))
    levels = LEVELS if args.levels == "all" else tuple(args.levels.split(","))
    names = ["relaxed"] if args.only_relaxed else list(OPINIONS)
    planners = {}
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        for name in names:
            overrides = [*RELAXED, *OPINIONS[name], *args.overrides]
            cfg = OmegaConf.to_container(compose(config_name="plan", overrides=overrides))
            planners[name] = planner_config("hybrid_astar", cfg["planner"], cfg, "planner")
    collision = collision_config(cfg)
    generator = GeneratorConfig(**cfg["generator"])
    for name, p in planners.items():
        print(
            f"{name}: Hybrid A* {p.discretisation.label}, weight {p.heuristic_weight}, "
            f"{p.direction.value}, {p.time_limit_s} s"
        )
    print(f"{args.split}, {args.n} per cell from index {args.start_index}")
    out = open(args.jsonl, "w", encoding="utf-8") if args.jsonl else None  # noqa: SIM115
    rows = []
    try:
        for kind in kinds:
            for level in levels:
                for index in range(args.start_index, args.start_index + args.n):
                    row = _run(kind, level, args.split, index, generator, planners, collision)
                    rows.append(row)
                    line = json.dumps(row)
                    print(line, flush=True)
                    if out:
                        out.write(line + "\n")
                        out.flush()
    finally:
        if out:
            out.close()
    _summary(rows, kinds, levels)


def _attempt(scenario, world, planner_cfg) -> dict:
    """One planner run, its path re-checked on its own."""
    t0 = time.perf_counter()
    result = hybrid_astar.plan(scenario, world, planner_cfg)
    wall = time.perf_counter() - t0
    ok = None
    problems: list[str] = []
    if result.found:
        check = check_path(
            result.path, world, scenario.vehicle, scenario.start.as_array(),
            scenario.goal.as_array(),
        )  # fmt: skip
        ok, problems = check.ok, list(check.problems)
    return {
        "found": bool(result.found and ok),
        "path_ok": ok,
        "path_problems": problems,
        "stop_reason": result.stop_reason,
        "planning_time_s": round(result.planning_time_s, 4),
        "wall_s": round(wall, 4),
        "expansions": result.expansions,
        "cost": None if result.cost is None else round(result.cost.total, 3),
    }


def _run(kind, level, split, index, generator, planners, collision) -> dict:
    scenario = generate(kind, level, split, index, generator, layout="lot")
    layout = describe(kind, level, split, index, generator, layout="lot")
    world = CollisionWorld(scenario, collision)
    shot = direct_shot_free(scenario, world)
    names = list(planners)
    first = _attempt(scenario, world, planners[names[0]])
    others: dict[str, dict] = {}
    solved_by = names[0] if first["found"] else None
    last = first
    for name in names[1:]:
        if solved_by is not None or (
            last["stop_reason"] == "exhausted" and last["expansions"] <= 1
        ):
            break  # found, or no motion leaves the goal at all: none can reach it either
        last = others[name] = _attempt(scenario, world, planners[name])
        if last["found"]:
            solved_by = name
    return {
        "scenario": scenario.name,
        "kind": kind,
        "level": level,
        **first,
        "other_opinions": others,
        "solved_by": solved_by,
        "solvable": solved_by is not None,
        "direct_shot_free": shot,
        "start_distance_m": layout["start_distance_m"],
        "start_facing_away": layout["start_facing_away"],
        "start_region": layout["start_region"],
        "width_m": layout["width_m"],
        "height_m": layout["height_m"],
        "num_obstacles": len(scenario.obstacles),
    }


def _summary(rows: list[dict], kinds, levels) -> None:
    print()
    header = (
        f"{'kind':<14}{'level':<9}{'relaxed':>9}{'median s':>10}{'p90 s':>8}{'med exp':>9}"
        f"{'p90 exp':>9}{'solvable':>10}{'direct shot':>12}{'facing away':>12}"
    )
    print(header)
    for kind in kinds:
        for level in levels:
            cell = [r for r in rows if r["kind"] == kind and r["level"] == level]
            if not cell:
                continue
            ok = [r for r in cell if r["found"]]
            times = [r["planning_time_s"] for r in ok]
            exps = [r["expansions"] for r in ok]
            shot = np.mean([r["direct_shot_free"] for r in cell])
            away = np.mean([r["start_facing_away"] for r in cell])
            solvable = sum(r["solvable"] for r in cell)
            print(
                f"{kind:<14}{level:<9}{len(ok):>4}/{len(cell):<4}"
                f"{_percentile(times, 50):>10.2f}{_percentile(times, 90):>8.2f}"
                f"{_percentile(exps, 50):>9.0f}{_percentile(exps, 90):>9.0f}"
                f"{solvable:>5}/{len(cell):<4}{shot:>12.2f}{away:>12.2f}"
            )
    ok = [r for r in rows if r["found"]]
    invalid = sum(
        1 for r in rows for a in (r, *r["other_opinions"].values()) if a.get("path_ok") is False
    )
    first_by = ", ".join(f"{name} {sum(r['solved_by'] == name for r in rows)}" for name in OPINIONS)
    print(
        f"all: relaxed settings solved {len(ok)}/{len(rows)}, any setting "
        f"{sum(r['solvable'] for r in rows)}/{len(rows)} (first solved by: {first_by}); "
        f"no direct Reeds-Shepp shot in "
        f"{np.mean([not r['direct_shot_free'] for r in rows]):.2f} of the scenes; "
        f"invalid paths {invalid}"
    )
    for r in rows:
        if not r["found"]:
            then = "".join(
                f"; {name}: {a['stop_reason']}, {a['expansions']} exp, {a['planning_time_s']:.1f} s"
                for name, a in r["other_opinions"].items()
            )
            print(
                f"  relaxed missed: {r['scenario']} ({r['stop_reason']}, {r['expansions']} exp"
                f"{then})"
            )


if __name__ == "__main__":
    main()
