"""The Python implementations the compiled MCTS core replaced, as its oracles.

LoopSearch is the former iteration loop (collect / finish, candidates, stop rules) in Python over
the core's pieces (its tree, selection, backup, expander and goal connector): the oracle of
_core.MctsSearch, which parkzero.planning.mcts.search.Search drives. ReferenceTree is the former
numpy tree, selection and backup, the oracle of _core.MctsTree; ReferenceSearch is LoopSearch on
that tree with the former numpy expansion, so the two differ only in the code the core replaced."""

from __future__ import annotations

import math
import time

import numpy as np

from costs_reference import path_cost  # tests/costs_reference.py
from parkzero import _core
from parkzero.collision import CollisionWorld
from parkzero.planning.common import Direction
from parkzero.planning.connection import ROOT_ACTION, GoalConnector
from parkzero.planning.costs import motion_cost
from parkzero.planning.heuristics import build_grid_heuristic
from parkzero.planning.mcts.config import FirstPlayUrgency, MCTSConfig, SearchMode
from parkzero.planning.mcts.evaluators import Evaluator
from parkzero.planning.mcts.search import Candidate, SearchParts, _round, shortcut_anchor_every
from parkzero.planning.mcts.tree import EXPLORED, NO_CHILD, ROOT, TRIMMED, TRIMMED_CHILD, UNEXPLORED
from parkzero.planning.motions import expand, motion_poses
from parkzero.planning.paths import gears_from_geometry, reverse_path, shortcut
from parkzero.scenario import Scenario
from parkzero.vehicle import arc_samples

_NODE_ARRAYS = ("pose", "gear", "steer_rad", "cost", "parent", "action", "driven", "status",
                "visits", "value", "connected", "in_flight")  # fmt: skip
_EDGE_ARRAYS = ("children", "prior", "edge_visits", "q", "virtual_visits")
ARRAYS = _NODE_ARRAYS + _EDGE_ARRAYS


