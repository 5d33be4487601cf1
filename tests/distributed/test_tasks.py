"""The actors' work as pure functions, without Ray."""

import numpy as np
import pytest
from helpers import compose_train

from parkzero.distributed import tasks
from parkzero.distributed.evaluation import eval_metrics
from parkzero.distributed.setup import training_setup
from parkzero.learning.checkpoint import latest_checkpoint, read_checkpoint
from parkzero.learning.learner import Learner, LearnerConfig
from parkzero.learning.net import NetworkEvaluator, PolicyValueNet
from parkzero.learning.replay import ReplayReader, ReplayWriter
from parkzero.scenario.sets import round_robin


@pytest.fixture(scope="module")
def ctx():
    return training_setup(compose_train(["train=smoke", "selfplay.max_expansions=60"])).ctx


def _evaluator(ctx):
    model = PolicyValueNet(
        ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net
    )
    return NetworkEvaluator(model, ctx.features)


def test_selfplay_specs_cycle_cells_and_stay_in_the_train_split(ctx):
    specs = tasks.selfplay_specs(
        ("parallel", "diagonal"), ("normal",), 6, np.random.default_rng(0), ctx.generator
    )
    assert {s.kind for s in specs} == {"parallel", "diagonal"}
    assert all(
        s.split == "train" and 0 <= s.index < ctx.generator.split_size("train") for s in specs
    )


def test_play_writes_balanced_labelled_samples(ctx):
    specs = round_robin(("parallel", "perpendicular"), ("normal",), "train", 2)
    samples, stats = tasks.play(
        specs, _evaluator(ctx), ctx, tasks.WorldCache(ctx), np.random.default_rng(1), 7
    )
    assert stats["episodes"] == 2 and stats["weights_version"] == 7
    if samples is not None:
        assert len(samples) == stats["samples"]
        assert np.allclose(samples.policy.sum(axis=1), 1.0)
        assert set(np.unique(samples.value)) <= {0.0, 1.0}


def test_selfplay_shards_train_the_learner_and_a_checkpoint_resumes_it(ctx, tmp_path):
    # The driver's round without Ray: self-play -> a shard -> learner steps on the replay window
    # -> a checkpoint whose cursor counts the rows; a new learner resumes from it.
    writer = ReplayWriter(tmp_path / "replay", "w0")
    reader = ReplayReader(tmp_path / "replay")
    worlds, total = tasks.WorldCache(ctx), 0
    for r in range(2):
        specs = tasks.selfplay_specs(
            ("perpendicular",), ("normal",), 2, np.random.default_rng(r), ctx.generator
        )
        samples, stats = tasks.play(
            specs, _evaluator(ctx), ctx, worlds, np.random.default_rng(r), 0
        )
        if samples is not None:
            writer.write_shard(samples, {"weights_version": 0, **stats})
            total += len(samples)
    assert total > 0
    learner = Learner(
        PolicyValueNet(ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net),
        ctx.features,
        LearnerConfig(batch_size=8),
    )
    window = reader.read_window(10_000)
    learner.cursor = reader.cursor
    assert len(window) == total
    losses = learner.train_steps(window, 3)
    assert losses["steps"] == 3 and learner.step == 3
    learner.save_checkpoint(tmp_path / "checkpoints")
    state = read_checkpoint(latest_checkpoint(tmp_path / "checkpoints"))
    assert state["cursor"]["rows_total"] == total and state["step"] == 3
    resumed = Learner(
        PolicyValueNet(ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net),
        ctx.features,
        LearnerConfig(batch_size=8),
    )
    cursor = resumed.load_checkpoint(latest_checkpoint(tmp_path / "checkpoints"))
    assert resumed.step == 3 and cursor.rows_total == total
    assert ReplayReader(tmp_path / "replay", cursor=cursor).new_rows() == 0


def test_reference_and_evaluation_rows_are_the_benchmark_protocol(ctx):
    spec = round_robin(("perpendicular",), ("normal",), "val", 1)[0]
    worlds = tasks.WorldCache(ctx)
    ref = tasks.reference(spec, ctx, worlds)
    assert ref["key"] == spec.key and ref["planner"] == "hybrid_astar"
    row = tasks.evaluate(spec, ref, _evaluator(ctx), ctx, worlds, 0.05, keep_path=True)
    assert row["planner"] == "mcts" and row["key"] == spec.key
    if ref["found"]:
        assert row["target_cost"] == pytest.approx(ref["cost"] * 1.05)
    if row["time_to_quality_s"] is not None:
        assert row["found"] and row["cost"] <= row["target_cost"] + 1e-9
        assert np.asarray(row["path"]).shape[1] == 4


def test_eval_metrics_censor_failures_at_the_time_limit():
    refs = {
        "a": {"found": True, "planning_time_s": 1.0, "cost": 10.0},
        "b": {"found": True, "planning_time_s": 2.0, "cost": 10.0},
        "c": {"found": True, "planning_time_s": 4.0, "cost": 10.0},
    }
    rows = [
        {"key": "a", "found": True, "time_to_quality_s": 0.1, "planning_time_s": 0.1, "cost": 10.2},
        {"key": "b", "found": True, "time_to_quality_s": 0.4, "planning_time_s": 0.4, "cost": 10.0},
        {
            "key": "c",
            "found": False,
            "time_to_quality_s": None,
            "planning_time_s": 5.0,
            "cost": None,
        },
    ]
    m = eval_metrics(refs, rows, time_limit_s=5.0)
    assert m["eval/mcts_time_median_s"] == pytest.approx(0.4)
    assert m["eval/mcts_time_p90_s"] > 4.0  # the failure counts at 5 s
    assert m["eval/mcts_quality_rate"] == pytest.approx(2 / 3)
    assert m["eval/hybrid_time_median_s"] == pytest.approx(2.0)
    assert m["eval/ratio_of_medians"] == pytest.approx(0.2)
    assert m["eval/time_ratio_median"] == pytest.approx(0.2)  # ratios 0.1, 0.2, 1.25
    assert m["eval/cost_ratio_mean"] == pytest.approx((1.02 + 1.0) / 2)
