"""Per-node speed, old -> new: Hybrid A* expansions/s and MCTS iterations/s, by layout and level.

    .venv/bin/python benchmarks/bench_nodes.py [--baseline REV] [--n 6] [--layouts aisle lot]
        [--levels normal complex extreme] [--split val] [--time-limit-s S] [--min-nodes 20]
        [--selfplay] [--out DIR] [BENCH_OVERRIDE ...]

Measures this tree ("new") and, with --baseline, the git revision REV ("old", e.g. 31dc5aa, the
commit before the compiled planning core) in the same run, on the same scenarios, through the one
interface both have: each tree's own benchmark, `python -m parkzero.cli.bench
planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[L] levels=[V] split=S n=N workers=1
figures=0 checkpoint=C out=DIR` (plus the time limits and the overrides), run with PYTHONPATH on
that tree's src/, from a scratch folder outside both trees, without PARKZERO_* variables. REV is
checked out into a temporary git worktree (`git worktree add --detach`) whose compiled modules are
built in place with this interpreter (`setup.py build_ext --inplace`: an old tree needs only
setuptools, a newer one pybind11 as well, which `make setup` installs); the worktree is removed
afterwards, also on an error.

Every layout x level cell runs twice per tree: with `checkpoint=none` (MCTS on the uniform
evaluator: no network forward pass) and with `checkpoint=default` (the shipped model); Hybrid A*
plans in both (MCTS's quality target comes from its paths), so each Hybrid A* cell has two plans
per scenario. Run order: cell by cell (first every cell with checkpoint=none, then with
checkpoint=default), both trees back to back, the tree that goes first alternating from one cell
to the next, so that load drift hits both alike.

From the rows (`expansions` / `planning_time_s` of each plan, the planner's own clock, set-up
included), per planner, layout and level (and all levels):
- the median over plans of nodes per second, over the plans counted, and how many that is of how
  many: a plan counts when it has >= --min-nodes nodes (fewer measure set-up, not nodes) or when
  the clock stopped it (a miss searched for its whole time limit: its rate is a rate of nodes,
  and dropping it would favour the slower tree);
- the speed-up new / old: the median over the scenario's plans of the new tree's rate over the
  old one's (pairs where both counted), and how many pairs;
- how many plans found a path, old and new (the searches should be alike, not the same: both
  trees' defaults may differ).

With --selfplay also each tree's `python -m parkzero.cli.train train=smoke run_dir=TMP` (local Ray
on 127.0.0.1; a few minutes each, old first): episodes and replay rows of its summary.json, per
CPU-second of its self-play workers (user + system time of the Ray actor processes titled
SelfPlayWorker, sampled every 0.5 s; they also run the evaluation rounds) and per second of the
driver's loop (elapsed_s). A smoke run's worker time is mostly start-up, evaluation and waiting
on its 40 learner steps, so --selfplay also measures self-play's own cost: each tree's one warm
worker (benchmarks/selfplay_worker_cpu.py, the worker process's CPU clock around its tasks only)
under train=smoke's and the default self-play settings, each tree with its own teachers, this tree
also with only the old tree's (OLD_TEACHER: equal settings).

Writes DIR/nodes.json (settings, the summary, every plan's row, the self-play figures), DIR/nodes.md
(the tables), each benchmark's own output under DIR/bench/TREE/CHECKPOINT/LAYOUT-LEVEL/ (its
results.json) and each smoke run's summary.json under DIR/selfplay/TREE/; prints the tables.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import harness
import psutil
from harness import markdown_table, median

from parkzero.scenario import Level, SceneLayout

REPO = Path(__file__).resolve().parents[1]
HYBRID = ("hybrid_astar", "hybrid_astar_tuned")
# MCTS's rows by the benchmark's checkpoint setting: without and with the network's forward pass.
MCTS_LABELS = {"none": "mcts_uniform", "default": "mcts_model"}
PLANNER_NAMES = {
    "hybrid_astar": "hybrid_astar (expansions/s)",
    "hybrid_astar_tuned": "hybrid_astar_tuned (expansions/s)",
    "mcts_uniform": "mcts, uniform evaluator (iterations/s)",
    "mcts_model": "mcts, shipped model (iterations/s)",
}
MIN_NODES = 20
TREES = ("old", "new")

Log = Callable[[str], None]


# ---------------------------------------------------------------------------- the two trees
@dataclass(frozen=True)
class Tree:
    """A source tree the benchmark runs: `old` (the baseline revision) or `new` (this one)."""

    label: str
    revision: str  # what the tables call it
    root: Path

    def env(self) -> dict[str, str]:
        """The environment of its runs: its own src/ first, no PARKZERO_* setting of ours."""
        env = {k: v for k, v in os.environ.items() if not k.startswith("PARKZERO_")}
        env["PYTHONPATH"] = str(self.root / "src")
        return env


def _run(
    cmd: Sequence[str], what: str, check: bool = True, **kwargs
) -> subprocess.CompletedProcess:
    """cmd run to its end, its output captured; with check a RuntimeError naming what failed and
    the end of its output when it fails."""
    proc = subprocess.run(list(cmd), capture_output=True, text=True, **kwargs)
    if check and proc.returncode != 0:
        raise _failure(what, cmd, proc)
    return proc


def _tail(proc: subprocess.CompletedProcess, chars: int = 3000) -> str:
    return (proc.stdout + proc.stderr)[-chars:]


def _error_line(output: str) -> str:
    """The exception a failed run ended on (its last `...Error: ...` line), else its last line."""
    lines = [line.strip() for line in output.strip().splitlines()] or [""]
    errors = [line for line in lines if re.match(r"^[\w.]+(Error|Exception)\b", line)]
    return (errors or lines)[-1]


def _failure(what: str, cmd: Sequence[str], proc: subprocess.CompletedProcess) -> RuntimeError:
    return RuntimeError(f"{what} failed (exit {proc.returncode}): {' '.join(cmd)}\n{_tail(proc)}")


def resolve_revision(rev: str, repo: Path = REPO) -> str:
    """The commit rev names in repo; ValueError naming it when it names none."""
    proc = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0 or not proc.stdout.strip():
        raise ValueError(f"--baseline: {rev!r} is not a commit of the repository at {repo}")
    return proc.stdout.strip()


@contextlib.contextmanager
def baseline_tree(rev: str, scratch: Path, log: Log, repo: Path = REPO) -> Iterator[Tree]:
    """REV checked out into a worktree under scratch, its compiled modules built in place; the
    worktree removed on exit, whatever happened."""
    sha = resolve_revision(rev, repo)
    path = scratch / f"baseline-{sha[:12]}"
    try:
        _run(["git", "-C", str(repo), "worktree", "add", "--detach", str(path), sha], "git worktree add")  # fmt: skip
        log(f"building {rev} ({sha[:12]}) in {path}")
        build_env = {k: v for k, v in os.environ.items() if not k.startswith("PARKZERO_")}
        seconds, _ = harness.timed(
            lambda: _run(
                [sys.executable, "setup.py", "build_ext", "--inplace"],
                f"building {rev}'s compiled modules",
                cwd=path,
                env=build_env,
            )
        )
        log(f"built in {seconds:.0f} s")
        yield Tree("old", f"{rev} ({sha[:12]})", path)
    finally:
        subprocess.run(
            ["git", "-C", str(repo), "worktree", "remove", "--force", str(path)],
            capture_output=True,
        )
        subprocess.run(["git", "-C", str(repo), "worktree", "prune"], capture_output=True)


def check_tree(tree: Tree, scratch: Path) -> None:
    """The tree's runs import its own package (not an installed one that would shadow it)."""
    out = _run(
        [sys.executable, "-c", "import parkzero; print(parkzero.__file__)"],
        f"importing parkzero from {tree.root}",
        cwd=scratch,
        env=tree.env(),
    )
    found = Path(out.stdout.strip()).resolve()
    if not found.is_relative_to((tree.root / "src").resolve()):
        raise RuntimeError(f"the {tree.label} tree's runs import {found}, not {tree.root}/src")


