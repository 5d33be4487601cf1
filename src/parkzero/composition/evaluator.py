"""The MCTS leaf evaluator for a `checkpoint` setting: `default` (the shipped model), `none`
(uniform priors, i.e. untrained MCTS) or a path (a checkpoint or a TorchScript export)."""

from __future__ import annotations

from pathlib import Path

from parkzero.errors import ConfigError
from parkzero.planning.common import ActionSet
from parkzero.planning.mcts import Evaluator, UniformEvaluator

DEFAULT_MODEL = Path(__file__).resolve().parents[1] / "models" / "parkzero-default.pt"
_UNIFORM = ("none", "null", "uniform")


def resolve_checkpoint(checkpoint: str | None) -> Path | None:
    """The model file a `checkpoint` setting names; None for the uniform evaluator (`none`, or
    `default` when no model is shipped)."""
    if checkpoint is None or str(checkpoint).lower() in _UNIFORM:
        return None
    if str(checkpoint) == "default":
        return DEFAULT_MODEL if DEFAULT_MODEL.exists() else None
    path = Path(str(checkpoint)).expanduser()
    if not path.exists():
        raise ConfigError(f"checkpoint: file not found: {path}")
    return path


def evaluator_from(model: Path | None, actions: ActionSet) -> Evaluator:
    """The evaluator of a resolved model file (None: uniform); refused unless the model was
    trained with exactly this action set (its head predicts those actions only)."""
    if model is None:
        return UniformEvaluator(actions.num_actions)
    # Only a model needs torch, whose import takes about 3 s on this machine
    # (python -X importtime -c 'import torch'): Hybrid A* and untrained MCTS do without it.
    from parkzero.learning.checkpoint import load_evaluator

    evaluator = load_evaluator(model)
    trained = getattr(evaluator, "actions", None)
    wanted = actions.to_dict()
    if trained is None:
        raise ConfigError(
            f"checkpoint {model} records no action set (a model from before they were recorded); "
            f"retrain it with actions={wanted}"
        )
    if trained != wanted:
        differ = ", ".join(
            f"actions.{k}={trained.get(k)!r} (planner: {v!r})"
            for k, v in wanted.items()
            if trained.get(k) != v
        )
        raise ConfigError(f"checkpoint {model} was trained with another action set: {differ}")
    return evaluator


def model_label(model: Path | None) -> str:
    """How rows and summaries name the evaluator."""
    return "uniform" if model is None else str(model)


def make_evaluator(checkpoint: str | None, actions: ActionSet) -> tuple[Evaluator, str]:
    """resolve_checkpoint, then evaluator_from; also returns the model's label."""
    model = resolve_checkpoint(checkpoint)
    return evaluator_from(model, actions), model_label(model)


__all__ = [
    "DEFAULT_MODEL",
    "evaluator_from",
    "make_evaluator",
    "model_label",
    "resolve_checkpoint",
]
