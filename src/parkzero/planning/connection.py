"""Goal connection ("analytic expansion"), shared by both planners: a collision-free Reeds–Shepp
(or Dubins) shot between a search node and the search's target.

The candidate words are ranked by their C_path without the safety term, the junction with the tree
included (a lower bound of their full cost), and the best few are sampled and checked in rank
order, each only while it can still beat the best free word found (its lower bound below that
word's full cost). Checking is coarse first (every 5th pose, 0.5 m apart at the default spacing:
most shots collide, and a fifth of the poses shows it), then every pose; the cheapest free word by
full cost is the shot. The result equals checking every pose of every candidate.

It runs in the compiled core (core/analytic_expansion.cpp, which the core's Hybrid A* loop calls
too); this class is its facade, tests/planning/connection_reference.py the numpy oracle it equals.
Both planners use one connector so that their goal shots, and so their path qualities, compare like
with like.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from parkzero import _core
from parkzero.planning import reeds_shepp
from parkzero.planning.common import Connector, Direction
from parkzero.planning.costs import CostWeights
from parkzero.vehicle import VehicleParams

ROOT_ACTION = -1  # action id of a root (no arriving motion)


@dataclass(frozen=True, slots=True)
class Shot:
    """A collision-free connection in driving order: poses with gear [K, 4], and its cost (C_path
    of the shot, the junction with the tree included)."""

    path: np.ndarray
    cost: float


def cost_weights(cost: CostWeights) -> tuple[float, float, float, float, float, float]:
    """The weights in the order the core takes them."""
    return (
        cost.forward_per_m,
        cost.reverse_per_m,
        cost.gear_change,
        cost.steer_change_per_rad,
        cost.safety_per_m,
        cost.safety_threshold_m,
    )


@functools.lru_cache(maxsize=32)
def _connector_core(
    forward: bool,
    dubins: bool,
    radius_m: float,
    max_steer_rad: float,
    drive_gear: tuple[float, ...],
    steer_rad: tuple[float, ...],
    weights: tuple[float, float, float, float, float, float],
    max_words: int,
    spacing_m: float,
    max_length_m: float,
    slack_m: float,
) -> _core.GoalConnectorCore:
    """The core's connector for these settings, built once and shared: it holds no state of a
    scene or a search (the core copies it into each search), and building it per plan cost part
    of the set-up that counts in the planners' times."""
    return _core.GoalConnectorCore(
        forward=forward,
        dubins=dubins,
        radius_m=radius_m,
        max_steer_rad=max_steer_rad,
        drive_gear=np.asarray(drive_gear, dtype=float),
        steer_rad=np.asarray(steer_rad, dtype=float),
        weights=weights,
        max_words=max_words,
        spacing_m=spacing_m,
        max_length_m=max_length_m,
        slack_m=slack_m,
    )


class GoalConnector:
    """Cheapest collision-free shot from a node to the target among the best-ranked words.

    `drive_gear` [A] and `steer_rad` [A] are the gear the car drives each action in and its
    front-wheel angle: the junction between the word and the node's arriving motion costs a gear
    or steering change like any other.
    """

    def __init__(
        self,
        *,
        world,
        vehicle: VehicleParams,
        cost: CostWeights,
        direction: Direction,
        connector: Connector,
        drive_gear: np.ndarray,
        steer_rad: np.ndarray,
        max_words: int,
        spacing_m: float = 0.1,
        max_length_m: float = math.inf,
    ) -> None:
        self.world = world
        self.weights = cost
        self.forward = Direction(direction) == Direction.FORWARD
        self.core = _connector_core(
            self.forward,
            Connector(connector) == Connector.DUBINS,
            vehicle.min_turning_radius_m,
            vehicle.max_steer_rad,
            tuple(np.asarray(drive_gear, dtype=float).tolist()),
            tuple(np.asarray(steer_rad, dtype=float).tolist()),
            cost_weights(cost),
            max_words,
            spacing_m,
            max_length_m,
            world.clearance_slack_m,
        )

    def base_cost(self, word: reeds_shepp.Word, node_action: int) -> float:
        """C_path of a candidate word without its safety term, the junction with the tree
        included (inf for a word of formula noise alone)."""
        return self.core.base_cost(word, node_action)

    def connect(
        self, pose: np.ndarray, node_action: int, target: np.ndarray, budget: float = math.inf
    ) -> Shot | None:
        """Cheapest collision-free word between pose and target (driving order) under budget."""
        path, cost, counts = self.core.connect(
            self.world.core, pose, int(node_action), target, budget
        )
        self.world.stats.add(counts)
        return None if path is None else Shot(path, cost)

    def connect_many(
        self, poses: np.ndarray, node_actions, target: np.ndarray, budget: float = math.inf
    ) -> list[Shot | None]:
        """`connect` for several nodes [N, 3]: a word's verdict depends only on its own poses, so
        each node's result is the one `connect` returns for it alone."""
        return [
            self.connect(pose, action, target, budget)
            for pose, action in zip(np.asarray(poses), node_actions, strict=True)
        ]


__all__ = ["ROOT_ACTION", "GoalConnector", "Shot", "cost_weights"]
