"""Hybrid A* (Dolgov et al. 2008): the baseline MCTS is timed against.

States are continuous poses; the closed set is the shared `Discretisation` (one state per cell and
arriving gear). Motion primitives are the shared `ActionSet` (steer samples x forward/reverse, one
step length), integrated as exact arcs. g accumulates the shared C_path increments
(`costs.motion_cost`: efficiency, gear and steering changes, safety from
`world.clearance_lower_bound`), so the path's reported cost (`paths.cost_of`) is the quantity MCTS
reports too. h = max(obstacle-aware 2-D grid distance, obstacle-free Reeds–Shepp length) times the
cheapest cost per metre. Goal shots (`connection.GoalConnector`, shared with MCTS: the cheapest
collision-free Reeds–Shepp or Dubins word) are tried periodically, at every expansion near the goal. By default the first collision-free shot ends
the search (classic Hybrid A*); with `stop_at_first_connection=False` a shot becomes a goal entry
of the open list at its full cost and the search ends when that entry is popped.

Hot loop: every child of a node is made, collision-checked, costed and given its heuristic in one
vectorised call each; the arc samples of each primitive are precomputed in the body frame.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from typing import NoReturn

import numpy as np

from parkzero.planning.common import ActionSet, Connector, Direction, Discretisation, PlanResult
from parkzero.planning.connection import ROOT_ACTION, GoalConnector, Shot
from parkzero.planning.costs import CostWeights, driven_mean, motion_cost, safety_rate
from parkzero.planning.heuristics import GridHeuristic, build_grid_heuristic, rs_lengths
from parkzero.planning.motions import Motions, expand, motion_poses
from parkzero.planning.paths import cost_of, join, reverse_path
from parkzero.scenario.model import Scenario
from parkzero.vehicle import VehicleParams, arc_samples, wrap_angle

__all__ = ["HybridAStarConfig", "Primitives", "admit_children", "plan"]

PLANNER = "hybrid_astar"
GOAL_ENTRY = -1  # node id of an open-list entry that is a complete start..goal path


@dataclass(frozen=True, slots=True)
class HybridAStarConfig:
    """Settings of `plan` (``planner.*`` of parkzero-plan, ``hybrid_astar.*`` of bench and train)."""

    actions: ActionSet = ActionSet()  # the same action set MCTS uses
    discretisation: Discretisation = Discretisation()  # closed-set cell; paper: 0.1 m / 0.01 rad
    cost: CostWeights = CostWeights()
    time_limit_s: float = 10.0
    max_expansions: int = 1_000_000
    direction: Direction = Direction.FROM_GOAL  # from the parking spot out, as the paper deploys it
    connector: Connector = Connector.REEDS_SHEPP
    heuristic_grid_m: float = 0.2  # node spacing of the 2-D obstacle-aware distance grid
    # Rear-axle clearance a grid node needs; None = min(rear overhang, front, width / 2), the
    # clearance of the rear axle in any collision-free pose (largest value that stays admissible).
    heuristic_inflation_m: float | None = None
    # > 1 trades optimality for speed (weighted A*); 1 keeps the search close to admissible.
    heuristic_weight: float = 1.0
    # Goal shots cost ~0.2 ms per word sampled and checked, as much as an expansion, so they are
    # rationed: every analytic_every-th expansion, and every expansion once the node's heuristic
    # distance is within analytic_near_goal_m (where shots succeed and matter).
    analytic_every: int = 5
    analytic_near_goal_m: float = 5.0
    max_analytic_words: int = 6  # candidate words sampled and checked per shot, cheapest first
    # True (the classic Hybrid A* of Dolgov et al., nav2 and Apollo): the first
    # collision-free shot ends the search. False: a shot becomes a goal entry of the open list at
    # its full cost and the search ends when it is popped, i.e. when no open node could beat it
    # (cheaper paths, but at 0.1 m / 0.01 rad that rarely happens within 10 s).
    stop_at_first_connection: bool = True
    # Arriving gear is part of a state: with a gear-change cost, the same pose reached forward and
    # reversing has different costs-to-go, so merging them loses the cheaper continuation.
    key_by_gear: bool = True
    sample_spacing_m: float = 0.1  # collision/cost samples along motions; the path's pose spacing
    # Pending nodes given their Reeds–Shepp term per vectorised call: the call costs about the
    # same for 1 or 30 poses, and most children never reach the top of the open list.
    heuristic_batch: int = 32

    def __post_init__(self) -> None:
        def fail(name: str, rule: str) -> NoReturn:
            raise ValueError(f"hybrid_astar.{name} must be {rule}, got {getattr(self, name)!r}")

        for name, kind in (
            ("actions", ActionSet),
            ("discretisation", Discretisation),
            ("cost", CostWeights),
        ):
            if not isinstance(getattr(self, name), kind):
                fail(name, f"a {kind.__name__}")
        for name in ("time_limit_s", "heuristic_grid_m", "sample_spacing_m"):
            if not (_is_number(getattr(self, name)) and getattr(self, name) > 0):
                fail(name, "a finite number > 0")
        for name in ("max_expansions", "analytic_every", "max_analytic_words", "heuristic_batch"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                fail(name, "an integer >= 1")
        for name, enum_type in (("direction", Direction), ("connector", Connector)):
            try:
                object.__setattr__(self, name, enum_type(getattr(self, name)))
            except ValueError:
                fail(name, f"one of {[e.value for e in enum_type]}")
        v = self.heuristic_inflation_m
        if v is not None and not (_is_number(v) and v >= 0):
            fail("heuristic_inflation_m", "None or a finite number >= 0")
        if not (_is_number(self.heuristic_weight) and self.heuristic_weight >= 1):
            fail("heuristic_weight", "a finite number >= 1")
        v = self.analytic_near_goal_m
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v) or v < 0:
            fail("analytic_near_goal_m", ">= 0 (inf: shoot at every expansion)")
        if self.sample_spacing_m > 0.1:
            fail("sample_spacing_m", "<= 0.1 (returned poses are at most 0.1 m apart)")


def _is_number(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


@dataclass(frozen=True, slots=True)
class Primitives:
    """Per-action constants of the search, [A] unless noted (A = actions.num_actions).

    `dist_m` is signed in the search's own time; `drive_gear` is the gear the car drives that
    motion in (flipped when searching from the goal, where the car drives each motion backwards).
    """

    steer_rad: np.ndarray
    dist_m: np.ndarray
    curvature_per_m: np.ndarray
    search_gear: np.ndarray  # int8
    drive_gear: np.ndarray  # int8
    local_samples: np.ndarray  # [A, K, 3] arc samples from the origin (end included)
    base_cost: np.ndarray  # [A + 1, A]: C_path increment at infinite clearance; row 0 = root
    length_m: np.ndarray  # |dist_m|
    per_m: np.ndarray  # efficiency weight per metre of each action (its driving gear's)

    @staticmethod
    def build(config: HybridAStarConfig, vehicle: VehicleParams) -> Primitives:
        acts = config.actions
        steer = acts.steer_rad(vehicle.max_steer_rad)
        dist = acts.distance_m()
        kappa = acts.curvature_per_m(vehicle.max_steer_rad, vehicle.wheelbase_m)
        forward = config.direction == Direction.FORWARD
        search_gear = np.sign(dist).astype(np.int8)
        drive_gear = search_gear if forward else -search_gear
        drive_dist = dist if forward else -dist
        a = len(steer)
        local = arc_samples(np.zeros((a, 3)), kappa, dist, config.sample_spacing_m)
        # Row 0: the root. Searching forward the car starts with straight wheels (as path_cost
        # assumes); from the goal the root's wheels are whatever the last motion used: no change.
        prev_gear = np.concatenate([[0], drive_gear]).astype(float)
        prev_steer = np.concatenate([[0.0], steer])
        rows, cols = np.meshgrid(np.arange(a + 1), np.arange(a), indexing="ij")
        prev_steer_grid = prev_steer[rows]
        if not forward:
            prev_steer_grid[0] = steer
        far = np.full((rows.size, 1), np.inf)
        base = motion_cost(
            drive_dist[cols].ravel(),
            steer[cols].ravel(),
            prev_gear[rows].ravel(),
            prev_steer_grid.ravel(),
            far,
            config.cost,
        ).reshape(a + 1, a)
        w = config.cost
        per_m = np.where(drive_gear < 0, w.reverse_per_m, w.forward_per_m)
        for arr in (steer, dist, kappa, search_gear, drive_gear, local, base, per_m):
            arr.setflags(write=False)
        return Primitives(
            steer, dist, kappa, search_gear, drive_gear, local, base, np.abs(dist), per_m
        )

    def child_samples(self, pose: np.ndarray) -> np.ndarray:
        """Arc samples [A, K, 3] of every action from one pose (body-frame samples moved there)."""
        return _move(self.local_samples, pose[0], pose[1], pose[2])

    def motion_samples(self, poses: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Arc samples [N, K, 3] of action actions[i] from poses[i] ([N, 3])."""
        p = np.asarray(poses, dtype=float)
        return _move(self.local_samples[actions], p[:, 0:1], p[:, 1:2], p[:, 2:3])

    def children(self, world, pose: np.ndarray, actions: ActionSet) -> Motions:
        """The living motions from one pose, a colliding one cut back (`motions.expand`)."""
        samples = self.child_samples(pose)  # [A, K, 3]
        return expand(world, pose, samples, self.curvature_per_m, self.dist_m, actions)


