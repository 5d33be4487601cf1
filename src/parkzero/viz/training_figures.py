"""Fig. 5a: MCTS planning time against learner step, one panel per evaluation group (each layout
and the hard tier): the censored median (a miss counts at the time limit) with its p10-p90 band,
the baselines' censored medians as lines, and below it the success and quality rates."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from parkzero.viz.figures import write_figure

BASELINES = ("hybrid_astar", "hybrid_astar_tuned")
GROUP_TITLES = {"all": "all", "aisle": "aisle", "lot": "lot", "hard": "hard tier"}
MCTS_KEYS = (
    "mcts_censored_median_s",
    "mcts_censored_p10_s",
    "mcts_censored_p90_s",
    "mcts_success_rate",
    "mcts_quality_rate",
)


def metric_keys(groups) -> list[str]:
    """Every history key the figure reads for these groups."""
    names = [*MCTS_KEYS, *(f"{b}_censored_median_s" for b in BASELINES)]
    return [f"eval/{g}/{n}" for g in groups for n in names]


def _series(history: dict, group: str, name: str) -> dict[int, float]:
    return dict(sorted(history.get(f"eval/{group}/{name}") or []))


def plot_fig5a_from_history(
    history: dict[str, list[tuple[int, float]]], out_png, groups=("aisle", "lot", "hard")
) -> Path | None:
    """history: metric key -> [(step, value)]. One column per group with data (`all` where no
    group has any); None when there is nothing to draw."""
    shown = [g for g in groups if _series(history, g, MCTS_KEYS[0])]
    if not shown:
        shown = ["all"] if _series(history, "all", MCTS_KEYS[0]) else []
    if not shown:
        return None
    fig = Figure(figsize=(4.2 * len(shown), 5.6))
    axes = fig.subplots(2, len(shown), squeeze=False, sharex="col", height_ratios=(2.2, 1))
    for col, group in enumerate(shown):
        ax, ax_rate = axes[0][col], axes[1][col]
        median = _series(history, group, "mcts_censored_median_s")
        steps = np.array(list(median))
        lo = _series(history, group, "mcts_censored_p10_s")
        hi = _series(history, group, "mcts_censored_p90_s")
        if lo and hi:
            ax.fill_between(
                steps,
                [lo.get(s, np.nan) for s in steps],
                [hi.get(s, np.nan) for s in steps],
                color="#d62728",
                alpha=0.15,
                label="MCTS p10-p90",
            )
            ax.plot(steps, [hi.get(s, np.nan) for s in steps], color="#d62728", lw=0.8, ls=":")
        ax.plot(
            steps, list(median.values()), color="#d62728", marker="o", ms=3, label="MCTS median"
        )
        for base, colour in zip(BASELINES, ("#1f77b4", "#2ca02c"), strict=True):
            line = _series(history, group, f"{base}_censored_median_s")
            if line:
                label = "Hybrid A* (paper)" if base == "hybrid_astar" else "Hybrid A* tuned"
                ax.axhline(list(line.values())[-1], color=colour, lw=1.2, label=f"{label} median")
        ax.set_yscale("log")
        ax.set_title(GROUP_TITLES.get(group, group))
        ax.set_ylabel("censored time s (miss = limit)")
        ax.legend(loc="upper right", fontsize=7)
        for name, style, label in (
            ("mcts_success_rate", "-", "success"),
            ("mcts_quality_rate", "--", "met quality"),
        ):
            rate = _series(history, group, name)
            if rate:
                ax_rate.plot(list(rate), list(rate.values()), color="grey", ls=style, label=label)
        ax_rate.set_ylim(0, 1.05)
        ax_rate.set_xlabel("learner step")
        ax_rate.set_ylabel("rate")
        ax_rate.legend(loc="lower right", fontsize=7)
    fig.suptitle("Fig. 5a: MCTS planning time (to the baselines' quality) vs training")
    fig.tight_layout()
    write_figure(fig, out_png, 110)
    return Path(out_png)


def plot_fig5a(tracker, out_png, groups=("aisle", "lot", "hard")) -> Path | None:
    """Fig. 5a from a tracker's metric history (anything with `metric_history(key)`)."""
    history = {k: tracker.metric_history(k) for k in metric_keys([*groups, "all"])}
    return plot_fig5a_from_history(history, out_png, groups)
