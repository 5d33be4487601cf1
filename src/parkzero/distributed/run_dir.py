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
    root: Path
    replay: Path = field(init=False)
    checkpoints: Path = field(init=False)

    def __post_init__(self) -> None:
        self.root = Path(self.root).resolve()
        self.replay = self.root / "replay"
        self.checkpoints = self.root / "checkpoints"

    @property
    def run_json(self) -> Path:
        return self.root / "run.json"

    @property
    def references(self) -> Path:
        return self.root / "eval_reference.json"

    @property
    def config_yaml(self) -> Path:
        return self.root / "config.yaml"

    @property
    def eval_history(self) -> Path:
        return self.root / "eval_history.jsonl"

    @property
    def summary_json(self) -> Path:
        return self.root / "summary.json"

    @property
    def figures(self) -> Path:
        return self.root / "figures"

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
        atomic_write_text(self.run_json, json.dumps(info, indent=1) + "\n")

    def read_references(self) -> dict[str, dict]:
        """The cached Hybrid A* rows of the evaluation scenarios, by scenario key."""
        if not self.references.exists():
            return {}
        return json.loads(self.references.read_text())

    def write_references(self, references: dict[str, dict]) -> None:
        atomic_write_text(self.references, json.dumps(references, indent=1) + "\n")

    def append_eval_history(self, step: int, metrics: dict) -> None:
        with open(self.eval_history, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"step": step, **metrics}) + "\n")

    def write_summary(self, summary: dict) -> Path:
        return atomic_write_text(
            self.summary_json, json.dumps(summary, indent=1, default=str) + "\n"
        )


__all__ = ["RunDir"]
