"""Fig. 5a from a training run's MLflow history.

.venv/bin/python scripts/plot_fig5a.py runs/RUN_DIR [--out fig5a.png]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from parkzero.tracking import Tracker
from parkzero.viz.training_figures import plot_fig5a


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    info = json.loads((args.run_dir / "run.json").read_text())
    tracker = Tracker(info["mlflow_tracking_uri"], info.get("mlflow_experiment", "parkzero"))
    tracker.run_id = info["mlflow_run_id"]
    out = args.out or args.run_dir / "figures" / "fig5a.png"
    written = plot_fig5a(tracker, out)
    print(written or "no evaluation metrics in this run yet")


if __name__ == "__main__":
    main()
