"""A real two-node Ray cluster on loopback: `ray start --head` plus a second `ray start --address`
node, and a few learner steps trained across both."""

from __future__ import annotations

import json
import os
import signal
import subprocess

import pytest
from helpers import (
    BIN,
    FAST,
    free_port,
    kill_run,
    mlflow_run,
    ray,
    ray_head,
    shards_read_back,
    short_tmp,
    stop_group,
    wait_nodes,
)

pytestmark = pytest.mark.ray


@pytest.mark.timeout(1200)  # two node starts and a training, each bounded below
def test_training_runs_across_a_head_and_a_second_node(tmp_path):
    port = free_port()
    address = f"127.0.0.1:{port}"
    temp = short_tmp("pzcl-")
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "1"}
    head = ray_head(port, temp, env)
    second = None
    try:
        wait_nodes(address, 1)
        second = ray(
            "start",
            "--block",
            f"--address={address}",
            "--node-ip-address=127.0.0.1",
            "--num-cpus=1",
            "--disable-usage-stats",
            env=env,
        )
        wait_nodes(address, 2)
        run_dir = tmp_path / "run"
        done = subprocess.run(
            [
                str(BIN / "parkzero-train"),
                *FAST,
                "train.max_learner_steps=10",
                "train.eval.every_steps=10",
                "train.num_workers=2",
                f"cluster.address={address}",
                f"run_dir={run_dir}",
            ],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=400,
        )
        assert done.returncode == 0, done.stderr[-3000:]
        summary = json.loads((run_dir / "summary.json").read_text())
        assert summary["step"] == 10
        assert len(set(summary["nodes"])) == 2, summary["nodes"]  # both nodes ran self-play
        _, run = mlflow_run(run_dir)
        assert run.info.status == "FINISHED"
        assert "eval/all/mcts_censored_median_s" in run.data.metrics
        assert shards_read_back(run_dir) > 0
    finally:
        for proc in (second, head):
            stop_group(proc, signal.SIGTERM)
        kill_run(temp)
