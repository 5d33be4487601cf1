import numpy as np
import pytest
import torch
from learning_helpers import cluttered, make_scenario

from parkzero.learning.features import FeatureConfig
from parkzero.learning.learner import LearnerConfig, latest_checkpoint, read_checkpoint
from parkzero.learning.loop import LoopConfig, run_episodes, run_policy_iteration
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet
from parkzero.learning.replay import ReplayReader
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
    evaluator = NetworkEvaluator(PolicyValueNet(17, 14, SMALL_NET), SMALL_FEATURES)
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


def test_mode_must_be_training():
    with pytest.raises(ValueError, match="loop.mcts.mode must be 'training'"):
        LoopConfig(mcts=MCTSConfig(mode=SearchMode.PLANNING))


def test_uniform_evaluator_fits_run_episodes():
    out = run_episodes(
        [make_scenario()], UniformEvaluator(14), _mcts(), SampleConfig(), np.random.default_rng(0)
    )
    assert len(out) == 1 and out[0].expansions > 0


def test_policy_iteration_rounds_write_shards_checkpoints_and_resume(tmp_path):
    cfg = LoopConfig(
        rounds=2,
        episodes_per_round=2,
        lockstep=2,
        kinds=("perpendicular", "diagonal"),
        mcts=_mcts(max_expansions=60, num_paths=16),
        samples=SampleConfig(max_per_class=8),
        learner=LearnerConfig(batch_size=8, steps_per_round=3),
        net=SMALL_NET,
        features=SMALL_FEATURES,
        torch_threads=1,
    )
    stats = run_policy_iteration(tmp_path, cfg, log=None)
    assert [s.round for s in stats] == [0, 1]
    assert all(s.episodes == 2 for s in stats)
    total = sum(s.samples for s in stats)
    assert total > 0
    window = ReplayReader(tmp_path / "replay").read_window(10_000)
    assert len(window) == total
    trained = np.cumsum([s.losses.get("steps", 0) > 0 for s in stats])
    assert [s.weights_version for s in stats] == (3 * trained).tolist()
    assert stats[-1].window_rows == total
    ckpt = latest_checkpoint(tmp_path / "checkpoints")
    state = read_checkpoint(ckpt)
    assert state["cursor"]["rows_total"] == total
    # Resume: round numbers and the learner step go on from what is on disk.
    more = run_policy_iteration(tmp_path, LoopConfig(**{**_fields(cfg), "rounds": 1}), log=None)
    assert more[0].round == 2
    stepped = more[0].losses.get("steps", 0) > 0
    assert more[0].weights_version == stats[-1].weights_version + (3 if stepped else 0)
    assert latest_checkpoint(tmp_path / "checkpoints") != ckpt or not stepped


def _fields(cfg):
    return {name: getattr(cfg, name) for name in cfg.__slots__}
