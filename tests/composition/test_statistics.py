"""The protocol rows' statistics, on hand-made rows: censoring, success, quality, the groups and
their order, and that the benchmark summary and the training evaluation report the same numbers
for the same rows."""

import pytest

from parkzero.bench.summary import summarise
from parkzero.composition import statistics as st
from parkzero.distributed.evaluation import eval_metrics
from protocol_rows import protocol_row

# MCTS on four scenes at a 5 s limit: two met the quality, one found a path too costly, one none.
ROWS = [
    protocol_row("a", level="normal", time_s=0.1, target=10.5, ttq=0.1, iterations=4, limit_s=5.0),
    protocol_row("b", level="complex", time_s=0.9, target=10.5, ttq=0.4, iterations=8, limit_s=5.0),
    protocol_row("c", layout="lot", time_s=3.0, target=10.5, limit_s=5.0),
    protocol_row("d", layout="lot", level="extreme", found=False, time_s=5.0, limit_s=5.0),
]


def test_planner_stats_censor_misses_at_the_time_limit():
    s = st.planner_stats(ROWS)
    # censored: 0.1, 0.4, 5.0 (a path, but never the quality), 5.0 (none)
    assert st.censored_times(ROWS) == [0.1, 0.4, 5.0, 5.0]
    assert s["n"] == 4 and s["success_rate"] == pytest.approx(0.75)
    assert s["censored_median_s"] == pytest.approx(2.7)
    assert s["censored_p10_s"] == pytest.approx(0.19)
    assert s["censored_p90_s"] == pytest.approx(5.0)
    assert st.planner_stats([])["censored_median_s"] is None


def test_quality_counts_only_rows_with_a_target_and_reached_takes_any_path_without_one():
    q = st.quality_stats(ROWS)
    assert (q["with_target"], q["quality_met"]) == (3, 2)  # d had no baseline path
    assert q["quality_rate"] == pytest.approx(2 / 3)
    assert q["median_iterations_to_quality"] == pytest.approx(6.0)
    assert [st.reached(r) for r in ROWS] == [True, True, False, False]
    no_target_path = protocol_row("e", time_s=0.3)
    assert st.reached(no_target_path) and not st.met_quality(no_target_path)
    assert st.quality_stats([no_target_path])["quality_rate"] is None


def test_held_to_quality_counts_a_baseline_path_above_the_target_as_a_miss():
    """The scene's target comes from its MCTS row; a baseline keeps its time only where its own
    path meets it, and with no target (no baseline path) every row keeps its censored time."""
    rows = [
        protocol_row("a", "hybrid_astar", time_s=2.0, cost=10.0, limit_s=5.0),  # sets the target
        protocol_row("a", "hybrid_astar_tuned", time_s=0.1, cost=12.0, limit_s=5.0),  # too costly
        protocol_row("a", "mcts", time_s=1.0, target=10.5, ttq=0.3, limit_s=5.0),
        protocol_row("b", "hybrid_astar_tuned", time_s=0.2, cost=10.5, limit_s=5.0),  # on it
        protocol_row("b", "mcts", time_s=5.0, target=10.5, limit_s=5.0),  # a path, too costly
        protocol_row("c", "hybrid_astar", found=False, time_s=5.0, limit_s=5.0),
        protocol_row("c", "mcts", time_s=0.7, limit_s=5.0),  # no target: its first path counts
        protocol_row("d", "hybrid_astar_tuned", time_s=0.4, cost=9.0, limit_s=5.0),  # no MCTS
    ]
    held = {(r["key"], r["planner"]): r for r in st.held_to_quality(rows)}
    assert [
        (k, r["censored_time_s"], r["met_quality"]) for k, r in held.items() if k[0] != "d"
    ] == [
        (("a", "hybrid_astar"), 2.0, True),
        (("a", "hybrid_astar_tuned"), 5.0, False),
        (("a", "mcts"), 0.3, True),
        (("b", "hybrid_astar_tuned"), 0.2, True),
        (("b", "mcts"), 5.0, False),
        (("c", "hybrid_astar"), 5.0, False),
        (("c", "mcts"), 0.7, True),
    ]
    assert held[("d", "hybrid_astar_tuned")] == rows[-1]  # nothing to hold it to
    assert rows[1]["censored_time_s"] == 0.1  # the input rows are not changed


def test_same_quality_summary_puts_every_planner_under_the_one_target():
    rows = [
        protocol_row("a", "hybrid_astar_tuned", layout="lot", time_s=0.1, cost=12.0),
        protocol_row("a", "mcts", layout="lot", time_s=1.0, target=10.5, ttq=0.3),
        protocol_row("b", "hybrid_astar_tuned", layout="lot", time_s=0.2, cost=10.0),
        protocol_row("b", "mcts", layout="lot", time_s=1.0, target=10.5, ttq=0.5),
    ]
    entry = summarise(rows, 0.05)["same_quality"][0]
    assert (entry["layout"], entry["n"]) == (st.HARD_TIER, 2)
    tuned = entry["hybrid_astar_tuned"]
    assert tuned["quality_met"] == 1 and tuned["censored_median_s"] == pytest.approx(5.1)
    assert entry["mcts"]["censored_median_s"] == pytest.approx(0.4)
    assert entry["ratio_vs_hybrid_astar_tuned"] == pytest.approx(0.4 / 5.1)
    # the first-path comparison is unchanged: the tuned planner's median is 0.15 s there
    first = summarise(rows, 0.05)["comparison"][0]
    assert first["hybrid_astar_tuned"]["censored_median_s"] == pytest.approx(0.15)


def test_groups_hard_tier_first_then_each_layout_by_level_hardest_first():
    groups = st.groups(ROWS)
    assert list(groups) == [
        ("hard tier", "all"),
        ("lot", "extreme"),
        ("lot", "normal"),
        ("lot", "all"),
        ("aisle", "complex"),
        ("aisle", "normal"),
        ("aisle", "all"),
        ("all", "all"),
    ]
    assert [r["key"] for r in groups[("hard tier", "all")]] == ["b", "c", "d"]
    assert st.groups([]) == {}
    assert st.ratio(1.0, 0.0) is None and st.ratio(None, 2.0) is None
    assert st.ratio(1.0, 4.0) == pytest.approx(0.25)


def test_the_benchmark_and_the_training_evaluation_report_the_same_numbers():
    refs = {
        r["key"]: {"hybrid_astar": protocol_row(r["key"], "hybrid_astar", layout=r["layout"],
                                                level=r["level"], time_s=2.0)}
        for r in ROWS
    }  # fmt: skip
    rows = ROWS + [ref for by in refs.values() for ref in by.values()]
    bench = {(e["layout"], e["level"]): e for e in summarise(rows, 0.05)["comparison"]}
    train = eval_metrics(refs, ROWS)
    for group, cell in (("hard", ("hard tier", "all")), ("lot", ("lot", "all"))):
        m = bench[cell]["mcts"]
        assert train[f"eval/{group}/mcts_censored_median_s"] == m["censored_median_s"]
        assert train[f"eval/{group}/mcts_censored_p90_s"] == m["censored_p90_s"]
        assert train[f"eval/{group}/mcts_success_rate"] == m["success_rate"]
        assert train[f"eval/{group}/ratio_vs_hybrid_astar"] == bench[cell]["ratio_vs_hybrid_astar"]
