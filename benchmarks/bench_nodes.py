"""Per-node speed of both planners: Hybrid A* expansions/s and MCTS iterations/s, by layout and level.

    .venv/bin/python benchmarks/bench_nodes.py [--n 6] [--layouts aisle lot]
        [--levels normal complex extreme] [--kernels compiled] [--checkpoint PATH]
        [--time-limit-s S] [--profile-n 2] [--profile-planner hybrid_astar] [--out DIR]
        [BENCH_OVERRIDE ...]

Plans --n generated scenarios (--split, val by default) of every layout x level cell, kinds in the
round-robin order of the benchmark, by the benchmark's protocol (composition.protocol, settings
from conf/bench.yaml and conf/planner/ plus the overrides): the paper's Hybrid A*
(`hybrid_astar`), the tuned one (`hybrid_astar_tuned`), then untrained MCTS (`checkpoint=none`)
and, with --checkpoint, MCTS with that model, each to the quality of the better baseline path.
Each run counts its nodes: expansions for Hybrid A*, iterations for MCTS.

Every scenario is planned once per collision implementation of --kernels, planner by planner and
back to back, in alternating order: the same scenarios, the same commit, the same load, so two
compare. Since the collision checks run only in the compiled core (the numpy reference is a test
oracle now) there is one, `compiled`; the comparison columns below need two.
A model's per-scene feature raster is built before the runs (it is cached per scene): the figures
are per node.

Reported per planner, collision implementation, layout and level:
- median over scenarios of nodes / planning time, over runs with >= --min-nodes nodes (fewer
  nodes measure set-up, not nodes), and how many runs that is;
- the total: all nodes over all planning time, every run counted;
- the speed-up: the median over scenarios of one implementation's per-run rate over the other's
  (runs where both reached --min-nodes);
- runs whose search decisions differ between the implementations (found, nodes, cost; searches
  that ended on the time limit excluded): 0 expected, `fingerprint_search.py` is the full check.

Then a per-phase profile of one Hybrid A* expansion (--profile-planner) on the first --profile-n
scenarios of every cell, per implementation: microseconds per expansion in the heuristic, the goal
shots, the motion samples, the motions' collision checks and cut refinement, the clearance bound
and cost, the open list, and the rest, as the compiled search times them (a clock reading, some
tens of nanoseconds, per phase and expansion).

Writes DIR/nodes.json (every run, the summary, the profile) and DIR/nodes.md (the tables), and
prints the tables.
"""

from __future__ import annotations

import math
import sys
from collections import defaultdict
from collections.abc import Callable, Sequence

import harness
from harness import cell_specs, markdown_table, median

from parkzero.collision import CollisionWorld
from parkzero.composition.evaluator import evaluator_from, model_label, resolve_checkpoint
from parkzero.composition.jobs import BenchJob
from parkzero.composition.protocol import best_reference, run_reference, run_to_quality
from parkzero.planning import hybrid_astar
from parkzero.scenario import Level, SceneLayout
from parkzero.scenario.generator import generate_spec

HYBRID = ("hybrid_astar", "hybrid_astar_tuned")
MIN_NODES = 20


# ---------------------------------------------------------------------------- the runs
def _job(args) -> BenchJob:
    limits = []
    if args.time_limit_s is not None:
        limits = [f"{p}.time_limit_s={args.time_limit_s}" for p in (*HYBRID, "mcts")]
    return harness.job(
        [
            "planners=[hybrid_astar,hybrid_astar_tuned,mcts]",
            "checkpoint=none",
            f"split={args.split}",
            *limits,
            *args.overrides,
        ]
    )


def _evaluators(job: BenchJob, checkpoint: str | None) -> list[tuple[str, object, str]]:
    """(planner label, evaluator, model label): untrained MCTS, and MCTS with the given model."""
    assert job.mcts_cfg is not None
    out = [("mcts_untrained", evaluator_from(None, job.mcts_cfg.actions), model_label(None))]
    if checkpoint is not None:
        model = resolve_checkpoint(checkpoint)
        out.append(("mcts_model", evaluator_from(model, job.mcts_cfg.actions), model_label(model)))
    return out


