"""Benchmark figures: planning times by planner and kind; Fig. 5b across discretisations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from parkzero.viz.figures import draw_scenario, write_figure

PLANNER_COLOURS = {"hybrid_astar": "#1f77b4", "hybrid_astar_tuned": "#2ca02c", "mcts": "#d62728"}


def plot_bench(rows: list[dict], out_png) -> None:
    """Planning time (log) per planner and kind; a second panel per discretisation when several."""
    discs = sorted({r["discretisation"] for r in rows})
    kinds = sorted({r["kind"] for r in rows})
    planners = sorted({r["planner"] for r in rows})
    fig = Figure(figsize=(11, 4.2))
    ax = fig.add_subplot(1, 2, 1)
    width = 0.8 / max(1, len(planners))
    solved_any = False
    for j, planner in enumerate(planners):
        data = []
        for kind in kinds:
            times = [
                r["time_to_quality_s"]
                if planner == "mcts" and r.get("time_to_quality_s") is not None
                else r["planning_time_s"]
                for r in rows
                if r["planner"] == planner
                and r["kind"] == kind
                and r["found"]
                and r["discretisation"] == discs[0]
            ]
            data.append(times or [np.nan])
            solved_any = solved_any or any(t > 0 for t in times)
        positions = np.arange(len(kinds)) + (j - (len(planners) - 1) / 2) * width
        parts = ax.boxplot(
            data,
            positions=positions,
            widths=width * 0.9,
            patch_artist=True,
            showfliers=False,
            manage_ticks=False,
        )
        for box in parts["boxes"]:
            box.set_facecolor(PLANNER_COLOURS.get(planner, "grey"))
            box.set_alpha(0.6)
        ax.plot([], [], color=PLANNER_COLOURS.get(planner, "grey"), lw=6, alpha=0.6, label=planner)
    ax.set_xticks(np.arange(len(kinds)), kinds)
    # A log axis needs a positive value: with nothing solved the panel stays empty, and says so.
    if solved_any:
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no scenario solved", transform=ax.transAxes, ha="center")
    ax.set_ylabel("planning time s (MCTS: to Hybrid A*'s quality)")
    ax.set_title(f"solved scenarios, {discs[0]}")
    ax.legend()
    # Fig. 5b: median planning time and success rate by discretisation.
    ax2 = fig.add_subplot(1, 2, 2)
    ax3 = ax2.twinx()
    for j, planner in enumerate(planners):
        med, succ = [], []
        for d in discs:
            rs = [r for r in rows if r["planner"] == planner and r["discretisation"] == d]
            ok = [r for r in rs if r["found"]]
            t = [
                r["time_to_quality_s"]
                if planner == "mcts" and r.get("time_to_quality_s") is not None
                else r["planning_time_s"]
                for r in ok
            ]
            med.append(np.median(t) if t else np.nan)
            succ.append(len(ok) / len(rs) if rs else np.nan)
        x = np.arange(len(discs)) + (j - (len(planners) - 1) / 2) * width
        ax2.bar(
            x,
            med,
            width=width * 0.9,
            color=PLANNER_COLOURS.get(planner, "grey"),
            alpha=0.7,
            label=f"{planner} median time",
        )
        # At the bars' offsets, so equal success rates of two planners stay two markers.
        ax3.plot(
            x,
            succ,
            marker="o",
            color=PLANNER_COLOURS.get(planner, "grey"),
            label=f"{planner} success",
        )
    ax2.set_xticks(np.arange(len(discs)), discs)
    ax2.set_ylabel("median planning time s (MCTS: to Hybrid A*'s quality)")
    ax3.set_ylabel("success rate")
    ax3.set_ylim(0, 1.05)
    ax2.set_title("by discretisation (Fig. 5b)")
    ax2.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    write_figure(fig, out_png, 110)


def plot_kept(item: dict, out_dir) -> None:
    """Fig. 6 style: one panel per planner for a scenario, path and visited nodes."""
    scenario = item["scenario"]
    results = item["results"]
    fig = Figure(figsize=(6 * len(results), 5))
    for i, ((planner, disc), result) in enumerate(sorted(results.items())):
        ax = fig.add_subplot(1, len(results), i + 1)
        title = (
            f"{planner} {disc}: cost {result.cost.total:.1f}, {result.planning_time_s * 1e3:.0f} ms"
            if result.found
            else f"{planner} {disc}: not found ({result.stop_reason})"
        )
        draw_scenario(
            ax,
            scenario,
            path_poses=result.path if result.found else None,
            visited_poses=result.visited_poses,
            title=title,
        )
    fig.tight_layout()
    write_figure(fig, Path(out_dir) / f"plan-{scenario.name}.png", 90)


__all__ = ["plot_bench", "plot_kept"]
