"""The learner: eq. (7) training steps, atomic checkpoints, weights and TorchScript for actors.

Loss, eq. (7): -pi^T log p (cross-entropy of the policy logits against the soft eq. (6) target) +
value_loss_weight * (v - r)^2, averaged over the minibatch. Weight decay is AdamW's decoupled decay
(not an L2 term in the loss), so the reported losses are the paper's terms alone.

A checkpoint holds only tensors and plain containers (``torch.load(path, weights_only=True)``
reads it): model and optimiser state, the learner step, the RNG states (torch, the learner's numpy
generator as its plain state dict, python's ``random``), the replay cursor, the configs and a small
``meta`` dict of the driver's (rounds done). It is written to a hidden temp name and renamed; the
newest keep_checkpoints are kept.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import random
import re
import uuid
import warnings
import zipfile
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from parkzero.errors import ParkzeroError
from parkzero.learning.features import FeatureConfig, FeatureRenderer
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet
from parkzero.learning.replay import ReplayCursor
from parkzero.learning.samples import SampleSet

CHECKPOINT_FORMAT = "parkzero.checkpoint/1"
TORCHSCRIPT_META = "parkzero.json"
_CKPT_RE = re.compile(r"^ckpt-(\d{9,})\.pt$")


class CheckpointError(ParkzeroError, RuntimeError):
    """A checkpoint that cannot be loaded (corrupt, truncated, not a parkzero checkpoint)."""

    def __init__(self, path: str | os.PathLike, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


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


@contextmanager
def _quiet_torchscript():
    """torch 2.10+ marks torch.jit deprecated (in favour of torch.export); the brief asks for a
    TorchScript file, so its DeprecationWarnings are silenced here, and only here."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"torch\.jit")
        yield


def _atomic_save(
    obj: Any, path: Path, *, torchscript: nn.Module | None = None, extra_files: dict | None = None
) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".tmp-{path.stem}-{os.getpid()}-{uuid.uuid4().hex[:8]}{path.suffix}"
    try:
        if torchscript is not None:
            with _quiet_torchscript():
                torch.jit.save(torchscript, str(tmp), _extra_files=extra_files or {})
        else:
            torch.save(obj, tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass
    return path


def read_checkpoint(path: str | os.PathLike) -> dict:
    """The checkpoint's contents (weights_only load on CPU); CheckpointError if unusable."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except (
        RuntimeError,
        EOFError,
        OSError,
        ValueError,
        pickle.UnpicklingError,
        zipfile.BadZipFile,
    ) as err:
        raise CheckpointError(path, f"cannot be read ({type(err).__name__}: {err})") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(path, f"not a {CHECKPOINT_FORMAT} checkpoint")
    for key in ("model", "optimizer", "step", "rng", "cursor", "config"):
        if key not in state:
            raise CheckpointError(path, f"has no {key!r}")
    return state


def list_checkpoints(directory: str | os.PathLike) -> list[Path]:
    """Checkpoints in directory, oldest (lowest step) first; temp files are not listed."""
    d = Path(directory)
    if not d.is_dir():
        return []
    found = sorted((int(m[1]), name) for name in os.listdir(d) if (m := _CKPT_RE.match(name)))
    return [d / name for _, name in found]


def latest_checkpoint(directory: str | os.PathLike) -> Path | None:
    found = list_checkpoints(directory)
    return found[-1] if found else None


def model_from_config(config: dict) -> tuple[PolicyValueNet, FeatureConfig]:
    """An (untrained) model and the feature config described by a checkpoint's "config"."""
    features = FeatureConfig(**config["features"])
    model = PolicyValueNet(
        int(config["in_channels"]), int(config["num_actions"]), NetConfig(**config["net"])
    )
    return model, features


class Learner:
    """Trains a PolicyValueNet on SampleSets; saves and restores everything a resume needs."""

    def __init__(
        self,
        model: PolicyValueNet,
        feature_config: FeatureConfig | None = None,
        cfg: LearnerConfig | None = None,
        device: str | torch.device = "cpu",
        generator: np.random.Generator | None = None,
    ) -> None:
        self.cfg = cfg if cfg is not None else LearnerConfig()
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
        }

    def export_weights(self) -> dict[str, torch.Tensor]:
        """The model's state dict as CPU tensors (copies), for actors."""
        return {k: v.detach().to("cpu", copy=True) for k, v in self.model.state_dict().items()}

    def export_torchscript(self, path: str | os.PathLike) -> Path:
        """A TorchScript file of the model in eval mode, with the feature config as an extra file,
        so a planner runs it with torch alone (``load_evaluator``)."""
        model, _ = model_from_config(self.config_dict())
        model.load_state_dict(self.export_weights())
        with _quiet_torchscript():
            scripted = torch.jit.script(model.eval())
        meta = {"format": "parkzero.torchscript/1", "step": self.step, **self.config_dict()}
        return _atomic_save(
            None, Path(path), torchscript=scripted, extra_files={TORCHSCRIPT_META: json.dumps(meta)}
        )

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
        path = _atomic_save(self.state_dict(), Path(directory) / f"ckpt-{self.step:09d}.pt")
        for old in list_checkpoints(directory)[: -self.cfg.keep_checkpoints]:
            old.unlink(missing_ok=True)
        return path

    def load_checkpoint(self, path: str | os.PathLike) -> ReplayCursor:
        """Restore model, optimiser, step, RNG states and cursor; returns the cursor."""
        state = read_checkpoint(path)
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

    @staticmethod
    def from_checkpoint(
        path: str | os.PathLike,
        device: str | torch.device = "cpu",
        generator: np.random.Generator | None = None,
    ) -> Learner:
        """A learner built from the configs inside a checkpoint, then restored from it."""
        state = read_checkpoint(path)
        model, features = model_from_config(state["config"])
        learner = Learner(
            model, features, LearnerConfig(**state["config"]["learner"]), device, generator
        )
        learner.load_checkpoint(path)
        return learner


def _is_torchscript(path: str | os.PathLike) -> bool:
    try:
        with zipfile.ZipFile(path) as zf:
            return any(name.split("/", 1)[-1].startswith("code/") for name in zf.namelist())
    except (zipfile.BadZipFile, OSError):
        return False


def load_evaluator(path: str | os.PathLike, device: str | torch.device = "cpu") -> NetworkEvaluator:
    """A NetworkEvaluator from a checkpoint (ckpt-*.pt) or a file of export_torchscript."""
    if _is_torchscript(path):
        extra = {TORCHSCRIPT_META: ""}
        try:
            with _quiet_torchscript():
                model = torch.jit.load(str(path), map_location=device, _extra_files=extra)
            meta = json.loads(extra[TORCHSCRIPT_META])
        except (RuntimeError, ValueError) as err:
            raise CheckpointError(path, f"not a parkzero TorchScript model ({err})") from None
        # For inference only: freezing folds batch norm into the convolutions and inlines the
        # weights, a sixth off a batch-1 forward pass of the shipped net (scripts/bench_net.py --shipped).
        model = torch.jit.freeze(model.eval())
        return NetworkEvaluator(
            model, FeatureConfig(**meta["features"]), device, num_actions=int(meta["num_actions"])
        )
    state = read_checkpoint(path)
    model, features = model_from_config(state["config"])
    model.load_state_dict(state["model"])
    return NetworkEvaluator(model, features, device)


__all__ = [
    "CHECKPOINT_FORMAT",
    "CheckpointError",
    "Learner",
    "LearnerConfig",
    "latest_checkpoint",
    "list_checkpoints",
    "load_evaluator",
    "model_from_config",
    "policy_value_loss",
    "read_checkpoint",
]
