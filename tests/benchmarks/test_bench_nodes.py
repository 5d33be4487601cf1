"""benchmarks/bench_nodes.py: per-node speed old -> new (the table's arithmetic from hand-made rows,
the run order, the self-play rates, argument validation and the baseline worktree's clean-up; no
timing is asserted)."""

import argparse
import json
import subprocess
from pathlib import Path

import pytest

from protocol_rows import protocol_row


def _node(bn, tree, scenario, nodes, time_s, planner="hybrid_astar", checkpoint="none", **kw):
    """One plan's row as bench_nodes tabulates it, from a protocol row of a lot scene."""
    row = protocol_row(scenario, planner, layout="lot", expansions=nodes, time_s=time_s, **kw)
    return bn.node_rows({"scenarios": [row]}, tree, checkpoint)[0]


def test_rows_take_rate_from_expansions_and_planning_time_and_name_mcts_by_evaluator(bn):
    ha = _node(bn, "old", "a", 300, 1.5)
    assert ha["nodes_per_s"] == pytest.approx(200.0) and ha["planner"] == "hybrid_astar"
    assert _node(bn, "new", "a", 50, 0.5, "mcts", "none")["planner"] == "mcts_uniform"
    assert _node(bn, "new", "a", 50, 0.5, "mcts", "default")["planner"] == "mcts_model"
    assert _node(bn, "new", "a", 0, 0.0)["nodes_per_s"] is None  # no time: no rate


def test_summary_medians_filter_misses_and_speedups(bn):
    rows = [
        _node(bn, "old", "a", 100, 1.0),
        _node(bn, "new", "a", 100, 0.5),  # 2x
        _node(bn, "old", "b", 300, 1.0),
        _node(bn, "new", "b", 300, 0.25),  # 4x
        # too few nodes: set-up, not nodes; in neither median nor a pair
        _node(bn, "old", "c", 5, 0.001),
        _node(bn, "new", "c", 6, 0.001),
        # a miss the clock stopped with few nodes: a real rate, counted (dropping it would
        # favour the slower tree)
        _node(bn, "old", "d", 10, 2.0, level="complex", found=False),
        _node(bn, "new", "d", 40, 2.0, level="complex", found=False),
        # the same scenario planned again in the checkpoint=default benchmark: its own pair
        _node(bn, "old", "a", 100, 1.0, checkpoint="default"),
        _node(bn, "new", "a", 100, 0.125, checkpoint="default"),  # 8x
    ]
    summary = bn.summarise(rows, min_nodes=20)
    cells = {(e["layout"], e["level"]): e for e in summary}
    assert set(cells) == {("lot", "normal"), ("lot", "complex"), ("lot", "all")}
    normal = cells[("lot", "normal")]
    assert normal["trees"]["old"] == {
        "plans": 4, "counted": 3, "median_nodes_per_s": pytest.approx(100.0), "found": 4,
        "time_limited": 0,
    }  # fmt: skip
    assert normal["trees"]["new"]["median_nodes_per_s"] == pytest.approx(800.0)  # 200, 800, 1200
    assert normal["speedup"] == pytest.approx(4.0) and normal["speedup_pairs"] == 3
    complex_ = cells[("lot", "complex")]
    assert complex_["trees"]["old"]["counted"] == 1
    assert complex_["trees"]["old"]["time_limited"] == 1
    assert complex_["trees"]["old"]["found"] == 0
    assert complex_["trees"]["old"]["median_nodes_per_s"] == pytest.approx(5.0)
    assert complex_["speedup"] == pytest.approx(4.0)
    everything = cells[("lot", "all")]
    assert everything["trees"]["new"]["plans"] == 5 and everything["speedup_pairs"] == 4
    assert everything["speedup"] == pytest.approx(4.0)  # 2, 4, 4, 8

    table = bn.markdown(summary, {"old": "31dc5aa (31dc5aa0)", "new": "this tree"})
    assert table.count("\n") == 1 + len(summary)
    assert "| old (31dc5aa (31dc5aa0)): median/s (counted/plans) |" in table
    assert "| hybrid_astar (expansions/s) | lot | normal | 100 (3/4) | 800 (3/4) | 4.00× (3) | 4/4 |" in table  # fmt: skip


