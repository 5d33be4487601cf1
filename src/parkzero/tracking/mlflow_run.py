"""One MLflow run per training, written only by the driver.

We use `MlflowClient` with an explicit run id and step instead of the fluent API: the fluent API
keeps one active run per process in global state and is not thread-safe (docs/design.md).
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from parkzero.tracking.backlog import Backlog
from parkzero.tracking.server import (
    TrackingError,
    bound_http_retries,
    is_remote,
    require_reachable,
    unreachable_reason,
)

# MLflow's alembic migrations and its own INFO lines would drown the training display.
logging.getLogger("alembic").setLevel(logging.WARNING)
logging.getLogger("mlflow").setLevel(logging.WARNING)

_MAX_PARAM_LEN = 6000
_BATCH = 100


def flatten(node: Mapping[str, Any], prefix: str = "") -> dict[str, str]:
    """{'a': {'b': 1}} -> {'a.b': '1'}: MLflow params are flat strings."""
    out: dict[str, str] = {}
    for key, value in node.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = str(value)[:_MAX_PARAM_LEN]
    return out


def _notice(message: str) -> None:
    """A line for the operator on stderr: the training display owns stdout."""
    print(f"parkzero: {message}", file=sys.stderr, flush=True)


@dataclass(frozen=True, slots=True)
class LocalStore:
    tracking_uri: str
    artifact_uri: str


def local_store(root: str | os.PathLike = "runs") -> LocalStore:
    """One store for every local run (`mlflow ui --backend-store-uri sqlite:///runs/mlflow.db`)."""
    root = Path(root).resolve()
    root.mkdir(parents=True, exist_ok=True)
    return LocalStore(f"sqlite:///{root / 'mlflow.db'}", (root / "mlartifacts").as_uri())


class Tracker:
    """Creates or resumes one run; logs params, metrics (with step), artifacts; marks the end.

    With a backlog path and a remote server, a server that goes away mid-run does not stop the
    training: the first call that fails and finds the server gone prints one line, and from then on
    every call is kept in the backlog (`tracking/backlog.py`). The server is asked again every
    `retry_s`; when it answers, or at the next `resume`, the backlog is logged in order.
    """

    def __init__(
        self,
        tracking_uri: str,
        experiment: str,
        artifact_uri: str | None = None,
        backlog: str | os.PathLike | None = None,
        retry_s: float = 60.0,
    ) -> None:
        # mlflow takes 1-3 s to import (python -X importtime -c 'import mlflow.tracking'): it is
        # loaded when a tracker starts, not when a training setup is composed.
        from mlflow.tracking import MlflowClient

        self.tracking_uri = tracking_uri
        self.remote = is_remote(tracking_uri)
        if self.remote:
            bound_http_retries()
            require_reachable(tracking_uri)
        self.client = MlflowClient(tracking_uri=tracking_uri)
        self.backlog = Backlog(backlog) if backlog is not None else None
        self.retry_s = retry_s
        self.offline_since: float | None = None  # monotonic time of the outage
        self.outages: list[dict] = []
        self.replayed = 0
        self._last_step: int | None = None
        self._history: dict[str, list[tuple[int, float]]] = {}
        existing = self._setup_call(lambda: self.client.get_experiment_by_name(experiment))
        if existing is None:
            try:
                self.experiment_id = self.client.create_experiment(
                    experiment, artifact_location=artifact_uri
                )
            except Exception:  # another process created it first
                self.experiment_id = self._setup_call(
                    lambda: self.client.get_experiment_by_name(experiment)
                ).experiment_id
        else:
            self.experiment_id = existing.experiment_id
        self.run_id: str | None = None

    # ------------------------------------------------------------------ set-up calls
    def _setup_call(self, fn):
        """Calls a run cannot go on without: a vanished server is a one-line TrackingError."""
        try:
            return fn()
        except Exception as err:
            if self.remote and (reason := unreachable_reason(self.tracking_uri)) is not None:
                raise TrackingError(
                    f"tracking.uri: the MLflow server at {self.tracking_uri} went away ({reason})"
                ) from err
            raise

    def start(self, run_name: str, tags: Mapping[str, str] | None = None) -> str:
        run = self._setup_call(
            lambda: self.client.create_run(
                self.experiment_id, run_name=run_name, tags=dict(tags or {})
            )
        )
        self.run_id = run.info.run_id
        return self.run_id

    def resume(self, run_id: str) -> str:
        """Continue an earlier run: same id, status back to RUNNING, then log its backlog."""
        run = self._setup_call(lambda: self.client.get_run(run_id))  # raises if the id is unknown
        self.run_id = run.info.run_id
        self._setup_call(lambda: self.client.update_run(self.run_id, status="RUNNING"))
        if self.backlog is not None and len(self.backlog):
            # The earlier session's final status is stale: this session sets its own.
            n = self._setup_call(lambda: self.backlog.drain(self._send_batch, skip_ops=("status",)))
            self.replayed += n
            _notice(
                f"logged {n} tracking entries that the server missed before, "
                f"from {self.backlog.path}"
            )
        return self.run_id

    # ------------------------------------------------------------------ calls that may wait
    def _apply(self, entry: dict) -> None:
        from mlflow.entities import Param  # loaded with MlflowClient (see __init__)

        op = entry["op"]
        if op == "metrics":
            self._log_metric_entries([entry])
        elif op == "params":
            have = self.client.get_run(self.run_id).data.params
            # Params are immutable in MLflow: on resume, only new keys are logged.
            items = [Param(k, v) for k, v in entry["params"].items() if k not in have]
            for i in range(0, len(items), _BATCH):
                self.client.log_batch(self.run_id, params=items[i : i + _BATCH])
        elif op == "artifact":
            if Path(entry["path"]).exists():
                self.client.log_artifact(self.run_id, entry["path"], entry["artifact_path"])
            else:
                _notice(f"artifact {entry['path']} is gone; not logged")
        elif op == "tag":
            self.client.set_tag(self.run_id, entry["key"], entry["value"])
        elif op == "status":
            self.client.set_terminated(self.run_id, status=entry["status"])
        else:  # pragma: no cover - written only by this class
            raise ValueError(f"tracking backlog: unknown op {op!r}")

    def _log_metric_entries(self, entries: list[dict]) -> None:
        from mlflow.entities import Metric  # loaded with MlflowClient (see __init__)

        items = [
            Metric(k, float(v), int(e["timestamp_ms"]), int(e["step"]))
            for e in entries
            for k, v in e["metrics"].items()
        ]
        for i in range(0, len(items), _BATCH):
            self.client.log_batch(self.run_id, metrics=items[i : i + _BATCH])

    def _send_batch(self, entries: list[dict]) -> None:
        """Backlog replay: a run of metrics entries goes in as few requests as fit."""
        if all(e["op"] == "metrics" for e in entries):
            self._log_metric_entries(entries)
        else:
            for entry in entries:
                self._apply(entry)

    def _send(self, entry: dict) -> None:
        """Log now, or keep it for later if the server is away (see the class docstring)."""
        if self.offline_since is not None and not self._back_online():
            self.backlog.append(entry)
            return
        try:
            self._apply(entry)
        except Exception as err:
            reason = unreachable_reason(self.tracking_uri) if self.remote else None
            if reason is None or self.backlog is None:
                raise
            self._go_offline(f"{type(err).__name__}: {reason}")
            self.backlog.append(entry)

    def _go_offline(self, reason: str) -> None:
        self.offline_since = time.monotonic()
        self.outages.append({"after_step": self._last_step, "reason": reason[:300]})
        _notice(
            f"the MLflow server at {self.tracking_uri} is not answering ({reason[:200]})"
            f" after step {self._last_step}; training goes on, and what is not logged is kept in "
            f"{self.backlog.path} and logged when the server answers again or on resume="
        )

    def _back_online(self) -> bool:
        """Ask the server again (at most every retry_s); if it answers, log the backlog."""
        if time.monotonic() - self.offline_since < self.retry_s:
            return False
        if unreachable_reason(self.tracking_uri) is not None:
            self.offline_since = time.monotonic()
            return False
        try:
            n = self.backlog.drain(self._send_batch)
        except Exception:
            self.offline_since = time.monotonic()
            return False
        self.replayed += n
        self.offline_since = None
        _notice(
            f"the MLflow server at {self.tracking_uri} answers again; "
            f"logged the {n} entries it missed"
        )
        return True

    def log_params(self, params: Mapping[str, Any]) -> None:
        self._send({"op": "params", "params": flatten(params)})

    def log_metrics(self, metrics: Mapping[str, float | None], step: int) -> None:
        clean = {
            k: float(v) for k, v in metrics.items() if v is not None and math.isfinite(float(v))
        }
        if not clean:
            return
        self._last_step = int(step)
        for key, history in self._history.items():
            if key in clean:
                history.append((int(step), clean[key]))
        self._send(
            {
                "op": "metrics",
                "step": int(step),
                "timestamp_ms": int(time.time() * 1000),
                "metrics": clean,
            }
        )

    def log_artifact(self, path: str | os.PathLike, artifact_path: str | None = None) -> None:
        self._send(
            {"op": "artifact", "path": str(Path(path).resolve()), "artifact_path": artifact_path}
        )

    def set_tag(self, key: str, value: str) -> None:
        self._send({"op": "tag", "key": key, "value": value})

    def finish(self, status: str = "FINISHED") -> None:
        """status: FINISHED, FAILED or KILLED."""
        if self.run_id is None:
            return
        self._send({"op": "status", "status": status})
        if self.offline_since is not None:
            s = self.backlog.summary()
            _notice(
                f"not logged to {self.tracking_uri}: {s['metric_values']} metric values"
                f" (steps {s['metric_steps']}), {len(s['artifacts'])} artifacts, "
                f"{len(s['tags'])} tags and the status {status}; they are in {self.backlog.path}:"
                f" run parkzero-train resume={self.backlog.path.parent} once the server is back"
            )

    def report(self) -> dict:
        """For summary.json: where it logs, whether it could, and what it has not logged."""
        offline = self.offline_since is not None
        return {
            "uri": self.tracking_uri,
            "online": not offline,
            "outages": list(self.outages),
            "replayed_entries": self.replayed,
            "backlog": str(self.backlog.path) if self.backlog is not None and offline else None,
            "not_logged": self.backlog.summary() if self.backlog is not None and offline else None,
        }

    def metric_history(self, key: str) -> list[tuple[int, float]]:
        """(step, value) of a metric; read from the server once, then kept up to date here (one
        writer per run), so figures can be drawn while the server is away."""
        if key not in self._history:
            if self.offline_since is not None:
                raise TrackingError(f"{self.tracking_uri} is away; no history of {key} kept yet")
            self._history[key] = [
                (m.step, m.value) for m in self.client.get_metric_history(self.run_id, key)
            ]
        return list(self._history[key])