class ReferenceTree:
    """The tree's arrays in numpy, with the core's methods (same names, same arguments)."""

    def __init__(self, num_actions: int, capacity: int = 1024) -> None:
        self.num_actions = num_actions
        self.size = 0
        self._alloc(capacity)

    def _alloc(self, capacity: int) -> None:
        a = self.num_actions
        self.pose = np.zeros((capacity, 3))
        self.gear = np.zeros(capacity, dtype=np.int8)
        self.steer_rad = np.zeros(capacity)
        self.cost = np.zeros(capacity)
        self.parent = np.full(capacity, -1, dtype=np.int32)
        self.action = np.full(capacity, -1, dtype=np.int16)
        self.driven = np.zeros(capacity)
        self.status = np.zeros(capacity, dtype=np.int8)
        self.visits = np.zeros(capacity, dtype=np.int32)
        self.value = np.zeros(capacity)
        self.connected = np.zeros(capacity, dtype=bool)
        self.in_flight = np.zeros(capacity, dtype=bool)
        self.children = np.full((capacity, a), NO_CHILD, dtype=np.int32)
        self.prior = np.zeros((capacity, a), dtype=np.float64)
        self.edge_visits = np.zeros((capacity, a), dtype=np.int32)
        self.q = np.zeros((capacity, a))
        self.virtual_visits = np.zeros((capacity, a), dtype=np.int32)

    @property
    def capacity(self) -> int:
        return len(self.pose)

    def add_nodes(self, pose, gear, steer_rad, cost, parent: int, action, driven=0) -> np.ndarray:
        n = len(pose)
        if self.size + n > self.capacity:
            capacity = self.capacity
            while capacity < self.size + n:
                capacity *= 2
            old = {name: getattr(self, name) for name in ARRAYS}
            self._alloc(capacity)
            for name, array in old.items():
                getattr(self, name)[: len(array)] = array
        ids = np.arange(self.size, self.size + n, dtype=np.int32)
        self.pose[ids] = pose
        self.gear[ids] = gear
        self.steer_rad[ids] = steer_rad
        self.cost[ids] = cost
        self.parent[ids] = parent
        self.action[ids] = action
        self.driven[ids] = driven
        self.status[ids] = UNEXPLORED
        self.size += n
        return ids

    def path_to(self, node: int) -> list[int]:
        chain = []
        while node >= 0:
            chain.append(int(node))
            node = int(self.parent[node])
        return chain[::-1]

    def living_actions(self, node: int) -> np.ndarray:
        return np.flatnonzero(self.children[node] >= 0)

    def select(self, c_puct: float, fpu_parent: bool, virtual_loss_value: float) -> int:
        node = ROOT
        while self.status[node] == EXPLORED and not self.in_flight[node]:
            children = self.children[node]
            n_sa = self.edge_visits[node]
            q = self.q[node]
            if fpu_parent:
                q = np.where(n_sa > 0, q, self.value[node])
            visits = self.visits[node]
            vl = self.virtual_visits[node]
            if vl.any():
                q = (n_sa * q + vl * virtual_loss_value) / np.maximum(n_sa + vl, 1)
                n_sa = n_sa + vl
                visits = visits + int(vl.sum())
            score = q + c_puct * self.prior[node] * np.sqrt((visits + 1.0) / (n_sa + 1.0))
            score = np.where(children >= 0, score, -np.inf)
            node = int(children[int(np.argmax(score))])
        return node

    def add_virtual_loss(self, leaf: int, count: int) -> None:
        self.in_flight[leaf] = count > 0
        node = leaf
        while node != ROOT:
            parent = int(self.parent[node])
            self.virtual_visits[parent, int(self.action[node])] += count
            node = parent

    def set_priors(self, leaf: int, priors: np.ndarray) -> None:
        p = np.asarray(priors, dtype=float).copy()
        living = self.living_actions(leaf)
        dead = np.ones(len(p), dtype=bool)
        dead[living] = False
        p[living] += p[dead].sum() / len(living)
        p[dead] = 0.0
        self.prior[leaf] = p / p.sum()

    def backpropagate(self, node: int, value: float) -> None:
        self.value[node] = value
        v = value
        while node != ROOT:
            if self.connected[node]:
                v = max(v, self.value[node])
            parent, a = int(self.parent[node]), int(self.action[node])
            n_sa = self.edge_visits[parent, a]
            self.q[parent, a] = (n_sa * self.q[parent, a] + v) / (n_sa + 1)
            self.edge_visits[parent, a] = n_sa + 1
            self.visits[parent] += 1
            node = parent

    def trim(self, node: int) -> None:
        while node != -1:
            self.status[node] = TRIMMED
            parent = int(self.parent[node])
            if parent < 0:
                return
            a = int(self.action[node])
            share = self.prior[parent, a]
            self.children[parent, a] = TRIMMED_CHILD
            self.prior[parent, a] = 0.0
            living = self.living_actions(parent)
            if len(living):
                self.prior[parent, living] += share / len(living)
                return
            node = parent

    @staticmethod
    def node_batch(trees, tree_index, nodes) -> tuple[np.ndarray, ...]:
        b = len(nodes)
        pose, parent_pose = np.empty((b, 3)), np.empty((b, 3))
        gear, steer, parent_gear, parent_steer = (np.empty(b) for _ in range(4))
        for i, (t, node) in enumerate(zip(tree_index, nodes, strict=True)):
            tree = trees[t]
            parent = int(tree.parent[node]) if node != ROOT else node
            pose[i], parent_pose[i] = tree.pose[node], tree.pose[parent]
            gear[i], steer[i] = tree.gear[node], tree.steer_rad[node]
            parent_gear[i], parent_steer[i] = tree.gear[parent], tree.steer_rad[parent]
        return pose, parent_pose, gear, steer, parent_gear, parent_steer


