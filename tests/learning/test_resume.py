"""Resume picks the newest checkpoint that reads, and says which newer ones it skipped."""

import numpy as np
import pytest
import torch
from learning_helpers import random_samples

from parkzero.learning.checkpoint import CheckpointError
from parkzero.learning.features import FeatureConfig
from parkzero.learning.learner import Learner, LearnerConfig
from parkzero.learning.net import NetConfig, PolicyValueNet
from parkzero.learning.resume import load_newest_valid

FEATURES = FeatureConfig(grid_size=32)
NET = NetConfig(channels=8, blocks=2, downsample=1, hidden=32)


def _learner() -> Learner:
    torch.manual_seed(0)
    model = PolicyValueNet(FEATURES.num_channels, 14, NET)
    return Learner(model, FEATURES, LearnerConfig(batch_size=4), "cpu", np.random.default_rng(0))


def _three_checkpoints(tmp_path, open_scenario):
    samples = random_samples([open_scenario], 20, seed=1)
    learner = _learner()
    paths = []
    for _ in range(3):
        learner.train_steps(samples, 1)
        paths.append(learner.save_checkpoint(tmp_path))
    return paths


def test_a_corrupt_newest_checkpoint_falls_back_to_the_one_before(tmp_path, open_scenario, capsys):
    paths = _three_checkpoints(tmp_path, open_scenario)
    data = paths[-1].read_bytes()
    paths[-1].write_bytes(data[: len(data) // 2])  # truncated, as a bad disk or copy leaves it
    fresh = _learner()
    path, cursor = load_newest_valid(fresh, tmp_path)
    assert path == paths[1] and fresh.step == 2 and cursor == fresh.cursor
    err = capsys.readouterr().err
    assert paths[-1].name in err and "resuming from ckpt-000000002.pt (step 2)" in err
    assert paths[-1].exists()  # left in place: evidence, and replaced by the next step-3 save


def test_no_checkpoint_is_a_fresh_start_and_none_readable_is_an_error(tmp_path, open_scenario):
    assert load_newest_valid(_learner(), tmp_path / "none") is None
    for path in _three_checkpoints(tmp_path, open_scenario):
        path.write_bytes(b"\0" * 64)
    with pytest.raises(CheckpointError, match="no readable checkpoint"):
        load_newest_valid(_learner(), tmp_path)