# ---------------------------------------------------------------------------- the runs
def schedule(
    trees: Sequence[Tree], layouts: Sequence[str], levels: Sequence[str]
) -> list[tuple[str, str, str, Tree]]:
    """(checkpoint, layout, level, tree) in run order: every cell with checkpoint=none, then with
    checkpoint=default, both trees back to back, the first alternating from cell to cell."""
    out = []
    cells = [(c, lay, lv) for c in MCTS_LABELS for lay in layouts for lv in levels]
    for i, (checkpoint, layout, level) in enumerate(cells):
        for tree in trees if i % 2 == 0 else list(reversed(trees)):
            out.append((checkpoint, layout, level, tree))
    return out


def bench_command(args, checkpoint: str, layout: str, level: str, out: Path) -> list[str]:
    """One tree's benchmark on one cell (options both revisions' conf/bench.yaml have)."""
    limits = []
    if args.time_limit_s is not None:
        limits = [f"{p}.time_limit_s={args.time_limit_s}" for p in (*HYBRID, "mcts")]
    return [
        sys.executable, "-m", "parkzero.cli.bench",
        "planners=[hybrid_astar,hybrid_astar_tuned,mcts]",
        f"layouts=[{layout}]", f"levels=[{level}]", f"split={args.split}", f"n={args.n}",
        "workers=1", "figures=0", f"checkpoint={checkpoint}", f"out={out}",
        *limits, *args.overrides,
    ]  # fmt: skip


