"""The in-training evaluation: MCTS with the weights of one learner step against the Hybrid A*
baselines on fixed scenarios of the test split (best.pt is chosen by them; the benchmark reports
the val split), by the benchmark's protocol, and the Fig. 5a numbers.

The baselines' rows do not change during a run, so they are computed once (with the evaluation's
one time limit, MCTS's too) and cached in the run directory; each evaluation runs MCTS only, to
the quality of the best path the baselines found (`protocol.best_reference`), every call from
cold caches (`tasks.evaluate`). An evaluation is an `EvaluationRound`: the weights and learner
step it was submitted with, its calls, and the rows back so far. The driver runs its calls on the
self-play workers beside self-play and collects them as they finish; this module builds the
calls and turns the rows into metrics (overall, per layout and for the hard tier), history, the
best-model choice and figures.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from parkzero.composition import statistics
from parkzero.composition.protocol import best_reference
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

# The hard tier: every lot scene plus aisle complex and extreme (statistics.in_hard_tier).
HARD = "hard"
# Fig. 5a's panels: each layout and the hard tier (groups without scenarios are left out).
FIG5A_GROUPS = ("aisle", "lot", HARD)


def _numpy_default(value):
    """json.dumps's fallback for numpy scalars and arrays (a planner's numbers may be either)."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def plain_row(row: Mapping) -> dict:
    """A row as plain JSON data: what a weights_only checkpoint load and a JSON line take."""
    return json.loads(json.dumps(row, default=_numpy_default))


def eval_groups(rows: list[dict]) -> dict[str, list[dict]]:
    """The rows of each group metrics are logged for: all, each layout, the hard tier (the
    benchmark's groups of every level, under the names the metrics use)."""
    names = {statistics.HARD_TIER: HARD, statistics.ALL: "all"}
    return {
        names.get(layout, layout): rs
        for (layout, level), rs in statistics.groups(rows).items()
        if level == statistics.ALL
    }


def group_metrics(
    rows: list[dict], refs: Mapping[str, Mapping[str, dict]]
) -> dict[str, float | None]:
    """One group's numbers (composition.statistics). Times are censored (`censored_time_s`: a
    miss counts at its time limit), so a median cannot look better by dropping failures."""
    mcts = statistics.planner_stats(rows)
    quality = statistics.quality_stats(rows)
    out: dict[str, float | None] = {
        "scenarios": float(len(rows)),
        "mcts_success_rate": mcts["success_rate"],
        "mcts_quality_rate": quality["quality_rate"],
        "mcts_censored_median_s": mcts["censored_median_s"],
        "mcts_censored_geomean_s": mcts["censored_geomean_s"],
        "mcts_censored_p10_s": mcts["censored_p10_s"],
        "mcts_censored_p90_s": mcts["censored_p90_s"],
        "mcts_iterations_to_quality_median": quality["median_iterations_to_quality"],
    }
    cost_ratios = []
    for r in rows:
        best = best_reference(list(refs[r["key"]].values()))
        if best is not None and r["found"] and r["cost"] is not None:
            cost_ratios.append(r["cost"] / float(best["cost"]))
    out["cost_ratio_mean"] = float(np.mean(cost_ratios)) if cost_ratios else None
    baselines = sorted({name for r in rows for name in refs[r["key"]]})
    for name in baselines:
        base = statistics.planner_stats(
            [refs[r["key"]][name] for r in rows if name in refs[r["key"]]]
        )
        out[f"{name}_success_rate"] = base["success_rate"]
        out[f"{name}_censored_median_s"] = base["censored_median_s"]
        out[f"ratio_vs_{name}"] = statistics.ratio(
            mcts["censored_median_s"], base["censored_median_s"]
        )
    return out


def eval_metrics(refs: Mapping[str, Mapping[str, dict]], rows: list[dict]) -> dict[str, float]:
    """`eval/{group}/{name}` for every group with scenarios (eval_groups), None values left out."""
    out = {}
    for group, rs in eval_groups(rows).items():
        for name, value in group_metrics(rs, refs).items():
            if value is not None:
                out[f"eval/{group}/{name}"] = value
    return out


def best_key(metrics: Mapping[str, float], group: str) -> tuple[str, float, float]:
    """What best.pt is chosen by: (the group used, the geometric mean of its censored MCTS
    times, minus its success rate), lower is better; a group without scenarios falls back to
    all. The geometric mean, not the median: over 60 scenes a median moves with a few of them
    and ignores the misses past it (a run's best median came from a model that missed more)."""
    used = group if f"eval/{group}/mcts_censored_geomean_s" in metrics else "all"
    return (
        used,
        float(metrics[f"eval/{used}/mcts_censored_geomean_s"]),
        -float(metrics[f"eval/{used}/mcts_success_rate"]),
    )


