"""The learner: eq. (7) training steps, atomic checkpoints, weights and TorchScript for actors.

Loss, eq. (7): -pi^T log p (cross-entropy of the policy logits against the soft eq. (6) target) +
value_loss_weight * (v - r)^2, averaged over the minibatch. Weight decay is AdamW's decoupled decay
(not an L2 term in the loss), so the reported losses are the paper's terms alone.

Checkpoints (``state_dict`` / ``load_checkpoint``) are in the format of ``checkpoint.py``.
"""

from __future__ import annotations

import math
import os
import random
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from parkzero.learning.checkpoint import (
    CHECKPOINT_FORMAT,
    CheckpointError,
    model_from_config,
    read_checkpoint,
    write_checkpoint,
    write_torchscript,
)
from parkzero.learning.features import FeatureConfig, FeatureRenderer
from parkzero.learning.net import PolicyValueNet
from parkzero.learning.replay import ReplayCursor
from parkzero.learning.samples import SampleSet
from parkzero.planning.common import ActionSet


@dataclass(frozen=True, slots=True)
class LearnerConfig:
    """Optimisation settings (``learner.*``)."""

    lr: float = 1e-3
    weight_decay: float = 1e-4  # AdamW, decoupled
    batch_size: int = 64
    steps_per_round: int = 100
    value_loss_weight: float = 1.0
    policy_temperature: float | None = None  # relabel eq. (6) from visit counts; None: as stored
    grad_clip_norm: float | None = 5.0
    keep_checkpoints: int = 3

    def __post_init__(self) -> None:
        def number(name: str, ok) -> None:
            v = getattr(self, name)
            good = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
            if not (good and ok(v)):
                raise ValueError(f"learner.{name} has an invalid value {v!r}")

        number("lr", lambda v: v > 0)
        number("weight_decay", lambda v: v >= 0)
        number("value_loss_weight", lambda v: v >= 0)
        for name, minimum in (("batch_size", 2), ("steps_per_round", 1), ("keep_checkpoints", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
                raise ValueError(f"learner.{name} must be an integer >= {minimum}, got {v!r}")
        if self.policy_temperature is not None:
            number("policy_temperature", lambda v: v >= 0)
        if self.grad_clip_norm is not None:
            number("grad_clip_norm", lambda v: v > 0)


def policy_value_loss(
    logits: torch.Tensor,
    value: torch.Tensor,
    policy_target: torch.Tensor,
    value_target: torch.Tensor,
    value_loss_weight: float = 1.0,
) -> dict[str, torch.Tensor]:
    """eq. (7) over a minibatch: loss, policy_ce, value_mse, and policy_kl (= ce - H(pi), >= 0)."""
    log_p = F.log_softmax(logits, dim=-1)
    ce = -(policy_target * log_p).sum(-1).mean()
    entropy = -(torch.xlogy(policy_target, policy_target)).sum(-1).mean()
    mse = F.mse_loss(value, value_target)
    return {
        "loss": ce + value_loss_weight * mse,
        "policy_ce": ce,
        "policy_kl": ce - entropy,
        "value_mse": mse,
    }


def _numpy_state(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state  # a dict of str / int (PCG64: two 128-bit ints)


def _python_state() -> list:
    version, internal, gauss = random.getstate()
    return [version, list(internal), gauss]


def _set_python_state(state: list) -> None:
    version, internal, gauss = state
    random.setstate((int(version), tuple(int(v) for v in internal), gauss))


class Learner:
    """Trains a PolicyValueNet on SampleSets; saves and restores everything a resume needs."""

    def __init__(
        self,
        model: PolicyValueNet,
        feature_config: FeatureConfig | None = None,
        cfg: LearnerConfig | None = None,
        device: str | torch.device = "cpu",
        generator: np.random.Generator | None = None,
        actions: ActionSet | None = None,
    ) -> None:
        self.cfg = cfg if cfg is not None else LearnerConfig()
        # The action set the model learns to choose among; recorded in every checkpoint and
        # export, so a planner with another set refuses the model (composition.evaluator).
        self.actions = actions
        if actions is not None and actions.num_actions != model.num_actions:
            raise ValueError(
                f"model predicts {model.num_actions} actions, the action set has "
                f"{actions.num_actions}"
            )
        self.device = torch.device(device)
        self.model = model.to(self.device)
        self.renderer = FeatureRenderer(feature_config)
        self.feature_config = self.renderer.config
        if model.in_channels != self.renderer.num_channels:
            raise ValueError(
                f"model takes {model.in_channels} channels, features give "
                f"{self.renderer.num_channels}"
            )
        self.rng = generator if generator is not None else np.random.default_rng(0)
        self.optimizer = torch.optim.AdamW(
            self.model.parameters(), lr=self.cfg.lr, weight_decay=self.cfg.weight_decay
        )
        self.step = 0
        self.cursor = ReplayCursor()
        # Small plain facts a driver wants back on resume (rounds done, weight version, ...).
        self.meta: dict[str, Any] = {}

    # ------------------------------------------------------------------ training
    def _tensors(self, samples: SampleSet, index: np.ndarray):
        x = torch.from_numpy(self.renderer.render(samples.node_batch(index))).to(self.device)
        pi = torch.from_numpy(samples.policy[index].astype(np.float32)).to(self.device)
        r = torch.from_numpy(samples.value[index].astype(np.float32)).to(self.device)
        return x, pi, r

    def train_steps(self, samples: SampleSet, n: int | None = None) -> dict[str, float]:
        """n (default steps_per_round) AdamW steps on minibatches drawn uniformly from samples.

        Returns the mean of each loss term over the steps, and "steps" / "samples".
        """
        n = self.cfg.steps_per_round if n is None else int(n)
        if len(samples) < 2 or n <= 0:  # batch norm needs two samples
            return {"steps": 0.0, "samples": float(len(samples))}
        if self.cfg.policy_temperature is not None:
            samples = samples.relabel(self.cfg.policy_temperature)
        batch = min(self.cfg.batch_size, len(samples))
        self.model.train()
        totals: dict[str, float] = {}
        for _ in range(n):
            index = self.rng.choice(len(samples), size=batch, replace=False)
            x, pi, r = self._tensors(samples, index)
            logits, value = self.model(x)
            terms = policy_value_loss(logits, value, pi, r, self.cfg.value_loss_weight)
            self.optimizer.zero_grad(set_to_none=True)
            terms["loss"].backward()
            if self.cfg.grad_clip_norm is not None:
                nn.utils.clip_grad_norm_(self.model.parameters(), self.cfg.grad_clip_norm)
            self.optimizer.step()
            self.step += 1
            for k, v in terms.items():
                totals[k] = totals.get(k, 0.0) + float(v.detach())
        out = {k: v / n for k, v in totals.items()}
        out.update(steps=float(n), samples=float(len(samples)))
        return out

    @torch.no_grad()
    def evaluate_loss(self, samples: SampleSet, batch_size: int = 256) -> dict[str, float]:
        """eq. (7) terms over all samples, model in eval mode (no update)."""
        self.model.eval()
        sums: dict[str, float] = {}
        for lo in range(0, len(samples), batch_size):
            index = np.arange(lo, min(lo + batch_size, len(samples)))
            x, pi, r = self._tensors(samples, index)
            logits, value = self.model(x)
            for k, v in policy_value_loss(logits, value, pi, r, self.cfg.value_loss_weight).items():
                sums[k] = sums.get(k, 0.0) + float(v) * len(index)
        return {k: v / max(1, len(samples)) for k, v in sums.items()}

    # ------------------------------------------------------------------ weights for actors
    def config_dict(self) -> dict:
        return {
            "learner": asdict(self.cfg),
            "net": self.model.cfg.to_dict(),
            "features": self.feature_config.to_dict(),
            "in_channels": int(self.model.in_channels),
            "num_actions": int(self.model.num_actions),
            "actions": None if self.actions is None else self.actions.to_dict(),
        }

    def export_weights(self) -> dict[str, torch.Tensor]:
        """The model's state dict as CPU tensors (copies), for actors."""
        return {k: v.detach().to("cpu", copy=True) for k, v in self.model.state_dict().items()}

    def export_torchscript(
        self,
        path: str | os.PathLike,
        weights: dict[str, torch.Tensor] | None = None,
        step: int | None = None,
    ) -> Path:
        """A TorchScript file of the model in eval mode, with the feature config as an extra file,
        so a planner loads it without the training code (``checkpoint.load_evaluator``, which
        exports its weights to the compiled forward pass). weights and step:
        an earlier version's (export_weights then), e.g. the one an evaluation chose; default
        the model's now."""
        model, _ = model_from_config(self.config_dict())
        model.load_state_dict(self.export_weights() if weights is None else weights)
        step = self.step if step is None else int(step)
        return write_torchscript(model, path, {"step": step, **self.config_dict()})

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        return {
            "format": CHECKPOINT_FORMAT,
            "step": int(self.step),
            "model": self.model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "rng": {
                "torch": torch.get_rng_state(),
                "numpy": _numpy_state(self.rng),
                "python": _python_state(),
            },
            "cursor": self.cursor.to_dict(),
            "config": self.config_dict(),
            "meta": dict(self.meta),
        }

    def save_checkpoint(self, directory: str | os.PathLike) -> Path:
        """Write ckpt-{step}.pt atomically; prune all but the newest keep_checkpoints."""
        return write_checkpoint(self.state_dict(), directory, self.cfg.keep_checkpoints)

    def load_checkpoint(self, path: str | os.PathLike) -> ReplayCursor:
        """Restore model, optimiser, step, RNG states and cursor; returns the cursor."""
        state = read_checkpoint(path)
        recorded = state["config"].get("actions")
        if self.actions is not None and recorded != self.actions.to_dict():
            raise CheckpointError(
                path,
                f"was trained with the action set {recorded}, this run has "
                f"{self.actions.to_dict()}",
            )
        try:
            self.model.load_state_dict(state["model"])
            self.optimizer.load_state_dict(state["optimizer"])
            rng = state["rng"]
            torch.set_rng_state(rng["torch"])
            self.rng.bit_generator.state = rng["numpy"]
            _set_python_state(rng["python"])
            self.step = int(state["step"])
            self.cursor = ReplayCursor.from_dict(state["cursor"])
            self.meta = dict(state.get("meta", {}))
        except (RuntimeError, KeyError, ValueError, TypeError) as err:
            raise CheckpointError(path, f"does not fit this learner ({err})") from None
        return self.cursor


__all__ = ["Learner", "LearnerConfig", "policy_value_loss"]
