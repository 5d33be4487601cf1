"""Fig. 5a: MCTS planning-time median with its p10-p90 band against learner step, Hybrid A* as a line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from parkzero.viz.figures import write_figure

KEYS = (
    "eval/mcts_time_median_s",
    "eval/mcts_time_p10_s",
    "eval/mcts_time_p90_s",
    "eval/hybrid_time_median_s",
    "eval/mcts_quality_rate",
)


def plot_fig5a_from_history(history: dict[str, list[tuple[int, float]]], out_png) -> Path | None:
    """history: metric key -> [(step, value)]; None when there is nothing to draw yet."""
    median = sorted(history.get(KEYS[0], []))
    if not median:
        return None
    steps = np.array([s for s, _ in median])
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    lo = dict(history.get(KEYS[1], []))
    hi = dict(history.get(KEYS[2], []))
    if lo and hi:
        ax.fill_between(
            steps,
            [lo.get(s, np.nan) for s in steps],
            [hi.get(s, np.nan) for s in steps],
            color="#d62728",
            alpha=0.18,
            label="MCTS p10-p90",
        )
    ax.plot(
        steps,
        [v for _, v in median],
        color="#d62728",
        marker="o",
        label="MCTS median (to HA* quality)",
    )
    hybrid = sorted(history.get(KEYS[3], []))
    if hybrid:
        ax.axhline(hybrid[-1][1], color="#1f77b4", label="Hybrid A* median")
    ax.set_yscale("log")
    ax.set_xlabel("learner step")
    ax.set_ylabel("planning time s")
    quality = sorted(history.get(KEYS[4], []))
    if quality:
        ax2 = ax.twinx()
        ax2.plot(
            [s for s, _ in quality],
            [v for _, v in quality],
            color="grey",
            ls="--",
            lw=1,
            label="MCTS met quality (rate)",
        )
        ax2.set_ylim(0, 1.05)
        ax2.set_ylabel("rate")
        ax2.legend(loc="upper right", fontsize=8)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Fig. 5a: planning time vs training")
    fig.tight_layout()
    write_figure(fig, out_png, 110)
    return Path(out_png)


def plot_fig5a(tracker, out_png) -> Path | None:
    """Fig. 5a from a tracker's metric history (anything with `metric_history(key)`)."""
    return plot_fig5a_from_history({k: tracker.metric_history(k) for k in KEYS}, out_png)
