# parkzero: `make train` and `make test` are all a new user needs.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
TORCH_WHEEL_DIR ?= /opt/wheels
STAMP   := $(VENV)/.installed

.PHONY: setup test test-all train smoke lint bench clean

setup: $(STAMP)

# torch first, pinned: a looser requirement would pull a multi-GB CUDA build.
# setup.py builds the compiled planning core: a change to its sources rebuilds it. setuptools and
# pybind11 as pyproject.toml's [build-system] requires them: tests/test_install.py builds the wheel
# offline, without build isolation.
$(STAMP): pyproject.toml setup.py $(wildcard src/parkzero/core/*.cpp src/parkzero/core/*.hpp)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip 'setuptools>=77' 'pybind11>=2.13'
	$(BIN)/python -m pip install -q --find-links $(TORCH_WHEEL_DIR) torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

test-all: $(STAMP)
	$(BIN)/python -m pytest -q

train: $(STAMP)
	$(BIN)/parkzero-train

smoke: $(STAMP)
	$(BIN)/parkzero-train train=smoke

lint: $(STAMP)
	$(BIN)/ruff check src tests scripts benchmarks
	$(BIN)/ruff format --check src tests scripts benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache build dist
