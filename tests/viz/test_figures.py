"""Figures: PNGs are written whole, are real PNGs of the expected size, and never use pyplot."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from parkzero.scenario.generator import GeneratorConfig, generate
from parkzero.viz import draw_scenario, plot_overview, plot_plan, write_figure
from parkzero.viz.bench_figures import plot_bench

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
CONFIG = GeneratorConfig(size_per_cell=20, seed=3)


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def _no_temp_files(folder: Path) -> bool:
    return not [p for p in folder.iterdir() if p.name.startswith(".tmp-")]


@pytest.fixture(scope="module")
def scenario():
    return generate("perpendicular", "complex", "train", 0, CONFIG)


def test_plot_plan_writes_a_png_of_the_figure_size(tmp_path: Path, scenario) -> None:
    out = tmp_path / "sub" / "plan.png"
    path = np.column_stack(
        [
            np.linspace(scenario.start.x_m, scenario.goal.x_m, 30),
            np.linspace(scenario.start.y_m, scenario.goal.y_m, 30),
            np.linspace(scenario.start.yaw_rad, scenario.goal.yaw_rad, 30),
            np.ones(30),
        ]
    )
    rng = np.random.default_rng(0)
    visited = np.column_stack(
        [rng.uniform(-5, 5, 5000), rng.uniform(0, 4, 5000), rng.uniform(-3, 3, 5000)]
    )
    plot_plan(scenario, out, path_poses=path, visited_poses=visited, title="a plan", dpi=50)
    width, height = _png_size(out)
    assert width == 500  # 10 inches at 50 dpi
    b = scenario.bounds
    # the panel follows the scene's aspect ratio: wider than tall for an aisle scene
    assert 100 < height < width
    assert height == pytest.approx(50 * (10 * b.height_m / b.width_m + 0.8), abs=2)
    assert out.stat().st_size > 5_000
    assert _no_temp_files(out.parent)


def test_plot_plan_without_path(tmp_path: Path, scenario) -> None:
    out = tmp_path / "bare.png"
    plot_plan(scenario, out, dpi=40)
    assert _png_size(out)[0] == 400


def test_plot_plan_overwrites_atomically(tmp_path: Path, scenario) -> None:
    out = tmp_path / "plan.png"
    out.write_bytes(b"old")
    plot_plan(scenario, out, dpi=30)
    assert out.read_bytes()[:8] == PNG_SIGNATURE
    assert _no_temp_files(tmp_path)


def test_overview_grid_size(tmp_path: Path) -> None:
    scenarios = [
        generate(kind, level, "val", 0, CONFIG)
        for kind in ("parallel", "diagonal")
        for level in ("normal", "complex", "extreme")
    ]
    out = tmp_path / "overview.png"
    plot_overview(scenarios, out, columns=4, dpi=30)
    width, height = _png_size(out)
    assert width == 4 * 4 * 30  # 4 columns of 4-inch panels
    assert height > 2 * 2 * 30  # two rows
    assert _no_temp_files(tmp_path)


def test_overview_panels_grow_with_car_parks_and_rows_fit_their_panels(tmp_path: Path) -> None:
    scenarios = [
        generate(kind, "normal", "val", i, CONFIG, layout="lot")
        for kind in ("parallel", "perpendicular", "diagonal")
        for i in range(2)
    ]
    span = max(max(s.bounds.width_m, s.bounds.height_m) for s in scenarios)
    assert span > 40.0  # car parks are larger than the aisle layout's scenes
    out = tmp_path / "lots.png"
    plot_overview(scenarios, out, columns=3, dpi=20)
    width, height = _png_size(out)
    panel_in = 4.0 * min(1.5, span / 40.0)
    assert abs(width - 3 * panel_in * 20) <= 1
    # each row is as tall as its own tallest panel (capped at 1.6 panel widths), not the tallest
    # panel of the whole grid
    rows = [scenarios[:3], scenarios[3:]]
    expected = sum(
        min(
            1.6 * panel_in,
            max(max(2.0, panel_in * s.bounds.height_m / s.bounds.width_m + 0.8) for s in r),
        )
        for r in rows
    )
    assert abs(height - expected * 20) <= 2


def test_overview_rejects_nothing_to_draw(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="at least one"):
        plot_overview([], tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_draw_scenario_draws_every_obstacle_and_the_path(scenario) -> None:
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    path = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.1], [2.0, 1.0, 0.2]])
    draw_scenario(ax, scenario, path_poses=path, visited_poses=path, title="t")
    # one patch per obstacle at least, plus bounds, start and goal
    assert len(ax.patches) >= len(scenario.obstacles) + 3
    assert any(np.allclose(line.get_xdata(), path[:, 0]) for line in ax.get_lines())
    assert ax.get_title() == "t"
    assert ax.get_aspect() == 1.0
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"vehicle", "start", "goal", "path", "visited"} <= set(legend)


def test_visited_nodes_are_capped(scenario) -> None:
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    draw_scenario(ax, scenario, legend=False)
    base = len(ax.patches)
    ax2 = fig.add_subplot(1, 2, 2)
    visited = np.zeros((10_000, 3))
    draw_scenario(ax2, scenario, visited_poses=visited, legend=False)
    assert len(ax2.patches) - base <= 2000


def test_bad_pose_shapes_are_refused(tmp_path: Path, scenario) -> None:
    with pytest.raises(ValueError, match="path_poses"):
        plot_plan(scenario, tmp_path / "p.png", path_poses=np.zeros((4, 2)))
    assert _no_temp_files(tmp_path)


def test_failed_render_leaves_no_file(tmp_path: Path) -> None:
    class Broken(Figure):
        def savefig(self, *args, **kwargs):
            raise RuntimeError("disk full")

    fig = Broken()
    FigureCanvasAgg(fig)
    with pytest.raises(RuntimeError):
        write_figure(fig, tmp_path / "f.png", 50)
    assert list(tmp_path.iterdir()) == []


def test_library_never_imports_pyplot() -> None:
    code = (
        "import sys; import parkzero.viz, parkzero.viz.figures; "
        "sys.exit(1 if 'matplotlib.pyplot' in sys.modules else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60)
    assert done.returncode == 0, done.stderr.decode()


def _bench_row(planner: str, kind: str, found: bool, time_s: float) -> dict:
    return {"planner": planner, "kind": kind, "found": found, "planning_time_s": time_s,
            "time_to_quality_s": None, "discretisation": "0.1 m / 0.01 rad"}  # fmt: skip


@pytest.mark.parametrize("found", [True, False])
def test_bench_figure_is_drawn_whether_or_not_anything_was_solved(tmp_path: Path, found) -> None:
    # A benchmark where no planner solved a scenario (a hard cell at a short limit) still gets its
    # figure: the log axis needs a positive time, so without one the panel stays linear and empty.
    rows = [_bench_row(p, "parallel", found, 0.25) for p in ("hybrid_astar", "mcts")]
    out = tmp_path / "planning_times.png"
    plot_bench(rows, out)
    assert _png_size(out)[0] > 0 and _no_temp_files(tmp_path)
