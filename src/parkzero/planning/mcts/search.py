"""One MCTS search over a scenario, and many of them advanced in lockstep.

Each iteration: 1) selection by eq. (4) PUCT down to an UNEXPLORED node; 2) expansion: every action
advanced by the bicycle model at once, children trimmed on collision / bounds / repeated cell;
2.1) connection: the cheapest collision-free Reeds-Shepp (or Dubins) shot to the destination; 3) simulation:
V = alpha0 * v - (C_path + w h) / scale, eq. (5) with the cost-to-go estimate w h (MCTSConfig), v from
the evaluator; 4) backpropagation, Alg. 1.
With `connect_children` > 0 the connection of the leaf's most probable children is tested too, once
the evaluation gives their priors. That touches no statistic (a child is backed up only once it is
selected), so the search makes the same selections and needs no more iterations for any path; the
price is the extra shots.
Steps 1, 2 and 2.1 need no network, so a round collects leaves first (planning: up to leaf_batch
of one search under virtual loss; self-play: one from each of many searches) and one batched
evaluator call serves them all: one batching path (`_round`) for both.
The whole iteration loop is the compiled core's (core/mcts_search.cpp, _core.MctsSearch: the tree,
selection, expansion, goal shots, backup, candidates and stop rules); a round is its `collect`,
the evaluator call, and its `finish`. What stays Python is the batching across searches, the
root's Dirichlet noise (drawn from the search's numpy generator) and the result.
tests/planning/mcts/mcts_reference.py holds the Python loop the core replaced, as its oracle.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from parkzero import _core
from parkzero.collision import CollisionWorld
from parkzero.planning.common import Direction, PlanResult, action_arrays
from parkzero.planning.connection import GoalConnector, cost_weights
from parkzero.planning.costs import STEER_CHANGE_EPS_RAD
from parkzero.planning.heuristics import route_grid
from parkzero.planning.mcts.config import FirstPlayUrgency, MCTSConfig, SearchMode
from parkzero.planning.mcts.evaluators import Evaluation, Evaluator, NodeBatch
from parkzero.planning.mcts.tree import ROOT, UNEXPLORED, Tree
from parkzero.planning.paths import cost_of
from parkzero.scenario import Scenario

_SAMPLE_SPACING_M = 0.1  # vehicle.arc_samples' default: the expander's (and tree_poses_to's)


def shortcut_anchor_every(cfg: MCTSConfig) -> int:
    """The shortcut's anchor spacing in path poses (a path's poses lie _SAMPLE_SPACING_M apart)."""
    return max(1, round(cfg.shortcut_anchor_m / _SAMPLE_SPACING_M))


@dataclass(slots=True)
class Candidate:
    """A complete path found through a connected node: its C_path, when it was found (seconds from
    the search's start) and its poses in driving order."""

    node: int
    cost: float
    time_s: float
    path: np.ndarray  # [K, 4] driving order


@dataclass(frozen=True, slots=True)
class SearchParts:
    """What one search is built from: the action set's arrays, the root and the target, the goal
    connector and the expander's settings (shared by `Search` and the tests' Python loop)."""

    num_actions: int
    action_steer: np.ndarray
    action_distance: np.ndarray
    action_curvature: np.ndarray
    action_gear: np.ndarray
    # Searching from the spot out replays motions backwards in time: the car drives each of them
    # in the other gear, so costs use the flipped gear.
    drive_sign: float
    root_pose: np.ndarray
    target: np.ndarray
    connector: GoalConnector

    @classmethod
    def of(cls, scenario: Scenario, world: CollisionWorld, cfg: MCTSConfig) -> SearchParts:
        vehicle = scenario.vehicle
        steer, distance, curvature, gear = action_arrays(
            cfg.actions, vehicle.max_steer_rad, vehicle.wheelbase_m
        )
        drive_sign = 1.0 if cfg.direction == Direction.FORWARD else -1.0
        if cfg.direction == Direction.FORWARD:
            root_pose, target = scenario.start.as_array(), scenario.goal.as_array()
        else:
            root_pose, target = scenario.goal.as_array(), scenario.start.as_array()
        connector = GoalConnector(
            world=world,
            vehicle=vehicle,
            cost=cfg.cost,
            direction=cfg.direction,
            connector=cfg.connector,
            drive_gear=gear * int(drive_sign),
            steer_rad=steer,
            max_words=cfg.max_connect_words,
            max_length_m=cfg.max_connect_length_m,
        )
        return cls(
            cfg.actions.num_actions,
            steer,
            distance,
            curvature,
            gear,
            drive_sign,
            root_pose,
            target,
            connector,
        )

    def expander(self, cfg: MCTSConfig, world: CollisionWorld) -> _core.MctsExpander:
        """The core's leaf expansion over these actions, the root's cell held first."""
        cells = cfg.discretisation
        return _core.MctsExpander(
            self.action_curvature,
            self.action_distance,
            self.action_steer,
            self.action_gear,
            self.drive_sign,
            _SAMPLE_SPACING_M,
            (
                cfg.actions.shortens,
                cfg.actions.cut_levels(self.samples_per_step()),
                cfg.actions.step_m,
                cfg.actions.min_step_m,
            ),
            (cells.xy_m, cells.num_yaw_bins, cells.tight_factor),
            cost_weights(cfg.cost),
            STEER_CHANGE_EPS_RAD,
            world.clearance_slack_m,
            tuple(self.root_pose),
        )

    def samples_per_step(self) -> int:
        """K of vehicle.arc_samples for the action set's whole steps."""
        longest = float(np.max(np.abs(self.action_distance)))
        return max(1, math.ceil(longest / _SAMPLE_SPACING_M - 1e-9))


@dataclass
class Search:
    """The state of one search, the core's `MctsSearch`; `step()` runs one round with its own
    evaluator call."""

    scenario: Scenario
    world: CollisionWorld
    config: MCTSConfig
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))

    def __post_init__(self) -> None:
        # The clock starts here: the set-up (the route grid, the connector, the expander) counts
        # in the search's times and its time limit, as Hybrid A*'s set-up counts in its.
        started = time.perf_counter()
        cfg, self.vehicle = self.config, self.scenario.vehicle
        parts = SearchParts.of(self.scenario, self.world, cfg)
        self.num_actions, self.target = parts.num_actions, parts.target
        route = None
        if cfg.cost_to_go_weight > 0:
            route = route_grid(self.scenario, parts.target, cfg.route_resolution_m).core_grid
        self.core = _core.MctsSearch(
            expander=parts.expander(cfg, self.world),
            connector=parts.connector.core,
            root_pose=tuple(parts.root_pose),
            target=tuple(parts.target),
            planning=cfg.mode == SearchMode.PLANNING,
            c_puct=cfg.c_puct,
            fpu_parent=cfg.fpu == FirstPlayUrgency.PARENT,
            virtual_loss_value=cfg.virtual_loss_value,
            leaf_batch=cfg.leaf_batch,
            connect_children=cfg.connect_children,
            num_paths=cfg.num_paths,
            target_cost=cfg.target_cost,
            max_expansions=cfg.max_expansions,
            time_limit_s=cfg.time_limit_s,
            value_weight=cfg.value_weight,
            cost_scale=cfg.cost_scale,
            forward=cfg.direction == Direction.FORWARD,
            wheelbase_m=self.vehicle.wheelbase_m,
            weights=cost_weights(cfg.cost),
            steer_change_eps_rad=STEER_CHANGE_EPS_RAD,
            cost_to_go_weight=cfg.cost_to_go_weight,
            route=route,
            shortcut_tries=cfg.shortcut_tries,
            shortcut_anchor_every=shortcut_anchor_every(cfg),
            shortcut_radius_scales=list(cfg.shortcut_radius_scales),
            prune_dominated=cfg.prune_dominated,
            setup_s=time.perf_counter() - started,
        )
        # One wrapper of the core's tree for the search's life: batch_of tells trees apart by it.
        self.tree: Tree = self.core.tree
        self._candidates: list[Candidate] = []

    # ------------------------------------------------------------------ what the core found
    @property
    def candidates(self) -> list[Candidate]:
        """Complete paths found, in search order (the core's, converted once each)."""
        found = self.core.candidates(len(self._candidates))
        self._candidates += [Candidate(*c) for c in found]
        return self._candidates

    @property
    def best(self) -> Candidate | None:
        """The cheapest candidate so far (the first of equal ones)."""
        return None if self.core.best < 0 else self.candidates[self.core.best]

    @property
    def improvements(self) -> list[tuple[float, float, int]]:
        """(time_s, cost, iterations) of each new best candidate."""
        return self.core.improvements

    @property
    def expansions(self) -> int:
        return self.core.expansions

    @property
    def simulations(self) -> int:
        return self.core.simulations

    @property
    def pruned(self) -> int:
        """Selected leaves trimmed as unable to lead to a cheaper path (MCTSConfig.prune_dominated);
        not counted in `expansions`."""
        return self.core.pruned

    @property
    def stop_reason(self) -> str:
        return self.core.stop_reason

    def elapsed_s(self) -> float:
        """Seconds since the search was created (the core's steady clock)."""
        return self.core.elapsed_s()

    def done(self) -> bool:
        """A stop rule holds: root exhausted, target_cost, num_paths, max_expansions, time_limit."""
        return self.core.done()

    def tree_poses_to(self, node: int) -> np.ndarray:
        """Poses [K, 3] along the tree's motions from the root to `node` (0.1 m apart)."""
        return self.core.tree_poses_to(node)

    # ------------------------------------------------------------------ one round, in halves
    def collect(self) -> list[int]:
        """1), 2) and 2.1) for this search's share of one batched evaluation (in planning mode up
        to leaf_batch leaves under virtual loss, in training mode one); the leaves to evaluate."""
        leaves, counts = self.core.collect(self.world.core)
        self.world.stats.add(counts)
        return leaves.tolist()

    def finish(self, leaves: list[int], priors: np.ndarray, values: np.ndarray) -> None:
        """The evaluation of the collected leaves: priors (at a training search's root mixed with
        Dirichlet noise first), 3) simulation values, 4) backpropagation, then the connection of
        every leaf's likeliest children."""
        p = np.array(priors, dtype=float)
        if self.config.mode == SearchMode.TRAINING and ROOT in leaves:
            i = leaves.index(ROOT)
            noise = self.rng.dirichlet([self.config.dirichlet_alpha] * self.num_actions)
            share = self.config.dirichlet_fraction
            p[i] = (1 - share) * p[i] + share * noise
        counts = self.core.finish(self.world.core, leaves, p, np.asarray(values, dtype=float))
        self.world.stats.add(counts)

    def node_batch(self, leaves: list[int]) -> NodeBatch:
        return batch_of([(self, leaf) for leaf in leaves])

    def step(self, evaluator: Evaluator) -> None:
        """One round: up to leaf_batch iterations (one in training mode), one evaluator call."""
        _round([self], evaluator)

    def run(self, evaluator: Evaluator) -> None:
        """Runs the search until a stop rule holds. A planning search whose evaluator has a core
        form (`core_leaves`) runs its whole loop in the core, the same rounds without a Python
        round trip per batch of leaves; any other search round by round (`run_lockstep`)."""
        core_leaves = getattr(evaluator, "core_leaves", None)
        leaves = None
        if self.config.mode == SearchMode.PLANNING and core_leaves is not None:
            leaves = core_leaves(self.scenario, self.target)
        if leaves is None:
            run_lockstep([self], evaluator)
            return
        self.world.stats.add(self.core.run(self.world.core, leaves))

    # ------------------------------------------------------------------ result
    def result(self) -> PlanResult:
        best = self.best
        tree = self.tree
        explored = tree.status[: tree.size] != UNEXPLORED
        visited = tree.pose[: tree.size][explored]
        if best is None:
            return PlanResult(
                False,
                "mcts",
                self.elapsed_s(),
                self.expansions,
                np.zeros((0, 4)),
                stop_reason=self.stop_reason,
                visited_poses=visited,
            )
        cost = cost_of(best.path, self.world, self.vehicle, self.config.cost)
        return PlanResult(
            True,
            "mcts",
            self.elapsed_s(),
            self.expansions,
            best.path,
            cost,
            time_to_first_s=self.candidates[0].time_s,
            improvements=tuple(self.improvements),
            stop_reason=self.stop_reason,
            visited_poses=visited,
        )

    def good_nodes(self) -> np.ndarray:
        """Nodes that lie on a found path (root to each connected node)."""
        good: set[int] = set()
        for c in self.candidates:
            good.update(self.tree.path_to(c.node))
        return np.array(sorted(good), dtype=np.int64)


