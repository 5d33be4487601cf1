"""scripts/bench_tables.py: the README's tables from a benchmark's per-scenario rows."""

import json

import pytest


def _row(key, planner, layout, level, *, found, t, target=None, ttq=None, its=None, length=None):
    return {
        "key": key, "planner": planner, "layout": layout, "level": level, "found": found,
        "censored_time_s": t, "expansions": its or 10, "target_cost": target,
        "time_to_quality_s": ttq, "expansions_to_quality": its, "length_m": length,
    }  # fmt: skip


def _run(mcts_iterations):
    """Two scenes, lot-normal (a 15 m tuned path) and aisle-normal (a 60 m one, to test bins)."""
    rows = []
    for key, layout, length in (("a", "lot", 15.0), ("b", "aisle", 60.0)):
        rows.append(_row(key, "hybrid_astar_tuned", layout, "normal", found=True, t=0.5,
                         length=length))  # fmt: skip
        its = mcts_iterations[key]
        met = its is not None
        rows.append(_row(key, "mcts", layout, "normal", found=met, t=0.2 if met else 10.0,
                         target=30.0, ttq=0.2 if met else None, its=its))  # fmt: skip
    return rows


def test_groups_put_the_hard_tier_first_and_only_lot_scenes_in_it_here(bt):
    rows = _run({"a": 4, "b": 2})
    names = [(lay, lev) for lay, lev, _ in bt.groups(rows)]
    assert names[0] == ("hard tier", "all") and names[-1] == ("all", "all")
    assert names.index(("lot", "normal")) < names.index(("aisle", "normal"))
    hard = next(pred for lay, _, pred in bt.groups(rows) if lay == "hard tier")
    assert [r["key"] for r in rows if hard(r)] == ["a", "a"]  # aisle normal is not hard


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
