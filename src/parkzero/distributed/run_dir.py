"""The run directory: where every file of a run lives, and the bookkeeping files the driver keeps
there (run.json, config.yaml, eval_reference.json, eval_history.jsonl, summary.json).

Everything a run needs to continue is here, so `resume=RUN_DIR` picks it up after any crash.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from parkzero.atomic import atomic_write_text
from parkzero.errors import ConfigError

RUN_FORMAT = "parkzero.run/1"


@dataclass
class RunDir:
    """The paths of one run directory, fixed by its root."""

    root: Path
    replay: Path = field(init=False)  # the replay shards (learning/replay.py)
    checkpoints: Path = field(init=False)
    run_json: Path = field(init=False)  # which MLflow run this is
    config_yaml: Path = field(init=False)  # the composed config
    references: Path = field(init=False)  # eval_reference.json: the baselines' rows, cached
    eval_history: Path = field(init=False)
    summary_json: Path = field(init=False)
    figures: Path = field(init=False)

    def __post_init__(self) -> None:
        root = self.root = Path(self.root).resolve()
        self.replay = root / "replay"
        self.checkpoints = root / "checkpoints"
        self.run_json = root / "run.json"
        self.config_yaml = root / "config.yaml"
        self.references = root / "eval_reference.json"
        self.eval_history = root / "eval_history.jsonl"
        self.summary_json = root / "summary.json"
        self.figures = root / "figures"

    def read_run_json(self) -> dict:
        try:
            return json.loads(self.run_json.read_text())
        except FileNotFoundError:
            raise ConfigError(
                f"resume: {self.root} has no run.json; is it a parkzero run directory?"
            ) from None

    def write_run_files(
        self, composed: dict, tracking_uri: str, experiment: str, run_id: str
    ) -> None:
        """config.yaml (the composed config) and run.json (where its MLflow run is)."""
        atomic_write_text(self.config_yaml, yaml.safe_dump(composed, sort_keys=False))
        info = {
            "format": RUN_FORMAT,
            "run_dir": str(self.root),
            "mlflow_tracking_uri": tracking_uri,
            "mlflow_experiment": experiment,
            "mlflow_run_id": run_id,
            "hydra_config": str(self.config_yaml),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
        _write_json(self.run_json, info)

    def read_references(self) -> dict[str, dict]:
        """The cached Hybrid A* rows of the evaluation scenarios, by scenario key."""
        if not self.references.exists():
            return {}
        return json.loads(self.references.read_text())

    def write_references(self, references: dict[str, dict]) -> None:
        _write_json(self.references, references)

    def append_eval_history(self, step: int, metrics: dict) -> None:
        with open(self.eval_history, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"step": step, **metrics}) + "\n")

    def write_summary(self, summary: dict) -> Path:
        # The summary is for people: a value JSON has no type for is written as its str().
        return _write_json(self.summary_json, summary, default=str)


def _write_json(path: Path, doc: dict, default=None) -> Path:
    """Indented JSON, written atomically (json.dumps's default for values it has no type for)."""
    return atomic_write_text(path, json.dumps(doc, indent=1, default=default) + "\n")


__all__ = ["RunDir"]
