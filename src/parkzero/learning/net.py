"""The policy/value network of Fig. 4, and the MCTS evaluator that runs it (in the compiled core).

Input [B, C, H, W] -> backbone: a stem conv / batch norm / ReLU (stride stem_stride), then residual
blocks of conv / batch norm / ReLU, the first `downsample` of them with stride 2 -> adaptive
average pool to pool_size x pool_size -> flatten -> a 1-D hidden feature (linear + ReLU) -> two MLP
heads: policy logits [B, A] and a value in [0, 1] (sigmoid: the chance that the node lies on a good
path, the label r of eq. (7)).

The feature is flattened from a small spatial map rather than globally pooled: the crop is
egocentric, so *where* an obstacle is relative to the car is what the policy needs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from parkzero import _core
from parkzero.learning.export import export_model
from parkzero.learning.features import FeatureConfig, FeatureRenderer
from parkzero.planning.mcts.evaluators import Evaluation, NodeBatch
from parkzero.scenario import Scenario


@dataclass(frozen=True, slots=True)
class NetConfig:
    """Network size (``net.*``)."""

    # The shipped model's size, chosen by what a leaf costs (benchmarks/bench_net.py --candidates):
    # a stride-4 stem and one downsampling block (32 -> 8 -> 4 cells), 352 k multiply-adds a leaf,
    # about 60 us with its render at planning's batch of 8, against 110 us for the stride-2 stem
    # of the model before it (conf/net/stem2.yaml) -- planning time is the metric, and the
    # retrained model lost nothing by it. conf/net/wide.yaml is the wider net measured beside it.
    channels: int = 16  # backbone width
    stem_stride: int = 4  # the stem conv's stride (the costly full-resolution layers go)
    blocks: int = 2  # residual blocks
    downsample: int = 1  # the first this many blocks halve the resolution (stride 2)
    pool_size: int = 4  # the backbone output is pooled to pool_size x pool_size before flattening
    hidden: int = 64  # the 1-D feature and the heads' hidden width

    def __post_init__(self) -> None:
        for name, minimum in (
            ("channels", 1),
            ("stem_stride", 1),
            ("blocks", 1),
            ("downsample", 0),
            ("pool_size", 1),
            ("hidden", 1),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
                raise ValueError(f"net.{name} must be an integer >= {minimum}, got {v!r}")
        if self.downsample > self.blocks:
            raise ValueError(
                f"net.downsample must be <= net.blocks ({self.blocks}), got {self.downsample!r}"
            )

    def to_dict(self) -> dict:
        return asdict(self)


class ResidualBlock(nn.Module):
    """conv-BN-ReLU-conv-BN + skip (a strided 1x1 projection when the shape changes), ReLU."""

    def __init__(self, in_ch: int, out_ch: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, out_ch, 3, stride=stride, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(out_ch)
        self.conv2 = nn.Conv2d(out_ch, out_ch, 3, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_ch)
        if stride != 1 or in_ch != out_ch:
            self.skip: nn.Module = nn.Sequential(
                nn.Conv2d(in_ch, out_ch, 1, stride=stride, bias=False), nn.BatchNorm2d(out_ch)
            )
        else:
            self.skip = nn.Identity()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = torch.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return torch.relu(y + self.skip(x))


class PolicyValueNet(nn.Module):
    """Fig. 4: conv backbone -> 1-D feature -> policy logits [B, A] and value [B] in [0, 1]."""

    def __init__(self, in_channels: int, num_actions: int, cfg: NetConfig | None = None) -> None:
        super().__init__()
        cfg = cfg if cfg is not None else NetConfig()
        self.cfg = cfg
        self.in_channels = int(in_channels)
        self.num_actions = int(num_actions)
        c = cfg.channels
        self.stem = nn.Sequential(
            nn.Conv2d(in_channels, c, 3, stride=cfg.stem_stride, padding=1, bias=False),
            nn.BatchNorm2d(c),
            nn.ReLU(),
        )
        self.blocks = nn.Sequential(
            *(ResidualBlock(c, c, 2 if i < cfg.downsample else 1) for i in range(cfg.blocks))
        )
        self.pool = nn.AdaptiveAvgPool2d(cfg.pool_size)
        self.feature = nn.Sequential(
            nn.Flatten(), nn.Linear(c * cfg.pool_size**2, cfg.hidden), nn.ReLU()
        )
        self.policy_head = nn.Sequential(
            nn.Linear(cfg.hidden, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, num_actions)
        )
        self.value_head = nn.Sequential(
            nn.Linear(cfg.hidden, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, 1)
        )

    def forward(self, features_nchw: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(policy logits [B, A], value [B] in [0, 1])."""
        h = self.feature(self.pool(self.blocks(self.stem(features_nchw))))
        return self.policy_head(h), torch.sigmoid(self.value_head(h)).squeeze(-1)


