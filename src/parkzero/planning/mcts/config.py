"""MCTS settings."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from parkzero.planning.common import ActionSet, Connector, Direction, Discretisation
from parkzero.planning.costs import CostWeights


class SearchMode(str, enum.Enum):
    """PLANNING stops by the stop rule and returns the best path; TRAINING runs to the paper's
    termination (fully expanded, node/time limit, or K = num_paths paths found) with root Dirichlet
    noise on, and keeps the tree for sample extraction."""

    PLANNING = "planning"
    TRAINING = "training"


class FirstPlayUrgency(str, enum.Enum):
    ZERO = "zero"  # Q of an unvisited action = 0, as eq. (4) reads literally
    PARENT = (
        "parent"  # Q of an unvisited action = the parent's stored value (common in AlphaZero ports)
    )


@dataclass(frozen=True, slots=True)
class MCTSConfig:
    actions: ActionSet = field(default_factory=ActionSet)
    discretisation: Discretisation = field(default_factory=Discretisation)
    cost: CostWeights = field(default_factory=CostWeights)
    mode: SearchMode = SearchMode.PLANNING
    direction: Direction = Direction.FROM_GOAL  # from the parking spot out, as the paper deploys it
    connector: Connector = Connector.REEDS_SHEPP
    c_puct: float = 1.25
    # eq. (5): V = alpha0 * v - C_path / cost_scale (C_path >= 0 here, the paper's negative reward),
    # clipped to [-1, 1]. An unconnected node's C_path is only the cost so far, which makes every
    # node near the root look better than any complete path: with cost_to_go_weight w > 0 it is
    # C_path + w * h, h the node's obstacle-aware 2-D distance to the destination (Hybrid A*'s grid
    # heuristic at route_resolution_m, the features' route grid), so V estimates the whole path's
    # cost as A*'s f = g + h does. cost_scale ~ the cost of the longest car-park manoeuvres (70-160)
    # keeps V off its clip there. Both chosen on lot extreme val (docs/results.md); the paper's
    # form is w = 0 (conf/planner/mcts_paper.yaml). w = 2 plans with fewer iterations to the
    # quality than 1 on the lot val scenes (81 fewer, 16 more) and no worse on aisles; 3 and 0.5
    # did worse. Self-play keeps w = 1, as the shipped model was trained (conf/train.yaml).
    value_weight: float = 1.0
    cost_scale: float = 150.0
    cost_to_go_weight: float = 2.0
    route_resolution_m: float = 1.0
    fpu: FirstPlayUrgency = FirstPlayUrgency.PARENT
    time_limit_s: float = 10.0
    max_expansions: int = 50_000
    num_paths: int = 1  # stop after this many distinct connected nodes (K)
    target_cost: float | None = None  # stop as soon as the best path costs at most this
    max_connect_words: int = 3  # Reeds-Shepp words checked (cheapest by cost bound first) per test
    max_connect_length_m: float = 40.0
    # After a leaf is evaluated, also test the connection of its this-many most probable children
    # (by the new priors), so a path through a child is found one or more iterations before the
    # search would select that child: the search makes the same selections and finds a path in
    # no more iterations (README, Results). 0 = test only the selected leaf, as the paper does
    # (conf/planner/mcts_paper.yaml). 2 since plans evaluate one leaf a call: on the lot val
    # scenes 3 found the median plan as fast but its extra shots cost the long searches their
    # iterations (quality met 152 against 154 of 162, p90 1.5 against 1.0 s; docs/results.md).
    connect_children: int = 2
    # Planning mode only: a found path that is the cheapest the tree has found (by its own cost)
    # is smoothed (core/path_shortcut.hpp) before it counts: stretches of it, ending every
    # shortcut_anchor_m of path, at its gear changes and at its end, replaced by the cheapest
    # collision-free Reeds-Shepp word between their ends where that costs less. One pass per
    # radius in shortcut_radius_scales (multiples of the car's tightest turning radius), in
    # order, cycled while a cycle lowers the cost: a word at full lock steers 0.75 rad at each
    # junction of its arcs, a wider one less where there is room, and the tight pass fits what
    # is left. Up to shortcut_tries words a path and, all paths together, shortcut_tries plus
    # one a search iteration (a word costs about a tenth of an iteration); it stops once the
    # path meets target_cost. A tree path of whole 2 m motions at seven wheel angles weaves;
    # one word over the stretch does not. The tree keeps each path's own cost for eq. (5), so
    # the search makes the same decisions and stops sooner (docs/results.md). 0: off (the
    # paper; and self-play, whose targets are the tree's own paths, never shortcuts).
    shortcut_tries: int = 2000
    shortcut_anchor_m: float = 2.0
    shortcut_radius_scales: tuple[float, ...] = (2.0, 1.5, 1.0)
    # Planning mode only: once a path is found, a selected leaf that cannot lead to a cheaper
    # one is trimmed instead of expanded (branch and bound), and valued by eq. (5) without the
    # network's term (v = 0) so that its ancestors learn the region is worth less: its C_path
    # so far plus a lower bound of the rest (the shortest Reeds-Shepp length to the target at
    # the tightest action's radius, at the cheaper gear's cost per metre) is at least the
    # cheapest found path's own cost, before its shortcut. A search
    # held to a quality (target_cost) or asked for more paths spends its iterations where a
    # cheaper path can still be (docs/results.md). False: the paper's loop; self-play, which
    # plays on, never prunes.
    prune_dominated: bool = True
    # Planning mode only: select up to this many leaves before one batched evaluator call, each
    # selection seeing the ones before it as losses in flight (virtual loss: every edge on the way
    # to a waiting leaf counts one more visit of value virtual_loss_value). 1, the paper's loop,
    # since a plan's loop runs in the core: a batch of 8 saved a round trip per leaf but spread
    # its selections over siblings, and on car parks it needs half again the iterations to the
    # quality (84 against 56, lot val median; docs/results.md). Training mode batches across
    # searches instead (run_lockstep); parkzero-train refuses another value for self-play.
    leaf_batch: int = 1
    virtual_loss_value: float = -1.0
    dirichlet_alpha: float = 0.3
    dirichlet_fraction: float = 0.25
    seed: int = 0

    def __post_init__(self) -> None:
        def check(name: str, ok: bool) -> None:
            if not ok:
                raise ValueError(f"mcts.{name} has an invalid value {getattr(self, name)!r}")

        for name in (
            "c_puct",
            "cost_scale",
            "time_limit_s",
            "max_connect_length_m",
            "route_resolution_m",
            "shortcut_anchor_m",
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"mcts.{name} must be > 0, got {value!r}")
        check("value_weight", math.isfinite(self.value_weight) and self.value_weight >= 0)
        check(
            "cost_to_go_weight",
            math.isfinite(self.cost_to_go_weight) and self.cost_to_go_weight >= 0,
        )
        for name in ("max_expansions", "num_paths", "max_connect_words"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"mcts.{name} must be an integer >= 1, got {value!r}")
        lb = self.leaf_batch
        if isinstance(lb, bool) or not (isinstance(lb, int) and lb >= 1):
            raise ValueError(f"mcts.leaf_batch must be an integer >= 1, got {self.leaf_batch!r}")
        check("virtual_loss_value", -1.0 <= self.virtual_loss_value <= 1.0)
        if not (isinstance(self.connect_children, int) and self.connect_children >= 0):
            raise ValueError(
                f"mcts.connect_children must be an integer >= 0, got {self.connect_children!r}"
            )
        check("prune_dominated", isinstance(self.prune_dominated, bool))
        scales = self.shortcut_radius_scales
        if not (
            isinstance(scales, tuple)
            and scales
            and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                for x in scales
            )
            and min(scales) >= 1
        ):
            raise ValueError(
                "mcts.shortcut_radius_scales must be a non-empty list of numbers >= 1 (a word"
                f" no tighter than the car can turn), got {scales!r}"
            )
        if isinstance(self.shortcut_tries, bool) or not (
            isinstance(self.shortcut_tries, int) and self.shortcut_tries >= 0
        ):
            raise ValueError(
                f"mcts.shortcut_tries must be an integer >= 0, got {self.shortcut_tries!r}"
            )
        check("dirichlet_alpha", self.dirichlet_alpha > 0)
        check("dirichlet_fraction", 0 <= self.dirichlet_fraction <= 1)
        if self.target_cost is not None and not (
            math.isfinite(self.target_cost) and self.target_cost > 0
        ):
            raise ValueError(f"mcts.target_cost must be > 0 or null, got {self.target_cost!r}")