def node_rows(results: dict, tree: str, checkpoint: str) -> list[dict]:
    """The rows of one benchmark's results.json as this one tabulates them: planner (MCTS by its
    evaluator), nodes and their rate per second of planning time."""
    out = []
    for r in results["scenarios"]:
        planner = MCTS_LABELS[checkpoint] if r["planner"] == "mcts" else r["planner"]
        seconds = r["planning_time_s"]
        out.append(
            {
                "tree": tree,
                "checkpoint": checkpoint,
                "scenario": r["scenario"],
                "layout": r["layout"],
                "level": r["level"],
                "planner": planner,
                "found": bool(r["found"]),
                "stop_reason": r["stop_reason"],
                "nodes": int(r["expansions"]),
                "planning_time_s": seconds,
                "nodes_per_s": r["expansions"] / seconds if seconds else None,
            }
        )
    return out


def _sha256(path: str) -> str | None:
    p = Path(path)
    return hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else None


def measure(
    args, trees: Sequence[Tree], scratch: Path, out: Path, log: Log
) -> tuple[list[dict], list[dict]]:
    """Every (checkpoint, cell, tree) of the schedule: the plans' rows, and one entry per
    benchmark run (its command, wall time, the model it used)."""
    rows: list[dict] = []
    runs: list[dict] = []
    for checkpoint, layout, level, tree in schedule(trees, args.layouts, args.levels):
        cell_out = out / "bench" / tree.label / checkpoint / f"{layout}-{level}"
        cmd = bench_command(args, checkpoint, layout, level, cell_out)
        what = f"the {tree.label} tree's benchmark ({layout}, {level}, checkpoint={checkpoint})"
        written = cell_out / "results.json"
        written.unlink(missing_ok=True)  # only this run's rows are read
        seconds, proc = harness.timed(
            lambda: _run(cmd, what, check=False, cwd=scratch, env=tree.env())  # noqa: B023
        )
        # parkzero-bench writes its rows before it draws its figure: a figure that fails (its
        # log-scaled planning-time plot of a cell where no plan found a path, in both
        # revisions) leaves them whole, and they are what is measured here.
        if proc.returncode != 0 and not written.exists():
            raise _failure(what, cmd, proc)
        error = _error_line(_tail(proc)) if proc.returncode != 0 else None
        if error:
            log(f"{what} exited {proc.returncode} after writing its rows: {error}")
        results = json.loads(written.read_text())
        model = results["meta"]["checkpoint"]
        runs.append(
            {
                "tree": tree.label,
                "checkpoint": checkpoint,
                "layout": layout,
                "level": level,
                "command": cmd[1:],
                "wall_s": seconds,
                "exit": proc.returncode,
                "error_after_rows": error,
                "model": model,
                "model_sha256": _sha256(model),
            }
        )
        got = node_rows(results, tree.label, checkpoint)
        rows += got
        log(
            f"{tree.label} {layout}/{level} checkpoint={checkpoint}: {seconds:.0f} s, "
            + ", ".join(f"{r['planner']} {r['nodes']}" for r in got)
        )
    return rows, runs


