"""The training service under faults: kill -9 of the whole tree then resume; a worker killed
mid-run; a learner error. Bounded: every run is a few learner steps with hard timeouts."""

from __future__ import annotations

import json
import subprocess

import pytest
import torch
from helpers import (
    BIN,
    FAST,
    compose_train,
    kill_run,
    mlflow_run,
    pids_running,
    run_status,
    shards_read_back,
    short_tmp,
    start_killer,
    stop_group,
    wait_for,
)

from parkzero.distributed.driver import train
from parkzero.distributed.setup import training_setup
from parkzero.learning.checkpoint import latest_checkpoint
from parkzero.learning.learner import Learner
from parkzero.learning.net import PolicyValueNet

pytestmark = pytest.mark.ray


@pytest.mark.timeout(1200)  # two sessions of a training, each bounded below, on a busy machine
def test_kill9_of_the_whole_tree_then_resume_loses_nothing(tmp_path):
    run_dir = tmp_path / "run"
    ray_tmp = short_tmp("pzray-")
    args = [
        str(BIN / "parkzero-train"),
        *FAST,
        "train.max_learner_steps=30",
        f"run_dir={run_dir}",
        f"cluster.temp_dir={ray_tmp}",
    ]
    log = open(tmp_path / "first.log", "w")  # noqa: SIM115 - the child writes to it; closed below
    proc = subprocess.Popen(
        args, cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL, stderr=log
    )
    try:

        def progressed():
            # A checkpoint past step 0: the step-0 evaluation writes one of step 0 too.
            steps = [int(p.stem[5:]) for p in (run_dir / "checkpoints").glob("ckpt-*.pt")]
            shards = any((run_dir / "replay").glob("shard-*.parquet"))
            return shards and any(s >= 5 for s in steps)

        wait_for(progressed, 300, "a checkpoint past step 0 and a shard")
        assert proc.poll() is None, "the run ended before it could be killed"
        stop_group(proc)  # kill -9 of the whole tree
    finally:
        stop_group(proc)
        kill_run(ray_tmp)  # Ray's own daemons, in case any escaped the process group
        log.close()
    before = {p.name: p.stat().st_size for p in (run_dir / "replay").glob("shard-*.parquet")}
    run_id = json.loads((run_dir / "run.json").read_text())["mlflow_run_id"]
    shards_read_back(run_dir)  # what the crash left is whole

    ray_tmp2 = short_tmp("pzray-")
    done = subprocess.run(
        [
            str(BIN / "parkzero-train"),
            f"resume={run_dir}",
            "display=false",
            f"cluster.temp_dir={ray_tmp2}",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    kill_run(ray_tmp2)
    assert done.returncode == 0, done.stderr[-3000:]
    assert json.loads(done.stdout.strip().splitlines()[-1])["run_id"] == run_id
    client, run = mlflow_run(run_dir)
    assert run.info.run_id == run_id and run.info.status == "FINISHED"
    resumed_at = int(run.data.tags["parkzero.resumed_at_step"])
    assert resumed_at >= 5  # it went on from the checkpoint, not from zero
    steps = [m.step for m in client.get_metric_history(run_id, "eval/all/mcts_censored_median_s")]
    assert steps[0] == 0 and max(steps) == 30  # planning-time metrics before and after the crash
    rates = (
        "selfplay/path_rate",
        "selfplay/demonstrated_rate",
        "selfplay/forward_demonstrated_rate",
    )
    for rate in rates:  # shares of episodes
        values = [m.value for m in client.get_metric_history(run_id, rate)]
        assert values and all(0.0 <= v <= 1.0 for v in values), rate
    after = {p.name: p.stat().st_size for p in (run_dir / "replay").glob("shard-*.parquet")}
    assert all(
        after.get(name) == size for name, size in before.items()
    )  # nothing lost or rewritten
    assert len(after) > len(before)
    assert shards_read_back(run_dir) > 0
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["step"] == 30


def _setup(tmp_path, overrides=()):
    return training_setup(
        compose_train([*FAST, f"tracking.uri=sqlite:///{tmp_path / 'mlflow.db'}", *overrides])
    )


@pytest.mark.timeout(900)
def test_a_killed_worker_is_restarted_and_the_run_goes_on(tmp_path, monkeypatch, ray_cluster):
    monkeypatch.chdir(tmp_path)
    setup = _setup(tmp_path, ["train.max_learner_steps=25"])
    run_dir = tmp_path / "run"
    thread, killed = start_killer(
        lambda: pids_running(ray_cluster, "ray::SelfPlayWorker"),
        deadline_s=200,
        poll_s=0.3,
        ready=lambda: any((run_dir / "replay").glob("shard-*.parquet")),
    )
    summary = train(setup, run_dir, resume=False)
    thread.join(timeout=5)
    assert killed, "no self-play worker was found to kill"
    assert summary["step"] == 25
    assert summary["worker_restarts"] >= 1  # seen by the new pid of the restarted worker
    assert shards_read_back(run_dir) > 0
    assert run_status(run_dir) == "FINISHED"


@pytest.mark.timeout(900)
def test_a_learner_error_leaves_a_usable_checkpoint_and_a_failed_run(
    tmp_path, monkeypatch, ray_cluster
):
    monkeypatch.chdir(tmp_path)
    setup = _setup(tmp_path)
    calls = {"n": 0}
    original = Learner.train_steps

    def failing(self, samples, n=None):
        calls["n"] += 1
        if calls["n"] > 2:
            raise RuntimeError("simulated learner failure")
        return original(self, samples, n)

    monkeypatch.setattr(Learner, "train_steps", failing)
    run_dir = tmp_path / "run"
    with pytest.raises(RuntimeError, match="simulated learner failure"):
        train(setup, run_dir, resume=False)
    client, run = mlflow_run(run_dir)
    assert run.info.status == "FAILED"
    assert "simulated learner failure" in run.data.tags["parkzero.error"]
    latest = latest_checkpoint(run_dir / "checkpoints")
    state = torch.load(latest, weights_only=True)
    assert state["step"] > 0 and "model" in state and "optimizer" in state
    # The checkpoint written on the way out holds the step the learner had reached.
    history = [m.step for m in client.get_metric_history(run.info.run_id, "learner/loss")]
    assert state["step"] == max(history)
    ctx = setup.ctx
    fresh = Learner(
        PolicyValueNet(ctx.features.num_channels, ctx.selfplay_mcts.actions.num_actions, ctx.net),
        ctx.features,
        setup.learner,
    )
    fresh.load_checkpoint(latest)
    assert fresh.step == state["step"]
