"""Shared by the distributed tests: a small, fast training config and run inspection."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
import time
from collections.abc import Callable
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
    "train.eval.time_limit_s=1.0",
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


def pids_running(ray_tmp: str, text: str) -> list[int]:
    """This test's Ray processes whose command line holds `text` (Ray names a worker process
    after its actor and the method it runs). Only the test's own: the machine may run other
    trainings beside it."""
    from parkzero.distributed.processes import run_processes

    pids = []
    for proc in run_processes(None, ray_tmp):
        with contextlib.suppress(Exception):
            if text in " ".join(proc.cmdline()):
                pids.append(proc.pid)
    return pids


def start_killer(
    find_pids: Callable[[], list[int]],
    deadline_s: float,
    poll_s: float,
    ready: Callable[[], bool] = lambda: True,
) -> tuple[threading.Thread, list[int]]:
    """A daemon thread that SIGKILLs the first pid find_pids() gives once ready() holds, within
    deadline_s; returns it and the list the killed pid is appended to."""
    killed: list[int] = []

    def run() -> None:
        deadline = time.monotonic() + deadline_s
        while time.monotonic() < deadline and not killed:
            if ready():
                pids = find_pids()
                if pids:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                    return
            time.sleep(poll_s)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, killed