def _move(local: np.ndarray, x, y, yaw) -> np.ndarray:
    """Body-frame samples [..., K, 3] placed at pose(s) (x, y, yaw broadcast against [..., K])."""
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.empty(local.shape)
    out[..., 0] = x + c * local[..., 0] - s * local[..., 1]
    out[..., 1] = y + s * local[..., 0] + c * local[..., 1]
    out[..., 2] = wrap_angle(yaw + local[..., 2])
    return out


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


def _not_found(start_t: float, expansions: int, reason: str, visited=None) -> PlanResult:
    return PlanResult(
        found=False,
        planner=PLANNER,
        planning_time_s=time.perf_counter() - start_t,
        expansions=expansions,
        path=np.zeros((0, 4)),
        stop_reason=reason,
        visited_poses=visited,
    )


def plan(scenario: Scenario, world, config: HybridAStarConfig | None = None) -> PlanResult:
    """Plan start -> goal with Hybrid A*; the path is in driving order, poses <= 0.1 m apart."""
    config = HybridAStarConfig() if config is None else config
    t0 = time.perf_counter()
    vehicle = scenario.vehicle
    start, goal = scenario.start.as_array(), scenario.goal.as_array()
    forward = config.direction == Direction.FORWARD
    root_pose, target = (start, goal) if forward else (goal, start)
    if np.any(world.collides(start[None])):
        return _not_found(t0, 0, "start_in_collision")
    if np.any(world.collides(goal[None])):
        return _not_found(t0, 0, "goal_in_collision")

    prims = Primitives.build(config, vehicle)
    grid: GridHeuristic = build_grid_heuristic(
        scenario, target[:2], config.heuristic_grid_m, config.heuristic_inflation_m
    )
    connector = GoalConnector(
        world=world,
        vehicle=vehicle,
        cost=config.cost,
        direction=config.direction,
        connector=config.connector,
        drive_gear=prims.drive_gear,
        steer_rad=prims.steer_rad,
        max_words=config.max_analytic_words,
        spacing_m=config.sample_spacing_m,
    )
    disc = config.discretisation
    radius = vehicle.min_turning_radius_m
    min_w = min(config.cost.forward_per_m, config.cost.reverse_per_m)
    h_scale = min_w * config.heuristic_weight
    key_gear = config.key_by_gear

    batch = config.heuristic_batch

    def rs_m(poses: np.ndarray) -> np.ndarray:
        return rs_lengths(poses, target, radius, to_target=forward)

    tree = _Tree()
    h0 = max(float(grid.lookup(root_pose[:2])), float(rs_m(root_pose[None])[0]))
    if not math.isfinite(h0):
        return _not_found(t0, 0, "exhausted")  # the grid cannot reach the target at all
    root_key = disc.cell_keys(root_pose[None], np.ones(1) if key_gear else None)
    g0 = 0.0
    if not forward:
        # The tree charges each motion's samples end-included in search order; in driving order
        # that is every pose but the goal, plus each node's own. Charging the goal here (and the
        # goal shot not charging its last pose, the node) makes g equal the driven path's C_path.
        step_m = float(prims.length_m[0]) / prims.local_samples.shape[1]
        root_clear = world.clearance_lower_bound(root_pose[None])
        g0 = float(safety_rate(root_clear, config.cost)[0]) * step_m
    tree.add(
        root_pose[None],
        np.array([g0]),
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
        motions = prims.children(world, pose, actions_set)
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

    elapsed = time.perf_counter() - t0
    visited = tree.pose[np.asarray(expanded, dtype=np.int64)] if expanded else np.zeros((0, 3))
    if best is None:
        return _not_found(t0, len(expanded), stop_reason, visited)
    # A budget that ran out after a shot succeeded still returns that path (stop_reason says why
    # the search ended before proving nothing cheaper was left).
    node, shot = best
    path = _assemble(tree, prims, node, shot, forward)
    ids = tree.lineage(node)
    lineage = np.column_stack([tree.pose[ids], tree.action[ids].astype(float), tree.driven[ids]])
    cost = cost_of(path, world, vehicle, config.cost)
    return PlanResult(
        found=True,
        planner=PLANNER,
        planning_time_s=elapsed,
        expansions=len(expanded),
        path=path,
        cost=cost,
        time_to_first_s=time_to_first,
        # The search's g + shot cost equals C_path up to sampling; report the exact last value.
        improvements=(*improvements[:-1], (improvements[-1][0], cost.total, improvements[-1][2])),
        stop_reason=stop_reason,
        visited_poses=visited,
        lineage=lineage,
    )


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


def _assemble(tree: _Tree, prims: Primitives, node: int, shot: Shot, forward: bool) -> np.ndarray:
    """The driving-order path [K, 4]: tree motions root..node and the goal shot."""
    ids = tree.lineage(node)
    rows = [np.array([[*tree.pose[ids[0]], 1.0]])]
    if len(ids) > 1:
        actions = tree.action[ids[1:]]
        starts = tree.pose[ids[:-1]]
        samples = prims.motion_samples(starts, actions)  # [D, K, 3]
        # The very poses the expansion checked, cut motions included.
        poses = motion_poses(
            starts, samples, prims.curvature_per_m[actions], prims.dist_m[actions],
            tree.driven[ids[1:]],
        )  # fmt: skip
        per_motion = np.ceil(tree.driven[ids[1:]] - 1e-9).astype(np.int64)
        gears = np.repeat(prims.search_gear[actions].astype(float), per_motion)
        motion = np.column_stack([poses, gears])
        rows.append(motion)
    tree_path = np.concatenate(rows, axis=0)
    if len(tree_path) >= 2:
        tree_path[0, 3] = tree_path[1, 3]
    if forward:
        return join(tree_path, shot.path)
    return join(shot.path, reverse_path(tree_path))