def test_one_tree_alone_has_no_speedup_and_one_level_no_all_row(bn):
    summary = bn.summarise([_node(bn, "new", "a", 100, 1.0)])
    assert all("speedup" not in e for e in summary)
    assert [e["level"] for e in summary] == ["normal"]
    table = bn.markdown(summary, {"new": "this tree"})
    assert "speed-up" not in table and "| 100 (1/1) | 1 |" in table


def test_schedule_runs_every_cell_on_both_trees_alternating_which_first(bn):
    old, new = bn.Tree("old", "r", bn.REPO), bn.Tree("new", "this", bn.REPO)
    plan = bn.schedule([old, new], ["aisle", "lot"], ["normal", "complex"])
    assert len(plan) == 2 * 2 * 2 * 2  # checkpoints x layouts x levels x trees
    cells = [plan[i][:3] for i in range(0, len(plan), 2)]
    assert [plan[i + 1][:3] for i in range(0, len(plan), 2)] == cells  # back to back
    assert len(set(cells)) == len(cells) == 8
    firsts = [plan[i][3].label for i in range(0, len(plan), 2)]
    assert firsts == ["old", "new"] * 4
    assert [c[0] for c in cells] == ["none"] * 4 + ["default"] * 4


def test_bench_command_uses_options_both_revisions_have(bn):
    args = argparse.Namespace(n=3, split="val", time_limit_s=2.0, overrides=["seed=1"])
    cmd = bn.bench_command(args, "none", "lot", "extreme", bn.REPO / "x")
    assert cmd[1:3] == ["-m", "parkzero.cli.bench"]
    for option in ("layouts=[lot]", "levels=[extreme]", "n=3", "workers=1", "figures=0",
                   "checkpoint=none", "mcts.time_limit_s=2.0", "hybrid_astar_tuned.time_limit_s=2.0"):  # fmt: skip
        assert option in cmd
    assert cmd[-1] == "seed=1"


def test_selfplay_rates_per_worker_cpu_second_and_loop_second(bn):
    summary = {"episodes": 30, "rows_produced": 600, "elapsed_s": 60.0, "step": 40}
    e = bn.selfplay_rates(summary, worker_cpu_s=100.0, workers=2)
    assert e["episodes_per_cpu_s"] == pytest.approx(0.3)
    assert e["rows_per_cpu_s"] == pytest.approx(6.0)
    assert e["episodes_per_s"] == pytest.approx(0.5) and e["rows_per_s"] == pytest.approx(10.0)
    assert bn.selfplay_rates(summary, None, 0)["rows_per_cpu_s"] is None  # no worker seen
    faster = bn.selfplay_rates({**summary, "rows_produced": 1200}, 100.0, 2)
    table = bn.selfplay_markdown(
        [{**e, "tree": "old"}, {**faster, "tree": "new"}], {"old": "r", "new": "this"}
    )
    assert "| speed-up new/old |  |  |  |  | 1.00× | 2.00× | 1.00× | 2.00× |" in table


def test_warm_worker_runs_each_settings_old_first_and_this_tree_also_with_the_old_teacher(bn):
    old, new = bn.Tree("old", "r", Path("/o")), bn.Tree("new", "this", Path("/n"))
    runs = bn.worker_runs([old, new])
    assert [(t.label, s, teachers) for t, s, teachers, _ in runs] == [
        (tree, s, teachers)
        for s in bn.WORKER_SETTINGS
        for tree, teachers in (("old", "own"), ("new", "own"), ("new", "old's"))
    ]
    for _tree, s, teachers, overrides in runs:
        extra = bn.OLD_TEACHER if teachers == "old's" else []
        assert overrides == bn.WORKER_SETTINGS[s] + extra
    alone = bn.worker_runs([new])  # nothing to be equal to: only its own settings
    assert [teachers for _, _, teachers, _ in alone] == ["own"] * len(bn.WORKER_SETTINGS)


