"""The checkpoint format and inference loading: what a learner writes, what a planner loads.

A checkpoint holds only tensors and plain containers (``torch.load(path, weights_only=True)``
reads it): model and optimiser state, the learner step, the RNG states (torch, the learner's numpy
generator as its plain state dict, python's ``random``), the replay cursor, the configs and a small
``meta`` dict of the driver's (its counters). It is written atomically as ``ckpt-{step:09d}.pt``;
the newest few are kept.

A TorchScript export is the model in eval mode with the feature config as an extra file.
``load_evaluator`` reads either kind for inference, whose forward pass runs in the compiled core
from the weights (learning/export.py). Both record
the action set the model was trained with (``config["actions"]``, `ActionSet.to_dict`): the
network's action head means those actions and no others.
"""

from __future__ import annotations

import json
import os
import pickle
import re
import warnings
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import torch
from torch import nn

from parkzero.atomic import atomic_write
from parkzero.errors import UnusableFileError
from parkzero.learning.features import FeatureConfig
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet

CHECKPOINT_FORMAT = "parkzero.checkpoint/1"
TORCHSCRIPT_FORMAT = "parkzero.torchscript/1"
TORCHSCRIPT_META = "parkzero.json"
REQUIRED_KEYS = ("model", "optimizer", "step", "rng", "cursor", "config")
_CKPT_RE = re.compile(r"^ckpt-(\d{9,})\.pt$")


class CheckpointError(UnusableFileError):
    """A checkpoint that cannot be loaded (corrupt, truncated, not a parkzero checkpoint)."""


@contextmanager
def _quiet_torchscript() -> Iterator[None]:
    """torch 2.10+ marks torch.jit deprecated (in favour of torch.export); the brief asks for a
    TorchScript file, so its DeprecationWarnings are silenced here, and only here."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"torch\.jit")
        yield


def checkpoint_path(directory: str | os.PathLike, step: int) -> Path:
    return Path(directory) / f"ckpt-{int(step):09d}.pt"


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


def write_checkpoint(state: dict, directory: str | os.PathLike, keep: int) -> Path:
    """Write state (a learner's state_dict) as ckpt-{step}.pt atomically; prune all but the
    newest `keep`."""
    path = atomic_write(checkpoint_path(directory, state["step"]), lambda fh: torch.save(state, fh))
    for old in list_checkpoints(directory)[:-keep]:
        old.unlink(missing_ok=True)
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
    for key in REQUIRED_KEYS:
        if key not in state:
            raise CheckpointError(path, f"has no {key!r}")
    return state


def model_from_config(config: dict) -> tuple[PolicyValueNet, FeatureConfig]:
    """An (untrained) model and the feature config described by a checkpoint's "config"."""
    features = FeatureConfig.from_dict(config["features"])
    model = PolicyValueNet(
        int(config["in_channels"]), int(config["num_actions"]), NetConfig(**config["net"])
    )
    return model, features


def write_torchscript(model: nn.Module, path: str | os.PathLike, meta: dict) -> Path:
    """A TorchScript file of model (in eval mode) with meta (the checkpoint's "config" and step)
    as an extra file, written atomically."""
    with _quiet_torchscript():
        scripted = torch.jit.script(model.eval())
    extra = {TORCHSCRIPT_META: json.dumps({"format": TORCHSCRIPT_FORMAT, **meta})}

    def write(fh) -> None:
        with _quiet_torchscript():
            torch.jit.save(scripted, fh, _extra_files=extra)

    return atomic_write(path, write)


def _is_torchscript(path: str | os.PathLike) -> bool:
    try:
        with zipfile.ZipFile(path) as zf:
            return any(name.split("/", 1)[-1].startswith("code/") for name in zf.namelist())
    except (zipfile.BadZipFile, OSError):
        return False


def load_evaluator(path: str | os.PathLike) -> NetworkEvaluator:
    """A NetworkEvaluator from a checkpoint (ckpt-*.pt) or a file of write_torchscript: the
    model's weights, exported to the compiled core (learning/export.py), which runs them."""
    if _is_torchscript(path):
        extra = {TORCHSCRIPT_META: ""}
        try:
            with _quiet_torchscript():
                script = torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
            meta = json.loads(extra[TORCHSCRIPT_META])
        except (RuntimeError, ValueError) as err:
            raise CheckpointError(path, f"not a parkzero TorchScript model ({err})") from None
        # The script's state dict has the eager model's keys: only its weights are used.
        model, features = model_from_config(meta)
        model.load_state_dict(script.state_dict())
        return NetworkEvaluator(model, features, actions=meta.get("actions"))
    state = read_checkpoint(path)
    model, features = model_from_config(state["config"])
    model.load_state_dict(state["model"])
    return NetworkEvaluator(model, features, actions=state["config"].get("actions"))


__all__ = [
    "CHECKPOINT_FORMAT",
    "CheckpointError",
    "checkpoint_path",
    "latest_checkpoint",
    "list_checkpoints",
    "load_evaluator",
    "model_from_config",
    "read_checkpoint",
    "write_checkpoint",
    "write_torchscript",
]
