"""The search tree as preallocated arrays indexed by node id (after mctx's tree.py)."""

from __future__ import annotations

import numpy as np

ROOT = 0
NO_CHILD = -1  # the action's child is not created yet (its parent is UNEXPLORED)
TRIMMED_CHILD = -2  # the action's child was trimmed (collision, bounds, repeated cell) or died

UNEXPLORED, EXPLORED, TRIMMED = 0, 1, 2


class Tree:
    """Node and edge statistics; grows by doubling when full.

    Node arrays [N]: pose, gear (+1/-1, 0 at the root), steer_rad, cost (C_path from the root),
    parent, action (from the parent), status, visits N(n), value V(n) (Alg. 1), connected.
    Edge arrays [N, A]: children, prior P(n, a), edge_visits N(n, a), q Q(n, a), and
    virtual_visits: selections of the edge whose leaf awaits its evaluation (batched planning).
    """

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
        self.driven = np.zeros(capacity)  # sample pieces of the arriving motion driven
        self.status = np.zeros(capacity, dtype=np.int8)
        self.visits = np.zeros(capacity, dtype=np.int32)
        self.value = np.zeros(capacity)
        self.connected = np.zeros(capacity, dtype=bool)
        self.children = np.full((capacity, a), NO_CHILD, dtype=np.int32)
        self.prior = np.zeros((capacity, a), dtype=np.float64)
        self.edge_visits = np.zeros((capacity, a), dtype=np.int32)
        self.q = np.zeros((capacity, a))
        self.virtual_visits = np.zeros((capacity, a), dtype=np.int32)

    @property
    def capacity(self) -> int:
        return len(self.pose)

    def _grow(self, needed: int) -> None:
        capacity = self.capacity
        while capacity < needed:
            capacity *= 2
        old = {
            name: getattr(self, name)
            for name in (
                "pose",
                "gear",
                "steer_rad",
                "cost",
                "parent",
                "action",
                "driven",
                "status",
                "visits",
                "value",
                "connected",
                "children",
                "prior",
                "edge_visits",
                "q",
                "virtual_visits",
            )
        }
        self._alloc(capacity)
        for name, array in old.items():
            getattr(self, name)[: len(array)] = array

    def add_nodes(self, pose, gear, steer_rad, cost, parent: int, action, driven=0) -> np.ndarray:
        """Append len(pose) children of `parent`; returns their ids. driven: how many samples of
        each arriving motion the car drives (fewer than all for a shortened motion)."""
        n = len(pose)
        if self.size + n > self.capacity:
            self._grow(self.size + n)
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
        """Node ids from the root down to `node`."""
        chain = []
        while node >= 0:
            chain.append(int(node))
            node = int(self.parent[node])
        return chain[::-1]

    def living_actions(self, node: int) -> np.ndarray:
        return np.flatnonzero(self.children[node] >= 0)
