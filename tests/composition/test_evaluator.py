"""A model records the action set it was trained with; a planner with another set refuses it."""

from __future__ import annotations

import numpy as np
import pytest

from parkzero.composition.evaluator import evaluator_from
from parkzero.errors import ConfigError
from parkzero.learning.checkpoint import CheckpointError
from parkzero.learning.features import FeatureConfig
from parkzero.learning.learner import Learner
from parkzero.learning.net import NetConfig, PolicyValueNet
from parkzero.planning.common import ActionSet
from parkzero.planning.mcts import UniformEvaluator

FEATURES = FeatureConfig(grid_size=8, resolution_m=2.0, static_resolution_m=1.0)


def _learner(actions: ActionSet | None) -> Learner:
    num_actions = (actions or ActionSet()).num_actions
    model = PolicyValueNet(
        FEATURES.num_channels, num_actions, NetConfig(channels=4, blocks=1, downsample=1, hidden=8)
    )
    return Learner(model, FEATURES, generator=np.random.default_rng(0), actions=actions)


@pytest.mark.parametrize("kind", ["torchscript", "checkpoint"])
def test_a_model_loads_only_with_its_own_action_set(tmp_path, kind):
    trained = ActionSet()
    learner = _learner(trained)
    path = (
        learner.export_torchscript(tmp_path / "model.pt")
        if kind == "torchscript"
        else learner.save_checkpoint(tmp_path / "ckpt")
    )
    evaluator = evaluator_from(path, trained)
    assert evaluator.num_actions == trained.num_actions
    assert evaluator.actions == trained.to_dict()
    # The same number of actions, other motions (the paper's fixed 0.5 m steps): refused.
    with pytest.raises(ConfigError) as err:
        evaluator_from(path, ActionSet(min_step_m=0.5))
    message = str(err.value)
    assert "\n" not in message and "actions.min_step_m=0.1" in message and str(path) in message
    with pytest.raises(ConfigError, match=r"actions\.num_steer=7"):
        evaluator_from(path, ActionSet(num_steer=5))


def test_a_model_without_a_recorded_action_set_is_refused(tmp_path):
    path = _learner(None).export_torchscript(tmp_path / "old.pt")
    with pytest.raises(ConfigError, match="records no action set"):
        evaluator_from(path, ActionSet())


def test_resuming_with_another_action_set_is_refused(tmp_path):
    path = _learner(ActionSet()).save_checkpoint(tmp_path / "ckpt")
    other = _learner(ActionSet(min_step_m=0.2))
    with pytest.raises(CheckpointError, match="action set"):
        other.load_checkpoint(path)
    _learner(ActionSet()).load_checkpoint(path)  # the same set resumes


def test_uniform_evaluator_follows_the_action_set():
    evaluator = evaluator_from(None, ActionSet(num_steer=5))
    assert isinstance(evaluator, UniformEvaluator) and evaluator.num_actions == 10