class LoopSearch:
    """The former Search: the iteration loop in Python over the core's pieces (same decisions as
    _core.MctsSearch, the same public attributes as the facade's Search)."""

    def __init__(
        self,
        scenario: Scenario,
        world: CollisionWorld,
        config: MCTSConfig,
        rng: np.random.Generator,
    ) -> None:
        self.scenario, self.world, self.config, self.rng = scenario, world, config, rng
        cfg, self.vehicle = config, scenario.vehicle
        self.parts = parts = SearchParts.of(self.scenario, self.world, cfg)
        self.num_actions, self.target = parts.num_actions, parts.target
        self.action_curvature, self.action_distance = parts.action_curvature, parts.action_distance
        self.drive_sign = parts.drive_sign
        self.connector = parts.connector
        self.tree = self._new_tree()
        self.tree.add_nodes(parts.root_pose[None], 0, 0.0, 0.0, -1, -1)
        self.expander = self._new_expander(parts.root_pose)
        self.candidates: list[Candidate] = []
        self.best: Candidate | None = None  # kept up to date: done() asks every iteration
        self._connected_cost: dict[int, float] = {}  # node -> cost of the path it closes
        self._tested: set[int] = set()  # nodes whose connection has been tested
        self._best_tree_cost = math.inf  # the cheapest found path's own cost (before shortcuts)
        self._shortcut_words = 0  # words the shortcuts have looked for, all paths together
        self.improvements: list[tuple[float, float, int]] = []  # (time_s, cost, iterations)
        self.expansions = 0
        self.simulations = 0
        self.pruned = 0
        self.t0 = time.perf_counter()
        self.stop_reason = ""
        self._cost_scale = 1.0 / cfg.cost_scale
        # Planning mode's shortcut of a found path: the core's piece (planning.paths.shortcut)
        # with a copy of the shots' connector that searches forwards, as the core's search has.
        self._shortcut = (
            GoalConnector(
                world=world,
                vehicle=self.vehicle,
                cost=cfg.cost,
                direction=Direction.FORWARD,
                connector=cfg.connector,
                drive_gear=np.ones(self.num_actions),
                steer_rad=np.zeros(self.num_actions),
                max_words=cfg.max_connect_words,
                max_length_m=cfg.max_connect_length_m,
            )
            if cfg.mode == SearchMode.PLANNING and cfg.shortcut_tries > 0
            else None
        )
        # The cost-to-go's grid: built here from scratch, not taken from the shared cache.
        self._route = (
            build_grid_heuristic(scenario, np.round(parts.target[:2], 4), cfg.route_resolution_m)
            if cfg.cost_to_go_weight > 0
            else None
        )

    def _new_tree(self):
        return _core.MctsTree(self.num_actions)

    def _new_expander(self, root_pose: np.ndarray):
        return self.parts.expander(self.config, self.world)

    # ------------------------------------------------------------------ stop rule
    def elapsed_s(self) -> float:
        return time.perf_counter() - self.t0

    def _path_stop_reason(self) -> str:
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

    # ------------------------------------------------------------------ 1) selection, 2) expansion
    def select(self) -> int:
        cfg = self.config
        return self.tree.select(
            cfg.c_puct, cfg.fpu == FirstPlayUrgency.PARENT, cfg.virtual_loss_value
        )

    def _expand(self, leaf: int) -> bool:
        living, counts = self.expander.expand(self.tree, self.world.core, leaf)
        self.world.stats.add(counts)
        return living

    # ------------------------------------------------------------------ 2.1) connection
    def _test_connections(self, nodes: list[int]) -> None:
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
            self._connected_cost[node] = candidate.cost  # eq. (5) values the tree's own path
            cheapest = candidate.cost < self._best_tree_cost
            self._best_tree_cost = min(self._best_tree_cost, candidate.cost)
            target = self.config.target_cost
            meets = target is not None and candidate.cost <= target
            cap = self.config.shortcut_tries
            allowance = min(cap, cap + self.expansions - self._shortcut_words)
            if self._shortcut is not None and cheapest and not meets and allowance > 0:
                path, cost, words = shortcut(
                    candidate.path,
                    candidate.cost,
                    self.world,
                    self.vehicle,
                    self.config.cost,
                    self._shortcut,
                    allowance,
                    shortcut_anchor_every(self.config),
                    self.config.shortcut_radius_scales,
                    target,
                )
                self._shortcut_words += words
                candidate = Candidate(node, cost, self.elapsed_s(), path)
            self.candidates.append(candidate)
            if self.best is None or candidate.cost < self.best.cost:
                self.best = candidate
                self.improvements.append((candidate.time_s, candidate.cost, self.expansions))

    def _test_likely_children(self, *leaves: int) -> None:
        k = self.config.connect_children
        if k == 0 or self._path_stop_reason():
            return
        tree = self.tree
        children: list[int] = []
        for leaf in leaves:
            living = tree.living_actions(leaf)
            order = living[np.argsort(-tree.prior[leaf, living], kind="stable")][:k]
            children += [int(c) for c in tree.children[leaf, order]]
        self._test_connections(children)

    def _candidate(self, leaf: int, shot_poses: np.ndarray) -> Candidate:
        path = np.concatenate([self.tree_poses_to(leaf), shot_poses[1:]])
        path = gears_from_geometry(path)
        if self.config.direction == Direction.FROM_GOAL:
            path = reverse_path(path)
        # The former cost_of: numpy's path_cost with the world's clearance bound.
        clearance = self.world.clearance_lower_bound
        cost = path_cost(path, clearance, self.vehicle.wheelbase_m, self.config.cost).total
        return Candidate(leaf, cost, self.elapsed_s(), path)

    def tree_poses_to(self, node: int) -> np.ndarray:
        tree = self.tree
        chain = np.asarray(tree.path_to(node), dtype=np.int64)
        if len(chain) == 1:
            return tree.pose[ROOT][None].copy()
        actions = tree.action[chain[1:]]
        starts = tree.pose[tree.parent[chain[1:]]]
        kappa, dist = self.action_curvature[actions], self.action_distance[actions]
        samples = arc_samples(starts, kappa, dist)
        poses = motion_poses(starts, samples, kappa, dist, tree.driven[chain[1:]])
        return np.concatenate([tree.pose[ROOT][None], poses])

    # ------------------------------------------------------------------ 3), 4) and one round
    def set_priors(self, leaf: int, priors: np.ndarray) -> None:
        p = np.asarray(priors, dtype=float)
        if leaf == ROOT and self.config.mode == SearchMode.TRAINING:
            noise = self.rng.dirichlet([self.config.dirichlet_alpha] * len(p))
            p = (1 - self.config.dirichlet_fraction) * p + self.config.dirichlet_fraction * noise
        self.tree.set_priors(leaf, p)

    def _dominated(self, node: int) -> bool:
        cfg = self.config
        if not (cfg.mode == SearchMode.PLANNING and cfg.prune_dominated and self.best is not None):
            return False
        room = self._best_tree_cost - float(self.tree.cost[node])
        per_m = min(cfg.cost.forward_per_m, cfg.cost.reverse_per_m)
        if room <= 0 or per_m <= 0:
            return room <= 0
        pose = self.tree.pose[node]
        curvature = float(np.abs(self.action_curvature).max())
        rest = math.hypot(pose[0] - self.target[0], pose[1] - self.target[1])
        if curvature > 0:
            rest = max(rest, _core.rs_shortest_length(pose, self.target, 1.0 / curvature))
        return rest >= room / per_m

    def prepare(self, leaf: int) -> bool:
        tree = self.tree
        if tree.status[leaf] == UNEXPLORED and self._dominated(leaf):
            tree.backpropagate(leaf, self._value(leaf, 0.0))
            tree.trim(leaf)
            self.pruned += 1
            return False
        self.expansions += 1
        if tree.status[leaf] != UNEXPLORED:
            return False
        self._test_connections([leaf])
        if not self._expand(leaf):
            if tree.connected[leaf]:
                tree.backpropagate(leaf, self._value(leaf, 0.0))
            tree.trim(leaf)
            return False
        tree.status[leaf] = EXPLORED
        return True

    def _value(self, node: int, v: float) -> float:
        tree, cfg = self.tree, self.config
        if tree.connected[node]:
            cost = self._connected_cost[node]
            value = cfg.value_weight * 1.0 - cost * self._cost_scale
        else:
            cost = tree.cost[node]
            if self._route is not None:
                h = float(self._route.lookup(tree.pose[node][:2]))
                if math.isinf(h):  # the grid cannot reach it: no path goes through it
                    return -1.0
                cost = cost + cfg.cost_to_go_weight * h
            value = cfg.value_weight * v - cost * self._cost_scale
        return float(np.clip(value, -1.0, 1.0))

    def collect(self) -> list[int]:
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
                tree.add_virtual_loss(leaf, 1)
            if self._planning_done() or tree.status[ROOT] == TRIMMED:
                break
            if not waits and not leaves:
                return []
        for leaf in leaves:
            tree.add_virtual_loss(leaf, -1)
        return [] if self._planning_done() else leaves

    def finish(self, leaves: list[int], priors: np.ndarray, values: np.ndarray) -> None:
        for i, leaf in enumerate(leaves):
            self.set_priors(leaf, priors[i])
            self.tree.backpropagate(leaf, self._value(leaf, float(values[i])))
            self.simulations += 1
        self._test_likely_children(*leaves)

    def step(self, evaluator: Evaluator) -> None:
        _round([self], evaluator)  # type: ignore[list-item]

    def _planning_done(self) -> bool:
        return self.config.mode == SearchMode.PLANNING and bool(self._path_stop_reason())


