"""Benchmark summaries are recomputable from the per-scenario rows."""

import pytest

from parkzero.bench.summary import markdown, ratios, summarise
from parkzero.scenario.sets import round_robin


def _row(scenario, planner, found, t, cost=None, ttq=None, kind="parallel", level="normal"):
    return {
        "scenario": scenario,
        "kind": kind,
        "level": level,
        "planner": planner,
        "discretisation": "0.1m/0.01rad",
        "found": found,
        "path_ok": True if found else None,
        "planning_time_s": t,
        "time_to_first_s": t if found else None,
        "time_to_quality_s": ttq,
        "cost": cost,
        "expansions": 1,
    }


ROWS = [
    _row("a", "hybrid_astar", True, 1.0, 10.0),
    _row("a", "mcts", True, 0.2, 10.3, ttq=0.1),
    _row("b", "hybrid_astar", True, 2.0, 20.0),
    _row("b", "mcts", True, 5.0, 30.0, ttq=None),
    _row("c", "hybrid_astar", False, 10.0),
    _row("c", "mcts", True, 0.5, 12.0, ttq=None),
    _row("d", "hybrid_astar", True, 4.0, 8.0, kind="diagonal"),
    _row("d", "mcts", True, 0.4, 8.0, ttq=0.4, kind="diagonal"),
]


def test_ratios_use_only_scenarios_hybrid_astar_solved():
    r = ratios(ROWS, 0.05)
    assert r["scenarios_hybrid_astar_found"] == 3
    assert r["mcts_met_quality"] == 2
    assert r["median_ratio_per_scenario"] == pytest.approx((0.1 / 1.0 + 0.4 / 4.0) / 2)
    # median MCTS time-to-quality (0.1, 0.4) over median Hybrid A* time (1, 2, 4)
    assert r["ratio_of_medians"] == pytest.approx(0.25 / 2.0)
    assert r["mean_cost_ratio"] == pytest.approx((1.03 + 1.5 + 1.0) / 3)
    # Censored: (0.1, never, 0.4) -> median 0.4, over the same Hybrid A* median.
    assert r["ratio_of_medians_censored"] == pytest.approx(0.4 / 2.0)


def test_censored_ratio_is_undefined_once_the_median_scenario_misses_quality():
    rows = [r for r in ROWS if r["scenario"] != "d"]
    r = ratios(rows, 0.05)
    assert r["ratio_of_medians"] == pytest.approx(0.1 / 1.5)
    assert r["ratio_of_medians_censored"] is None


def test_groups_by_planner_kind_level():
    s = summarise(ROWS, 0.05)
    ha_all = next(
        g
        for g in s["groups"]
        if g["planner"] == "hybrid_astar" and g["kind"] == "all" and g["level"] == "all"
    )
    assert ha_all["n"] == 4 and ha_all["success_rate"] == pytest.approx(0.75)
    assert ha_all["median_time_s"] == pytest.approx(2.0)
    mcts_diag = next(
        g
        for g in s["groups"]
        if g["planner"] == "mcts" and g["kind"] == "diagonal" and g["level"] == "normal"
    )
    assert mcts_diag["median_time_to_quality_s"] == pytest.approx(0.4)
    assert "| hybrid_astar |" in markdown(s)


def test_the_benchmark_round_robin_over_cells():
    cs = round_robin(["parallel", "diagonal"], ["normal", "complex"], "val", 6)
    assert [(c.kind, c.level, c.index) for c in cs[:4]] == [
        ("parallel", "normal", 0),
        ("diagonal", "normal", 0),
        ("parallel", "complex", 0),
        ("diagonal", "complex", 0),
    ]
    assert cs[4].index == 1