def _distinct(objects: list) -> tuple[list, list[int]]:
    """The distinct objects by identity, in first-seen order, and each object's index into them."""
    index_of: dict[int, int] = {}
    distinct: list = []
    rows = []
    for obj in objects:
        row = index_of.setdefault(id(obj), len(distinct))
        if row == len(distinct):
            distinct.append(obj)
        rows.append(row)
    return distinct, rows


def batch_of(items: list[tuple[Search, int]]) -> NodeBatch:
    """A NodeBatch of (search, node) pairs, scenes deduplicated; the core fills the arrays.

    Built per search, not per item: a round's items come from a few searches (planning's one,
    a lockstep's one each), and numpy indexes the per-search rows out to the items in one go
    (a per-item loop of numpy scalar stores cost more than the rest of the round's Python)."""
    searches, rows = _distinct([search for search, _ in items])
    scenes, scene_of_search = _distinct([search.scenario for search in searches])
    row_of = np.array(rows, dtype=np.int64)
    # Searches are distinct and each has its own tree: a tree's index is its search's.
    nodes = np.array([node for _, node in items], dtype=np.int64)
    target = np.array([search.target for search in searches], dtype=float).reshape(-1, 3)[row_of]
    trees = [search.tree for search in searches]
    pose, parent_pose, gear, steer, parent_gear, parent_steer = type(trees[0]).node_batch(
        trees, row_of, nodes
    )
    index = np.array(scene_of_search, dtype=np.int64)[row_of]
    return NodeBatch(
        tuple(scenes), index, pose, parent_pose, target, gear, steer, parent_gear, parent_steer
    )