def _node_row(row: dict, kernels: str, model: str | None) -> dict:
    keep = ("scenario", "layout", "kind", "level", "index", "planner", "found", "planning_time_s")
    out = {k: row[k] for k in keep}
    out.update(
        kernels=kernels,
        model=model,
        nodes=int(row["expansions"]),
        stop_reason=row["stop_reason"],
        cost=row["cost"],
        target_cost=row["target_cost"],
        nodes_per_s=row["expansions"] / row["planning_time_s"] if row["planning_time_s"] else None,
    )
    return out


def measure(
    job: BenchJob,
    layouts: Sequence[str],
    levels: Sequence[str],
    n: int,
    kernels: Sequence[str],
    evaluators: list[tuple[str, object, str]],
    log: Callable[[str], None] = lambda line: None,
) -> list[dict]:
    """One row per scenario, planner and collision implementation (see the module docstring)."""
    assert job.hybrid_cfg is not None and job.tuned_cfg is not None and job.mcts_cfg is not None
    rows: list[dict] = []
    for layout in layouts:
        for level in levels:
            for j, spec in enumerate(cell_specs(job, layout, level, n)):
                scenario = generate_spec(spec, job.generator)
                worlds = {k: CollisionWorld(scenario, job.collision) for k in kernels}
                for _, evaluator, _ in evaluators:
                    renderer = getattr(evaluator, "renderer", None)
                    if renderer is not None:
                        renderer.static_raster(scenario)  # per scene, not per node
                order = list(kernels) if j % 2 == 0 else list(reversed(kernels))
                refs: dict[str, list[dict]] = defaultdict(list)
                for name, cfg in (("hybrid_astar", job.hybrid_cfg), ("hybrid_astar_tuned", job.tuned_cfg)):  # fmt: skip
                    for k in order:
                        run = run_reference(spec, scenario, worlds[k], cfg, name)
                        refs[k].append(run.row)
                        rows.append(_node_row(run.row, k, None))
                for label, evaluator, model in evaluators:
                    for k in order:
                        run = run_to_quality(
                            spec,
                            scenario,
                            worlds[k],
                            job.mcts_cfg,
                            evaluator,  # type: ignore[arg-type]
                            best_reference(refs[k]),
                            job.epsilon,
                        )
                        row = _node_row(run.row, k, model)
                        row["planner"] = label
                        rows.append(row)
                done = [r for r in rows if r["scenario"] == scenario.name]
                log(
                    f"{scenario.name}: "
                    + ", ".join(f"{r['planner']}/{r['kernels']} {r['nodes']}" for r in done)
                )
    return rows


# ---------------------------------------------------------------------------- the summary
def summarise(rows: list[dict], min_nodes: int = MIN_NODES) -> list[dict]:
    """One entry per planner, layout, level (and `all` levels) and implementation: the median rate
    over runs with >= min_nodes nodes, the total rate; and, per planner, layout and level, the
    speed-up between the implementations and the runs whose decisions differ."""
    cells: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        for level in (r["level"], "all"):
            cells[(r["planner"], r["layout"], level)].append(r)
    out = []
    for (planner, layout, level), group in cells.items():
        by_kernels: dict[str, list[dict]] = defaultdict(list)
        for r in group:
            by_kernels[r["kernels"]].append(r)
        entry: dict = {"planner": planner, "layout": layout, "level": level, "kernels": {}}
        for k, runs in by_kernels.items():
            counted = [r["nodes_per_s"] for r in runs if r["nodes"] >= min_nodes]
            nodes = sum(r["nodes"] for r in runs)
            seconds = sum(r["planning_time_s"] for r in runs)
            entry["kernels"][k] = {
                "runs": len(runs),
                "runs_counted": len(counted),
                "median_nodes_per_s": median(counted),
                "total_nodes": nodes,
                "total_time_s": seconds,
                "total_nodes_per_s": nodes / seconds if seconds > 0 else None,
                "found": sum(bool(r["found"]) for r in runs),
            }
        if set(by_kernels) >= {"numpy", "compiled"}:
            pairs = _pairs(by_kernels["numpy"], by_kernels["compiled"])
            ratios = [
                c["nodes_per_s"] / a["nodes_per_s"]
                for a, c in pairs
                if min(a["nodes"], c["nodes"]) >= min_nodes
            ]
            entry["speedup_compiled_over_numpy"] = median(ratios)
            entry["speedup_runs"] = len(ratios)
            entry["decisions_differ"] = sum(_differ(a, c) for a, c in pairs)
        out.append(entry)
    order = {name: i for i, name in enumerate((*HYBRID, "mcts_untrained", "mcts_model"))}
    levels = {lv.value: i for i, lv in enumerate(Level)} | {"all": len(Level)}
    out.sort(key=lambda e: (order.get(e["planner"], 99), e["layout"], levels.get(e["level"], 99)))
    return out


