"""The Docker files, checked without a Docker engine: they parse, copy what exists, pin torch, and
publish no port beyond loopback (Ray has no authentication)."""

import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
DOCKER = ROOT / "docker"


def _instructions(dockerfile: Path) -> list[tuple[str, str]]:
    text = dockerfile.read_text().replace("\\\n", " ")
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            op, _, rest = line.partition(" ")
            out.append((op.upper(), rest.strip()))
    return out


@pytest.mark.parametrize("name", ["Dockerfile.cpu", "Dockerfile.cuda", "Dockerfile.mlflow"])
def test_dockerfile_is_well_formed(name):
    steps = _instructions(DOCKER / name)
    assert steps[0][0] == "FROM"
    known = {"FROM", "ENV", "RUN", "WORKDIR", "COPY", "USER", "CMD", "EXPOSE", "ARG", "ENTRYPOINT"}
    assert {op for op, _ in steps} <= known
    for op, rest in steps:
        if op == "COPY":
            *sources, _dest = rest.split()
            for source in sources:
                assert (ROOT / source).exists(), f"{name}: COPY source {source} missing"
    assert any(op == "USER" and rest != "root" for op, rest in steps), "image must not run as root"


@pytest.mark.parametrize("name", ["Dockerfile.cpu", "Dockerfile.cuda"])
def test_torch_is_pinned_before_the_package(name):
    runs = [rest for op, rest in _instructions(DOCKER / name) if op == "RUN"]
    torch_at = next(i for i, r in enumerate(runs) if "torch==2.13.0" in r)
    package_at = next(i for i, r in enumerate(runs) if "pip install ." in r)
    assert torch_at < package_at


@pytest.mark.parametrize("name", ["Dockerfile.cpu", "Dockerfile.cuda"])
def test_the_package_is_installed_as_a_wheel_installs_it(name):
    """An editable install reads conf/ and the kernel from the copied sources: it would hide a
    package that lacks them."""
    installs = [r for op, r in _instructions(DOCKER / name) if op == "RUN" and "pip install" in r]
    assert installs and not any(
        re.search(r"pip install[^&]* (-e|--editable)\b", r) for r in installs
    )


def test_compose_binds_every_port_to_loopback_and_shares_run_storage():
    compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
    services = compose["services"]
    assert {"postgres", "mlflow", "ray-head", "ray-worker"} <= set(services)
    for name, service in services.items():
        for port in service.get("ports", []):
            assert re.match(r"^127\.0\.0\.1:\d+:\d+$", str(port)), f"{name} publishes {port}"
        build = service.get("build")
        if build:
            assert (DOCKER / build["context"] / build["dockerfile"]).resolve().exists()
    for node in ("ray-head", "ray-worker"):
        assert "runs:/data/runs" in services[node]["volumes"]
    assert "postgresql://" in services["mlflow"]["command"]
    assert "Ray has no authentication" in (DOCKER / "compose.yaml").read_text()
