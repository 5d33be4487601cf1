"""parkzero-plan: plan one scenario, write DIR/plan.json and DIR/plan.png, print one JSON line."""

from __future__ import annotations

import json
from pathlib import Path

from omegaconf import DictConfig

from parkzero.cli.config import entry_point, rewrite_scalar_group
from parkzero.cli.factory import (
    collision_config,
    generator_config,
    make_evaluator,
    make_planner,
    planner_config,
    scenario_from,
)
from parkzero.collision import CollisionWorld
from parkzero.scenario.io import atomic_write_text


def plan_once(cfg: DictConfig) -> int:
    scenario = scenario_from(cfg.scenario, cfg.split, generator_config(cfg))
    name = cfg.planner.name
    planner_cfg = planner_config(name, cfg.planner, cfg, "planner")
    evaluator, model = (None, None)
    if name == "mcts":
        evaluator, model = make_evaluator(cfg.checkpoint, planner_cfg.actions.num_actions)
    world = CollisionWorld(scenario, collision_config(cfg))
    result = make_planner(name, planner_cfg, evaluator)(scenario, world)
    line = result.to_json()
    line = {"scenario": scenario.name, **line}
    if model is not None:
        line["model"] = model
    if cfg.out:
        out = Path(cfg.out)
        atomic_write_text(out / "plan.json", json.dumps(line, indent=1) + "\n")
        if cfg.figure:
            from parkzero.viz import plot_plan

            title = f"{scenario.name} — {name}: " + (
                f"cost {result.cost.total:.1f}, {result.planning_time_s * 1e3:.0f} ms"
                if result.found
                else f"not found ({result.stop_reason})"
            )
            plot_plan(
                scenario,
                out / "plan.png",
                path_poses=result.path if result.found else None,
                visited_poses=result.visited_poses,
                title=title,
            )
    print(json.dumps(line))
    return 0


main = entry_point(
    "parkzero-plan",
    "plan",
    plan_once,
    argv_rewrite=lambda argv: rewrite_scalar_group(argv, "scenario", "file"),
)


if __name__ == "__main__":
    main()