def _evaluate(evaluator: Evaluator, items: list[tuple[Search, int]]) -> Evaluation:
    """The evaluator's answer for the items, its shapes checked: priors [B, A], values [B]."""
    ev = evaluator.evaluate(batch_of(items))
    b, a = len(items), items[0][0].num_actions
    priors, values = np.asarray(ev.priors), np.asarray(ev.values)
    if priors.shape != (b, a) or values.shape != (b,):
        raise ValueError(
            f"{type(evaluator).__name__}.evaluate returned priors of shape {priors.shape} and "
            f"values of shape {values.shape} for a batch of {b} nodes; expected ({b}, {a}) and "
            f"({b},)"
        )
    return Evaluation(priors, values)


def _round(searches: list[Search], evaluator: Evaluator) -> None:
    """One round of the one batching path: every search collects its leaves, one evaluator call
    serves all of them, each search backs its own up."""
    collected = [(s, s.collect()) for s in searches]
    items = [(s, leaf) for s, leaves in collected for leaf in leaves]
    if not items:
        return
    ev = _evaluate(evaluator, items)
    row = 0
    for s, leaves in collected:
        if len(leaves):
            s.finish(leaves, ev.priors[row : row + len(leaves)], ev.values[row : row + len(leaves)])
            row += len(leaves)


def run_lockstep(searches: list[Search], evaluator: Evaluator) -> None:
    """Advance many searches together until each is done (self-play's episodes, or one planning
    search): a round per evaluator call, `_round`."""
    active = [s for s in searches if not s.done()]
    while active:
        _round(active, evaluator)
        active = [s for s in active if not s.done()]


def plan(
    scenario: Scenario,
    world,
    config: MCTSConfig,
    evaluator: Evaluator,
    rng: np.random.Generator | None = None,
) -> PlanResult:
    """Plan one scenario in the configured mode; returns the best path found."""
    search = Search(
        scenario, world, config, rng if rng is not None else np.random.default_rng(config.seed)
    )
    search.run(evaluator)
    return search.result()


__all__ = [
    "Candidate",
    "Search",
    "SearchParts",
    "batch_of",
    "plan",
    "run_lockstep",
    "shortcut_anchor_every",
]
