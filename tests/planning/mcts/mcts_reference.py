"""The former numpy implementation of the MCTS tree, selection and backup: the oracle the compiled
core (parkzero._core.MctsTree) is compared with. ReferenceSearch is the facade's Search on this tree,
so the two differ only in the code the core replaced."""

from __future__ import annotations

import numpy as np

from parkzero.planning.costs import motion_cost
from parkzero.planning.mcts.search import Search
from parkzero.planning.mcts.tree import EXPLORED, NO_CHILD, ROOT, TRIMMED, TRIMMED_CHILD, UNEXPLORED
from parkzero.planning.motions import expand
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


class ReferenceSearch(Search):
    """Search on the numpy tree, expanding with numpy."""

    def _new_tree(self) -> ReferenceTree:  # type: ignore[override]
        return ReferenceTree(self.num_actions)

    def _new_expander(self, root_pose: np.ndarray):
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
            self.action_steer[living],
            prev_gear,
            np.full(len(living), tree.steer_rad[leaf]),
            clearance,
            cfg.cost,
            driven=driven,
        )
        ids = tree.add_nodes(
            motions.ends[alive],
            self.action_gear[living],
            self.action_steer[living],
            tree.cost[leaf] + step_cost,
            leaf,
            living,
            driven,
        )
        tree.children[leaf, living] = ids
        return True
