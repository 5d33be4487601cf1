"""benchmarks/selfplay_worker_cpu.py: one warm self-play worker's rows and episodes per CPU-second,
run as bench_nodes runs it (a script under a tree's src/, local Ray on loopback)."""

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "selfplay_worker_cpu.py"


def _run(*args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=timeout
    )


def test_one_task_counts_its_episodes_rows_and_the_worker_cpu_clock():
    proc = _run("--tasks", "1", "--episodes-per-task", "4", "train=smoke")
    assert proc.returncode == 0, proc.stderr[-3000:]
    row = json.loads(proc.stdout.strip().splitlines()[-1])
    assert row["tasks"] == 1 and row["episodes"] == 4 and row["overrides"] == ["train=smoke"]
    assert row["replay_rows"] > 0 and row["expansions"] > 0
    assert row["worker_cpu_s"] > 0 and row["wall_s"] > 0
    assert row["rows_per_cpu_s"] == row["replay_rows"] / row["worker_cpu_s"]
    assert row["episodes_per_cpu_s"] == row["episodes"] / row["worker_cpu_s"]


def test_bad_counts_and_overrides_are_refused_naming_them():
    proc = _run("--tasks", "0", timeout=60)
    assert proc.returncode == 2 and "--tasks and --episodes-per-task must be >= 1" in proc.stderr
    proc = _run("--tasks", "1", "--episodes-per-task", "1", "samples.demonstrate_cheaper_by=2")
    assert proc.returncode != 0 and "samples.demonstrate_cheaper_by" in proc.stderr
