"""The numpy Hybrid A* loop the compiled core replaced (planning/hybrid_astar.py's `plan` before
core/hybrid_astar.cpp): the tests' oracle, whose searches the core reproduces decision for
decision. Its set-up and result are the facade's (`prepare`, `finish`); its expansion and goal
shots are the numpy oracles of motions_reference.py and connection_reference.py.
"""

from __future__ import annotations

import heapq
import math
import time

import numpy as np
from connection_reference import GoalConnectorReference
from motions_reference import expand

from parkzero.planning.common import PlanResult
from parkzero.planning.connection import ROOT_ACTION, Shot
from parkzero.planning.costs import driven_mean, safety_rate
from parkzero.planning.heuristics import rs_lengths
from parkzero.planning.hybrid_astar import HybridAStarConfig, finish, prepare
from parkzero.scenario.model import Scenario

GOAL_ENTRY = -1  # node id of an open-list entry that is a complete start..goal path


class _Tree:
    """Search nodes as preallocated arrays indexed by node id, grown by doubling."""

    def __init__(self, capacity: int = 4096) -> None:
        self.size = 0
        self.pose = np.empty((capacity, 3))
        self.g = np.empty(capacity)
        self.h_m = np.empty(capacity)
        self.parent = np.empty(capacity, dtype=np.int64)
        self.action = np.empty(capacity, dtype=np.int64)
        self.key = np.empty(capacity, dtype=np.int64)
        self.driven = np.empty(capacity)  # sample pieces of the arriving motion driven
        self.closed = np.zeros(capacity, dtype=bool)
        self.h_done = np.zeros(capacity, dtype=bool)  # h includes the Reeds–Shepp term

    def add(self, pose, g, h_m, parent, action, key, driven) -> np.ndarray:
        """Append n nodes (array arguments of length n); returns their ids."""
        n = len(g)
        if self.size + n > len(self.g):
            self._grow(max(2 * len(self.g), self.size + n))
        ids = np.arange(self.size, self.size + n)
        sl = slice(self.size, self.size + n)
        self.pose[sl] = pose
        self.g[sl] = g
        self.h_m[sl] = h_m
        self.parent[sl] = parent
        self.action[sl] = action
        self.key[sl] = key
        self.driven[sl] = driven
        self.size += n
        return ids

    def _grow(self, capacity: int) -> None:
        for name in ("pose", "g", "h_m", "parent", "action", "key", "driven", "closed", "h_done"):
            old = getattr(self, name)
            new = np.zeros((capacity,) + old.shape[1:], dtype=old.dtype)
            new[: self.size] = old[: self.size]
            setattr(self, name, new)

    def lineage(self, node: int) -> np.ndarray:
        """Node ids root..node."""
        ids = []
        while node >= 0:
            ids.append(node)
            node = int(self.parent[node])
        return np.asarray(ids[::-1], dtype=np.int64)