@dataclass
class EvaluationRound:
    """One evaluation: MCTS with the weights of learner step `step` on every scenario. Its calls
    go out as workers come free and come back in any order; a call whose worker died goes out
    again. Resumable: its weights and the rows back so far are plain data (`state`)."""

    step: int
    weights: dict  # the model's state dict at submission (CPU tensors)
    num_calls: int
    rows: dict[int, dict] = field(default_factory=dict)
    queue: list[int] = field(default_factory=list)  # call indices to send
    in_flight: set[int] = field(default_factory=set)
    resubmitted: int = 0
    started_s: float = 0.0  # the driver's clock at submission (this session)
    final: bool = False  # the run's last evaluation: every worker takes its calls

    def __post_init__(self) -> None:
        if not self.queue and not self.in_flight:
            self.queue = [i for i in range(self.num_calls) if i not in self.rows]

    def next_call(self) -> int | None:
        if not self.queue:
            return None
        i = self.queue.pop(0)
        self.in_flight.add(i)
        return i

    def done(self, i: int, row: dict) -> None:
        self.in_flight.discard(i)
        self.rows[i] = row

    def retry(self, i: int) -> None:
        """The worker died mid-call: send it again, first."""
        self.in_flight.discard(i)
        self.queue.insert(0, i)
        self.resubmitted += 1

    @property
    def complete(self) -> bool:
        return len(self.rows) == self.num_calls

    def ordered_rows(self) -> list[dict]:
        return [self.rows[i] for i in range(self.num_calls)]

    def state(self) -> dict:
        """For the checkpoint meta (torch.load(weights_only=True) reads tensors and plain data)."""
        return {
            "step": self.step,
            "weights": self.weights,
            "num_calls": self.num_calls,
            # JSON-plain: a row's numbers may be numpy scalars, which weights_only loads refuse
            "rows": {str(i): plain_row(r) for i, r in self.rows.items()},
            "final": self.final,
        }

    @staticmethod
    def from_state(state: Mapping) -> EvaluationRound:
        return EvaluationRound(
            int(state["step"]),
            dict(state["weights"]),
            int(state["num_calls"]),
            rows={int(i): dict(r) for i, r in state.get("rows", {}).items()},
            final=bool(state.get("final", False)),
        )


def _as_baseline_rows(doc: dict) -> dict[str, dict[str, dict]]:
    """The cache as {scenario key: {baseline: row}}; a cache of one row per key (one baseline,
    before there were several) is read as that row's planner's."""
    out = {}
    for key, value in doc.items():
        if isinstance(value, dict) and "planner" in value and "key" in value:
            out[key] = {value["planner"]: value}
        else:
            out[key] = dict(value)
    return out


class TrainingEvaluation:
    """One run's evaluation: its scenarios, the cached references, each round's calls and what
    its rows become."""

    def __init__(self, cfg: EvalConfig, ctx: TaskContext, dirs: RunDir, tracker: Tracker) -> None:
        self.cfg, self.ctx, self.dirs, self.tracker = cfg, ctx, dirs, tracker
        self.specs: list[ScenarioSpec] = cfg.scenarios.specs()
        self.references: dict[str, dict[str, dict]] = {}

    def load_references(self, run: RunCalls, on_compute: Callable[[], None] = lambda: None) -> int:
        """Read the cached baseline rows; compute and cache the missing ones (calling on_compute
        first); how many were missing.

        A cached row counts only for a scenario of this evaluation (its key names the split and
        index) planned with this evaluation's time limit: a run directory from before (val
        scenarios, the baselines at another limit) gets its references planned again."""
        keys = {s.key for s in self.specs}
        self.references = {
            key: {
                name: row
                for name, row in rows.items()
                if row.get("time_limit_s") == self.cfg.time_limit_s
            }
            for key, rows in _as_baseline_rows(self.dirs.read_references()).items()
            if key in keys
        }
        missing = [
            (s, name)
            for s in self.specs
            for name in self.cfg.baselines
            if name not in self.references.get(s.key, {})
        ]
        if missing:
            on_compute()
            for row in run([("reference", (s, name)) for s, name in missing]):
                self.references.setdefault(row["key"], {})[row["planner"]] = row
            self.dirs.write_references(self.references)
        return len(missing)

    def reference(self, spec: ScenarioSpec) -> Mapping | None:
        """The row whose path sets MCTS's target: the best of this run's baselines."""
        rows = self.references.get(spec.key, {})
        return best_reference([rows[name] for name in self.cfg.baselines if name in rows])

    def call(self, i: int, version: int, weights_box: list) -> Call:
        """MCTS with weights `version` on scenario i, its path kept for the first few plots."""
        spec = self.specs[i]
        ref = self.reference(spec)
        return (
            "evaluate",
            (version, weights_box, spec, ref, self.cfg.epsilon, i < self.cfg.plots),
        )

    def new_round(self, step: int, weights: dict, now_s: float, final: bool = False):
        return EvaluationRound(step, weights, len(self.specs), started_s=now_s, final=final)

    def metrics(self, rows: list[dict]) -> dict[str, float]:
        refs = {
            s.key: {n: self.references[s.key][n] for n in self.cfg.baselines} for s in self.specs
        }
        return eval_metrics(refs, rows)

    def record(self, step: int, metrics: dict, rows: list[dict], facts: dict) -> None:
        """The history line (metrics and facts: when it finished, its wall time), the rows (one
        JSON line each, without paths) and the figures of an evaluation whose metrics are
        logged."""
        self.dirs.append_eval_history(step, {**facts, **metrics})
        lean = [{k: v for k, v in r.items() if k not in ("path", "visited")} for r in rows]
        with open(self.dirs.root / "eval_rows.jsonl", "a", encoding="utf-8") as fh:
            for r in lean:
                fh.write(json.dumps(plain_row({"step": step, **r})) + "\n")
        self._log_figures(rows, step)

    def _log_figures(self, rows: list[dict], step: int) -> None:
        figures = self.dirs.figures
        try:
            fig5a = plot_fig5a(self.tracker, figures / "fig5a.png", FIG5A_GROUPS)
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


__all__ = [
    "FIG5A_GROUPS",
    "HARD",
    "EvaluationRound",
    "TrainingEvaluation",
    "best_key",
    "eval_groups",
    "eval_metrics",
    "group_metrics",
]