def build_model(
    feature_config: FeatureConfig, num_actions: int, net_config: NetConfig | None = None
) -> PolicyValueNet:
    return PolicyValueNet(feature_config.num_channels, num_actions, net_config)


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


class NetworkEvaluator:
    """The MCTS Evaluator protocol over a policy/value model, run in the compiled core.

    The model's weights are exported once (learning/export.py: batch norm folded, float32) into
    ``parkzero._core.PolicyValueNetwork``, which every evaluation runs: torch is the learner's
    training model only. `load` re-exports after the model's weights change (a self-play worker's
    broadcast). An evaluation renders the batch's features into a buffer kept between calls and
    returns softmax priors [B, A] and values [B] as float64 numpy arrays. One thread at a time:
    the buffer is the evaluator's.
    """

    def __init__(
        self,
        model: PolicyValueNet,
        feature_config: FeatureConfig | None = None,
        *,
        actions: dict | None = None,
    ) -> None:
        self.renderer = FeatureRenderer(feature_config)
        self.feature_config = self.renderer.config
        self.load(model)
        # The action set (ActionSet.to_dict) the model was trained with; None if not recorded.
        self.actions = actions
        self._features = np.empty((0, *self.renderer.shape), dtype=np.float32)
        self.batches = 0
        self.nodes = 0

    def load(self, model: PolicyValueNet) -> None:
        """Export model's current weights; evaluations run them until the next load."""
        if model.in_channels != self.renderer.num_channels:
            raise ValueError(
                f"the model takes {model.in_channels} input planes, the features have "
                f"{self.renderer.num_channels}"
            )
        self.network = export_model(model)
        self.num_actions = self.network.num_actions

    def evaluate(self, batch: NodeBatch) -> Evaluation:
        b = len(batch)
        if len(self._features) < b:  # grown to the largest batch seen, then reused
            self._features = np.empty((b, *self.renderer.shape), dtype=np.float32)
        features = self._features[:b]
        self.renderer.render_into(batch, features)
        priors, values = self.network.forward(features)
        self.batches += 1
        self.nodes += b
        return Evaluation(priors, values)

    def core_leaves(self, scenario: Scenario, target: np.ndarray) -> _core.LeafEvaluator | None:
        """This evaluation in the core for one search on `scenario` aiming at `target`: the
        renderer's cached raster and route grid of that scene and target, these weights (a later
        `load` does not reach it). Its leaves are not counted in `batches` and `nodes`. None for
        a subclass that evaluates otherwise."""
        if type(self).evaluate is not NetworkEvaluator.evaluate:
            return None
        cfg = self.feature_config
        target = np.asarray(target, dtype=float).reshape(3)
        return _core.LeafEvaluator.network(
            self.network,
            self.renderer.scene_tuple(scenario),
            self.renderer.route_tuple(scenario, target[:2]) if cfg.route else None,
            cfg.grid_size,
            cfg.resolution_m,
            cfg.supersample,
            cfg.target_scale_m,
            cfg.route_scale_m,
            (float(target[0]), float(target[1]), float(target[2])),
        )


__all__ = [
    "NetConfig",
    "NetworkEvaluator",
    "PolicyValueNet",
    "ResidualBlock",
    "build_model",
    "parameter_count",
]
