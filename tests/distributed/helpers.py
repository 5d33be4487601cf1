"""Shared by the distributed tests: a small, fast training config and run inspection."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pyarrow.parquet as pq
from mlflow.tracking import MlflowClient

from parkzero.cli.config import compose_plain
from parkzero.distributed.processes import kill_all, run_processes

BIN = Path(sys.executable).parent  # the environment's console scripts: parkzero-train, ray, mlflow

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


def run_status(run_dir: Path) -> str:
    """The MLflow status of a run directory's run: FINISHED, FAILED, KILLED or RUNNING."""
    return mlflow_run(run_dir)[1].info.status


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


def short_tmp(prefix: str) -> str:
    """A fresh directory under /tmp: Ray's unix sockets live under its temp dir, and pytest's tmp
    paths can exceed their 107-byte limit."""
    return tempfile.mkdtemp(prefix=prefix, dir="/tmp")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listened on a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate: Callable[[], bool], timeout_s: float, what: str, poll_s: float = 0.5):
    """Poll predicate until it holds; AssertionError naming what after timeout_s."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(poll_s)


def kill_run(marker: str) -> None:
    """SIGKILL every process whose command line holds marker (a run's Ray temp dir), and theirs:
    Ray's daemons may escape the run's process group."""
    kill_all(run_processes(None, marker))


def stop_group(proc: subprocess.Popen | None, sig: int = signal.SIGKILL) -> None:
    """Signal the process group of a child started with start_new_session, and reap it; one that
    does not end within 30 s of a gentler signal is killed."""
    if proc is None or proc.poll() is not None:
        return
    os.killpg(proc.pid, sig)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)


def ray(*args: str, **kw) -> subprocess.Popen:
    """`ray ARGS` in its own session, output discarded."""
    return subprocess.Popen(
        [str(BIN / "ray"), *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
        **kw,
    )


def ray_head(port: int, temp_dir: str, env: dict) -> subprocess.Popen:
    """`ray start --head` on 127.0.0.1:port, one CPU, no dashboard, blocking in the foreground."""
    return ray(
        "start",
        "--head",
        "--block",
        f"--port={port}",
        "--node-ip-address=127.0.0.1",
        "--num-cpus=1",
        "--include-dashboard=false",
        f"--temp-dir={temp_dir}",
        "--disable-usage-stats",
        env={**env, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "1"},
    )


def wait_nodes(address: str, count: int, timeout_s: float = 90) -> None:
    """Until the cluster at address has count live nodes, as a driver joining it sees them."""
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
