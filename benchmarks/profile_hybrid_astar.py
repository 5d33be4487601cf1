"""Where one Hybrid A* expansion spends its time, phase by phase, from the compiled core's timers.

    .venv/bin/python benchmarks/profile_hybrid_astar.py [--planner hybrid_astar_tuned] [--n 2]
        [--layouts aisle lot] [--levels normal complex extreme] [--out DIR] [BENCH_OVERRIDE ...]

Plans the first --n val scenarios of every layout x level cell (the benchmark's round-robin
order, conf/bench.yaml's settings) with one Hybrid A*, asks the core for its seconds per phase
(`hybrid_astar.plan(..., profile=)`, labels `hybrid_astar.PHASES`), and prints microseconds per
expansion: each phase, and the rest of the planning time (set-up: the grid heuristic and the
world; the path's assembly and C_path; the loop itself).
"""

from __future__ import annotations

from collections import defaultdict

import harness
from harness import cell_specs, markdown_table

from parkzero.collision import CollisionWorld
from parkzero.planning import hybrid_astar
from parkzero.scenario.generator import generate_spec

PLANNERS = ("hybrid_astar", "hybrid_astar_tuned")


def profile(job, planner: str, layouts, levels, n: int) -> dict:
    """Microseconds per expansion, per phase and in all, over the first n scenarios per cell."""
    cfg = job.hybrid_cfg if planner == "hybrid_astar" else job.tuned_cfg
    seconds: dict[str, float] = defaultdict(float)
    time_s, expansions, exact, plans = 0.0, 0, 0, 0
    for layout in layouts:
        for level in levels:
            for spec in cell_specs(job, layout, level, n):
                scenario = generate_spec(spec, job.generator)
                world = CollisionWorld(scenario, job.collision)
                phases: dict[str, float] = {}
                result = hybrid_astar.plan(scenario, world, cfg, profile=phases)
                phases.pop("search", None)
                for label, s in phases.items():
                    seconds[label] += s
                time_s += result.planning_time_s
                expansions += result.expansions
                exact += world.stats.sent_to_exact
                plans += 1
    per = 1e6 / max(expansions, 1)
    phases_us = {label: per * seconds.get(label, 0.0) for label in hybrid_astar.PHASES}
    return {
        "planner": planner,
        "plans": plans,
        "expansions": expansions,
        "planning_time_s": time_s,
        "us_per_expansion": per * time_s,
        "phases_us": phases_us,
        "rest_us": per * time_s - sum(phases_us.values()),
        "exact_poses_per_expansion": exact / max(expansions, 1),
    }


def main() -> None:
    parser = harness.parser(__doc__, harness.BENCH_OVERRIDES)
    parser.add_argument("--planner", default="hybrid_astar_tuned", choices=PLANNERS)
    parser.add_argument("--n", type=int, default=2, help="scenarios per layout x level")
    parser.add_argument("--layouts", nargs="+", default=["aisle", "lot"])
    parser.add_argument("--levels", nargs="+", default=["normal", "complex", "extreme"])
    parser.add_argument("--out", default="bench-out/profile-hybrid-astar")
    args = parser.parse_args()
    if args.n < 1:
        parser.error(f"--n must be >= 1, got {args.n}")
    harness.check_choices(parser, "layouts", args.layouts, ["aisle", "lot"])
    harness.check_choices(parser, "levels", args.levels, ["normal", "complex", "extreme"])
    job = harness.job([f"planners=[{args.planner}]", *args.overrides])
    prof = profile(job, args.planner, args.layouts, args.levels, args.n)
    rows = [
        ("**all of an expansion (planning time / expansions)**", f"**{prof['us_per_expansion']:.0f}**"),
        *((label, f"{us:.0f}") for label, us in prof["phases_us"].items()),
        ("rest (set-up, the loop, path assembly and C_path)", f"{prof['rest_us']:.0f}"),
        ("poses sent to the exact test per expansion", f"{prof['exact_poses_per_expansion']:.1f}"),
    ]  # fmt: skip
    title = (
        f"One {args.planner} expansion, µs ({prof['expansions']} expansions in {prof['plans']} "
        f"plans, {prof['planning_time_s']:.2f} s of planning time)"
    )
    harness.write_results(
        args.out, "profile", prof, title + "\n\n" + markdown_table(("phase", "µs"), rows)
    )


if __name__ == "__main__":
    main()
