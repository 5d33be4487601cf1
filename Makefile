# parkzero: `make train` and `make test` are all a new user needs.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
TORCH_WHEEL_DIR ?= /opt/wheels
STAMP   := $(VENV)/.installed

.PHONY: setup test test-all train smoke lint bench clean

setup: $(STAMP)

# torch first, pinned: a looser requirement would pull a multi-GB CUDA build.
# setup.py builds the compiled planning core (paths, collision, distance field): a change to its
# sources rebuilds it.
$(STAMP): pyproject.toml setup.py $(wildcard src/parkzero/core/*.cpp src/parkzero/core/*.hpp)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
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
	$(BIN)/ruff check src tests scripts
	$(BIN)/ruff format --check src tests scripts
	$(BIN)/mypy
	$(BIN)/lint-imports

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache
