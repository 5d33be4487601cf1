"""The tracking backlog and the server probe, without a server."""

from __future__ import annotations

import json
import socket

import pytest

from parkzero.tracking import Tracker, TrackingError, local_store, require_reachable
from parkzero.tracking.backlog import Backlog
from parkzero.tracking.server import is_remote, unreachable_reason


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # closed again when the block ends: nothing listens there


def _metrics(step: int) -> dict:
    return {"op": "metrics", "step": step, "timestamp_ms": 1000 + step, "metrics": {"loss": 1.0}}


def test_backlog_survives_a_restart_and_a_line_cut_short(tmp_path):
    path = tmp_path / "run" / "tracking_backlog.jsonl"
    log = Backlog(path)
    log.append(_metrics(1))
    log.append({"op": "artifact", "path": str(tmp_path / "fig.png"), "artifact_path": "figures"})
    with open(path, "a") as fh:
        fh.write('{"op": "metrics", "st')  # a kill in the middle of a write
    again = Backlog(path)
    assert [e["op"] for e in again.entries] == ["metrics", "artifact"]
    summary = again.summary()
    assert summary["metric_values"] == 1 and summary["metric_steps"] == [1, 1]
    assert summary["artifacts"] == ["fig.png"] and summary["status"] is None


def test_drain_sends_in_order_and_keeps_what_was_not_sent(tmp_path):
    path = tmp_path / "tracking_backlog.jsonl"
    log = Backlog(path)
    for step in range(3):
        log.append(_metrics(step))
    log.append({"op": "tag", "key": "k", "value": "v"})
    log.append({"op": "status", "status": "FINISHED"})
    log.append(_metrics(3))
    sent: list[list[dict]] = []

    def send(batch):
        if batch[0]["op"] == "metrics" and batch[0]["step"] == 3:
            raise ConnectionError("server went away again")
        sent.append(batch)

    with pytest.raises(ConnectionError):
        log.drain(send, skip_ops=("status",))
    # The three metrics went as one batch, the tag alone, the status was dropped unsent.
    assert [[e.get("step", e["op"]) for e in b] for b in sent] == [[0, 1, 2], ["tag"]]
    left = [json.loads(line) for line in path.read_text().splitlines()]
    assert left == [_metrics(3)]  # on disk too: a kill now would not send anything twice
    assert Backlog(path).drain(lambda batch: None) == 1
    assert not path.exists()


def test_a_server_that_is_not_there_is_one_line_naming_the_uri(tmp_path):
    uri = f"http://127.0.0.1:{_closed_port()}"
    assert is_remote(uri) and not is_remote(f"sqlite:///{tmp_path}/db")
    assert unreachable_reason(uri) is not None
    with pytest.raises(TrackingError) as err:
        require_reachable(uri)
    assert uri in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(TrackingError, match="tracking.uri"):
        Tracker(uri, "parkzero-test")
    require_reachable(f"sqlite:///{tmp_path}/mlflow.db")  # local stores are not probed


def test_an_outage_mid_run_goes_to_the_backlog_and_out_when_the_server_answers(
    tmp_path, monkeypatch, capsys
):
    """The server's absence is simulated on a local store: its calls fail and the probe says
    'down' until it is back; nothing is lost and each value keeps its step."""
    import parkzero.tracking.mlflow_run as mlflow_run

    store = local_store(tmp_path / "runs")
    tracker = Tracker(
        store.tracking_uri, "parkzero-test", store.artifact_uri, backlog=tmp_path / "b.jsonl"
    )
    run_id = tracker.start("outage")
    tracker.remote = True  # behave as against a server
    down = {"now": False}
    monkeypatch.setattr(
        mlflow_run, "unreachable_reason", lambda uri: "Connection refused" if down["now"] else None
    )
    real_log_batch = tracker.client.log_batch

    def log_batch(*args, **kwargs):
        if down["now"]:
            raise ConnectionError("Connection refused")
        return real_log_batch(*args, **kwargs)

    monkeypatch.setattr(tracker.client, "log_batch", log_batch)
    tracker.log_metrics({"loss": 1.0}, step=1)
    assert tracker.metric_history("loss") == [(1, 1.0)]
    down["now"] = True
    tracker.log_metrics({"loss": 0.5}, step=2)  # fails, finds the server gone: backlog
    tracker.log_metrics({"loss": 0.25}, step=3)  # not tried: the server was asked < retry_s ago
    assert "is not answering" in capsys.readouterr().err
    assert tracker.report()["not_logged"]["metric_steps"] == [2, 3]
    assert tracker.metric_history("loss") == [(1, 1.0), (2, 0.5), (3, 0.25)]  # figures go on
    down["now"] = False
    tracker.retry_s = 0.0
    tracker.log_metrics({"loss": 0.125}, step=4)  # asks again, logs the backlog, then this
    assert "answers again" in capsys.readouterr().err
    assert tracker.report()["online"] and tracker.report()["replayed_entries"] == 2
    history = [(m.step, m.value) for m in tracker.client.get_metric_history(run_id, "loss")]
    assert sorted(history) == [(1, 1.0), (2, 0.5), (3, 0.25), (4, 0.125)]
    assert not (tmp_path / "b.jsonl").exists()
