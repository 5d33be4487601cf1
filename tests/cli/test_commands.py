"""The console scripts as a user runs them: output files, the JSON line, one-line errors."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from parkzero.vehicle import VehicleParams

BIN = Path(sys.executable).parent

BAY = {
    "format": "parkzero.scenario/1",
    "name": "cli-bay",
    "vehicle": VehicleParams().to_dict(),
    "start": {"x_m": -6.0, "y_m": 4.0, "yaw_rad": 0.0},
    "goal": {"x_m": 0.0, "y_m": -3.5, "yaw_rad": math.pi / 2},
    "bounds": {"x_min_m": -15.0, "x_max_m": 15.0, "y_min_m": -9.0, "y_max_m": 10.0},
    "obstacles": [
        {"kind": "vehicle", "polygon": [[-3.6, -6], [-1.6, -6], [-1.6, -1.3], [-3.6, -1.3]]},
        {"kind": "vehicle", "polygon": [[1.6, -6], [3.6, -6], [3.6, -1.3], [1.6, -1.3]]},
        {"kind": "wall", "polygon": [[-15, 8], [15, 8], [15, 8.3], [-15, 8.3]]},
    ],
}


def _run(tool, *args, timeout=240):
    return subprocess.run([str(BIN / tool), *args], capture_output=True, text=True, timeout=timeout)


def _ok(tool, *args, timeout=240):
    """A console script run that must succeed."""
    proc = _run(tool, *args, timeout=timeout)
    assert proc.returncode == 0, proc.stderr
    return proc


def _plan(*args) -> dict:
    """parkzero-plan's one line on stdout (it prints nothing else there), parsed."""
    lines = [ln for ln in _ok("parkzero-plan", *args).stdout.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    return json.loads(lines[0])


@pytest.fixture(scope="module")
def bay_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scen") / "bay.json"
    path.write_text(json.dumps(BAY))
    return path


@pytest.mark.parametrize(
    "planner, extra",
    [
        ("hybrid_astar", []),
        ("mcts", ["checkpoint=none", "planner.direction=from_goal"]),
    ],
)
def test_plan_writes_json_png_and_prints_the_design_line(bay_file, tmp_path, planner, extra):
    out = tmp_path / "out"
    doc = _plan(
        f"scenario={bay_file}",
        f"planner={planner}",
        "planner.time_limit_s=20",
        f"out={out}",
        *extra,
    )
    for key in (
        "found",
        "planner",
        "planning_time_s",
        "cost",
        "length_m",
        "gear_changes",
        "expansions",
        "path",
    ):
        assert key in doc
    assert doc["found"] and doc["planner"] == planner
    path = np.array(doc["path"])
    assert path.shape[1] == 4
    assert np.allclose(path[0, :3], [-6.0, 4.0, 0.0], atol=1e-3)
    assert np.allclose(path[-1, :2], [0.0, -3.5], atol=1e-3)
    assert np.hypot(*np.diff(path[:, :2], axis=0).T).max() <= 0.1 + 1e-6
    assert json.loads((out / "plan.json").read_text())["cost"] == doc["cost"]
    assert (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_generated_scenario_by_kind_level_index(tmp_path):
    doc = _plan(
        "planner=hybrid_astar",
        "scenario.kind=parallel",
        "scenario.level=normal",
        "scenario.index=1",
        "split=val",
        f"out={tmp_path}",
    )
    assert doc["scenario"] == "parallel-normal-val-000001"


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: "{not json", "invalid JSON"),
        (
            lambda d: {**d, "start": {"x_m": -2.6, "y_m": -3.0, "yaw_rad": 1.57}},
            "start: vehicle footprint collides",
        ),
        (
            lambda d: {**d, "obstacles": [{"kind": "tree", "polygon": [[0, 0], [1, 0], [1, 1]]}]},
            "obstacles[0].kind: unknown obstacle kind",
        ),
    ],
)
def test_plan_bad_input_is_one_line_and_nonzero(tmp_path, mutate, message):
    doc = mutate(dict(BAY))
    path = tmp_path / "bad.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    proc = _run("parkzero-plan", f"scenario={path}", f"out={tmp_path / 'o'}")
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1 and message in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_plan_bad_config_value(bay_file):
    proc = _run("parkzero-plan", f"scenario={bay_file}", "planner=mcts", "planner.c_puct=-1")
    assert proc.returncode == 2 and "planner.c_puct must be > 0" in proc.stderr


