"""The benchmarks under benchmarks/ are scripts, not a package: they import their harness from the
folder they are in, as Python's path has it when one runs; the tests put it on the path the same
way and import them by name."""

import importlib
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))


@pytest.fixture(scope="module")
def harness():
    return importlib.import_module("harness")


@pytest.fixture(scope="module")
def bn():
    return importlib.import_module("bench_nodes")


@pytest.fixture(scope="module")
def fp():
    return importlib.import_module("fingerprint_search")