class ReferenceSearch(LoopSearch):
    """Search on the numpy tree, expanding with numpy."""

    def _new_tree(self) -> ReferenceTree:  # type: ignore[override]
        return ReferenceTree(self.num_actions)

    def _new_expander(self, root_pose: np.ndarray):  # type: ignore[override]
        self.cells: set[int] = {int(self.config.discretisation.cell_keys(root_pose[None])[0])}
        return None

    def _expand(self, leaf: int) -> bool:
        """The former numpy expansion, over the search's own set of held cells."""
        tree, cfg = self.tree, self.config
        pose = tree.pose[leaf]
        a = self.num_actions
        samples = arc_samples(
            np.broadcast_to(pose, (a, 3)), self.action_curvature, self.action_distance
        )
        k = samples.shape[1]
        # A colliding motion is cut back to its free prefix, when that is long enough.
        motions = expand(
            self.world, pose, samples, self.action_curvature, self.action_distance, cfg.actions
        )
        keys = cfg.discretisation.cell_keys(motions.ends, tight=motions.driven < k)
        alive = np.zeros(len(motions.actions), dtype=bool)
        for i, key in enumerate(keys.tolist()):
            if key not in self.cells:  # else the tree already holds this cell
                alive[i] = True
                self.cells.add(key)
        living = motions.actions[alive]
        driven = motions.driven[alive]
        tree.children[leaf] = TRIMMED_CHILD
        if len(living) == 0:
            return False
        clearance = self.world.clearance_lower_bound(motions.poses[alive].reshape(-1, 3))
        clearance = clearance.reshape(len(living), -1)
        prev_gear = np.full(len(living), tree.gear[leaf] * self.drive_sign)
        step_cost = motion_cost(
            self.action_distance[living] * self.drive_sign * (driven / k),
            self.parts.action_steer[living],
            prev_gear,
            np.full(len(living), tree.steer_rad[leaf]),
            clearance,
            cfg.cost,
            driven=driven,
        )
        ids = tree.add_nodes(
            motions.ends[alive],
            self.parts.action_gear[living],
            self.parts.action_steer[living],
            tree.cost[leaf] + step_cost,
            leaf,
            living,
            driven,
        )
        tree.children[leaf, living] = ids
        return True
