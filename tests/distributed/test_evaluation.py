"""The in-training evaluation without Ray: per-layout and hard-tier metrics, the best-model key,
an evaluation round's bookkeeping and its checkpoint state, the reference cache, its scenarios
(the test split, apart from the benchmark's val) and its cold caches."""

import io
from dataclasses import replace

import numpy as np
import pytest
import torch
from helpers import compose_train

from parkzero.composition.jobs import BenchOptions
from parkzero.distributed import tasks
from parkzero.distributed.evaluation import (
    EvaluationRound,
    TrainingEvaluation,
    _as_baseline_rows,
    best_key,
    eval_groups,
    eval_metrics,
)
from parkzero.distributed.run_dir import RunDir
from parkzero.distributed.settings import EvalConfig
from parkzero.distributed.setup import training_setup
from parkzero.learning.net import NetworkEvaluator, PolicyValueNet
from parkzero.scenario import Level, ParkingKind, SceneLayout
from parkzero.scenario.generator import GeneratorConfig, generate_spec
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


def test_the_best_model_is_chosen_by_the_hard_tiers_geometric_mean_then_success():
    m = eval_metrics(REFS, ROWS)
    geomean = (0.4 * 5.0 * 2.0) ** (1 / 3)  # b, c's miss at the 5 s limit, d
    assert m["eval/hard/mcts_censored_geomean_s"] == pytest.approx(geomean)
    assert best_key(m, "hard") == ("hard", pytest.approx(geomean), pytest.approx(-2 / 3))
    aisle_only = eval_metrics(REFS, ROWS[:1])  # no hard-tier scene: the key falls back to all
    assert best_key(aisle_only, "hard")[0] == "all"
    faster = dict(m, **{"eval/hard/mcts_censored_geomean_s": geomean / 2})
    assert best_key(faster, "hard")[1:] < best_key(m, "hard")[1:]
    surer = dict(m, **{"eval/hard/mcts_success_rate": 1.0})  # the same times, more success
    assert best_key(surer, "hard")[1:] < best_key(m, "hard")[1:]


def test_the_geometric_mean_counts_every_time_and_stays_finite_at_zero():
    from parkzero.composition.statistics import geometric_mean

    assert geometric_mean([]) is None
    assert geometric_mean([1.0, 100.0]) == pytest.approx(10.0)
    # A median of these three is the same; the geometric mean sees the miss at 5 s.
    assert geometric_mean([0.1, 0.2, 5.0]) > geometric_mean([0.1, 0.2, 0.3])
    assert np.isfinite(geometric_mean([0.0, 1.0]))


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


def test_the_evaluation_chooses_on_the_test_split_apart_from_the_reported_val_scenarios():
    """best.pt is chosen by the evaluation's rows: none of its scenarios is one the benchmark
    reports (README, Results: 324 val scenarios of both layouts and every level)."""
    specs = EvalConfig().scenarios.specs()
    assert len(specs) == 72 and {s.split for s in specs} == {"test"}
    reported = BenchOptions(
        layouts=tuple(SceneLayout), levels=tuple(Level), split="val", n=324
    ).scenarios.specs()
    assert not {s.key for s in specs} & {s.key for s in reported}
    # ... and not the same scenes under another name: the splits draw their own scenarios.
    first = specs[0]
    same_cell = next(s for s in reported if (s.layout, s.kind, s.level) == (first.layout,
                     first.kind, first.level) and s.index == first.index)  # fmt: skip
    a, b = generate_spec(first, GeneratorConfig()), generate_spec(same_cell, GeneratorConfig())
    assert a.start.as_array().tolist() != b.start.as_array().tolist()


def _cache_row(spec, limit_s, planner="hybrid_astar_tuned"):
    return protocol_row(spec.key, planner, limit_s=limit_s, split=spec.split, index=spec.index)


def test_cached_references_count_only_for_this_evaluations_scenarios_and_time_limit(tmp_path):
    """A run directory from before (its references on val scenarios, or at another limit) does
    not lend them to this evaluation: those are planned again, and the cache keeps only what
    this evaluation uses."""
    cfg = EvalConfig(num_scenarios=3, layouts=(SceneLayout.AISLE,), kinds=(ParkingKind.PARALLEL,),
                     levels=(Level.NORMAL,), time_limit_s=5.0)  # fmt: skip
    fresh, stale, _missing = cfg.scenarios.specs()
    old_val = replace(fresh, split="val")
    dirs = RunDir(tmp_path)
    dirs.write_references(
        {
            fresh.key: {"hybrid_astar_tuned": _cache_row(fresh, 5.0)},
            stale.key: {"hybrid_astar_tuned": _cache_row(stale, 10.0)},
            old_val.key: {"hybrid_astar_tuned": _cache_row(old_val, 5.0)},
        }
    )
    evaluation = TrainingEvaluation(cfg, None, dirs, None)
    sent = []

    def run(calls):
        sent.extend(calls)
        return [_cache_row(spec, 5.0, name) for _, (spec, name) in calls]

    assert evaluation.load_references(run) == 2
    assert [spec.key for _, (spec, _) in sent] == [s.key for s in cfg.scenarios.specs()[1:]]
    cached = dirs.read_references()
    assert sorted(cached) == sorted(s.key for s in cfg.scenarios.specs())
    assert {row["time_limit_s"] for by in cached.values() for row in by.values()} == {5.0}


def test_every_evaluation_call_plans_from_cold_caches(tmp_path):
    """Two rounds on the same scenario: each call gets an evaluator of its own, whose scene
    raster is built during that call's plan (inside its planning time), as in a real plan; no
    round plans with what the round before it cached."""
    ctx = training_setup(compose_train(["train=smoke", "train.eval.time_limit_s=0.5"])).ctx
    spec = EvalConfig().scenarios.specs()[0]
    model = PolicyValueNet(ctx.features.num_channels, ctx.eval_mcts.actions.num_actions, ctx.net)
    made = []

    def new_evaluator():
        made.append(NetworkEvaluator(model, ctx.features))
        return made[-1]

    rows = [tasks.evaluate(spec, None, new_evaluator, ctx, 0.05) for _round in range(2)]
    assert len(made) == 2 and made[0] is not made[1]
    assert [ev.renderer.cache_misses for ev in made] == [1, 1]
    assert all(r["key"] == spec.key and r["time_limit_s"] == 0.5 for r in rows)