def test_generate_writes_scenarios_and_overview(tmp_path):
    _ok(
        "parkzero-generate",
        "split=val",
        "kind=diagonal",
        "level=complex",
        "n=3",
        "seed=0",
        f"out={tmp_path}",
    )
    files = sorted(tmp_path.glob("*.json"))
    assert [f.name for f in files] == [f"diagonal-complex-val-{i:06d}.json" for i in range(3)]
    assert (tmp_path / "overview.png").read_bytes()[:4] == b"\x89PNG"
    again = tmp_path / "again"
    _run("parkzero-generate", "split=val", "kind=diagonal", "level=complex", "n=3", f"out={again}")
    assert all(f.read_bytes() == (again / f.name).read_bytes() for f in files)


def test_generate_rejects_unknown_kind(tmp_path):
    proc = _run("parkzero-generate", "kind=angled", f"out={tmp_path}")
    assert proc.returncode == 2 and "kind must be one of" in proc.stderr


def test_bench_rows_and_summary(tmp_path):
    _ok(
        "parkzero-bench",
        "planners=[hybrid_astar,mcts]",
        "n=3",
        "levels=[normal]",
        "checkpoint=none",
        "hybrid_astar.time_limit_s=5",
        "mcts.time_limit_s=3",
        "mcts.direction=from_goal",
        "figures=1",
        f"out={tmp_path}",
        timeout=400,
    )
    results = json.loads((tmp_path / "results.json").read_text())
    rows = results["scenarios"]
    assert len(rows) == 6 and {r["planner"] for r in rows} == {"hybrid_astar", "mcts"}
    for r in rows:
        for key in (
            "scenario",
            "kind",
            "level",
            "planner",
            "discretisation",
            "found",
            "planning_time_s",
            "cost",
            "expansions",
            "time_to_first_s",
            "time_to_quality_s",
        ):
            assert key in r
        assert r["path_ok"] in (True, None)
    kinds = {r["kind"] for r in rows}
    assert kinds == {"parallel", "perpendicular", "diagonal"}
    # The summary's success rate is recomputable from the rows.
    ha = [r for r in rows if r["planner"] == "hybrid_astar"]
    group = next(
        g
        for g in results["summary"]["groups"]
        if g["planner"] == "hybrid_astar" and g["kind"] == "all" and g["level"] == "all"
    )
    assert group["success_rate"] == pytest.approx(sum(r["found"] for r in ha) / len(ha))
    assert "| planner |" in (tmp_path / "summary.md").read_text()
    assert (tmp_path / "planning_times.png").exists()


def test_a_field_no_yaml_mentions_is_an_override(tmp_path):
    doc = _plan(
        "scenario.kind=parallel", "planner=hybrid_astar", "planner.heuristic_weight=2.0",
        f"out={tmp_path}",
    )  # fmt: skip
    assert doc["planner"] == "hybrid_astar"


@pytest.mark.parametrize(
    "args, message",
    [
        (["planner=hybrid_astar", "planner.heuristic_weight=abc"], "planner.heuristic_weight:"),
        (
            ["planner=mcts", "planner.heuristic_weight=2"],
            "planner.heuristic_weight is not a setting",
        ),
        (["planner=astar"], "planner=astar: no such option"),
        (["scenario.index=-x"], "scenario.index:"),
    ],
)
def test_a_bad_key_or_value_is_one_line_naming_it(args, message):
    proc = _run("parkzero-plan", *args)
    assert proc.returncode == 2 and proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1 and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    "tool, args, keys",
    [
        ("parkzero-generate", [], ["overview:", "size_per_cell:"]),
        ("parkzero-plan", ["planner=mcts"], ["dirichlet_alpha:", "connect_children: 2"]),
        ("parkzero-bench", [], ["discretisations:", "heuristic_batch:", "max_connect_words:"]),
        ("parkzero-train", [], ["steps_per_round:", "cache_size:", "temp_dir:", "mask_trimmed:"]),
    ],
)
def test_cfg_job_prints_the_whole_composed_config(tool, args, keys):
    proc = _ok(tool, "--cfg", "job", *args)
    for key in keys:  # settings no YAML mentions: their dataclass defaults
        assert key in proc.stdout, key
