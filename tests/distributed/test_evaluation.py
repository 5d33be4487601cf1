"""The in-training evaluation without Ray: per-layout and hard-tier metrics, the best-model key,
an evaluation round's bookkeeping and its checkpoint state, the reference cache."""

import io

import numpy as np
import pytest
import torch

from parkzero.distributed.evaluation import (
    EvaluationRound,
    _as_baseline_rows,
    best_key,
    eval_groups,
    eval_metrics,
)
from protocol_rows import protocol_row


def _ref(key, found=True, time_s=1.0, cost=10.0, planner="hybrid_astar_tuned"):
    return protocol_row(key, planner, found=found, time_s=time_s, cost=cost)


def _mcts(key, layout, level, ttq, found=True, cost=10.0, iterations=4):
    """MCTS at the evaluation's 5 s limit, its target the reference's quality (10.5)."""
    return protocol_row(
        key, layout=layout, level=level, found=found, cost=cost, target=10.5, ttq=ttq,
        iterations=iterations, limit_s=5.0, time_s=ttq or 5.0,
    )  # fmt: skip


ROWS = [
    _mcts("a", "aisle", "normal", 0.1),
    _mcts("b", "aisle", "complex", 0.4, iterations=8),
    _mcts("c", "lot", "normal", None, found=False),
    _mcts("d", "lot", "extreme", 2.0, iterations=30, cost=10.2),
]
REFS = {
    "a": {"hybrid_astar_tuned": _ref("a", time_s=0.2)},
    "b": {"hybrid_astar_tuned": _ref("b", time_s=0.8)},
    "c": {"hybrid_astar_tuned": _ref("c", time_s=4.0)},
    "d": {"hybrid_astar_tuned": _ref("d", found=False)},
}


def test_groups_are_all_each_layout_and_the_hard_tier():
    groups = eval_groups(ROWS)
    assert {g: [r["key"] for r in rs] for g, rs in groups.items()} == {
        "all": ["a", "b", "c", "d"],
        "aisle": ["a", "b"],
        "hard": ["b", "c", "d"],  # aisle complex, and every lot scene
        "lot": ["c", "d"],
    }


def test_metrics_per_group_censor_misses_at_the_time_limit():
    m = eval_metrics(REFS, ROWS)
    assert m["eval/lot/mcts_censored_median_s"] == pytest.approx(3.5)  # 2.0 and a miss at 5.0
    assert m["eval/lot/mcts_success_rate"] == pytest.approx(0.5)
    assert m["eval/lot/mcts_quality_rate"] == pytest.approx(0.5)
    assert m["eval/hard/mcts_censored_median_s"] == pytest.approx(2.0)  # 0.4, 2.0, 5.0
    assert m["eval/hard/mcts_censored_p90_s"] > 4.0
    assert m["eval/hard/mcts_iterations_to_quality_median"] == pytest.approx(19)  # 8 and 30
    assert m["eval/aisle/mcts_censored_median_s"] == pytest.approx(0.25)
    # the baseline's censored median (its miss at its own limit) and the ratio to it
    assert m["eval/lot/hybrid_astar_tuned_censored_median_s"] == pytest.approx(7.0)
    assert m["eval/lot/hybrid_astar_tuned_success_rate"] == pytest.approx(0.5)
    assert m["eval/lot/ratio_vs_hybrid_astar_tuned"] == pytest.approx(3.5 / 7.0)
    assert m["eval/all/cost_ratio_mean"] == pytest.approx(1.0)  # a, b; d has no reference path
    assert m["eval/all/scenarios"] == 4


def test_the_best_model_is_chosen_by_the_hard_tier_then_success():
    m = eval_metrics(REFS, ROWS)
    assert best_key(m, "hard") == ("hard", pytest.approx(2.0), pytest.approx(-2 / 3))
    aisle_only = eval_metrics(REFS, ROWS[:1])  # no hard-tier scene: the key falls back to all
    assert best_key(aisle_only, "hard")[0] == "all"
    faster = dict(m, **{"eval/hard/mcts_censored_median_s": 1.0})
    assert best_key(faster, "hard")[1:] < best_key(m, "hard")[1:]
    surer = dict(m, **{"eval/hard/mcts_success_rate": 1.0})  # the same median, more success
    assert best_key(surer, "hard")[1:] < best_key(m, "hard")[1:]


def test_a_round_resends_a_lost_call_and_completes_in_call_order():
    r = EvaluationRound(step=40, weights={}, num_calls=3)
    calls = [r.next_call(), r.next_call(), r.next_call()]
    assert calls == [0, 1, 2] and r.next_call() is None
    r.done(2, {"key": "z"})
    r.retry(0)  # its worker died
    assert r.next_call() == 0 and r.resubmitted == 1
    r.done(0, {"key": "x"})
    assert not r.complete
    r.done(1, {"key": "y"})
    assert r.complete and [row["key"] for row in r.ordered_rows()] == ["x", "y", "z"]


def test_a_rounds_state_survives_a_weights_only_checkpoint():
    weights = {"w": torch.arange(4.0)}
    r = EvaluationRound(step=12, weights=weights, num_calls=3)
    for _ in range(3):
        r.next_call()
    r.done(1, {"key": "y", "planning_time_s": np.float64(0.25), "found": np.bool_(True)})
    buf = io.BytesIO()
    torch.save({"meta": {"evaluation_round": r.state()}}, buf)
    buf.seek(0)
    state = torch.load(buf, weights_only=True)["meta"]["evaluation_round"]
    back = EvaluationRound.from_state(state)
    assert back.step == 12 and torch.equal(back.weights["w"], weights["w"])
    assert back.rows == {1: {"key": "y", "planning_time_s": 0.25, "found": True}}
    assert back.queue == [0, 2]  # the calls in flight at the kill go out again


def test_a_reference_cache_of_one_row_per_scenario_reads_as_that_baselines():
    old = {"k": _ref("k", planner="hybrid_astar")}
    assert _as_baseline_rows(old) == {"k": {"hybrid_astar": old["k"]}}
    new = {"k": {"hybrid_astar_tuned": _ref("k")}}
    assert _as_baseline_rows(new) == new