def _pairs(a: list[dict], b: list[dict]) -> list[tuple[dict, dict]]:
    index = {r["scenario"]: r for r in b}
    return [(r, index[r["scenario"]]) for r in a if r["scenario"] in index]


def _differ(a: dict, b: dict) -> bool:
    """The two runs of one scenario decided differently (where neither ended on the clock)."""
    if "time_limit" in (a["stop_reason"], b["stop_reason"]):
        return False
    key = ("found", "nodes", "stop_reason")
    if any(a[k] != b[k] for k in key):
        return True
    return (a["cost"] is None) != (b["cost"] is None) or (
        a["cost"] is not None and not math.isclose(a["cost"], b["cost"], rel_tol=1e-12)
    )


def _fmt_rate(value: float | None) -> str:
    return "–" if value is None else f"{value:,.0f}"


def markdown(summary: list[dict], kernels: Sequence[str]) -> str:
    """The summary as a table: one row per planner, layout and level."""
    unit = {"hybrid_astar": "expansions/s", "hybrid_astar_tuned": "expansions/s"}
    head = ["planner", "layout", "level"]
    for k in kernels:
        head += [f"{k}: median/s (runs)", f"{k}: total/s"]
    both = set(kernels) >= {"numpy", "compiled"}
    if both:
        head += ["speed-up (median per scenario)", "decisions differ"]
    rows = []
    for e in summary:
        cells = [e["planner"] + f" ({unit.get(e['planner'], 'iterations/s')})", e["layout"]]
        cells.append(f"**{e['level']}**" if e["level"] == "all" else e["level"])
        for k in kernels:
            s = e["kernels"].get(k)
            if s is None:
                cells += ["–", "–"]
                continue
            cells.append(f"{_fmt_rate(s['median_nodes_per_s'])} ({s['runs_counted']}/{s['runs']})")
            cells.append(_fmt_rate(s["total_nodes_per_s"]))
        if both:
            x = e.get("speedup_compiled_over_numpy")
            cells.append("–" if x is None else f"{x:.2f}× ({e['speedup_runs']})")
            cells.append(str(e.get("decisions_differ", "–")))
        rows.append(cells)
    return markdown_table(head, rows)


# ---------------------------------------------------------------------------- the profile
# The search runs in the compiled core, which times its phases itself (hybrid_astar.plan's
# `profile`): they do not overlap, and "rest" is the search's time none of them covers plus the
# facade's set-up (grid heuristic, constants) and result (path assembly, C_path).
PHASES = hybrid_astar.PHASES


def profile(
    job: BenchJob,
    planner: str,
    layouts: Sequence[str],
    levels: Sequence[str],
    n: int,
    kernels: Sequence[str],
) -> dict[str, dict]:
    """Microseconds per expansion per phase of `planner` (hybrid_astar or hybrid_astar_tuned) on
    the first n scenarios of each cell, per implementation (interleaved by scenario)."""
    cfg = job.hybrid_cfg if planner == "hybrid_astar" else job.tuned_cfg
    assert cfg is not None
    totals = {k: {"seconds": defaultdict(float), "time_s": 0.0, "expansions": 0, "exact": 0} for k in kernels}  # fmt: skip
    for layout in layouts:
        for level in levels:
            for j, spec in enumerate(cell_specs(job, layout, level, n)):
                scenario = generate_spec(spec, job.generator)
                for k in list(kernels) if j % 2 == 0 else list(reversed(kernels)):
                    world = CollisionWorld(scenario, job.collision)
                    phases: dict[str, float] = {}
                    result = hybrid_astar.plan(scenario, world, cfg, profile=phases)
                    t = totals[k]
                    phases.pop("search", None)
                    for label, sec in phases.items():
                        t["seconds"][label] += sec
                    t["time_s"] += result.planning_time_s
                    t["expansions"] += result.expansions
                    t["exact"] += world.stats.sent_to_exact
    out = {}
    for k, t in totals.items():
        per = 1e6 / max(t["expansions"], 1)
        phases = {label: per * t["seconds"].get(label, 0.0) for label in PHASES}
        top = sum(phases.values())
        total = per * t["time_s"]
        out[k] = {
            "expansions": t["expansions"],
            "planning_time_s": t["time_s"],
            "us_per_expansion": total,
            "phases_us": phases,
            "rest_us": total - top,
            "exact_poses_per_expansion": t["exact"] / max(t["expansions"], 1),
        }
    return out


