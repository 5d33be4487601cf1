"""Fixtures of the learning tests; helpers live in learning_helpers.py."""

from __future__ import annotations

import pytest
import torch
from learning_helpers import cluttered, make_scenario

from parkzero.scenario import Scenario


@pytest.fixture(autouse=True)
def _one_thread():
    # Two cores shared with other work: one intra-op thread is faster than two fighting.
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


@pytest.fixture
def open_scenario() -> Scenario:
    return make_scenario()


@pytest.fixture
def cluttered_scenario() -> Scenario:
    return cluttered()
