"""One MLflow run per training, written only by the driver.

We use `MlflowClient` with an explicit run id and step instead of the fluent API: the fluent API keeps
one active run per process in global state and is not thread-safe (DESIGN.md).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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
    """Creates or resumes one run; logs params, metrics (with step), artifacts; marks the end."""

    def __init__(self, tracking_uri: str, experiment: str, artifact_uri: str | None = None) -> None:
        # mlflow takes 1-3 s to import (python -X importtime -c 'import mlflow.tracking'): it is
        # loaded when a tracker starts, not when a training setup is composed.
        from mlflow.tracking import MlflowClient

        self.tracking_uri = tracking_uri
        self.client = MlflowClient(tracking_uri=tracking_uri)
        existing = self.client.get_experiment_by_name(experiment)
        if existing is None:
            try:
                self.experiment_id = self.client.create_experiment(
                    experiment, artifact_location=artifact_uri
                )
            except Exception:  # another process created it first
                self.experiment_id = self.client.get_experiment_by_name(experiment).experiment_id
        else:
            self.experiment_id = existing.experiment_id
        self.run_id: str | None = None

    def start(self, run_name: str, tags: Mapping[str, str] | None = None) -> str:
        run = self.client.create_run(self.experiment_id, run_name=run_name, tags=dict(tags or {}))
        self.run_id = run.info.run_id
        return self.run_id

    def resume(self, run_id: str) -> str:
        """Continue an earlier run: same id, status back to RUNNING."""
        run = self.client.get_run(run_id)  # raises if the id is unknown to this store
        self.run_id = run.info.run_id
        self.client.update_run(self.run_id, status="RUNNING")
        return self.run_id

    def log_params(self, params: Mapping[str, Any]) -> None:
        from mlflow.entities import Param  # loaded with MlflowClient (see __init__)

        flat = flatten(params)
        have = self.client.get_run(self.run_id).data.params
        # Params are immutable in MLflow: on resume, only new keys are logged.
        items = [Param(k, v) for k, v in flat.items() if k not in have]
        for i in range(0, len(items), _BATCH):
            self.client.log_batch(self.run_id, params=items[i : i + _BATCH])

    def log_metrics(self, metrics: Mapping[str, float | None], step: int) -> None:
        from mlflow.entities import Metric  # loaded with MlflowClient (see __init__)

        now = int(time.time() * 1000)
        items = [
            Metric(k, float(v), now, int(step))
            for k, v in metrics.items()
            if v is not None and math.isfinite(float(v))
        ]
        for i in range(0, len(items), _BATCH):
            self.client.log_batch(self.run_id, metrics=items[i : i + _BATCH])

    def log_artifact(self, path: str | os.PathLike, artifact_path: str | None = None) -> None:
        self.client.log_artifact(self.run_id, str(path), artifact_path)

    def set_tag(self, key: str, value: str) -> None:
        self.client.set_tag(self.run_id, key, value)

    def finish(self, status: str = "FINISHED") -> None:
        """status: FINISHED, FAILED or KILLED."""
        if self.run_id is not None:
            self.client.set_terminated(self.run_id, status=status)

    def metric_history(self, key: str) -> list[tuple[int, float]]:
        return [(m.step, m.value) for m in self.client.get_metric_history(self.run_id, key)]
