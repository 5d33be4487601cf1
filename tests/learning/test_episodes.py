import numpy as np
import torch
from learning_helpers import cluttered, make_scenario

from parkzero.learning.episodes import run_episodes
from parkzero.learning.features import FeatureConfig
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet
from parkzero.learning.samples import SampleConfig
from parkzero.planning.mcts import MCTSConfig, SearchMode, UniformEvaluator

SMALL_FEATURES = FeatureConfig(grid_size=32)
SMALL_NET = NetConfig(channels=8, blocks=2, downsample=1, hidden=32)


def _mcts(**kw):
    base = dict(mode=SearchMode.TRAINING, max_expansions=40, num_paths=12, time_limit_s=30.0)
    return MCTSConfig(**{**base, **kw})


def test_run_episodes_is_deterministic_and_balanced():
    scenes = [make_scenario(), cluttered()]
    torch.manual_seed(0)
    evaluator = NetworkEvaluator(
        PolicyValueNet(SMALL_FEATURES.num_channels, 14, SMALL_NET), SMALL_FEATURES
    )
    runs = [
        run_episodes(
            scenes,
            evaluator,
            _mcts(),
            SampleConfig(max_per_class=5),
            np.random.default_rng(3),
            lockstep=2,
            weights_version=4,
        )
        for _ in range(2)
    ]
    for a, b in zip(*runs, strict=True):
        assert a.samples.equals(b.samples) and a.num_paths == b.num_paths
    for e in runs[0]:
        k = min(e.num_good, e.num_bad, 5)
        assert len(e.samples) == 2 * k and e.samples.value.sum() == k
        assert e.found == (e.num_paths > 0)
        assert (e.samples.weights_version == 4).all()


def test_uniform_evaluator_fits_run_episodes():
    out = run_episodes(
        [make_scenario()], UniformEvaluator(14), _mcts(), SampleConfig(), np.random.default_rng(0)
    )
    assert len(out) == 1 and out[0].expansions > 0
