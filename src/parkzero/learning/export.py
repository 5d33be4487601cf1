"""A trained PolicyValueNet's weights as the compiled core's network, which planners run.

The learner trains the torch model; every evaluation at planning and self-play time runs
``parkzero._core.PolicyValueNetwork`` (core/net_forward.hpp), a float32 CPU forward pass built from
the weights exported here. Export is cheap (a few small arrays), so a self-play worker re-exports
whenever the learner broadcasts new weights.

Batch norm is folded into the convolution before it, with the running statistics (eval mode):
w' = w * gamma / sqrt(var + eps), b' = beta - mean * gamma / sqrt(var + eps), computed in float64
and rounded to float32 once. eps is nn.BatchNorm2d's default, which PolicyValueNet uses.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import torch

from parkzero import _core

if TYPE_CHECKING:
    from parkzero.learning.net import NetConfig, PolicyValueNet

BATCH_NORM_EPS = 1e-5  # nn.BatchNorm2d's default eps, PolicyValueNet's
_BN_STATS = ("weight", "bias", "running_mean", "running_var")


class _Weights:
    """The state dict's tensors as float64 arrays, each taken at most once, so keys the network
    does not use (a mismatched config) are caught."""

    def __init__(self, state: Mapping[str, torch.Tensor]) -> None:
        self.state = state
        self.unused = {k for k in state if not k.endswith("num_batches_tracked")}

    def take(self, key: str) -> np.ndarray:
        if key not in self.state:
            raise ValueError(f"the weights have no {key!r} (another network's state dict?)")
        self.unused.discard(key)
        return self.state[key].detach().cpu().double().numpy()

    def has(self, key: str) -> bool:
        return key in self.state

    def folded_conv(self, conv: str, bn: str, stride: int, padding: int) -> tuple:
        """(weight, bias, stride, padding) of conv with batch norm bn folded in."""
        w = self.take(f"{conv}.weight")
        gamma, beta, mean, var = (self.take(f"{bn}.{k}") for k in _BN_STATS)
        scale = gamma / np.sqrt(var + BATCH_NORM_EPS)
        weight = (w * scale[:, None, None, None]).astype(np.float32)
        return weight, (beta - mean * scale).astype(np.float32), stride, padding

    def linear(self, name: str) -> tuple:
        return (
            self.take(f"{name}.weight").astype(np.float32),
            self.take(f"{name}.bias").astype(np.float32),
        )


def network_arguments(state: Mapping[str, torch.Tensor], cfg: NetConfig, in_channels: int) -> dict:
    """_core.PolicyValueNetwork's keyword arguments for a PolicyValueNet state dict (eager or
    TorchScript: the same keys) of config cfg; ValueError naming the key if they do not fit."""
    w = _Weights(state)
    stem = w.folded_conv("stem.0", "stem.1", cfg.stem_stride, 1)
    blocks = []
    for i in range(cfg.blocks):
        stride = 2 if i < cfg.downsample else 1
        p = f"blocks.{i}"
        skip = (
            w.folded_conv(f"{p}.skip.0", f"{p}.skip.1", stride, 0)
            if w.has(f"{p}.skip.0.weight")
            else None
        )
        blocks.append(
            (
                w.folded_conv(f"{p}.conv1", f"{p}.bn1", stride, 1),
                w.folded_conv(f"{p}.conv2", f"{p}.bn2", 1, 1),
                skip,
            )
        )
    heads = [w.linear(n) for n in ("feature.1", "policy_head.0", "policy_head.2")]
    heads += [w.linear(n) for n in ("value_head.0", "value_head.2")]
    if w.unused:
        raise ValueError(
            f"the weights hold tensors a net of {cfg} does not have: {sorted(w.unused)}"
        )
    names = ("feature", "policy_hidden", "policy_out", "value_hidden", "value_out")
    return {
        "in_channels": in_channels,
        "stem": stem,
        "blocks": blocks,
        "pool_size": cfg.pool_size,
        **dict(zip(names, heads, strict=True)),
    }


def export_weights(
    state: Mapping[str, torch.Tensor], cfg: NetConfig, in_channels: int
) -> _core.PolicyValueNetwork:
    """The core network of a state dict of config cfg (network_arguments); ValueError naming the
    key or layer if the weights do not fit it."""
    return _core.PolicyValueNetwork(**network_arguments(state, cfg, in_channels))


def export_model(model: PolicyValueNet) -> _core.PolicyValueNetwork:
    """The core network of model's current weights (its train/eval mode is left as it is: the
    export uses the running statistics either way)."""
    return export_weights(model.state_dict(), model.cfg, model.in_channels)


__all__ = ["BATCH_NORM_EPS", "export_model", "export_weights", "network_arguments"]
