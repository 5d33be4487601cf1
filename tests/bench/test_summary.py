"""Benchmark summaries are recomputable from the per-scenario rows."""

import pytest

from parkzero.bench.summary import markdown, ratios, summarise
from parkzero.scenario.sets import round_robin


def _row(
    scenario, planner, found, t, cost=None, ttq=None, kind="parallel", level="normal",
    layout="aisle", limit=10.0, iterations=None,
):  # fmt: skip
    done = ttq if planner == "mcts" else (t if found else None)
    return {
        "scenario": scenario,
        "layout": layout,
        "kind": kind,
        "level": level,
        "target_cost": None if planner != "mcts" else 1.0,
        "censored_time_s": limit if done is None else done,
        "expansions_to_quality": iterations,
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


def test_comparison_puts_the_hard_tier_first_and_censors_misses():
    rows = []
    for i, (ha_t, tuned_t, m_t, level, layout) in enumerate(
        [
            (None, 0.4, 0.05, "normal", "lot"),  # the paper's baseline misses: 10 s
            (2.0, 0.2, None, "complex", "aisle"),  # MCTS never meets the quality: 10 s
            (1.0, 0.1, 0.02, "extreme", "aisle"),
            (0.1, 0.05, 0.01, "normal", "aisle"),  # easy: not in the hard tier
        ]
    ):
        s = f"s{i}"
        rows.append(
            _row(
                s, "hybrid_astar", ha_t is not None, ha_t or 10.0, 10.0, level=level, layout=layout
            )
        )
        rows.append(_row(s, "hybrid_astar_tuned", True, tuned_t, 10.0, level=level, layout=layout))
        rows.append(
            _row(s, "mcts", True, 1.0, 10.0, ttq=m_t, level=level, layout=layout, iterations=3)
        )
    entries = summarise(rows, 0.05)["comparison"]
    hard = entries[0]
    assert (hard["layout"], hard["level"], hard["n"]) == ("hard tier", "all", 3)
    assert hard["hybrid_astar"]["censored_median_s"] == pytest.approx(2.0)  # of 10, 2, 1
    assert hard["hybrid_astar"]["success_rate"] == pytest.approx(2 / 3)
    assert hard["hybrid_astar_tuned"]["censored_median_s"] == pytest.approx(0.2)
    assert hard["mcts"]["censored_median_s"] == pytest.approx(0.05)  # of 0.05, 10, 0.02
    assert hard["ratio_vs_hybrid_astar"] == pytest.approx(0.05 / 2.0)
    assert hard["ratio_vs_hybrid_astar_tuned"] == pytest.approx(0.05 / 0.2)
    assert hard["mcts"]["quality_met"] == 2 and hard["mcts"]["median_iterations_to_quality"] == 3
    assert [(e["layout"], e["level"]) for e in entries][-1] == ("all", "all")
    assert entries[-1]["n"] == 4
    text = markdown(summarise(rows, 0.05))
    assert text.index("hard tier") < text.index("| aisle | normal")
