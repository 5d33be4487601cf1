"""One MCTS search over a scenario, and many of them advanced in lockstep.

Each iteration: 1) selection by eq. (4) PUCT down to an UNEXPLORED node; 2) expansion: every action
advanced by the bicycle model at once, children trimmed on collision / bounds / repeated cell;
2.1) connection: the cheapest collision-free Reeds-Shepp (or Dubins) shot to the destination; 3) simulation:
V = alpha0 * v - C_path / scale, eq. (5), with v from the evaluator; 4) backpropagation, Alg. 1.
With `connect_children` > 0 the connection of the leaf's most probable children is tested too, once
the evaluation gives their priors. That touches no statistic (a child is backed up only once it is
selected), so the search makes the same selections and needs no more iterations for any path; the
price is the extra shots.
Steps 1, 2 and 2.1 need no network, so a round collects leaves first (planning: up to leaf_batch
of one search under virtual loss; self-play: one from each of many searches) and one batched
evaluator call serves them all: one batching path (`_round`) for both.
The tree, selection, backup, trimming, a leaf's expansion and the evaluator's input arrays are the
compiled core's (core/mcts_*.cpp: mcts.tree.Tree and _core.MctsExpander, the latter over
core/expansion, which Hybrid A* shares); the goal shots run in the core behind
planning.connection.GoalConnector. What stays Python is the loop itself, the stop rules and a
found path's candidate (its poses and cost_of).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from parkzero import _core
from parkzero.collision import CollisionWorld
from parkzero.planning.common import Direction, PlanResult
from parkzero.planning.connection import ROOT_ACTION, GoalConnector
from parkzero.planning.costs import STEER_CHANGE_EPS_RAD
from parkzero.planning.mcts.config import FirstPlayUrgency, MCTSConfig, SearchMode
from parkzero.planning.mcts.evaluators import Evaluation, Evaluator, NodeBatch
from parkzero.planning.mcts.tree import (
    EXPLORED,
    ROOT,
    TRIMMED,
    UNEXPLORED,
    Tree,
)
from parkzero.planning.motions import motion_poses
from parkzero.planning.paths import cost_of, gears_from_geometry, reverse_path
from parkzero.scenario import Scenario
from parkzero.vehicle import arc_samples

_SAMPLE_SPACING_M = 0.1  # vehicle.arc_samples' default, which tree_poses_to rebuilds motions with


@dataclass(slots=True)
class Candidate:
    """A complete path found through a connected node (in search order until finalised)."""

    node: int
    cost: float
    time_s: float
    path: np.ndarray  # [K, 4] driving order


@dataclass
class Search:
    """The state of one search; `step()` runs one iteration with its own evaluator call."""

    scenario: Scenario
    world: CollisionWorld
    config: MCTSConfig
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))

    def __post_init__(self) -> None:
        cfg, vehicle = self.config, self.scenario.vehicle
        self.vehicle = vehicle
        self.num_actions = cfg.actions.num_actions
        self.action_steer = cfg.actions.steer_rad(vehicle.max_steer_rad)
        self.action_distance = cfg.actions.distance_m()
        self.action_curvature = cfg.actions.curvature_per_m(
            vehicle.max_steer_rad, vehicle.wheelbase_m
        )
        self.action_gear = np.sign(self.action_distance).astype(np.int8)
        # Searching from the spot out replays motions backwards in time: the car drives each of them
        # in the other gear, so costs use the flipped gear.
        self.drive_sign = 1.0 if cfg.direction == Direction.FORWARD else -1.0
        if cfg.direction == Direction.FORWARD:
            root_pose, self.target = self.scenario.start.as_array(), self.scenario.goal.as_array()
        else:
            root_pose, self.target = self.scenario.goal.as_array(), self.scenario.start.as_array()
        self.connector = GoalConnector(
            world=self.world,
            vehicle=vehicle,
            cost=cfg.cost,
            direction=cfg.direction,
            connector=cfg.connector,
            drive_gear=self.action_gear * int(self.drive_sign),
            steer_rad=self.action_steer,
            max_words=cfg.max_connect_words,
            max_length_m=cfg.max_connect_length_m,
        )
        self.tree = self._new_tree()
        self.tree.add_nodes(root_pose[None], 0, 0.0, 0.0, -1, -1)
        self.expander = self._new_expander(root_pose)
        self.candidates: list[Candidate] = []
        self._best: Candidate | None = None  # kept up to date: done() asks every iteration
        self._connected_cost: dict[int, float] = {}  # node -> cost of the path it closes
        self._tested: set[int] = set()  # nodes whose connection has been tested
        self.improvements: list[tuple[float, float, int]] = []  # (time_s, cost, iterations)
        self.expansions = 0
        self.simulations = 0
        self.t0 = time.perf_counter()
        self.stop_reason = ""
        self._cost_scale = 1.0 / cfg.cost_scale

    def _new_tree(self) -> Tree:
        return Tree(self.num_actions)

    def _new_expander(self, root_pose: np.ndarray) -> _core.MctsExpander:
        cfg, w, cells = self.config, self.config.cost, self.config.discretisation
        return _core.MctsExpander(
            self.action_curvature,
            self.action_distance,
            self.action_steer,
            self.action_gear,
            self.drive_sign,
            _SAMPLE_SPACING_M,
            (
                cfg.actions.shortens,
                cfg.actions.cut_levels(self._samples_per_step()),
                cfg.actions.step_m,
                cfg.actions.min_step_m,
            ),
            (cells.xy_m, cells.num_yaw_bins, cells.tight_factor),
            (
                w.forward_per_m,
                w.reverse_per_m,
                w.gear_change,
                w.steer_change_per_rad,
                w.safety_per_m,
                w.safety_threshold_m,
            ),
            STEER_CHANGE_EPS_RAD,
            self.world.clearance_slack_m,
            tuple(root_pose),
        )

    def _samples_per_step(self) -> int:
        """K of vehicle.arc_samples for the action set's whole steps."""
        longest = float(np.max(np.abs(self.action_distance)))
        return max(1, math.ceil(longest / _SAMPLE_SPACING_M - 1e-9))

    # ------------------------------------------------------------------ stop rule
    @property
    def best(self) -> Candidate | None:
        """The cheapest candidate so far (the first of equal ones)."""
        return self._best

    def elapsed_s(self) -> float:
        return time.perf_counter() - self.t0

    def _path_stop_reason(self) -> str:
        """Which stop rule the paths found so far satisfy ("target_cost", "num_paths") or ""."""
        cfg, best = self.config, self.best
        if cfg.target_cost is not None and best is not None and best.cost <= cfg.target_cost:
            return "target_cost"
        return "num_paths" if len(self.candidates) >= cfg.num_paths else ""

    def done(self) -> bool:
        if self.stop_reason:
            return True
        cfg = self.config
        if self.tree.status[ROOT] == TRIMMED:
            self.stop_reason = "exhausted"
        elif reason := self._path_stop_reason():
            self.stop_reason = reason
        elif self.expansions >= cfg.max_expansions:
            self.stop_reason = "max_expansions"
        elif self.elapsed_s() >= cfg.time_limit_s:
            self.stop_reason = "time_limit"
        return bool(self.stop_reason)

    # ------------------------------------------------------------------ 1) selection
    def select(self) -> int:
        """PUCT down to an unexplored node, or to a leaf still awaiting its evaluation (the core's
        mcts_selection: eq. (4) with first-play urgency and virtual loss)."""
        cfg = self.config
        return self.tree.select(
            cfg.c_puct, cfg.fpu == FirstPlayUrgency.PARENT, cfg.virtual_loss_value
        )

    # ------------------------------------------------------------------ 2) expansion
    def _expand(self, leaf: int) -> bool:
        """Create the leaf's living children; False when every child is trimmed (the core's
        mcts_expansion: core/expansion's motions, a motion into a cell the tree holds trimmed,
        costs.motion_cost of each living one)."""
        living, counts = self.expander.expand(self.tree, self.world.core, leaf)
        self.world.stats.add(counts)
        return living

    # ------------------------------------------------------------------ 2.1) connection
    def _test_connections(self, nodes: list[int]) -> None:
        """Test the connection of those nodes not tested yet (a shot depends only on the node's pose
        and arriving action), in one round of the connector. A success marks the node connected
        and becomes a candidate."""
        nodes = [n for n in nodes if n not in self._tested]
        if not nodes:
            return
        self._tested.update(nodes)
        tree = self.tree
        actions = [ROOT_ACTION if n == ROOT else int(tree.action[n]) for n in nodes]
        shots = self.connector.connect_many(tree.pose[nodes], actions, self.target)
        forward = self.config.direction == Direction.FORWARD
        for node, shot in zip(nodes, shots, strict=True):
            if shot is None:
                continue
            # The shot is in driving order; the candidate wants it in search order, from the node.
            candidate = self._candidate(node, shot.path[:, :3] if forward else shot.path[::-1, :3])
            tree.connected[node] = True
            self.candidates.append(candidate)
            self._connected_cost[node] = candidate.cost
            if self._best is None or candidate.cost < self._best.cost:
                self._best = candidate
                self.improvements.append((candidate.time_s, candidate.cost, self.expansions))

    def _test_likely_children(self, *leaves: int) -> None:
        """The connection of each leaf's `connect_children` most probable living children, in one
        round of the connector."""
        k = self.config.connect_children
        # They belong to this iteration even when it used the last of the budget; only a path
        # that already satisfies the stop rule makes them pointless.
        if k == 0 or self._path_stop_reason():
            return
        tree = self.tree
        children: list[int] = []
        for leaf in leaves:
            living = tree.living_actions(leaf)
            # Most probable first; ties keep action order, so the choice is deterministic.
            order = living[np.argsort(-tree.prior[leaf, living], kind="stable")][:k]
            children += [int(c) for c in tree.children[leaf, order]]
        self._test_connections(children)

    def _candidate(self, leaf: int, shot_poses: np.ndarray) -> Candidate:
        path = np.concatenate([self.tree_poses_to(leaf), shot_poses[1:]])
        path = gears_from_geometry(path)
        if self.config.direction == Direction.FROM_GOAL:
            path = reverse_path(path)
        cost = cost_of(path, self.world, self.vehicle, self.config.cost).total
        return Candidate(leaf, cost, self.elapsed_s(), path)

    def tree_poses_to(self, node: int) -> np.ndarray:
        """Poses [K, 3] along the tree's motions from the root to `node` (0.1 m apart)."""
        tree = self.tree
        chain = np.asarray(tree.path_to(node), dtype=np.int64)
        if len(chain) == 1:
            return tree.pose[ROOT][None].copy()
        # One call for every motion of the chain: all actions share |d|, so all have K samples;
        # each motion keeps the first `driven` of them, the very poses its expansion checked.
        actions = tree.action[chain[1:]]
        starts = tree.pose[tree.parent[chain[1:]]]
        kappa, dist = self.action_curvature[actions], self.action_distance[actions]
        samples = arc_samples(starts, kappa, dist)
        poses = motion_poses(starts, samples, kappa, dist, tree.driven[chain[1:]])
        return np.concatenate([tree.pose[ROOT][None], poses])

    # ------------------------------------------------------------------ trimming
    def trim(self, node: int) -> None:
        """Mark node TRIMMED; its prior goes evenly to living siblings; dead parents trim upwards."""
        self.tree.trim(node)

    def set_priors(self, leaf: int, priors: np.ndarray) -> None:
        """The leaf's priors, a trimmed child's share split evenly among its living siblings; at a
        training search's root, mixed with Dirichlet noise first."""
        p = np.asarray(priors, dtype=float)
        if leaf == ROOT and self.config.mode == SearchMode.TRAINING:
            noise = self.rng.dirichlet([self.config.dirichlet_alpha] * len(p))
            p = (1 - self.config.dirichlet_fraction) * p + self.config.dirichlet_fraction * noise
        self.tree.set_priors(leaf, p)

    # ------------------------------------------------------------------ 4) backpropagation
    def backpropagate(self, node: int, value: float) -> None:
        """Alg. 1: store V(n); walking up, a connected node lifts V to its own stored value."""
        self.tree.backpropagate(node, value)

    # ------------------------------------------------------------------ one iteration, in halves
    def prepare(self, leaf: int) -> bool:
        """Expansion and connection of the selected leaf; True when it awaits an evaluation."""
        self.expansions += 1
        tree = self.tree
        if tree.status[leaf] != UNEXPLORED:  # the root itself was trimmed on the way
            return False
        self._test_connections([leaf])
        if not self._expand(leaf):
            # A connected leaf with no room to move is still a solution; value it, then trim it.
            if tree.connected[leaf]:
                self.backpropagate(leaf, self._value(leaf, 0.0))
            self.trim(leaf)
            return False
        tree.status[leaf] = EXPLORED
        return True

    def _value(self, node: int, v: float) -> float:
        """eq. (5), with a connected node valued as the complete path it closes (r_t = 1)."""
        tree, cfg = self.tree, self.config
        if tree.connected[node]:
            cost = self._connected_cost[node]
            value = cfg.value_weight * 1.0 - cost * self._cost_scale
        else:
            value = cfg.value_weight * v - tree.cost[node] * self._cost_scale
        return float(np.clip(value, -1.0, 1.0))

    def collect(self) -> list[int]:
        """1), 2) and 2.1) for this search's share of one batched evaluation: in planning mode up
        to leaf_batch leaves under virtual loss, in training mode one. Collecting stops early at
        the stop rule, or when a selection lands on a leaf already waiting (the batch has run out
        of distinct leaves worth selecting). Returns the leaves to evaluate."""
        k = self.config.leaf_batch if self.config.mode == SearchMode.PLANNING else 1
        tree = self.tree
        leaves: list[int] = []
        while len(leaves) < k and not (leaves and self.done()):
            leaf = self.select()
            if tree.in_flight[leaf]:
                break
            waits = self.prepare(leaf)
            if waits:
                leaves.append(leaf)
                self._add_virtual(leaf, 1)
            if self._planning_done() or tree.status[ROOT] == TRIMMED:
                break
            if not waits and not leaves:
                return []  # a trimmed leaf, nothing to evaluate: the next round selects again
        for leaf in leaves:
            self._add_virtual(leaf, -1)
        # A planning search whose paths already satisfy its stop rule gains nothing from them.
        return [] if self._planning_done() else leaves

    def finish(self, leaves: list[int], priors: np.ndarray, values: np.ndarray) -> None:
        """For each collected leaf: priors for its children, 3) its simulation value and 4)
        backpropagation; then the connection of every leaf's likeliest children, in one connector
        round (a round's sampling and checking cost more per call than per shot). No waiting leaf
        can have been trimmed meanwhile: selection stops at waiting leaves, so no later leaf lies
        below one, and trimming climbs only from a dead leaf upwards."""
        for i, leaf in enumerate(leaves):
            self.set_priors(leaf, priors[i])
            self.backpropagate(leaf, self._value(leaf, float(values[i])))
            self.simulations += 1
        self._test_likely_children(*leaves)

    def node_batch(self, leaves: list[int]) -> NodeBatch:
        return batch_of([(self, leaf) for leaf in leaves])

    def step(self, evaluator: Evaluator) -> None:
        """One round: up to leaf_batch iterations (one in training mode), one evaluator call."""
        _round([self], evaluator)

    def _planning_done(self) -> bool:
        """A planning search whose paths already satisfy its stop rule: evaluating the last leaf
        would change nothing it returns."""
        return self.config.mode == SearchMode.PLANNING and bool(self._path_stop_reason())

    def _add_virtual(self, leaf: int, count: int) -> None:
        """Virtual visits on every edge from the root down to leaf; the leaf waits while > 0."""
        self.tree.add_virtual_loss(leaf, count)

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


def batch_of(items: list[tuple[Search, int]]) -> NodeBatch:
    """A NodeBatch of (search, node) pairs, scenes deduplicated; the core fills the arrays."""
    scenes: list[Scenario] = []
    scene_ids: dict[int, int] = {}
    trees: list[Tree] = []
    tree_ids: dict[int, int] = {}
    index = np.empty(len(items), dtype=np.int64)
    tree_index = np.empty(len(items), dtype=np.int64)
    nodes = np.empty(len(items), dtype=np.int64)
    target = np.empty((len(items), 3))
    for i, (search, node) in enumerate(items):
        index[i] = scene_ids.setdefault(id(search.scenario), len(scenes))
        if index[i] == len(scenes):
            scenes.append(search.scenario)
        tree_index[i] = tree_ids.setdefault(id(search.tree), len(trees))
        if tree_index[i] == len(trees):
            trees.append(search.tree)
        nodes[i], target[i] = node, search.target
    pose, parent_pose, gear, steer, parent_gear, parent_steer = type(trees[0]).node_batch(
        trees, tree_index, nodes
    )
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
        if leaves:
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
    run_lockstep([search], evaluator)
    return search.result()


__all__ = ["Candidate", "Search", "batch_of", "plan", "run_lockstep"]
