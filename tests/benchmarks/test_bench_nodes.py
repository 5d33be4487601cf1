"""benchmarks/bench_nodes.py: per-node speed of both planners by layout and level (structure and
sanity on a small instance; no timing is asserted)."""

import json

import pytest

from protocol_rows import protocol_row


def _row(planner, kernels, scenario, nodes, time_s, level="normal", stop="found", cost=10.0):
    """A protocol row of a lot scene as bench_nodes extends it (its kernels, nodes, speed)."""
    return protocol_row(
        scenario, planner, layout="lot", level=level, time_s=time_s, cost=cost, stop_reason=stop,
        kernels=kernels, model=None, nodes=nodes, nodes_per_s=nodes / time_s,
    )  # fmt: skip


def test_summary_medians_totals_speedup_and_differing_decisions(bn):
    rows = [
        _row("hybrid_astar", "numpy", "a", 100, 1.0),
        _row("hybrid_astar", "compiled", "a", 100, 0.5),
        _row("hybrid_astar", "numpy", "b", 300, 1.0),
        _row("hybrid_astar", "compiled", "b", 300, 0.25),
        # too few nodes for the median, but in the total; and a different decision
        _row("hybrid_astar", "numpy", "c", 5, 0.1),
        _row("hybrid_astar", "compiled", "c", 6, 0.1),
        # on the clock: where it stopped depends on speed, not a differing decision
        _row("hybrid_astar", "numpy", "d", 1000, 2.0, level="complex", stop="time_limit"),
        _row("hybrid_astar", "compiled", "d", 3000, 2.0, level="complex", stop="time_limit"),
    ]
    summary = bn.summarise(rows, min_nodes=20)
    cells = {(e["layout"], e["level"]): e for e in summary}
    assert set(cells) == {("lot", "normal"), ("lot", "complex"), ("lot", "all")}
    normal = cells[("lot", "normal")]
    assert normal["kernels"]["numpy"]["runs"] == 3
    assert normal["kernels"]["numpy"]["runs_counted"] == 2
    assert normal["kernels"]["numpy"]["median_nodes_per_s"] == pytest.approx(200.0)
    assert normal["kernels"]["compiled"]["median_nodes_per_s"] == pytest.approx(700.0)
    assert normal["kernels"]["numpy"]["total_nodes_per_s"] == pytest.approx(405 / 2.1)
    assert normal["speedup_compiled_over_numpy"] == pytest.approx(3.0)  # median of 2x and 4x
    assert normal["speedup_runs"] == 2
    assert normal["decisions_differ"] == 1  # c: 5 against 6 expansions
    assert cells[("lot", "complex")]["decisions_differ"] == 0
    assert cells[("lot", "all")]["kernels"]["compiled"]["runs"] == 4
    table = bn.markdown(summary, ["numpy", "compiled"])
    assert table.count("\n") == 1 + len(summary)
    assert "| hybrid_astar (expansions/s) | lot | normal | 200 (2/3) |" in table


def test_small_run_writes_runs_summary_tables_and_profile(bn, tmp_path, capsys):
    out = tmp_path / "nodes"
    bn.main([
        "--n", "1", "--layouts", "aisle", "lot", "--levels", "normal", "--time-limit-s", "0.5",
        "--profile-n", "1", "--out", str(out),
    ])  # fmt: skip
    doc = json.loads((out / "nodes.json").read_text())
    assert doc["settings"]["time_limit_s"] == {
        "hybrid_astar": 0.5, "hybrid_astar_tuned": 0.5, "mcts": 0.5
    }  # fmt: skip
    runs = doc["runs"]
    # 2 layouts x 1 scenario x (2 Hybrid A* + untrained MCTS) x the one collision implementation
    assert len(runs) == 6
    assert {(r["layout"], r["planner"], r["kernels"]) for r in runs} == {
        (lay, p, "compiled")
        for lay in ("aisle", "lot")
        for p in ("hybrid_astar", "hybrid_astar_tuned", "mcts_untrained")
    }
    for r in runs:
        assert r["nodes"] >= 0 and r["planning_time_s"] > 0
        assert r["nodes_per_s"] == pytest.approx(r["nodes"] / r["planning_time_s"])
        assert r["level"] == "normal"
        assert r["scenario"].startswith("lot-") == (r["layout"] == "lot")
    summary = doc["summary"]
    assert len(summary) == 3 * 2 * 2  # planners x layouts x (normal, all)
    for e in summary:
        assert set(e["kernels"]) == {"compiled"}
        for s in e["kernels"].values():
            assert s["runs"] == 1 and s["total_nodes"] >= 0
    prof = doc["profile"]
    assert set(prof) == {"compiled"}
    for p in prof.values():
        assert p["expansions"] > 0
        assert set(p["phases_us"]) == set(bn.PHASES)
        assert all(v >= 0 for v in p["phases_us"].values())
        # the timed phases lie inside the planning time; the rest is what none of them covers
        assert p["rest_us"] >= 0
    md = (out / "nodes.md").read_text()
    assert md.startswith("| planner | layout | level |")
    assert "Per-phase profile of one hybrid_astar expansion" in md
    assert md in capsys.readouterr().out


def test_bad_arguments_are_refused(bn, tmp_path):
    with pytest.raises(SystemExit):
        bn.main(["--layouts", "garage", "--out", str(tmp_path)])
    with pytest.raises(SystemExit):
        bn.main(["--kernels", "fortran", "--out", str(tmp_path)])
