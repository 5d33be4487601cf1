"""Leaf evaluators: a batch of nodes in, priors [B, A] and values [B] out (Fig. 3 (e))."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from parkzero import _core
from parkzero.scenario import Scenario


@dataclass(frozen=True, slots=True)
class NodeBatch:
    """The state of B nodes, possibly from different trees (lockstep self-play).

    scenes[scene_index[b]] is node b's scenario; target_pose is where its search must arrive
    (the goal, or the start when searching from the parking spot out).
    """

    scenes: tuple[Scenario, ...]
    scene_index: np.ndarray  # [B] int
    pose: np.ndarray  # [B, 3]
    parent_pose: np.ndarray  # [B, 3] (the node's own pose at a root)
    target_pose: np.ndarray  # [B, 3]
    gear: np.ndarray  # [B] +1 / -1, 0 at a root
    steer_rad: np.ndarray  # [B]
    parent_gear: np.ndarray  # [B]
    parent_steer_rad: np.ndarray  # [B]

    def __len__(self) -> int:
        return len(self.pose)


@dataclass(frozen=True, slots=True)
class Evaluation:
    priors: np.ndarray  # [B, A], rows sum to 1
    values: np.ndarray  # [B] in [0, 1]: chance the node lies on a good path


@runtime_checkable
class Evaluator(Protocol):
    """What a search's leaves are evaluated by. An evaluator may also offer
    `core_leaves(scenario, target) -> parkzero._core.LeafEvaluator | None`: the same evaluation
    in the compiled core for one search on one scenario, with which a planning search runs its
    whole loop there (`Search.run`) instead of one Python round per batch of leaves."""

    num_actions: int

    def evaluate(self, batch: NodeBatch) -> Evaluation: ...


@dataclass(slots=True)
class UniformEvaluator:
    """No network: uniform priors and one constant value, i.e. untrained MCTS."""

    num_actions: int
    value: float = 0.5

    def evaluate(self, batch: NodeBatch) -> Evaluation:
        b = len(batch)
        return Evaluation(
            np.full((b, self.num_actions), 1.0 / self.num_actions), np.full(b, self.value)
        )

    def core_leaves(self, scenario: Scenario, target: np.ndarray) -> _core.LeafEvaluator | None:
        """This evaluation in the core (the same priors and value); None for a subclass that
        evaluates otherwise, whose own evaluate must run."""
        if type(self).evaluate is not UniformEvaluator.evaluate:
            return None
        return _core.LeafEvaluator.uniform(self.num_actions, float(self.value))
