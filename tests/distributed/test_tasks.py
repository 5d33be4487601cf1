"""The actors' work as pure functions, without Ray."""

import numpy as np
import pytest
import torch
from helpers import compose_train

from parkzero.distributed import tasks
from parkzero.distributed.setup import training_setup
from parkzero.learning.checkpoint import latest_checkpoint, read_checkpoint
from parkzero.learning.learner import Learner, LearnerConfig
from parkzero.learning.net import NetworkEvaluator, PolicyValueNet
from parkzero.learning.replay import ReplayReader, ReplayWriter
from parkzero.scenario.sets import random_round_robin, round_robin


@pytest.fixture(scope="module")
def ctx():
    return training_setup(compose_train(["train=smoke", "selfplay.max_expansions=60"])).ctx


def _evaluator(ctx, seed=0):
    # A seeded untrained net: what a search does with it is then the same on every run.
    torch.manual_seed(seed)
    model = PolicyValueNet(
        ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net
    )
    return NetworkEvaluator(model, ctx.features)


def test_play_writes_balanced_labelled_samples(ctx):
    specs = round_robin(("parallel", "perpendicular"), ("normal",), "train", 2)
    samples, stats = tasks.play(
        specs, _evaluator(ctx), ctx, tasks.WorldCache(ctx), np.random.default_rng(1), 7
    )
    assert stats["episodes"] == 2 and stats["weights_version"] == 7
    # One line per episode, in spec order, with its (layout, level) cell: the curriculum's input.
    lines = stats["per_episode"]
    assert [(e["cell"], e["kind"]) for e in lines] == [
        ("aisle-normal", "parallel"),
        ("aisle-normal", "perpendicular"),
    ]
    assert sum(e["found"] for e in lines) == stats["episodes_with_path"]
    assert sum(e["samples"] for e in lines) == stats["samples"]
    assert sum(e["expansions"] for e in lines) == stats["expansions"]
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
    # Four episodes a round over two kinds: a short search's tree may hold no bad node to pair
    # with its good ones (no samples), so a round of two could write nothing at all.
    for r in range(2):
        specs = random_round_robin(
            ("parallel", "perpendicular"),
            ("normal",),
            "train",
            4,
            ctx.generator.split_size("train"),
            np.random.default_rng(r),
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
    ref = tasks.reference(spec, ctx, "hybrid_astar_tuned")
    assert ref["key"] == spec.key and ref["planner"] == "hybrid_astar_tuned"
    row = tasks.evaluate(spec, ref, lambda: _evaluator(ctx), ctx, 0.05, keep_path=True)
    assert row["planner"] == "mcts" and row["key"] == spec.key
    if ref["found"]:
        assert row["target_cost"] == pytest.approx(ref["cost"] * 1.05)
    if row["time_to_quality_s"] is not None:
        assert row["found"] and row["cost"] <= row["target_cost"] + 1e-9
        assert np.asarray(row["path"]).shape[1] == 4


def test_a_layout_budget_bounds_that_layouts_episodes(tmp_path):
    setup = training_setup(
        compose_train(
            ["train=smoke", "selfplay.max_expansions=60", "train.selfplay_max_expansions.lot=25"]
        )
    )
    ctx = setup.ctx
    specs = round_robin(("parallel",), ("normal",), "train", 2, layouts=("aisle", "lot"))
    _, stats = tasks.play(
        specs, _evaluator(ctx), ctx, tasks.WorldCache(ctx), np.random.default_rng(3), 0
    )
    by_cell = {e["cell"]: e for e in stats["per_episode"]}
    # The lot episode (start 5-45 m away) runs out of its own budget; the aisle one has more.
    assert by_cell["lot-normal"]["stop_reason"] == "max_expansions"
    assert by_cell["lot-normal"]["expansions"] == 25
    assert by_cell["aisle-normal"]["expansions"] <= 60
    assert by_cell["aisle-normal"]["expansions"] > 25 or by_cell["aisle-normal"]["found"]