# ---------------------------------------------------------------------------- the summary
def counted(row: dict, min_nodes: int = MIN_NODES) -> bool:
    """A plan whose rate measures nodes: min_nodes or more of them, or stopped by the clock."""
    if row["nodes_per_s"] is None:
        return False
    return row["nodes"] >= min_nodes or row["stop_reason"] == "time_limit"


def summarise(rows: list[dict], min_nodes: int = MIN_NODES) -> list[dict]:
    """One entry per planner, layout and level (and `all` levels, where there are several): per tree the median rate over
    its counted plans; the median speed-up new / old over the plans both trees counted."""
    cells: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    several = len({r["level"] for r in rows}) > 1  # else `all` repeats the one level
    for r in rows:
        for level in (r["level"], "all") if several else (r["level"],):
            cells[(r["planner"], r["layout"], level)].append(r)
    out = []
    for (planner, layout, level), group in cells.items():
        by_tree: dict[str, list[dict]] = defaultdict(list)
        for r in group:
            by_tree[r["tree"]].append(r)
        entry: dict = {"planner": planner, "layout": layout, "level": level, "trees": {}}
        for tree, plans in by_tree.items():
            rates = [r["nodes_per_s"] for r in plans if counted(r, min_nodes)]
            entry["trees"][tree] = {
                "plans": len(plans),
                "counted": len(rates),
                "median_nodes_per_s": median(rates),
                "found": sum(r["found"] for r in plans),
                "time_limited": sum(r["stop_reason"] == "time_limit" for r in plans),
            }
        if set(by_tree) >= set(TREES):
            old = {(r["checkpoint"], r["scenario"]): r for r in by_tree["old"]}
            ratios = []
            for new in by_tree["new"]:
                before = old.get((new["checkpoint"], new["scenario"]))
                if before is not None and counted(before, min_nodes) and counted(new, min_nodes):
                    ratios.append(new["nodes_per_s"] / before["nodes_per_s"])
            entry["speedup"] = median(ratios)
            entry["speedup_pairs"] = len(ratios)
        out.append(entry)
    order = {name: i for i, name in enumerate(PLANNER_NAMES)}
    levels = {lv.value: i for i, lv in enumerate(Level)} | {"all": len(Level)}
    out.sort(key=lambda e: (order.get(e["planner"], 99), e["layout"], levels.get(e["level"], 99)))
    return out


def _rate(value: float | None) -> str:
    return "–" if value is None else f"{value:,.0f}"


def markdown(summary: list[dict], revisions: dict[str, str]) -> str:
    """The summary as a table: one row per planner, layout and level; old and new columns."""
    trees = [t for t in TREES if t in revisions]
    head = ["planner", "layout", "level"]
    head += [f"{t} ({revisions[t]}): median/s (counted/plans)" for t in trees]
    both = len(trees) == 2
    if both:
        head += ["speed-up new/old (pairs)"]
    head += ["found " + "/".join(trees)]
    rows = []
    for e in summary:
        cells = [PLANNER_NAMES.get(e["planner"], e["planner"]), e["layout"]]
        cells.append(f"**{e['level']}**" if e["level"] == "all" else e["level"])
        for t in trees:
            s = e["trees"].get(t)
            cells.append(
                "–"
                if s is None
                else f"{_rate(s['median_nodes_per_s'])} ({s['counted']}/{s['plans']})"
            )
        if both:
            x = e.get("speedup")
            cells.append("–" if x is None else f"{x:.2f}× ({e['speedup_pairs']})")
        cells.append("/".join(str(e["trees"][t]["found"]) if t in e["trees"] else "–" for t in trees))  # fmt: skip
        rows.append(cells)
    return markdown_table(head, rows)