def plan(scenario: Scenario, world, config: HybridAStarConfig | None = None) -> PlanResult:
    """The numpy search of `hybrid_astar.plan`, on the same set-up and result."""
    config = HybridAStarConfig() if config is None else config
    t0 = time.perf_counter()
    setup = prepare(scenario, world, config, t0, GoalConnectorReference)
    if isinstance(setup, PlanResult):
        return setup
    prims, grid, connector = setup.prims, setup.grid, setup.connector
    root_pose, target, forward = setup.root_pose, setup.target, setup.forward
    disc = config.discretisation
    radius = scenario.vehicle.min_turning_radius_m
    h_scale = setup.h_scale
    key_gear = config.key_by_gear
    batch = config.heuristic_batch

    def rs_m(poses: np.ndarray) -> np.ndarray:
        return rs_lengths(poses, target, radius, to_target=forward)

    tree = _Tree()
    h0, root_key = setup.h0, np.array([setup.root_key])
    tree.add(
        root_pose[None],
        np.array([setup.g0]),
        np.array([h0]),
        np.array([-1]),
        np.array([ROOT_ACTION]),
        root_key,
        np.zeros(1),
    )
    tree.h_done[0] = True
    cell: dict[int, int] = {int(root_key[0]): 0}
    heap: list[tuple[float, int, int]] = [(h0 * h_scale, 0, 0)]
    seq = 1
    best_cost = math.inf
    best: tuple[int, Shot] | None = None
    time_to_first: float | None = None
    improvements: list[tuple[float, float, int]] = []  # (time_s, C_path as searched, expansions)
    expanded: list[int] = []
    countdown = 0
    stop_reason = "exhausted"
    max_exp = config.max_expansions
    deadline = t0 + config.time_limit_s
    base_cost = prims.base_cost
    per_m = prims.per_m
    actions_set = config.actions
    length = prims.length_m
    search_gear = prims.search_gear.astype(float)
    k_samples = prims.local_samples.shape[1]
    weights = config.cost
    near_m = config.analytic_near_goal_m
    every = config.analytic_every

    def live(node: int) -> bool:
        """Not closed and still its cell's state (else a stale heap entry: lazy deletion)."""
        return not tree.closed[node] and cell.get(int(tree.key[node])) == node

    while heap:
        if time.perf_counter() > deadline:
            stop_reason = "time_limit"
            break
        # 1) the best open entry; a goal entry on top means no open node can beat that path
        f, _, node = heapq.heappop(heap)
        if node == GOAL_ENTRY:
            stop_reason = "found"
            break
        if not live(node):
            continue
        # 1.1) lazy heuristic: children enter the open list with the grid term only (a lower
        # bound of the full h); the Reeds–Shepp term is added, for a batch of the best pending
        # nodes in one vectorised call, when one of them reaches the top.
        if not tree.h_done[node]:
            pending: list[int] = [node]
            held: list[tuple[float, int, int]] = []
            # The best pending nodes among the next few entries; finished ones go back as they were.
            while heap and len(pending) < batch and len(held) < batch:
                entry = heapq.heappop(heap)
                nxt = entry[2]
                if nxt == GOAL_ENTRY or (live(nxt) and tree.h_done[nxt]):
                    held.append(entry)
                elif live(nxt):
                    pending.append(nxt)
            for entry in held:
                heapq.heappush(heap, entry)
            ids = np.asarray(pending)
            h_new = np.maximum(tree.h_m[ids], rs_m(tree.pose[ids]))
            tree.h_m[ids] = h_new
            tree.h_done[ids] = True
            f_new = tree.g[ids] + h_new * h_scale
            for nid, fn in zip(pending, f_new.tolist(), strict=True):
                if fn < best_cost:
                    heapq.heappush(heap, (fn, seq, nid))
                    seq += 1
            continue
        if len(expanded) >= max_exp:
            stop_reason = "max_expansions"
            break
        tree.closed[node] = True
        expanded.append(node)
        pose = tree.pose[node]
        g = float(tree.g[node])
        action = int(tree.action[node])

        # 2) analytic expansion: a goal shot periodically, at every node near the goal
        countdown -= 1
        if countdown <= 0:
            countdown = 1 if tree.h_m[node] <= near_m else every
            shot = connector.connect(pose, action, target, best_cost - g)
            if shot is not None and g + shot.cost < best_cost:
                best_cost = g + shot.cost
                best = (node, shot)
                found_at = time.perf_counter() - t0
                if time_to_first is None:
                    time_to_first = found_at
                improvements.append((found_at, best_cost, len(expanded)))
                if config.stop_at_first_connection:
                    stop_reason = "found"
                    break
                heapq.heappush(heap, (best_cost, seq, GOAL_ENTRY))
                seq += 1

        # 3) expansion: every primitive at once, a colliding one cut back to its free prefix
        samples = prims.child_samples(pose)  # [A, K, 3]
        motions = expand(world, pose, samples, prims.curvature_per_m, prims.dist_m, actions_set)
        free, driven = motions.actions, motions.driven
        if free.size == 0:
            continue
        ends = motions.ends
        h_m = grid.lookup(ends[:, :2])
        clear = world.clearance_lower_bound(motions.poses.reshape(-1, 3))
        clear = clear.reshape(len(free), k_samples)
        # A whole step (driven == K) costs exactly base + mean safety x length, as it always has.
        frac = driven / k_samples
        length_child = length[free] * frac
        g_child = (
            g
            + (base_cost[action + 1, free] - per_m[free] * length[free] * (1.0 - frac))
            + (driven_mean(safety_rate(clear, weights), driven) * length_child)
        )
        keys = disc.cell_keys(
            ends, search_gear[free] if key_gear else None, tight=driven < k_samples
        )
        f_child = g_child + h_m * h_scale
        # 3.1) open-list update: one state per cell; a cheaper arrival replaces the holder
        key_list = keys.tolist()
        accept = admit_children(key_list, g_child, f_child, best_cost, cell, tree.closed, tree.g)
        if not accept:
            continue
        acc = np.asarray(accept)
        ids = tree.add(
            ends[acc],
            g_child[acc],
            h_m[acc],
            np.full(len(acc), node),
            free[acc],
            keys[acc],
            driven[acc],
        )
        for j, nid in zip(accept, ids.tolist(), strict=True):
            cell[key_list[j]] = nid  # the old holder's heap entry is now stale
            heapq.heappush(heap, (float(f_child[j]), seq, nid))
            seq += 1

    visited = tree.pose[np.asarray(expanded, dtype=np.int64)] if expanded else np.zeros((0, 3))
    lineage = shot_path = None
    if best is not None:
        node, shot = best
        ids = tree.lineage(node)
        lineage = np.column_stack(
            [tree.pose[ids], tree.action[ids].astype(float), tree.driven[ids]]
        )
        shot_path = shot.path
    return finish(
        scenario, world, config, setup, t0,
        expansions=len(expanded), stop_reason=stop_reason, visited=visited, lineage=lineage,
        shot_path=shot_path, improvements=improvements,
    )  # fmt: skip


def admit_children(
    keys: list[int],
    g_child: np.ndarray,
    f_child: np.ndarray,
    best_cost: float,
    cell: dict[int, int],
    closed: np.ndarray,
    g_node: np.ndarray,
) -> list[int]:
    """Which children enter the open list: indices into keys, at most one per cell.

    A child is dropped when its f cannot beat the best path (inf f: the grid cannot reach the
    target from it), when its cell's state is closed, or when that state's g is no worse; of
    siblings landing in one cell the cheapest wins. `cell` maps a cell key to its node id.
    """
    accept: list[int] = []
    slot_of: dict[int, int] = {}
    g = g_child.tolist()
    f = f_child.tolist()
    for j, k in enumerate(keys):
        if not f[j] < best_cost:
            continue
        slot = slot_of.get(k)
        if slot is not None:
            if g[accept[slot]] > g[j]:
                accept[slot] = j
            continue
        holder = cell.get(k)
        if holder is not None and (closed[holder] or g_node[holder] <= g[j]):
            continue
        slot_of[k] = len(accept)
        accept.append(j)
    return accept