def profile_markdown(prof: dict[str, dict], planner: str) -> str:
    kernels = list(prof)

    def row(label: str, key: str, fmt: str = ".0f", phase: bool = False) -> list[str]:
        values = [prof[k]["phases_us"][key] if phase else prof[k][key] for k in kernels]
        return [label, *(f"{v:{fmt}}" for v in values)]

    rows = [
        [f"**{c}**" for c in row("all of an expansion", "us_per_expansion")],
        *(row(label, label, phase=True) for label in PHASES),
        row("rest (the loop, set-up, path assembly and C_path)", "rest_us"),
        row("poses sent to the exact test per expansion", "exact_poses_per_expansion", ".1f"),
    ]
    title = f"Per-phase profile of one {planner} expansion, µs " + ", ".join(
        f"({k}: {prof[k]['expansions']} expansions)" for k in kernels
    )
    return title + "\n\n" + markdown_table(["phase", *kernels], rows)


# ---------------------------------------------------------------------------- main
def main(argv: Sequence[str] | None = None) -> None:
    parser = harness.parser(__doc__, harness.BENCH_OVERRIDES)
    parser.add_argument("--n", type=int, default=6, help="scenarios per layout x level")
    parser.add_argument("--split", default="val")
    parser.add_argument("--layouts", nargs="+", default=["aisle", "lot"])
    parser.add_argument("--levels", nargs="+", default=["normal", "complex", "extreme"])
    parser.add_argument("--kernels", nargs="+", default=["compiled"], choices=["compiled"])
    parser.add_argument("--checkpoint", default=None, help="also MCTS with this model")
    parser.add_argument("--time-limit-s", type=float, default=None, help="default: conf's")
    parser.add_argument("--min-nodes", type=int, default=MIN_NODES)
    parser.add_argument("--profile-n", type=int, default=2, help="0: no profile")
    parser.add_argument("--profile-planner", default="hybrid_astar", choices=HYBRID)
    parser.add_argument("--out", default="bench-out/nodes")
    args = parser.parse_args(argv)
    harness.check_choices(parser, "layouts", args.layouts, [v.value for v in SceneLayout])
    harness.check_choices(parser, "levels", args.levels, [v.value for v in Level])
    if args.n < 1 or args.profile_n < 0:
        parser.error("--n must be >= 1 and --profile-n >= 0")
    job = _job(args)
    evaluators = _evaluators(job, args.checkpoint)

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    rows = measure(job, args.layouts, args.levels, args.n, args.kernels, evaluators, log)
    summary = summarise(rows, args.min_nodes)
    tables = [markdown(summary, args.kernels)]
    prof = None
    if args.profile_n:
        prof = profile(
            job, args.profile_planner, args.layouts, args.levels, args.profile_n, args.kernels
        )
        tables.append(profile_markdown(prof, args.profile_planner))
    settings = {
        "n": args.n,
        "split": args.split,
        "layouts": args.layouts,
        "levels": args.levels,
        "kernels": args.kernels,
        "min_nodes": args.min_nodes,
        "time_limit_s": {
            "hybrid_astar": job.hybrid_cfg.time_limit_s,  # type: ignore[union-attr]
            "hybrid_astar_tuned": job.tuned_cfg.time_limit_s,  # type: ignore[union-attr]
            "mcts": job.mcts_cfg.time_limit_s,  # type: ignore[union-attr]
        },
        "models": {label: model for label, _, model in evaluators},
        "overrides": args.overrides,
        "profile_planner": args.profile_planner if prof else None,
        "profile_n": args.profile_n,
    }
    doc = {"settings": settings, "summary": summary, "profile": prof, "runs": rows}
    harness.write_results(args.out, "nodes", doc, "\n\n".join(tables))


if __name__ == "__main__":
    main()