# ---------------------------------------------------------------------------- self-play
def _worker_cpu_s(root: psutil.Process, seen: dict[int, float]) -> None:
    """Record the user + system seconds of every self-play actor process under root."""
    for p in root.children(recursive=True):
        with contextlib.suppress(psutil.Error):
            if "SelfPlayWorker" in " ".join(p.cmdline()):
                t = p.cpu_times()
                seen[p.pid] = t.user + t.system


def selfplay(tree: Tree, scratch: Path, out: Path, log: Log) -> dict:
    """One smoke training of the tree: its episodes and replay rows, per self-play worker
    CPU-second and per second of the driver's loop."""
    run_dir = scratch / f"selfplay-{tree.label}"
    cmd = [sys.executable, "-m", "parkzero.cli.train", "train=smoke", f"run_dir={run_dir}"]
    log_path = scratch / f"selfplay-{tree.label}.log"
    cpu: dict[int, float] = {}
    t0 = time.perf_counter()
    with log_path.open("w") as sink:
        proc = subprocess.Popen(cmd, cwd=scratch, env=tree.env(), stdout=sink, stderr=subprocess.STDOUT)  # fmt: skip
        root = psutil.Process(proc.pid)
        while proc.poll() is None:
            with contextlib.suppress(psutil.Error):
                _worker_cpu_s(root, cpu)
            time.sleep(0.5)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(
            f"the {tree.label} tree's smoke training failed (exit {proc.returncode}): "
            f"{' '.join(cmd)}\n{log_path.read_text()[-3000:]}"
        )
    dest = out / "selfplay" / tree.label
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(run_dir / "summary.json", dest / "summary.json")
    summary = json.loads((run_dir / "summary.json").read_text())
    entry = selfplay_rates(summary, sum(cpu.values()) if cpu else None, len(cpu))
    entry.update(tree=tree.label, command=cmd[1:], wall_s=wall)
    log(f"{tree.label} smoke training: {wall:.0f} s, {entry['episodes']} episodes")
    return entry


def selfplay_rates(summary: dict, worker_cpu_s: float | None, workers: int) -> dict:
    """Episodes and replay rows of a training's summary.json, per worker CPU-second and per
    second of its loop."""
    episodes, rows, loop_s = summary["episodes"], summary["rows_produced"], summary["elapsed_s"]

    def per(n: float, s: float | None) -> float | None:
        return n / s if s else None

    return {
        "episodes": episodes,
        "replay_rows": rows,
        "learner_steps": summary.get("step"),
        "loop_s": loop_s,
        "workers_seen": workers,
        "worker_cpu_s": worker_cpu_s,
        "episodes_per_cpu_s": per(episodes, worker_cpu_s),
        "rows_per_cpu_s": per(rows, worker_cpu_s),
        "episodes_per_s": per(episodes, loop_s),
        "rows_per_s": per(rows, loop_s),
    }


