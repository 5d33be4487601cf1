"""Matplotlib figures of scenarios and plans (nothing in planning imports this package)."""

from parkzero.viz.figures import (
    OBSTACLE_COLOURS,
    _write_figure_atomic,
    draw_scenario,
    plot_overview,
    plot_plan,
)

__all__ = [
    "OBSTACLE_COLOURS",
    "_write_figure_atomic",
    "draw_scenario",
    "plot_overview",
    "plot_plan",
]