def test_warm_worker_entry_parsed_from_the_last_line_and_a_silent_run_refused(bn, monkeypatch):
    line = {"episodes": 4, "replay_rows": 40, "expansions": 90, "worker_cpu_s": 2.0,
            "episodes_per_cpu_s": 2.0, "rows_per_cpu_s": 20.0}  # fmt: skip
    calls = []

    def run(cmd, what, check=True, **kwargs):
        calls.append((cmd, kwargs))
        return subprocess.CompletedProcess(cmd, 0, "ray says hello\n" + json.dumps(line), "")

    monkeypatch.setattr(bn, "_run", run)
    tree = bn.Tree("new", "this", Path("/n"))
    entry = bn.selfplay_worker(tree, "train=smoke", "own", ["train=smoke"], Path("/s"), print)
    assert entry == {**line, "tree": "new", "settings": "train=smoke", "teachers": "own"}
    cmd, kwargs = calls[0]
    assert cmd[1].endswith("selfplay_worker_cpu.py") and cmd[-1] == "train=smoke"
    assert kwargs["env"]["PYTHONPATH"] == "/n/src" and kwargs["cwd"] == Path("/s")
    monkeypatch.setattr(
        bn, "_run", lambda cmd, what, **kw: subprocess.CompletedProcess(cmd, 0, "", "boom")
    )
    with pytest.raises(RuntimeError, match="printed no JSON line"):
        bn.selfplay_worker(tree, "train=smoke", "own", [], Path("/s"), print)


def test_warm_worker_table_divides_each_new_run_by_the_old_one_of_its_settings(bn):
    def entry(tree, settings, teachers, rows_per_cpu_s):
        return {"tree": tree, "settings": settings, "teachers": teachers, "episodes": 24,
                "replay_rows": 100, "expansions": 500, "worker_cpu_s": 10.0,
                "episodes_per_cpu_s": 2.4, "rows_per_cpu_s": rows_per_cpu_s}  # fmt: skip

    entries = [entry("old", "a", "own", 10.0), entry("new", "a", "own", 30.0),
               entry("new", "a", "old's", 50.0), entry("old", "b", "own", 4.0),
               entry("new", "b", "own", 6.0)]  # fmt: skip
    table = bn.worker_markdown(entries, {"old": "r", "new": "this"})
    assert (
        "| a | speed-up new/old (new with own teachers) |  |  |  |  |  | 1.00× | 3.00× |" in table
    )
    assert (
        "| a | speed-up new/old (new with old's teachers) |  |  |  |  |  | 1.00× | 5.00× |" in table
    )
    assert (
        "| b | speed-up new/old (new with own teachers) |  |  |  |  |  | 1.00× | 1.50× |" in table
    )
    assert "speed-up" not in bn.worker_markdown(entries[1:3], {"new": "this"})  # no old: no ratio


def _fake_bench(rc: int, write: bool):
    """A stand-in for running a tree's parkzero-bench: exit rc, its results.json written or not."""

    def run(cmd, what, check=True, **kwargs):
        out = Path(next(a for a in cmd if a.startswith("out="))[4:])
        if write:
            out.mkdir(parents=True, exist_ok=True)
            rows = [protocol_row("s", p, expansions=50) for p in ("hybrid_astar", "mcts")]
            meta = {"checkpoint": "uniform"}
            (out / "results.json").write_text(json.dumps({"meta": meta, "scenarios": rows}))
        err = "Traceback\nValueError: log-scaled\n\nSet HYDRA_FULL_ERROR=1 for a complete trace.\n"
        return subprocess.CompletedProcess(cmd, rc, "", err)

    return run


def test_rows_written_before_a_failing_figure_are_measured_and_the_failure_recorded(
    bn, tmp_path, monkeypatch
):
    args = argparse.Namespace(
        n=1, split="val", time_limit_s=None, overrides=[], layouts=["aisle"], levels=["normal"]
    )
    trees = [bn.Tree("new", "this", bn.REPO)]
    monkeypatch.setattr(bn, "_run", _fake_bench(1, write=True))
    lines = []
    rows, runs = bn.measure(args, trees, tmp_path, tmp_path / "out", lines.append)
    assert [r["planner"] for r in rows] == [
        "hybrid_astar",
        "mcts_uniform",
        "hybrid_astar",
        "mcts_model",
    ]
    assert [(r["checkpoint"], r["exit"], r["error_after_rows"]) for r in runs] == [
        ("none", 1, "ValueError: log-scaled"), ("default", 1, "ValueError: log-scaled")
    ]  # fmt: skip
    assert any("after writing its rows" in line for line in lines)
    # no rows: the failure is the run's, and stale rows of an earlier run are not read instead
    monkeypatch.setattr(bn, "_run", _fake_bench(1, write=False))
    with pytest.raises(RuntimeError, match=r"the new tree's benchmark \(aisle, normal"):
        bn.measure(args, trees, tmp_path, tmp_path / "out", lines.append)


