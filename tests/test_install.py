"""The package as a user installs it: a wheel built from this checkout, installed (not editable)
into a fresh virtual environment, runs its console scripts from a directory outside the checkout.
An editable install finds the checkout's files wherever they lie, so it cannot show that the wheel
carries its configs, shipped models and compiled core."""

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# What a wheel is built from: the files the Docker images copy.
SOURCES = ("src", "conf", "pyproject.toml", "setup.py", "README.md")
# In-place build outputs of this checkout, which a clean build must not pick up.
BUILT = shutil.ignore_patterns("__pycache__", "*.so", "*.pyd", "*.egg-info", "build")
# A subprocess sees the installed package only: no PYTHONPATH pointing into a checkout.
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


def _in_checkout(path: Path) -> bool:
    path = path.resolve()
    return path == ROOT or any(path.is_relative_to(ROOT / d) for d in ("src", "tests", "conf"))


def _check(*cmd, cwd: Path) -> str:
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=ENV, capture_output=True, text=True, timeout=240
    )
    assert proc.returncode == 0, f"{cmd}: {proc.stderr[-3000:]}"
    return proc.stdout


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built (the core compiled) from a copy of the checkout's sources."""
    tmp = tmp_path_factory.mktemp("wheel")
    tree = tmp / "tree"
    tree.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, tree / name, ignore=BUILT)
        else:
            shutil.copy2(ROOT / name, tree / name)
    dist = tmp / "dist"
    # Offline: with this environment's setuptools (make setup installs what [build-system] asks).
    _check(sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
           "--check-build-dependencies", "-w", dist, tree, cwd=tmp)  # fmt: skip
    (built,) = dist.glob("parkzero-*.whl")
    return built


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    """A fresh virtual environment holding the wheel alone; its dependencies (torch, Ray, ...) are
    this interpreter's, seen through a .pth file that lists its import path (less the checkout)
    rather than downloaded again. The venv's own site-packages comes first: its parkzero wins."""
    env = tmp_path_factory.mktemp("venv") / "env"
    _check(sys.executable, "-m", "venv", "--without-pip", env, cwd=env.parent)
    python = env / "bin" / "python"
    _check(sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps", wheel,
           cwd=env.parent)  # fmt: skip
    # Only after the install: pip would otherwise take this environment's parkzero for the one to
    # replace. The folders a .pth file names are searched; the .pth files in them (an editable
    # install's) are not run.
    # The checkout's own folders are left out (its sources, the tests pytest puts on the path), not
    # an environment that happens to live inside it (make setup's .venv).
    here = [p for p in sys.path if p and Path(p).is_dir() and not _in_checkout(Path(p))]
    purelib = _check(python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))",
                     cwd=env.parent).strip()  # fmt: skip
    (Path(purelib) / "_parkzero_test_deps.pth").write_text("\n".join(here) + "\n")
    return env


def test_wheel_carries_the_configs_the_models_and_the_core(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    configs = {
        f"parkzero/conf/{p.relative_to(ROOT / 'conf')}" for p in (ROOT / "conf").rglob("*.yaml")
    }
    assert "parkzero/conf/planner/hybrid_astar_tuned.yaml" in configs
    assert configs <= names, sorted(configs - names)
    models = {f"parkzero/models/{p.name}" for p in (ROOT / "src/parkzero/models").iterdir()}
    assert "parkzero/models/parkzero-default.pt" in models and models <= names
    assert any(n.startswith("parkzero/_core.") for n in names), "no compiled core"


def test_installed_package_is_the_wheel_and_its_core_imports(venv, tmp_path):
    out = _check(
        venv / "bin" / "python",
        "-c",
        "import parkzero._core as k; from parkzero.cli.config import conf_dir; "
        "print(k.__file__); print(conf_dir())",
        cwd=tmp_path,
    )
    core, conf = (Path(line) for line in out.splitlines())
    assert core.is_relative_to(venv) and conf.is_relative_to(venv)
    assert (conf / "plan.yaml").is_file()


def test_generate_then_plan_outside_the_checkout(venv, tmp_path):
    bin_ = venv / "bin"
    _check(bin_ / "parkzero-generate", "kind=perpendicular", "level=normal", "n=1", "out=gen",
           cwd=tmp_path)  # fmt: skip
    (scenario,) = (tmp_path / "gen").glob("*.json")
    out = _check(bin_ / "parkzero-plan", f"scenario={scenario}", "planner=hybrid_astar_tuned",
                 "out=plan", cwd=tmp_path)  # fmt: skip
    line = json.loads(out)
    assert line["found"] and line["planner"] == "hybrid_astar_tuned" and len(line["path"]) >= 2
    assert (tmp_path / "plan" / "plan.json").is_file()


@pytest.mark.parametrize(
    "tool, args, expected",
    [
        ("parkzero-plan", ["planner=hybrid_astar_tuned"], "planner:\n  name: hybrid_astar_tuned"),
        ("parkzero-bench", [], "hybrid_astar_tuned:"),
        ("parkzero-train", ["train=smoke"], "steps_per_round:"),
    ],
)
def test_cfg_job_composes_from_the_installed_configs(venv, tmp_path, tool, args, expected):
    out = _check(venv / "bin" / tool, "--cfg", "job", *args, cwd=tmp_path)
    assert expected in out
