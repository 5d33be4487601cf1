"""scripts/bench_tables.py: the README's tables from a benchmark's per-scenario rows."""

import json

import pytest

from protocol_rows import protocol_row


def _run(mcts_iterations):
    """Two scenes, lot-normal (a 15 m tuned path) and aisle-normal (a 60 m one, to test bins)."""
    rows = []
    for key, layout, length in (("a", "lot", 15.0), ("b", "aisle", 60.0)):
        rows.append(protocol_row(key, "hybrid_astar_tuned", layout=layout, time_s=0.5,
                                 length_m=length))  # fmt: skip
        its = mcts_iterations[key]
        met = its is not None
        rows.append(protocol_row(key, "mcts", layout=layout, found=met, time_s=0.2 if met else 10.0,
                                 target=30.0, ttq=0.2 if met else None, iterations=its,
                                 expansions=its or 10))  # fmt: skip
    return rows


def test_the_planners_table_puts_the_hard_tier_first_and_only_lot_scenes_in_it_here(bt):
    table = bt.planners_table(_run({"a": 4, "b": 2})).splitlines()
    labels = [line.split(" | ")[:3] for line in table[2:]]
    assert labels[0] == ["| **hard tier**", "all", "1"]  # aisle normal is not hard
    assert labels[-1] == ["| all", "all", "2"]
    assert labels.index(["| lot", "normal", "1"]) < labels.index(["| aisle", "normal", "1"])
    assert "1.00, 0.200, 0.200, 4" in table[2]  # trained MCTS on the lot scene


def test_same_quality_table_counts_a_baseline_path_above_the_target_at_the_limit(bt):
    rows = _run({"a": 4, "b": 2})
    rows[0]["cost"] = 31.0  # the tuned path on the lot scene costs more than its target of 30
    table = bt.same_quality_table(rows).splitlines()
    hard = next(line for line in table if line.startswith("| **hard tier**"))
    assert "| 0/1, 10.000, 10.000 | 1/1, 0.200, 0.200 |" in hard
    everything = next(line for line in table if line.startswith("| all | all"))
    assert "| 1/2, 5.250," in everything  # the aisle scene's tuned path (10) meets its 30


def test_effect_table_pairs_the_scenarios_both_met(bt):
    trained, untrained = _run({"a": 4, "b": 2}), _run({"a": 40, "b": None})
    table = bt.effect_table(trained, untrained)
    hard = next(line for line in table.splitlines() if line.startswith("| **hard tier**"))
    assert hard.endswith("| 1, 40 → 4 |")
    everything = next(line for line in table.splitlines() if line.startswith("| all | all"))
    assert "0.50, 1/2, 40" in everything and "1.00, 2/2, 3" in everything


def test_effect_table_refuses_runs_on_other_scenarios(bt):
    other = [dict(r, key="z" + r["key"]) for r in _run({"a": 4, "b": 2})]
    with pytest.raises(SystemExit, match="not on the same scenarios"):
        bt.effect_table(_run({"a": 4, "b": 2}), other)


def test_length_table_bins_by_the_tuned_path(bt):
    rows = _run({"a": 4, "b": None})
    for r in rows:
        r["layout"] = "lot"
    table = bt.length_table(rows)
    assert "| 0–20 m | 1 | 1.00 | 1/1 |" in table
    assert "| ≥ 50 m | 1 | 0.00 | 0/1 |" in table


def test_a_file_that_is_not_a_results_file_is_named(bt, tmp_path):
    bad = tmp_path / "results.json"
    bad.write_text(json.dumps({"rows": []}))
    with pytest.raises(SystemExit, match="results.json"):
        bt.load_rows(bad)


def test_driving_table_counts_paths_that_back_down_the_aisle(bt):
    rows = []
    # (key, tuned path m, tuned m reversed, MCTS m reversed): scene c is short, so left out
    for key, length, tuned_back, mcts_back in (("a", 40.0, 6.0, 36.0), ("b", 60.0, 30.0, 8.0),
                                               ("c", 20.0, 20.0, 20.0)):  # fmt: skip
        for planner, back in (("hybrid_astar_tuned", tuned_back), ("mcts", mcts_back)):
            rows.append(protocol_row(key, planner, layout="lot", length_m=length,
                                     reverse_length_m=back))  # fmt: skip
    table = bt.driving_table(rows).splitlines()
    assert "| Hybrid A* tuned | 2 | 18.0 | 0 | 1/2 |" in table
    assert "| MCTS | 2 | 22.0 | 0 | 1/2 |" in table
    with pytest.raises(SystemExit, match="reverse_length_m"):
        bt.driving_table([dict(r, reverse_length_m=None) for r in rows])


def test_ratio_table_takes_each_scene_s_ratio_before_the_median(bt):
    rows = _run({"a": 4, "b": 2})  # MCTS 0.2 s against the tuned 0.5 s on both scenes
    rows[3]["censored_time_s"] = 2.0  # aisle: MCTS 2.0 against 0.5, a ratio of 4
    table = bt.ratio_table(rows).splitlines()
    everything = next(line for line in table if line.startswith("| all | all"))
    # per-scene ratios 0.4 and 4: median 2.2, geometric mean 1.26; medians 1.1 / 0.5 = 2.2
    assert everything.startswith("| all | all | 2 | 2.20, 1.26 | 2.20 |")
    hard = next(line for line in table if line.startswith("| **hard tier**"))
    assert "| 1 | 0.40, 0.40 | 0.40 |" in hard


def test_paired_table_counts_the_scenes_each_run_needed_fewer_iterations_on(bt):
    this, other = _run({"a": 4, "b": 20}), _run({"a": 40, "b": None})
    table = bt.paired_table(this, other).splitlines()
    everything = next(line for line in table if line.startswith("| all | all"))
    # this run: 4 and 20; the other: 40 and a miss (counted at 50,000)
    assert everything == "| all | all | 2 | 2, 1 | 12, 18 | 25020, 45004 | 2 / 0 |"
    with pytest.raises(SystemExit, match="not on the same scenarios"):
        bt.paired_table(this, [dict(r, key="z" + r["key"]) for r in other])
