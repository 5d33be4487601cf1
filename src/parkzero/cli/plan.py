"""parkzero-plan: plan one scenario, write DIR/plan.json and DIR/plan.png, print one JSON line."""

from __future__ import annotations

import json

from omegaconf import DictConfig

from parkzero.atomic import atomic_write_text
from parkzero.cli.config import entry_point, plain, rewrite_scalar_group
from parkzero.collision import CollisionWorld
from parkzero.composition.evaluator import evaluator_from, model_label
from parkzero.composition.jobs import plan_job
from parkzero.composition.planners import make_planner


def plan_once(cfg: DictConfig) -> int:
    job = plan_job(plain(cfg))
    scenario, name = job.scenario, job.planner
    evaluator = None
    if name == "mcts":
        evaluator = evaluator_from(job.model, job.planner_cfg.actions)
    world = CollisionWorld(scenario, job.collision)
    result = make_planner(job.planner_cfg, evaluator)(scenario, world)
    # The configured planner's name: hybrid_astar_tuned is Hybrid A* with other settings.
    line = {"scenario": scenario.name, **result.to_json(), "planner": name}
    if name == "mcts":
        line["model"] = model_label(job.model)
    if job.out is not None:
        atomic_write_text(job.out / "plan.json", json.dumps(line, indent=1) + "\n")
        if job.figure:
            # matplotlib takes about 1 s to import (python -X importtime -c 'import parkzero.viz'),
            # a plan without a figure does without it.
            from parkzero.viz import plot_plan

            title = f"{scenario.name} — {name}: " + (
                f"cost {result.cost.total:.1f}, {result.planning_time_s * 1e3:.0f} ms"
                if result.found and result.cost is not None
                else f"not found ({result.stop_reason})"
            )
            plot_plan(
                scenario,
                job.out / "plan.png",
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
