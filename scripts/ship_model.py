"""Ship a trained run's model as the package default: TorchScript model, its config, and the MLflow
run summary (run id, final metrics, evaluation history).

    .venv/bin/python scripts/ship_model.py runs/RUN_DIR [--model model.pt]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from parkzero.composition.evaluator import DEFAULT_MODEL
from parkzero.learning.checkpoint import load_evaluator
from parkzero.tracking import Tracker


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--model", default="model.pt", help="file in run_dir: model.pt or best.pt")
    args = parser.parse_args()
    src = args.run_dir / args.model
    load_evaluator(src)  # refuse to ship something that does not load
    info = json.loads((args.run_dir / "run.json").read_text())
    tracker = Tracker(info["mlflow_tracking_uri"], info.get("mlflow_experiment", "parkzero"))
    run = tracker.client.get_run(info["mlflow_run_id"])
    history = [
        json.loads(line) for line in (args.run_dir / "eval_history.jsonl").read_text().splitlines()
    ]
    summary = {
        "mlflow_run_id": run.info.run_id,
        "mlflow_status": run.info.status,
        "run_dir": str(args.run_dir),
        "model_file": args.model,
        "final_metrics": dict(sorted(run.data.metrics.items())),
        "evaluation_history": history,
        "summary": json.loads((args.run_dir / "summary.json").read_text()),
    }
    # The shipped files name the run's places relative to the working directory (the checkout):
    # the absolute paths of the machine that trained it mean nothing in a clone.
    here = f"{Path.cwd().resolve()}/"
    DEFAULT_MODEL.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src, DEFAULT_MODEL)
    config = (args.run_dir / "config.yaml").read_text()
    DEFAULT_MODEL.with_suffix(".config.yaml").write_text(config.replace(here, ""))
    DEFAULT_MODEL.with_suffix(".run.json").write_text(
        json.dumps(summary, indent=1, default=str).replace(here, "") + "\n"
    )
    print(f"shipped {src} -> {DEFAULT_MODEL} ({DEFAULT_MODEL.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