def selfplay_markdown(entries: list[dict], revisions: dict[str, str]) -> str:
    def fmt(v: float | None, spec: str) -> str:
        return "–" if v is None else format(v, spec)

    keys = ("episodes_per_cpu_s", "rows_per_cpu_s", "episodes_per_s", "rows_per_s")
    rows = [
        [
            f"{e['tree']} ({revisions[e['tree']]})",
            e["episodes"],
            e["replay_rows"],
            fmt(e["loop_s"], ".0f"),
            f"{fmt(e['worker_cpu_s'], '.0f')} ({e['workers_seen']})",
            *(fmt(e[k], ".3f") for k in keys),
        ]
        for e in entries
    ]
    by = {e["tree"]: e for e in entries}
    if set(by) >= set(TREES):
        ratios = [
            fmt(by["new"][k] / by["old"][k] if by["new"][k] and by["old"][k] else None, ".2f") + "×"
            for k in keys
        ]
        rows.append(["speed-up new/old", "", "", "", "", *ratios])
    head = ["train=smoke", "episodes", "replay rows", "loop s", "worker CPU s (workers)",
            "episodes/CPU-s", "rows/CPU-s", "episodes/s", "rows/s"]  # fmt: skip
    return "Self-play throughput\n\n" + markdown_table(head, rows)


# Self-play's own cost (benchmarks/selfplay_worker_cpu.py, one warm worker, its CPU clock): under
# train=smoke's settings and under the default ones, each tree at its defaults; this tree also with
# only the teacher the old one had (a demonstration completes a search that found nothing), so
# one comparison is at equal settings.
WORKER_SETTINGS = {"train=smoke": ["train=smoke"], "train default": []}
OLD_TEACHER = ["samples.demonstrate_cheaper_by=null", "samples.forward_demonstration_above=null"]
WORKER_TASKS, WORKER_EPISODES_PER_TASK = 6, 4


def worker_runs(trees: Sequence[Tree]) -> list[tuple[Tree, str, str, list[str]]]:
    """(tree, settings, teachers, overrides) of every warm-worker run, old first in each
    settings; teachers "own" (the tree's defaults) or "old's" (this tree with the old one's)."""
    runs = []
    for settings, overrides in WORKER_SETTINGS.items():
        for tree in trees:
            runs.append((tree, settings, "own", overrides))
            if tree.label == "new" and len(trees) > 1:
                runs.append((tree, settings, "old's", overrides + OLD_TEACHER))
    return runs


def selfplay_worker(
    tree: Tree, settings: str, teachers: str, overrides: list[str], scratch: Path, log: Log
) -> dict:
    """One warm self-play worker of the tree: replay rows and episodes per CPU-second."""
    cmd = [sys.executable, str(REPO / "benchmarks" / "selfplay_worker_cpu.py"),
           "--tasks", str(WORKER_TASKS), "--episodes-per-task", str(WORKER_EPISODES_PER_TASK),
           *overrides]  # fmt: skip
    what = f"the {tree.label} tree's self-play worker ({settings})"
    proc = _run(cmd, what, cwd=scratch, env=tree.env())
    try:
        entry = json.loads(proc.stdout.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError) as err:
        raise RuntimeError(f"{what} printed no JSON line: {_tail(proc)}") from err
    entry.update(tree=tree.label, settings=settings, teachers=teachers)
    log(f"{what}, teachers {teachers}: {entry['rows_per_cpu_s']:.1f} rows/CPU-s")
    return entry


def worker_markdown(entries: list[dict], revisions: dict[str, str]) -> str:
    """The warm-worker table: every run, then each new run's rates over the old tree's."""
    keys = ("episodes_per_cpu_s", "rows_per_cpu_s")
    rows = [
        [
            e["settings"],
            f"{e['tree']} ({revisions[e['tree']]})",
            e["teachers"],
            e["episodes"],
            e["replay_rows"],
            e["expansions"],
            f"{e['worker_cpu_s']:.1f}",
            *(f"{e[k]:.2f}" for k in keys),
        ]  # fmt: skip
        for e in entries
    ]
    old = {e["settings"]: e for e in entries if e["tree"] == "old"}
    for e in entries:
        base = old.get(e["settings"])
        if e["tree"] == "new" and base is not None:
            ratios = [f"{e[k] / base[k]:.2f}×" for k in keys]
            label = f"speed-up new/old (new with {e['teachers']} teachers)"
            rows.append([e["settings"], label, "", "", "", "", "", *ratios])
    head = ["settings", "tree", "teachers", "episodes", "replay rows", "MCTS expansions",
            "worker CPU s", "episodes/CPU-s", "rows/CPU-s"]  # fmt: skip
    intro = (
        f"Self-play per CPU-second of one warm worker ({WORKER_TASKS} tasks x "
        f"{WORKER_EPISODES_PER_TASK} train-split episodes, untrained net; "
        "benchmarks/selfplay_worker_cpu.py)"
    )
    return intro + "\n\n" + markdown_table(head, rows)


