"""Benchmark summaries are recomputable from the per-scenario rows."""

import pytest

from parkzero.bench.summary import markdown, ratios, summarise
from parkzero.scenario.sets import round_robin
from protocol_rows import protocol_row


def _base(scenario, found, t, cost=None, **kw):
    return protocol_row(scenario, "hybrid_astar", found=found, time_s=t, cost=cost, **kw)


def _mcts(scenario, t, cost, ttq, **kw):
    """MCTS with a target (the baseline's quality), met at ttq (None: never)."""
    return protocol_row(scenario, "mcts", time_s=t, cost=cost, target=1.0, ttq=ttq, **kw)


ROWS = [
    _base("a", True, 1.0, 10.0),
    _mcts("a", 0.2, 10.3, ttq=0.1),
    _base("b", True, 2.0, 20.0),
    _mcts("b", 5.0, 30.0, ttq=None),
    _base("c", False, 10.0),
    _mcts("c", 0.5, 12.0, ttq=None),
    _base("d", True, 4.0, 8.0, kind="diagonal"),
    _mcts("d", 0.4, 8.0, ttq=0.4, kind="diagonal"),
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
        cell = {"level": level, "layout": layout}
        rows.append(_base(s, ha_t is not None, ha_t or 10.0, 10.0, **cell))
        rows.append(protocol_row(s, "hybrid_astar_tuned", time_s=tuned_t, cost=10.0, **cell))
        rows.append(_mcts(s, 1.0, 10.0, ttq=m_t, iterations=3, **cell))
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
    held = text.index("Every planner held to that quality")
    # these rows' target (1.0) is below every baseline path (10.0): all count at the limit
    assert text.index("| hard tier | all | 3 | 0/3 | 10.000 | 10.000 | 0/3 |", held) > held
