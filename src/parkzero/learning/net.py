"""The policy/value network of Fig. 4, and the MCTS evaluator that runs it.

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

from parkzero.learning.features import FeatureConfig, FeatureRenderer
from parkzero.planning.mcts.evaluators import Evaluation, NodeBatch


@dataclass(frozen=True, slots=True)
class NetConfig:
    """Network size (``net.*``)."""

    # The shipped model's size (conf/net/wide.yaml: the wider net measured beside it): a small net
    # keeps each leaf's evaluation cheap, and planning time is the metric.
    channels: int = 16  # backbone width
    stem_stride: int = 2  # the stem conv's stride (2: the costly full-resolution layers go)
    blocks: int = 2  # residual blocks
    downsample: int = 2  # the first this many blocks halve the resolution (stride 2)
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
    """The MCTS Evaluator protocol over a (eager or TorchScript) policy/value model.

    Renders the batch's features, runs the model in eval mode under inference_mode, returns softmax
    priors [B, A] and values [B] as float64 numpy arrays. max_batch splits very large batches.
    """

    def __init__(
        self,
        model: nn.Module,
        feature_config: FeatureConfig | None = None,
        device: str | torch.device = "cpu",
        *,
        num_actions: int | None = None,
        max_batch: int = 256,
        actions: dict | None = None,
    ) -> None:
        self.device = torch.device(device)
        self.model = model.to(self.device)
        self.model.eval()
        self.renderer = FeatureRenderer(feature_config)
        self.feature_config = self.renderer.config
        if num_actions is None:
            # An eager PolicyValueNet and its TorchScript export both carry it as an int attribute.
            num_actions = int(model.num_actions)  # type: ignore[arg-type]
        self.num_actions = int(num_actions)
        # The action set (ActionSet.to_dict) the model was trained with; None if not recorded.
        self.actions = actions
        self.max_batch = max_batch
        self.batches = 0
        self.nodes = 0

    def warmup(self, calls: int = 3) -> None:
        """Run the model a few times on zeros: TorchScript optimises on its first calls, which is
        start-up cost, not planning time."""
        c = self.renderer.num_channels
        n = self.feature_config.grid_size
        x = torch.zeros((1, c, n, n), device=self.device)
        with torch.inference_mode():
            for _ in range(calls):
                self.model(x)

    def evaluate(self, batch: NodeBatch) -> Evaluation:
        b = len(batch)
        priors = np.empty((b, self.num_actions))
        values = np.empty(b)
        if self.model.training:  # .eval() walks every submodule: ~0.2 ms a call on a script module
            self.model.eval()
        features = self.renderer.render(batch)
        with torch.inference_mode():
            for lo in range(0, b, self.max_batch):
                x = torch.from_numpy(features[lo : lo + self.max_batch]).to(self.device)
                logits, value = self.model(x)
                priors[lo : lo + len(x)] = torch.softmax(logits.double(), dim=-1).cpu().numpy()
                values[lo : lo + len(x)] = value.double().cpu().numpy()
        self.batches += 1
        self.nodes += b
        return Evaluation(priors, values)


__all__ = [
    "NetConfig",
    "NetworkEvaluator",
    "PolicyValueNet",
    "ResidualBlock",
    "build_model",
    "parameter_count",
]
