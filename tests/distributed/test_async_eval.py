"""The evaluation runs on the workers beside self-play: the learner trains while it is in flight,
its rows carry the step it was submitted at, a killed worker's call goes out again, a crash in
the middle of one is resumed with the same weights, and its metrics are logged per layout and
for the hard tier. Bounded: a few learner steps, hard timeouts."""

from __future__ import annotations

import json

import pytest
from helpers import FAST, compose_train, mlflow_run, pids_running, run_status, start_killer

from parkzero.distributed import driver as driver_module
from parkzero.distributed.driver import train
from parkzero.distributed.setup import training_setup
from parkzero.learning.checkpoint import (
    TORCHSCRIPT_META,
    latest_checkpoint,
    read_checkpoint,
)

pytestmark = pytest.mark.ray

# Both layouts in the evaluation (3 aisle and 3 lot scenes at the normal level): the untrained
# network misses most lot scenes, so each of those calls runs to its 2 s limit while the other
# worker goes on with self-play. A train bucket large enough that rows do not bound the learner
# (these small episodes give few rows): what the evaluation costs the learner is then what shows.
BOTH_LAYOUTS = [
    "train.eval.num_scenarios=6",
    "train.eval.time_limit_s=2.0",
    "train.eval.worker_share=0.5",
    "train.train_ratio=40",
]


def _torchscript_step(path) -> int:
    import warnings

    import torch

    extra = {TORCHSCRIPT_META: ""}
    with warnings.catch_warnings():  # torch 2.10+ marks torch.jit deprecated; the file is one
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.jit.load(str(path), _extra_files=extra)
    return int(json.loads(extra[TORCHSCRIPT_META])["step"])


def _history(run_dir) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "eval_history.jsonl").read_text().splitlines()]


def _rows(run_dir) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "eval_rows.jsonl").read_text().splitlines()]


def _setup(tmp_path, overrides=()):
    return training_setup(
        compose_train(
            [*FAST, *BOTH_LAYOUTS, f"tracking.uri=sqlite:///{tmp_path / 'mlflow.db'}", *overrides]
        )
    )


@pytest.mark.timeout(900)
def test_the_learner_trains_while_an_evaluation_runs_and_metrics_are_per_layout(
    tmp_path, monkeypatch, ray_cluster
):
    monkeypatch.chdir(tmp_path)
    run_dir = tmp_path / "run"
    summary = train(_setup(tmp_path, ["train.max_learner_steps=30"]), run_dir, resume=False)
    assert summary["step"] == 30
    history = _history(run_dir)
    steps = [h["step"] for h in history]
    assert steps[0] == 0 and steps[-1] == 30 and steps == sorted(steps)
    # The learner did not wait: its step moved on while evaluations were out.
    assert any(h["completed_at_step"] > h["step"] for h in history), history
    assert all(h["completed_at_step"] >= h["step"] for h in history)
    # Every row of an evaluation ran the weights of the step it was submitted at.
    rows = _rows(run_dir)
    for step in steps:
        mine = [r for r in rows if r["step"] == step]
        assert len(mine) == 6 and {r["learner_step"] for r in mine} == {step}
    # On the test split (best.pt is chosen by them; the benchmark reports val), MCTS and the
    # baseline planned with the one time limit.
    refs = json.loads((run_dir / "eval_reference.json").read_text())
    baseline_rows = [row for by in refs.values() for row in by.values()]
    assert {r["split"] for r in rows + baseline_rows} == {"test"}
    assert {r["time_limit_s"] for r in rows + baseline_rows} == {2.0}
    # Per layout and the hard tier, at the evaluations' own steps, in MLflow.
    client, run = mlflow_run(run_dir)
    for group in ("all", "aisle", "lot", "hard"):
        for name in ("mcts_censored_median_s", "mcts_censored_p90_s", "mcts_success_rate"):
            logged = client.get_metric_history(run.info.run_id, f"eval/{group}/{name}")
            assert sorted(m.step for m in logged) == steps, (group, name)
    lot = {
        m.step: m.value for m in client.get_metric_history(run.info.run_id, "eval/lot/scenarios")
    }
    assert set(lot.values()) == {3.0}
    # The curriculum's mix, one metric per cell, logged with the learner step.
    for cell in ("aisle-normal", "lot-normal"):
        assert client.get_metric_history(run.info.run_id, f"curriculum/{cell}")
    # best.pt is the export of the evaluation counters.best_eval names.
    best = summary["best_eval"]
    assert best["step"] in steps and best["group"] == "hard"
    assert _torchscript_step(run_dir / "best.pt") == best["step"]
    assert run.data.tags["parkzero.best_step"] == str(best["step"])


@pytest.mark.timeout(900)
def test_a_killed_workers_evaluation_call_is_sent_again(tmp_path, monkeypatch, ray_cluster):
    monkeypatch.chdir(tmp_path)
    run_dir = tmp_path / "run"
    # Ray names the process after the method it runs: an evaluation call is in flight there.
    thread, killed = start_killer(
        lambda: pids_running(ray_cluster, "SelfPlayWorker.evaluate"), deadline_s=300, poll_s=0.1
    )
    summary = train(_setup(tmp_path, ["train.max_learner_steps=20"]), run_dir, resume=False)
    thread.join(timeout=5)
    assert killed, "no worker was seen running an evaluation call"
    assert summary["eval_calls_resubmitted"] >= 1
    # Every evaluation is whole: each scenario once, with its own step.
    rows = _rows(run_dir)
    for h in _history(run_dir):
        mine = [r for r in rows if r["step"] == h["step"]]
        assert sorted(r["key"] for r in mine) == sorted({r["key"] for r in rows})
        assert {r["learner_step"] for r in mine} == {h["step"]}
    assert sum(h["calls_resubmitted"] for h in _history(run_dir)) >= 1
    assert run_status(run_dir) == "FINISHED"


@pytest.mark.timeout(900)
def test_a_crash_during_an_evaluation_resumes_it_with_its_own_weights(
    tmp_path, monkeypatch, ray_cluster
):
    monkeypatch.chdir(tmp_path)
    run_dir = tmp_path / "run"
    setup = _setup(tmp_path, ["train.max_learner_steps=20"])
    original = driver_module.Driver._collect_eval
    crashed: dict = {}

    def crash_midway(self, ref, worker, index):
        original(self, ref, worker, index)
        r = self.round
        if r is not None and r.step > 0 and len(r.rows) == 2:
            crashed["step"] = r.step
            raise RuntimeError("simulated crash during an evaluation")

    monkeypatch.setattr(driver_module.Driver, "_collect_eval", crash_midway)
    with pytest.raises(RuntimeError, match="simulated crash"):
        train(setup, run_dir, resume=False)
    state = read_checkpoint(latest_checkpoint(run_dir / "checkpoints"))
    pending = state["meta"]["evaluation_round"]
    assert pending["step"] == crashed["step"] and len(pending["rows"]) == 2
    assert state["step"] >= pending["step"]
    monkeypatch.setattr(driver_module.Driver, "_collect_eval", original)
    summary = train(setup, run_dir, resume=True)
    assert summary["step"] == 20
    rows = [r for r in _rows(run_dir) if r["step"] == crashed["step"]]
    assert len(rows) == 6 and {r["learner_step"] for r in rows} == {crashed["step"]}
    # the two rows back before the crash were kept, not planned again
    kept = {r["key"]: r for r in pending["rows"].values()}
    for r in rows:
        if r["key"] in kept:
            assert r["planning_time_s"] == kept[r["key"]]["planning_time_s"]
    assert crashed["step"] in [h["step"] for h in _history(run_dir)]
