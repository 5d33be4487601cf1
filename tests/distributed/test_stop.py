"""The stop path: a run that ends with self-play still in flight stops that work (the actors are
killed: ray.cancel cannot stop a running actor task) and leaves the cluster's CPUs free."""

from __future__ import annotations

import threading
import time

import psutil
import pytest
from helpers import FAST, compose_train, run_status, shards_read_back

from parkzero.distributed.processes import run_processes

pytestmark = pytest.mark.ray


def _selfplay_workers(ray_tmp: str) -> list[psutil.Process]:
    out = []
    for proc in run_processes(None, ray_tmp):
        try:
            if "SelfPlayWorker" in " ".join(proc.cmdline()):
                out.append(proc)
        except psutil.Error:
            continue
    return out


@pytest.mark.timeout(900)
def test_a_run_that_ends_with_work_in_flight_stops_it(tmp_path, monkeypatch, ray_cluster):
    import ray

    from parkzero.distributed.driver import train
    from parkzero.distributed.setup import training_setup

    monkeypatch.chdir(tmp_path)
    # One evaluation scenario for two workers: the final evaluation waits for one worker only,
    # and two tasks queued per worker keep the other busy when the run ends.
    cfg = compose_train(
        [
            *FAST,
            f"tracking.uri=sqlite:///{tmp_path / 'mlflow.db'}",
            "train.max_learner_steps=10",
            "train.eval.num_scenarios=1",
            "train.inflight_per_worker=2",
        ]
    )
    setup = training_setup(cfg)
    seen: dict[int, psutil.Process] = {}
    running = threading.Event()
    running.set()

    def watch():
        while running.is_set():
            for proc in _selfplay_workers(ray_cluster):
                seen.setdefault(proc.pid, proc)
            time.sleep(0.5)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        summary = train(setup, tmp_path / "run", resume=False)
    finally:
        running.clear()
        watcher.join(timeout=10)
    assert summary["step"] == 10
    assert len(seen) >= 2, "the self-play workers were never seen"
    gone, alive = psutil.wait_procs(list(seen.values()), timeout=60)
    assert not alive, f"self-play workers still running after the run: {[p.pid for p in alive]}"
    shards = shards_read_back(tmp_path / "run")
    # Nothing works for the finished run any more: its CPUs are back, and no shard appears.
    deadline = time.monotonic() + 60
    while ray.available_resources().get("CPU", 0) < 2 and time.monotonic() < deadline:
        time.sleep(0.5)
    assert ray.available_resources().get("CPU", 0) == 2
    assert shards_read_back(tmp_path / "run") == shards
    assert run_status(tmp_path / "run") == "FINISHED"
