"""Shared by the distributed tests: a small, fast training config and run inspection."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
from mlflow.tracking import MlflowClient

from parkzero.cli.config import compose_plain

# Smaller than train=smoke: a few learner steps, two evaluations. The step count ends these runs,
# never the wall-clock budget: smoke's 120 s ran out on a loaded machine and cut off the steps and
# evaluations the tests count (each test bounds its own time with timeouts).
FAST = [
    "train=smoke",
    "train.time_budget_s=3600",
    "train.max_learner_steps=20",
    "train.checkpoint_every_steps=5",
    "train.eval.every_steps=10",
    "train.eval.num_scenarios=2",
    "train.eval.mcts_time_limit_s=1.0",
    "train.eval.hybrid_time_limit_s=3.0",
    "train.min_replay_rows=32",
    "train.steps_per_update=5",
    "selfplay.max_expansions=60",
    "display=false",
]


def compose_train(overrides) -> dict:
    """conf/train.yaml with overrides, as plain data (what distributed.setup takes)."""
    return compose_plain("train", overrides)


def shards_read_back(run_dir: Path) -> int:
    """Every visible shard reads with plain pyarrow; returns the number of rows."""
    rows = 0
    shards = sorted((Path(run_dir) / "replay").glob("shard-*.parquet"))
    assert shards, "no replay shards were written"
    for shard in shards:
        rows += pq.read_table(shard).num_rows
    return rows


def mlflow_run(run_dir: Path):
    info = json.loads((Path(run_dir) / "run.json").read_text())
    client = MlflowClient(info["mlflow_tracking_uri"])
    return client, client.get_run(info["mlflow_run_id"])
