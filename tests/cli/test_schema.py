"""The schemas mirror the config dataclasses: same fields, same defaults, overridable nodes."""

import dataclasses
import enum

import pytest
from omegaconf import OmegaConf
from omegaconf.errors import ValidationError

from parkzero.cli.schema import schema_of
from parkzero.collision import CollisionConfig
from parkzero.composition.jobs import BenchOptions, GenerateOptions, PlanOptions, TrainOptions
from parkzero.composition.planners import SharedSettings
from parkzero.distributed.settings import ClusterConfig, EvalConfig, TrainConfig
from parkzero.learning.features import FeatureConfig
from parkzero.learning.learner import LearnerConfig
from parkzero.learning.net import NetConfig
from parkzero.learning.samples import SampleConfig
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import MCTSConfig
from parkzero.tracking import TrackingConfig

CONFIGS = [
    SharedSettings,
    CollisionConfig,
    HybridAStarConfig,
    MCTSConfig,
    GenerateOptions,
    PlanOptions,
    BenchOptions,
    TrainOptions,
    TrainConfig,
    EvalConfig,
    ClusterConfig,
    TrackingConfig,
    NetConfig,
    FeatureConfig,
    SampleConfig,
    LearnerConfig,
]


def _plain(value):
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return value


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_a_schema_has_the_dataclass_fields_and_defaults(cls):
    node = OmegaConf.structured(schema_of(cls))
    assert OmegaConf.to_container(node) == _plain(cls())
    assert not OmegaConf.is_readonly(node)  # a frozen dataclass itself would be


def test_a_schema_node_type_checks_an_override():
    node = OmegaConf.structured(schema_of(HybridAStarConfig))
    node.heuristic_weight = "2.5"  # converted, as a command line's text is
    assert node.heuristic_weight == 2.5
    with pytest.raises(ValidationError):
        node.heuristic_weight = "abc"
    with pytest.raises(ValidationError):
        node.max_expansions = 1.5
