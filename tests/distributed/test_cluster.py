"""A real two-node Ray cluster on loopback: `ray start --head` plus a second `ray start --address`
node, and a few learner steps trained across both."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import FAST, mlflow_run, shards_read_back
from test_train import _kill_all, _short_tmp

BIN = Path(sys.executable).parent
pytestmark = pytest.mark.ray


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ray(*args, **kw):
    return subprocess.Popen(
        [str(BIN / "ray"), *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
        **kw,
    )


def _wait_nodes(address: str, count: int, timeout_s: float = 90) -> None:
    probe = (
        "import ray,sys; ray.init(address=sys.argv[1], log_to_driver=False); "
        "print(sum(n['Alive'] for n in ray.nodes()))"
    )
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        out = subprocess.run(
            [sys.executable, "-c", probe, address], capture_output=True, text=True, timeout=60
        )
        if out.returncode == 0 and out.stdout.strip().splitlines()[-1:] == [str(count)]:
            return
        time.sleep(2)
    raise AssertionError(f"cluster at {address} did not reach {count} nodes")


@pytest.mark.timeout(1200)  # two node starts and a training, each bounded below
def test_training_runs_across_a_head_and_a_second_node(tmp_path):
    port = _free_port()
    address = f"127.0.0.1:{port}"
    temp = _short_tmp()
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "1"}
    head = _ray(
        "start",
        "--head",
        "--block",
        f"--port={port}",
        "--node-ip-address=127.0.0.1",
        "--num-cpus=1",
        "--include-dashboard=false",
        f"--temp-dir={temp}",
        "--disable-usage-stats",
        env=env,
    )
    second = None
    try:
        _wait_nodes(address, 1)
        second = _ray(
            "start",
            "--block",
            f"--address={address}",
            "--node-ip-address=127.0.0.1",
            "--num-cpus=1",
            "--disable-usage-stats",
            env=env,
        )
        _wait_nodes(address, 2)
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
            if proc is not None and proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
        _kill_all(temp)
