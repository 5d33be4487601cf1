"""Fig. 5a per layout and for the hard tier, redrawn from a training run's MLflow history (or, with
--from-history, or when the tracking store is not reachable, from the run's eval_history.jsonl).

.venv/bin/python scripts/plot_fig5a.py runs/RUN_DIR [--out fig5a.png] [--from-history]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from parkzero.viz.training_figures import metric_keys, plot_fig5a_from_history

GROUPS = ("aisle", "lot", "hard")


def history_from_jsonl(path: Path) -> dict[str, list[tuple[int, float]]]:
    """eval_history.jsonl as metric key -> [(step, value)], as the MLflow history reads."""
    out: dict[str, list[tuple[int, float]]] = {}
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        doc = json.loads(line)
        for key, value in doc.items():
            if key.startswith("eval/") and isinstance(value, (int, float)):
                out.setdefault(key, []).append((int(doc["step"]), float(value)))
    return out


def history_from_mlflow(run_dir: Path) -> dict[str, list[tuple[int, float]]]:
    from parkzero.tracking import Tracker

    info = json.loads((run_dir / "run.json").read_text())
    tracker = Tracker(info["mlflow_tracking_uri"], info.get("mlflow_experiment", "parkzero"))
    tracker.run_id = info["mlflow_run_id"]
    return {k: tracker.metric_history(k) for k in metric_keys([*GROUPS, "all"])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--from-history", action="store_true", help="read eval_history.jsonl")
    args = parser.parse_args()
    history = None
    if not args.from_history:
        try:
            history = history_from_mlflow(args.run_dir)
        except Exception as err:  # a server that is away: the run directory has the numbers
            print(
                f"MLflow history not readable ({type(err).__name__}: {err}); using eval_history.jsonl"
            )
    if history is None:
        history = history_from_jsonl(args.run_dir / "eval_history.jsonl")
    out = args.out or args.run_dir / "figures" / "fig5a.png"
    written = plot_fig5a_from_history(history, out, GROUPS)
    print(written or "no evaluation metrics in this run yet")


if __name__ == "__main__":
    main()
