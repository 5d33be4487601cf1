"""Matplotlib figures of scenarios and plans (nothing in planning imports this package)."""

from parkzero.viz.figures import (
    OBSTACLE_COLOURS,
    draw_scenario,
    plot_overview,
    plot_plan,
    write_figure,
)

__all__ = [
    "OBSTACLE_COLOURS",
    "write_figure",
    "draw_scenario",
    "plot_overview",
    "plot_plan",
]
