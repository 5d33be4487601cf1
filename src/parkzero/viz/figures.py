"""Scenario and plan figures in the style of the paper's Fig. 6.

Figures are built on `matplotlib.figure.Figure` with an Agg canvas: no pyplot, no global state,
safe in worker processes without a display.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.patches import Polygon as PolygonPatch

from parkzero.atomic import atomic_write
from parkzero.scenario.model import ObstacleKind, Scenario
from parkzero.vehicle import footprint_corners

OBSTACLE_COLOURS = {
    ObstacleKind.VEHICLE: "#d62728",  # red
    ObstacleKind.CURB: "#7b3fa0",  # purple
    ObstacleKind.WALL: "#111111",  # black
    ObstacleKind.PILLAR: "#555555",  # dark grey
    ObstacleKind.GENERIC: "#8c564b",  # brown
}
START_COLOUR = "#1f77b4"  # blue
GOAL_COLOUR = "#e6c300"  # yellow
PATH_COLOUR = "#ff7f0e"  # orange
VISITED_COLOUR = "#98df8a"  # pale green
MAX_VISITED_FOOTPRINTS = 2000
PATH_FOOTPRINTS = 8  # faint footprints drawn along a path


def _subsample(n: int, at_most: int) -> np.ndarray:
    """Evenly spaced indices, deterministic, first and last included when n > at_most."""
    if n <= at_most:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, at_most).round().astype(int))


def _poses(values, name: str) -> np.ndarray:
    poses = np.asarray(values, dtype=float)
    if poses.ndim != 2 or poses.shape[1] not in (3, 4):
        raise ValueError(f"{name} must be [K, 3] or [K, 4] poses, got shape {poses.shape}")
    return poses[:, :3]


def _footprint_patches(ax: Axes, corners: np.ndarray, **style) -> None:
    for c in corners:
        ax.add_patch(PolygonPatch(c, closed=True, **style))


def draw_scenario(
    ax: Axes,
    scenario: Scenario,
    *,
    path_poses=None,
    visited_poses=None,
    title: str | None = None,
    legend: bool = True,
) -> None:
    """Draw obstacles by kind, bounds, start (blue), goal (yellow), visited nodes and a path.

    path_poses: [K, 3] or [K, 4] (x_m, y_m, yaw_rad[, gear]) in driving order.
    visited_poses: [M, 3] nodes a planner expanded; at most MAX_VISITED_FOOTPRINTS are drawn.
    """
    v = scenario.vehicle
    b = scenario.bounds

    # visited nodes first, so everything else is drawn over them
    if visited_poses is not None:
        visited = _poses(visited_poses, "visited_poses")
        keep = visited[_subsample(len(visited), MAX_VISITED_FOOTPRINTS)]
        if len(keep):
            _footprint_patches(
                ax,
                footprint_corners(keep, v),
                facecolor=VISITED_COLOUR,
                edgecolor="none",
                alpha=0.15,
                zorder=1,
            )

    ax.add_patch(
        Rectangle(
            (b.x_min_m, b.y_min_m),
            b.width_m,
            b.height_m,
            fill=False,
            edgecolor="#444444",
            linewidth=1.0,
            linestyle="--",
            zorder=2,
        )
    )
    for o in scenario.obstacles:
        colour = OBSTACLE_COLOURS[o.kind]
        ax.add_patch(
            PolygonPatch(
                o.vertices,
                closed=True,
                facecolor=colour,
                edgecolor=colour,
                alpha=0.85,
                linewidth=0.5,
                zorder=3,
            )
        )

    if path_poses is not None:
        path = _poses(path_poses, "path_poses")
        if len(path):
            some = path[_subsample(len(path), PATH_FOOTPRINTS)]
            _footprint_patches(
                ax,
                footprint_corners(some, v),
                facecolor="none",
                edgecolor=PATH_COLOUR,
                alpha=0.35,
                linewidth=0.8,
                zorder=4,
            )
            ax.plot(path[:, 0], path[:, 1], color=PATH_COLOUR, linewidth=1.8, zorder=6)

    for pose, colour in ((scenario.start, START_COLOUR), (scenario.goal, GOAL_COLOUR)):
        corners = footprint_corners(pose.as_array(), v)
        ax.add_patch(PolygonPatch(corners, closed=True, facecolor=colour, alpha=0.3, zorder=5))
        ax.add_patch(
            PolygonPatch(
                corners, closed=True, fill=False, edgecolor=colour, linewidth=1.5, zorder=5
            )
        )
        # heading tick: rear axle to the front bumper's middle
        nose = v.wheelbase_m + v.front_overhang_m
        x, y, yaw = pose.x_m, pose.y_m, pose.yaw_rad
        ax.plot(
            [x, x + nose * math.cos(yaw)],
            [y, y + nose * math.sin(yaw)],
            color=colour,
            linewidth=1.0,
            zorder=5,
        )

    pad = 0.5
    ax.set_xlim(b.x_min_m - pad, b.x_max_m + pad)
    ax.set_ylim(b.y_min_m - pad, b.y_max_m + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(scenario.name if title is None else title, fontsize=9)
    if legend:
        handles = [
            Patch(facecolor=OBSTACLE_COLOURS[k], label=k.value)
            for k in ObstacleKind
            if any(o.kind == k for o in scenario.obstacles)
        ]
        handles += [
            Patch(facecolor=START_COLOUR, alpha=0.5, label="start"),
            Patch(facecolor=GOAL_COLOUR, alpha=0.5, label="goal"),
        ]
        if path_poses is not None:
            handles.append(Line2D([], [], color=PATH_COLOUR, label="path"))
        if visited_poses is not None:
            handles.append(Patch(facecolor=VISITED_COLOUR, label="visited"))
        ax.legend(handles=handles, loc="upper right", fontsize=6, framealpha=0.8)


def _new_figure(width_in: float, height_in: float) -> Figure:
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def write_figure(fig: Figure, out_png: str | os.PathLike, dpi: int) -> None:
    """Render fig as a PNG at out_png, atomically: readers never see half a PNG."""
    atomic_write(out_png, lambda fh: fig.savefig(fh, format="png", dpi=dpi))


def _panel_size_in(scenario: Scenario, width_in: float) -> tuple[float, float]:
    b = scenario.bounds
    aspect = b.height_m / b.width_m if b.width_m > 0 else 1.0
    return width_in, max(2.0, width_in * aspect + 0.8)


def plot_plan(
    scenario: Scenario,
    out_png: str | os.PathLike,
    *,
    path_poses=None,
    visited_poses=None,
    title: str | None = None,
    dpi: int = 120,
) -> None:
    """One scenario, with an optional path and visited nodes, written to out_png."""
    fig = _new_figure(*_panel_size_in(scenario, 10.0))
    ax = fig.add_subplot(1, 1, 1)
    draw_scenario(ax, scenario, path_poses=path_poses, visited_poses=visited_poses, title=title)
    fig.tight_layout()
    write_figure(fig, out_png, dpi)


def plot_overview(
    scenarios: Sequence[Scenario], out_png: str | os.PathLike, *, columns: int = 5, dpi: int = 90
) -> None:
    """A grid of small panels, one per scenario, titled by name."""
    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError("plot_overview needs at least one scenario")
    if columns < 1:
        raise ValueError(f"columns must be >= 1, got {columns}")
    columns = min(columns, len(scenarios))
    rows = math.ceil(len(scenarios) / columns)
    # 4-inch panels up to 40 m across (the aisle layout), wider for car parks of up to 60 m, so
    # that a parked car stays a few pixels wide.
    span_m = max(max(s.bounds.width_m, s.bounds.height_m) for s in scenarios)
    panel_w = 4.0 * min(1.5, max(1.0, span_m / 40.0))
    # Each grid row as tall as its tallest panel (tall and wide car parks mix), a tall one capped.
    row_of = [scenarios[r * columns : (r + 1) * columns] for r in range(rows)]
    heights = [
        min(1.6 * panel_w, max(_panel_size_in(s, panel_w)[1] for s in row)) for row in row_of
    ]
    fig = _new_figure(columns * panel_w, sum(heights))
    grid = fig.add_gridspec(rows, columns, height_ratios=heights)
    for i, scenario in enumerate(scenarios):
        ax = fig.add_subplot(grid[i // columns, i % columns])
        draw_scenario(ax, scenario, legend=False)
        ax.tick_params(labelsize=6)
        ax.xaxis.label.set_size(7)
        ax.yaxis.label.set_size(7)
    fig.tight_layout()
    write_figure(fig, out_png, dpi)
