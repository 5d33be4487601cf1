"""The actors' work as pure functions, without Ray."""

import numpy as np
import pytest
from helpers import compose_train

from parkzero.distributed import tasks


@pytest.fixture(scope="module")
def ctx():
    from parkzero.cli.train import _setup

    cfg = compose_train(["train=smoke", "selfplay.max_expansions=60"])
    return _setup(cfg, {}).ctx


def test_selfplay_specs_cycle_cells_and_stay_in_the_train_split(ctx):
    specs = tasks.selfplay_specs(
        ("parallel", "diagonal"), ("normal",), 6, np.random.default_rng(0), ctx.generator
    )
    assert {s.kind for s in specs} == {"parallel", "diagonal"}
    assert all(
        s.split == "train" and 0 <= s.index < ctx.generator.split_size("train") for s in specs
    )


def test_play_writes_balanced_labelled_samples(ctx):
    from parkzero.learning.net import NetworkEvaluator, PolicyValueNet

    model = PolicyValueNet(
        ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net
    )
    evaluator = NetworkEvaluator(model, ctx.features)
    specs = tasks.eval_specs(("parallel", "perpendicular"), ("normal",), "train", 2)
    samples, stats = tasks.play(
        specs, evaluator, ctx, tasks.WorldCache(ctx), np.random.default_rng(1), 7
    )
    assert stats["episodes"] == 2 and stats["weights_version"] == 7
    if samples is not None:
        assert len(samples) == stats["samples"]
        assert np.allclose(samples.policy.sum(axis=1), 1.0)
        assert set(np.unique(samples.value)) <= {0.0, 1.0}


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
    m = tasks.eval_metrics(refs, rows, time_limit_s=5.0)
    assert m["eval/mcts_time_median_s"] == pytest.approx(0.4)
    assert m["eval/mcts_time_p90_s"] > 4.0  # the failure counts at 5 s
    assert m["eval/mcts_quality_rate"] == pytest.approx(2 / 3)
    assert m["eval/hybrid_time_median_s"] == pytest.approx(2.0)
    assert m["eval/ratio_of_medians"] == pytest.approx(0.2)
    assert m["eval/time_ratio_median"] == pytest.approx(0.2)  # ratios 0.1, 0.2, 1.25
    assert m["eval/cost_ratio_mean"] == pytest.approx((1.02 + 1.0) / 2)
