"""The in-training evaluation: MCTS with the current weights against Hybrid A* on a fixed
validation subset, by the benchmark's protocol, and the Fig. 5a numbers.

Hybrid A*'s rows do not change during a run, so they are computed once and cached in the run
directory; each evaluation runs MCTS only. The calls run on the self-play workers (the driver
maps them); this module builds them and turns their rows into metrics, history and figures.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from parkzero.distributed.run_dir import RunDir
from parkzero.distributed.settings import EvalConfig
from parkzero.distributed.tasks import TaskContext
from parkzero.scenario.generator import generate_spec
from parkzero.scenario.sets import ScenarioSpec
from parkzero.tracking import Tracker
from parkzero.viz import plot_plan
from parkzero.viz.training_figures import plot_fig5a

log = logging.getLogger("parkzero.train")

Call = tuple[str, tuple]  # a worker method and its arguments
RunCalls = Callable[[list[Call]], list]  # runs calls on the workers, results in call order


def eval_metrics(refs: dict[str, dict], rows: list[dict], time_limit_s: float) -> dict[str, float]:
    """Fig. 5a numbers. A scenario where MCTS never met the quality counts at its time limit (a
    censored time), so the median cannot look better by dropping failures."""
    times, ratios, cost_ratios, ha_times = [], [], [], []
    met = 0
    for row in rows:
        ref = refs[row["key"]]
        t = (
            row["time_to_quality_s"]
            if row["time_to_quality_s"] is not None
            else (row["planning_time_s"] if (row["found"] and not ref["found"]) else time_limit_s)
        )
        times.append(t)
        if ref["found"]:
            ha_times.append(ref["planning_time_s"])
            ratios.append(t / ref["planning_time_s"])
            if row["found"] and row["cost"] is not None:
                cost_ratios.append(row["cost"] / ref["cost"])
        met += row["time_to_quality_s"] is not None
    out = {
        "eval/mcts_time_median_s": float(np.median(times)),
        "eval/mcts_time_p10_s": float(np.percentile(times, 10)),
        "eval/mcts_time_p90_s": float(np.percentile(times, 90)),
        "eval/mcts_success_rate": float(np.mean([r["found"] for r in rows])),
        "eval/mcts_quality_rate": met / len(rows),
        "eval/hybrid_time_median_s": float(np.median(ha_times)) if ha_times else None,
        "eval/hybrid_success_rate": float(np.mean([refs[r["key"]]["found"] for r in rows])),
        "eval/time_ratio_median": float(np.median(ratios)) if ratios else None,
        "eval/cost_ratio_mean": float(np.mean(cost_ratios)) if cost_ratios else None,
    }
    if ha_times:
        out["eval/ratio_of_medians"] = (
            out["eval/mcts_time_median_s"] / out["eval/hybrid_time_median_s"]
        )
    return out


class TrainingEvaluation:
    """One run's evaluation: its scenarios, the cached references, each round's calls and what
    its rows become."""

    def __init__(self, cfg: EvalConfig, ctx: TaskContext, dirs: RunDir, tracker: Tracker) -> None:
        self.cfg, self.ctx, self.dirs, self.tracker = cfg, ctx, dirs, tracker
        self.specs: list[ScenarioSpec] = cfg.scenarios.specs()
        self.references: dict[str, dict] = {}

    def load_references(self, run: RunCalls, on_compute: Callable[[], None] = lambda: None) -> int:
        """Read the cached Hybrid A* rows; compute and cache the missing ones (calling on_compute
        first); how many were missing."""
        self.references = self.dirs.read_references()
        missing = [s for s in self.specs if s.key not in self.references]
        if missing:
            on_compute()
            for row in run([("reference", (s,)) for s in missing]):
                self.references[row["key"]] = row
            self.dirs.write_references(self.references)
        return len(missing)

    def calls(self, version: int, weights_box: list) -> list[Call]:
        """MCTS with weights `version` on every scenario, paths kept for the first few plots."""
        return [
            (
                "evaluate",
                (
                    version,
                    weights_box,
                    s,
                    self.references[s.key],
                    self.cfg.epsilon,
                    i < self.cfg.plots,
                ),
            )
            for i, s in enumerate(self.specs)
        ]

    def metrics(self, rows: list[dict]) -> dict[str, float]:
        return eval_metrics(self.references, rows, self.cfg.mcts_time_limit_s)

    def record(self, step: int, metrics: dict, rows: list[dict]) -> None:
        """The history line and the figures of an evaluation whose metrics are logged."""
        self.dirs.append_eval_history(step, metrics)
        self._log_figures(rows, step)

    def _log_figures(self, rows: list[dict], step: int) -> None:
        figures = self.dirs.figures
        try:
            fig5a = plot_fig5a(self.tracker, figures / "fig5a.png")
            if fig5a is not None:
                self.tracker.log_artifact(fig5a, "figures")
            for spec, row in zip(self.specs, rows, strict=True):
                if "path" not in row:
                    continue
                scenario = generate_spec(spec, self.ctx.generator)
                out = figures / f"plan-{spec.key}-step{step:07d}.png"
                plot_plan(
                    scenario,
                    out,
                    path_poses=np.array(row["path"]),
                    visited_poses=np.array(row["visited"]).reshape(-1, 3),
                    title=f"{scenario.name} step {step}: cost {row['cost']:.1f}, "
                    f"{row['planning_time_s'] * 1e3:.0f} ms",
                )
                self.tracker.log_artifact(out, f"figures/step{step:07d}")
        except Exception as err:  # figures are a convenience; never let them stop training
            log.warning("could not draw evaluation figures: %s", err)


__all__ = ["TrainingEvaluation", "eval_metrics"]
