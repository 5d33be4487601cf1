"""Training against a real MLflow tracking server (`mlflow server` on 127.0.0.1, its own sqlite
store and proxied artifact directory): down at start, gone mid-run, back for the resume."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import urllib.request
from pathlib import Path

import pytest
from helpers import BIN, FAST, free_port, kill_run, short_tmp, stop_group, wait_for

pytestmark = pytest.mark.ray


class MlflowServer:
    """`mlflow server` on 127.0.0.1:port; restartable on the same port and the same store."""

    def __init__(self, port: int, root: Path) -> None:
        self.port = port
        self.root = root
        self.uri = f"http://127.0.0.1:{port}"
        self.proc: subprocess.Popen | None = None

    def start(self) -> None:
        log = open(self.root / "server.log", "a")  # noqa: SIM115 - the server writes to it
        self.proc = subprocess.Popen(
            [
                str(BIN / "mlflow"),
                "server",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--workers",
                "1",
                "--backend-store-uri",
                f"sqlite:///{self.root / 'mlflow.db'}",
                "--artifacts-destination",
                str(self.root / "artifacts"),
            ],
            cwd=self.root,
            start_new_session=True,
            stdout=log,
            stderr=log,
        )
        log.close()
        wait_for(self.healthy, 240, f"the MLflow server on port {self.port}", poll_s=1.0)

    def healthy(self) -> bool:
        assert self.proc is not None and self.proc.poll() is None, (
            self.root / "server.log"
        ).read_text()[-3000:]
        try:
            with urllib.request.urlopen(f"{self.uri}/health", timeout=2) as answer:
                return answer.status == 200
        except OSError:
            return False

    def kill(self) -> None:
        stop_group(self.proc)
        self.proc = None


@pytest.fixture
def server(tmp_path):
    root = tmp_path / "server"
    root.mkdir()
    srv = MlflowServer(free_port(), root)
    srv.start()
    yield srv
    srv.kill()


def _train(args, tmp_path, ray_tmp, **kw):
    return subprocess.run(
        [str(BIN / "parkzero-train"), *args, f"cluster.temp_dir={ray_tmp}"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        **kw,
    )


def test_a_server_that_is_down_at_start_fails_the_run_at_once(tmp_path):
    uri = f"http://127.0.0.1:{free_port()}"  # nothing listens there
    ray_tmp = short_tmp("pzml-")
    run_dir = tmp_path / "run"
    # MLflow's own retries would take about four minutes before the first error.
    done = _train(
        [*FAST, f"run_dir={run_dir}", f"tracking.uri={uri}"], tmp_path, ray_tmp, timeout=90
    )
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2, done.stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("parkzero-train: error: tracking.uri"), lines
    assert uri in lines[0]
    assert not run_dir.exists()  # nothing written
    assert not os.listdir(ray_tmp)  # and Ray was never started


@pytest.mark.timeout(1200)
def test_a_run_outlives_its_server_and_the_resume_logs_what_it_missed(tmp_path, server):
    from mlflow.tracking import MlflowClient

    run_dir = tmp_path / "run"
    ray_tmp = short_tmp("pzml-")
    log = open(tmp_path / "first.log", "w")  # noqa: SIM115 - the child writes to it; closed below
    first = subprocess.Popen(
        [
            str(BIN / "parkzero-train"),
            *FAST,
            "train.max_learner_steps=20",
            "train.eval.plots=2",  # a plan figure of every scenario that MCTS solves
            f"run_dir={run_dir}",
            f"tracking.uri={server.uri}",
            f"cluster.temp_dir={ray_tmp}",
        ],
        cwd=tmp_path,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=log,
    )
    try:

        def logged_and_checkpointed():
            assert first.poll() is None, (tmp_path / "first.log").read_text()[-3000:]
            history = run_dir / "eval_history.jsonl"
            return history.exists() and any((run_dir / "checkpoints").glob("ckpt-*.pt"))

        wait_for(logged_and_checkpointed, 300, "the step-0 evaluation and a checkpoint")
        server.kill()  # the server goes away in the middle of the run
        first.wait(timeout=600)
    finally:
        stop_group(first)
        kill_run(ray_tmp)
        log.close()
    stderr = (tmp_path / "first.log").read_text()
    assert first.returncode == 0, stderr[-3000:]
    assert f"the MLflow server at {server.uri} is not answering" in stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["step"] == 20
    missed = summary["tracking"]["not_logged"]
    assert summary["tracking"]["online"] is False and missed["metric_values"] > 0
    assert missed["metric_steps"][1] == 20 and "model.pt" in missed["artifacts"]
    backlog = Path(summary["tracking"]["backlog"])
    missed_values = {
        (key, entry["step"], value)
        for entry in map(json.loads, backlog.read_text().splitlines())
        if entry["op"] == "metrics"
        for key, value in entry["metrics"].items()
    }
    assert len(missed_values) > 0
    assert sorted(p.name for p in (run_dir / "checkpoints").glob("ckpt-*.pt"))  # kept on disk
    assert any((run_dir / "replay").glob("shard-*.parquet"))

    server.start()  # the same port, the same store
    done = _train(
        [f"resume={run_dir}", "train.max_learner_steps=30", "display=false"],
        tmp_path,
        short_tmp("pzml-"),
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "tracking entries that the server missed" in done.stderr
    again = json.loads((run_dir / "summary.json").read_text())
    assert again["step"] == 30 and again["tracking"]["online"] is True
    assert again["tracking"]["replayed_entries"] >= missed["entries"] - 1  # all but the status
    assert not backlog.exists()

    # Read back through the server.
    client = MlflowClient(server.uri)
    run_id = json.loads((run_dir / "run.json").read_text())["mlflow_run_id"]
    runs = client.search_runs([client.get_experiment_by_name("parkzero").experiment_id])
    assert [r.info.run_id for r in runs] == [run_id]  # one run, resumed, not a second one
    run = client.get_run(run_id)
    assert run.info.status == "FINISHED"
    eval_steps = {
        m.step for m in client.get_metric_history(run_id, "eval/all/mcts_censored_median_s")
    }
    # Step 0 before the outage, the evaluations during it (every ~10 steps, and the final one at
    # 20) from the backlog, and 30 after the resume.
    assert {0, 20, 30} <= eval_steps and any(0 < s < 20 for s in eval_steps), eval_steps
    logged = {
        (key, m.step, m.value)
        for key in {k for k, _, _ in missed_values}
        for m in client.get_metric_history(run_id, key)
    }
    assert missed_values <= logged  # every value the outage missed is on the server now
    assert max(m.step for m in client.get_metric_history(run_id, "learner/loss")) == 30

    def names(path=None):
        return {Path(f.path).name for f in client.list_artifacts(run_id, path)}

    assert {"config", "checkpoints", "figures", "summary.json"} <= names()
    assert {"model.pt", "best.pt"} <= names("checkpoints")
    assert any(n.startswith("ckpt-") for n in names("checkpoints"))
    figures = names("figures")
    assert "fig5a.png" in figures
    solved_at = [
        e["step"]
        for e in map(json.loads, (run_dir / "eval_history.jsonl").read_text().splitlines())
        if e["eval/all/mcts_success_rate"] > 0
    ]
    assert solved_at, "no evaluation solved a scenario: no plan figure to look for"
    for step in solved_at:
        assert any(p.startswith("plan-") for p in names(f"figures/step{step:07d}")), step
    with contextlib.suppress(OSError):
        os.rmdir(ray_tmp)