# ---------------------------------------------------------------------------- main
def main(argv: Sequence[str] | None = None) -> None:
    parser = harness.parser(__doc__, harness.BENCH_OVERRIDES + ", for both trees")
    parser.add_argument("--baseline", default=None, help="git revision to compare with (old)")
    parser.add_argument("--n", type=int, default=6, help="scenarios per layout x level")
    parser.add_argument("--split", default="val")
    parser.add_argument("--layouts", nargs="+", default=["aisle", "lot"])
    parser.add_argument("--levels", nargs="+", default=["normal", "complex", "extreme"])
    parser.add_argument("--time-limit-s", type=float, default=None, help="default: conf's")
    parser.add_argument("--min-nodes", type=int, default=MIN_NODES)
    parser.add_argument(
        "--selfplay",
        action="store_true",
        help="also self-play per tree: train=smoke and a warm worker",
    )
    parser.add_argument("--out", default="bench-out/nodes")
    args = parser.parse_args(argv)
    harness.check_choices(parser, "layouts", args.layouts, [v.value for v in SceneLayout])
    harness.check_choices(parser, "levels", args.levels, [v.value for v in Level])
    if args.n < 1 or args.min_nodes < 0:
        parser.error(f"--n must be >= 1 and --min-nodes >= 0, got {args.n}, {args.min_nodes}")
    if args.time_limit_s is not None and not args.time_limit_s > 0:
        parser.error(f"--time-limit-s must be > 0, got {args.time_limit_s}")
    if args.baseline is not None:
        try:
            resolve_revision(args.baseline)
        except ValueError as err:
            parser.error(str(err))
    out = Path(args.out).resolve()

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    new = Tree("new", "this tree", REPO)
    with tempfile.TemporaryDirectory(prefix="bench-nodes-") as tmp, contextlib.ExitStack() as stack:
        scratch = Path(tmp)
        trees = [new]
        if args.baseline is not None:
            trees.insert(0, stack.enter_context(baseline_tree(args.baseline, scratch, log)))
        for tree in trees:
            check_tree(tree, scratch)
        rows, runs = measure(args, trees, scratch, out, log)
        played = [selfplay(t, scratch, out, log) for t in trees] if args.selfplay else []
        workers = (
            [selfplay_worker(*run, scratch, log) for run in worker_runs(trees)]
            if args.selfplay
            else []
        )
    revisions = {t.label: t.revision for t in trees}
    summary = summarise(rows, args.min_nodes)
    order = "cell by cell (checkpoint=none, then default), the trees alternating which goes first"
    tables = [f"Run order: {order}.", markdown(summary, revisions)]
    models = {(r["tree"], r["model_sha256"]) for r in runs if r["checkpoint"] == "default"}
    if len({sha for _, sha in models}) > 1:
        tables.append(f"**The trees' shipped models differ**: {sorted(models)}")
    if played:
        tables.append(selfplay_markdown(played, revisions))
        tables.append(worker_markdown(workers, revisions))
    settings = {
        "baseline": args.baseline,
        "revisions": revisions,
        "n": args.n,
        "split": args.split,
        "layouts": args.layouts,
        "levels": args.levels,
        "time_limit_s": args.time_limit_s,
        "min_nodes": args.min_nodes,
        "overrides": args.overrides,
        "order": order,
    }
    doc = {
        "settings": settings,
        "summary": summary,
        "selfplay": played,
        "selfplay_worker": workers,
        "runs": runs,
        "rows": rows,
    }
    harness.write_results(out, "nodes", doc, "\n\n".join(tables))


if __name__ == "__main__":
    main()