def _worktrees() -> str:
    return subprocess.run(
        ["git", "worktree", "list", "--porcelain"], capture_output=True, text=True, check=True
    ).stdout


def test_bad_arguments_are_refused_naming_them(bn, tmp_path, capsys):
    before = _worktrees()
    with pytest.raises(SystemExit):
        bn.main(["--baseline", "no-such-rev-x", "--out", str(tmp_path)])
    assert "'no-such-rev-x' is not a commit" in capsys.readouterr().err
    assert _worktrees() == before
    for argv, named in (
        (["--layouts", "garage"], "--layouts"),
        (["--n", "0"], "--n"),
        (["--time-limit-s", "0"], "--time-limit-s"),
    ):
        with pytest.raises(SystemExit):
            bn.main([*argv, "--out", str(tmp_path)])
        assert named in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # refused before anything ran


def test_baseline_worktree_is_removed_when_its_build_fails(bn, tmp_path, monkeypatch):
    before = _worktrees()
    real = bn._run

    def failing_build(cmd, what, **kwargs):
        if "setup.py" in cmd:
            raise RuntimeError(f"{what} failed")
        return real(cmd, what, **kwargs)

    monkeypatch.setattr(bn, "_run", failing_build)
    with (
        pytest.raises(RuntimeError, match="building HEAD"),
        bn.baseline_tree("HEAD", tmp_path, lambda line: None),
    ):
        pass  # pragma: no cover - the build fails first
    assert _worktrees() == before and str(tmp_path) not in _worktrees()
    assert not list(tmp_path.iterdir())


def _check_run(bn, out, trees, min_nodes=20):
    """What a real run leaves: each benchmark's rows, and a summary recomputed from them."""
    doc = json.loads((out / "nodes.json").read_text())
    assert set(doc["settings"]["revisions"]) == set(trees)
    for run in doc["runs"]:
        written = out / "bench" / run["tree"] / run["checkpoint"] / "aisle-normal"
        results = json.loads((written / "results.json").read_text())
        # parkzero-bench's figure fails where a planner solved nothing (0.5 s limits)
        assert (run["exit"] == 0) == (run["error_after_rows"] is None)
        assert (run["model_sha256"] is None) == (run["checkpoint"] == "none")
        rows = bn.node_rows(results, run["tree"], run["checkpoint"])
        assert rows and all(r in doc["rows"] for r in rows)
    assert len(doc["rows"]) == len(trees) * 2 * 3  # trees x checkpoints x planners
    assert doc["summary"] == bn.summarise(doc["rows"], min_nodes)
    assert {e["planner"] for e in doc["summary"]} == set(bn.PLANNER_NAMES)
    return doc


def test_this_tree_alone_end_to_end(bn, tmp_path):
    out = tmp_path / "nodes"
    bn.main(["--n", "1", "--layouts", "aisle", "--levels", "normal", "--time-limit-s", "0.5",
             "--out", str(out)])  # fmt: skip
    doc = _check_run(bn, out, ["new"])
    assert doc["selfplay"] == [] and "speedup" not in doc["summary"][0]


@pytest.mark.slow
def test_against_the_commit_before_the_compiled_core_end_to_end(bn, tmp_path):
    out = tmp_path / "nodes"
    before = _worktrees()
    # --min-nodes 1: an aisle normal plan takes MCTS a few iterations; here every plan counts
    bn.main(["--baseline", "31dc5aa", "--n", "1", "--layouts", "aisle", "--levels", "normal",
             "--time-limit-s", "0.5", "--min-nodes", "1", "--out", str(out)])  # fmt: skip
    doc = _check_run(bn, out, ["old", "new"], min_nodes=1)
    assert all(e["speedup_pairs"] >= 1 for e in doc["summary"])
    assert "speed-up new/old" in (out / "nodes.md").read_text()
    assert _worktrees() == before
