"""A local run listens on loopback only: every TCP listener of every process of the run (the
driver, Ray's GCS, raylet, agents and the self-play workers), sampled while it trains, is on
127.0.0.0/8 or ::1. Ray has no authentication a network can rely on, so one wildcard listener is
one too many."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from helpers import BIN, FAST, free_port, kill_run, ray_head, short_tmp, stop_group, wait_nodes

from parkzero.distributed.processes import is_loopback, listeners, run_processes

pytestmark = pytest.mark.ray


def _sample(pid: int, marker: str, seen: dict) -> None:
    for listener in listeners(run_processes(pid, marker)):
        seen[(listener.pid, listener.ip, listener.port)] = listener


@pytest.mark.timeout(600)
def test_a_local_run_listens_on_loopback_only(tmp_path):
    run_dir = tmp_path / "run"
    ray_tmp = short_tmp("pzlo-")
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    log = open(tmp_path / "train.log", "w")  # noqa: SIM115 - the child writes to it; closed below
    proc = subprocess.Popen(
        [
            str(BIN / "parkzero-train"),
            *FAST,
            "train.max_learner_steps=1000",  # it is stopped below, once it has been seen at work
            f"run_dir={run_dir}",
            f"cluster.temp_dir={ray_tmp}",
        ],
        cwd=tmp_path,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=log,
    )
    seen: dict = {}
    try:
        # Sample until the self-play workers have written shards and the learner has
        # checkpointed: by then every kind of process of the run has started.
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            _sample(proc.pid, ray_tmp, seen)
            shards = list((run_dir / "replay").glob("shard-*.parquet"))
            ckpts = list((run_dir / "checkpoints").glob("ckpt-*.pt"))
            if shards and ckpts:
                break
            time.sleep(0.5)
        _sample(proc.pid, ray_tmp, seen)
        assert proc.poll() is None, (tmp_path / "train.log").read_text()[-3000:]
        assert shards and ckpts, "the run did not write a shard and a checkpoint in 300 s"
    finally:
        stop_group(proc)
        kill_run(ray_tmp)
        log.close()
    names = {listener.process for listener in seen.values()}
    listed = "\n  ".join(sorted(str(listener) for listener in seen.values()))
    # The sample is the whole run, not a part of it: each kind of process was seen listening.
    for expected in ("gcs_server", "raylet", "ray::SelfPlayWorker", "ray::DashboardAgent"):
        assert any(expected in name for name in names), f"no {expected} listener in:\n  {listed}"
    assert any(listener.pid == proc.pid for listener in seen.values()), (
        f"the driver's own listener was not seen:\n  {listed}"
    )
    exposed = [listener for listener in seen.values() if not listener.loopback]
    assert not exposed, "listening outside loopback:\n  " + "\n  ".join(map(str, exposed))


def test_ray_imported_first_still_listens_on_loopback_and_nothing_is_left_set(monkeypatch):
    """The in-process path (tests, scripts): Ray was imported before, with the variable set to
    1, so only the constant it was read into can still take effect; stop() puts both back."""
    import ray
    import ray._private.ray_constants as constants

    from parkzero.distributed import local_ray

    monkeypatch.setenv(local_ray.LOOPBACK_ENV, "1")
    monkeypatch.setattr(constants, "ENABLE_RAY_CLUSTER", True)
    ray_tmp = short_tmp("pzlo-")

    @ray.remote(num_cpus=1)
    class Probe:
        def pid(self) -> int:
            return os.getpid()

    local_ray.start(num_cpus=1, temp_dir=ray_tmp)
    try:
        probe = Probe.remote()  # held: Ray kills an actor once its last handle is dropped
        actor_pid = ray.get(probe.pid.remote(), timeout=120)
        # Sampled until the actor's and the GCS's listeners show (bounded): under load a
        # process may answer a call before every one of its servers is listening.
        deadline = time.monotonic() + 60
        while True:
            found = listeners([*run_processes(None, ray_tmp), *run_processes(actor_pid)])
            seen = any(x.pid == actor_pid for x in found) and any(
                "gcs_server" in x.process for x in found
            )
            if seen or time.monotonic() > deadline:
                break
            time.sleep(0.5)
    finally:
        local_ray.stop()
        kill_run(ray_tmp)
    assert any(x.pid == actor_pid for x in found), "the actor's listener was not seen"
    assert any("gcs_server" in x.process for x in found)
    exposed = [str(x) for x in found if not x.loopback]
    assert not exposed, exposed
    assert os.environ[local_ray.LOOPBACK_ENV] == "1"  # back as it was: a later join is unaffected
    assert constants.ENABLE_RAY_CLUSTER is True


def test_joining_a_cluster_is_left_to_the_cluster(tmp_path):
    """cluster.address set: parkzero neither sets the loopback variable nor checks loopback; the
    driver joins with the node address the cluster uses (here the head's, as `ray start` chose
    it), so a driver on a real cluster stays reachable by the other nodes."""
    port = free_port()
    address = f"127.0.0.1:{port}"
    temp = short_tmp("pzlo-")
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    head = ray_head(port, temp, env)
    probe = (
        "import json, os, sys\n"
        "from parkzero.distributed.driver import TrainingSetup, _ray_init\n"
        "import ray\n"
        "setup = TrainingSetup(train=None, ctx=None, learner=None, composed={},"
        " cluster_address=sys.argv[1])\n"
        "assert _ray_init(setup) is True\n"
        "print(json.dumps({'node_ip': ray.util.get_node_ip_address(),"
        " 'head_ip': ray.nodes()[0]['NodeManagerAddress'],"
        " 'env': os.environ.get('RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER')}))\n"
        "ray.shutdown()\n"
    )
    try:
        wait_nodes(address, 1)
        done = subprocess.run(
            [sys.executable, "-c", probe, address],
            capture_output=True,
            text=True,
            timeout=120,
            env=env,
        )
        assert done.returncode == 0, done.stderr[-3000:]
        joined = json.loads(done.stdout.strip().splitlines()[-1])
        head_listeners = listeners(run_processes(None, temp))
    finally:
        stop_group(head, signal.SIGTERM)
        kill_run(temp)
    assert joined["env"] is None
    assert joined["node_ip"] == joined["head_ip"]  # not 127.0.0.1 forced onto a cluster driver
    gcs = [x for x in head_listeners if x.port == port]
    assert gcs, "the head's GCS was not seen listening"
    if not is_loopback(joined["head_ip"]):
        # What the README says of cluster mode: Ray itself binds the GCS to every interface.
        assert not any(x.loopback for x in gcs), [str(x) for x in gcs]
