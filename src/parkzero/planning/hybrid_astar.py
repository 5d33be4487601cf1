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

The search runs in the compiled core (core/hybrid_astar.cpp, over core/expansion.cpp and
core/analytic_expansion.cpp, which MCTS calls too): this module is its facade, which builds the
per-action constants (`Primitives`), the grid heuristic and the root, hands them over, and makes a
`PlanResult` of what the core returns. tests/planning/hybrid_astar_reference.py is the numpy loop
it replaced, whose searches it reproduces decision for decision.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import NoReturn

import numpy as np

from parkzero import _core
from parkzero.planning.common import (
    ActionSet,
    Connector,
    Direction,
    Discretisation,
    PlanResult,
    action_arrays,
)
from parkzero.planning.connection import GoalConnector
from parkzero.planning.costs import CostWeights, motion_cost, safety_rate
from parkzero.planning.heuristics import GridHeuristic, build_grid_heuristic, rs_lengths
from parkzero.planning.motions import motion_poses
from parkzero.planning.paths import cost_of, join, reverse_path
from parkzero.scenario.model import Scenario
from parkzero.vehicle import VehicleParams, arc_samples, wrap_angle

__all__ = [
    "PHASES",
    "HybridAStarConfig",
    "Primitives",
    "Setup",
    "finish",
    "plan",
    "prepare",
    "search_arguments",
]

PLANNER = "hybrid_astar"
# The phases of the search the core times (plan's `profile` gets seconds per label).
PHASES: tuple[str, ...] = _core.HYBRID_ASTAR_PHASES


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
    # A goal shot (words sampled and checked in rank order) costs about as much as an expansion
    # (benchmarks/profile_hybrid_astar.py), so shots are rationed: every analytic_every-th
    # expansion, and every expansion once the node's heuristic distance is within
    # analytic_near_goal_m (where shots succeed and matter).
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
    @functools.lru_cache(maxsize=16)
    def build(config: HybridAStarConfig, vehicle: VehicleParams) -> Primitives:
        """The constants of one (config, vehicle): built once and shared, since every array is
        read-only and a search's set-up counts in its planning time (~0.5 ms a plan)."""
        steer, dist, kappa, search_gear = action_arrays(
            config.actions, vehicle.max_steer_rad, vehicle.wheelbase_m
        )
        forward = config.direction == Direction.FORWARD
        drive_gear = search_gear if forward else -search_gear
        drive_dist = dist if forward else -dist
        a = len(steer)
        local = arc_samples(np.zeros((a, 3)), kappa, dist, config.sample_spacing_m)
        # Row 0: the root. Searching forward the car starts with straight wheels (as cost_of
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
        length = np.abs(dist)
        for arr in (drive_gear, local, base, length, per_m):  # the rest are read-only already
            arr.setflags(write=False)
        return Primitives(steer, dist, kappa, search_gear, drive_gear, local, base, length, per_m)

    def child_samples(self, pose: np.ndarray) -> np.ndarray:
        """Arc samples [A, K, 3] of every action from one pose (body-frame samples moved there)."""
        return _move(self.local_samples, pose[0], pose[1], pose[2])

    def motion_samples(self, poses: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Arc samples [N, K, 3] of action actions[i] from poses[i] ([N, 3])."""
        p = np.asarray(poses, dtype=float)
        return _move(self.local_samples[actions], p[:, 0:1], p[:, 1:2], p[:, 2:3])


def _move(local: np.ndarray, x, y, yaw) -> np.ndarray:
    """Body-frame samples [..., K, 3] placed at pose(s) (x, y, yaw broadcast against [..., K])."""
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.empty(local.shape)
    out[..., 0] = x + c * local[..., 0] - s * local[..., 1]
    out[..., 1] = y + s * local[..., 0] + c * local[..., 1]
    out[..., 2] = wrap_angle(yaw + local[..., 2])
    return out


def not_found(start_t: float, expansions: int, reason: str, visited=None) -> PlanResult:
    """The result of a search that found no path."""
    return PlanResult(
        found=False,
        planner=PLANNER,
        planning_time_s=time.perf_counter() - start_t,
        expansions=expansions,
        path=np.zeros((0, 4)),
        stop_reason=reason,
        visited_poses=visited,
    )


@dataclass(frozen=True, slots=True)
class Setup:
    """What a search starts from: the per-action constants, the grid heuristic, the goal
    connector, and the root (its pose, cost, heuristic distance and cell key)."""

    prims: Primitives
    grid: GridHeuristic
    connector: GoalConnector
    root_pose: np.ndarray
    target: np.ndarray
    forward: bool
    g0: float
    h0: float
    root_key: int
    h_scale: float  # cost per heuristic metre: the cheapest cost per metre x the weight


def prepare(
    scenario: Scenario, world, config: HybridAStarConfig, t0: float, connector_type=GoalConnector
) -> Setup | PlanResult:
    """The search's set-up, or the result when there is nothing to search (an end in collision,
    a target the grid cannot reach)."""
    vehicle = scenario.vehicle
    start, goal = scenario.start.as_array(), scenario.goal.as_array()
    forward = config.direction == Direction.FORWARD
    root_pose, target = (start, goal) if forward else (goal, start)
    if np.any(world.collides(start[None])):
        return not_found(t0, 0, "start_in_collision")
    if np.any(world.collides(goal[None])):
        return not_found(t0, 0, "goal_in_collision")
    prims = Primitives.build(config, vehicle)
    grid = build_grid_heuristic(
        scenario, target[:2], config.heuristic_grid_m, config.heuristic_inflation_m
    )
    connector = connector_type(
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
    rs_m = rs_lengths(root_pose[None], target, vehicle.min_turning_radius_m, to_target=forward)
    h0 = max(float(grid.lookup(root_pose[:2])), float(rs_m[0]))
    if not math.isfinite(h0):
        return not_found(t0, 0, "exhausted")  # the grid cannot reach the target at all
    root_key = config.discretisation.cell_keys(
        root_pose[None], np.ones(1) if config.key_by_gear else None
    )
    g0 = 0.0
    if not forward:
        # The tree charges each motion's samples end-included in search order; in driving order
        # that is every pose but the goal, plus each node's own. Charging the goal here (and the
        # goal shot not charging its last pose, the node) makes g equal the driven path's C_path.
        step_m = float(prims.length_m[0]) / prims.local_samples.shape[1]
        root_clear = world.clearance_lower_bound(root_pose[None])
        g0 = float(safety_rate(root_clear, config.cost)[0]) * step_m
    min_w = min(config.cost.forward_per_m, config.cost.reverse_per_m)
    return Setup(
        prims, grid, connector, root_pose, target, forward, g0, h0, int(root_key[0]),
        min_w * config.heuristic_weight,
    )  # fmt: skip


def plan(
    scenario: Scenario,
    world,
    config: HybridAStarConfig | None = None,
    *,
    profile: dict[str, float] | None = None,
) -> PlanResult:
    """Plan start -> goal with Hybrid A*; the path is in driving order, poses <= 0.1 m apart.

    profile: a dict to receive the core's seconds per phase of the search (labels as keys) and
    the search's own seconds ("search"), for benchmarks/bench_nodes.py's profile."""
    config = HybridAStarConfig() if config is None else config
    t0 = time.perf_counter()
    setup = prepare(scenario, world, config, t0)
    if isinstance(setup, PlanResult):
        return setup
    called_at = time.perf_counter() - t0  # the core's clock starts here
    out = _core.hybrid_astar_search(
        **search_arguments(world, config, setup, config.time_limit_s - called_at)
    )
    world.stats.add(out["counts"])
    if profile is not None:
        profile.update(out["phase_seconds"], search=out["seconds"])
    improvements = [(t + called_at, c, e) for t, c, e in out["improvements"]]
    return finish(
        scenario, world, config, setup, t0,
        expansions=out["expansions"], stop_reason=out["stop_reason"], visited=out["visited"],
        lineage=out["lineage"] if out["found"] else None, shot_path=out["shot_path"],
        improvements=improvements,
    )  # fmt: skip


def search_arguments(world, config: HybridAStarConfig, setup: Setup, time_limit_s: float) -> dict:
    """The core search's arguments (`_core.hybrid_astar_search`) for a set-up."""
    prims, grid, disc, acts = setup.prims, setup.grid, config.discretisation, config.actions
    k = prims.local_samples.shape[1]
    diagonal = grid.resolution_m * math.sqrt(2.0)  # GridHeuristic.lookup takes it off
    return {
        "world": world.core,
        "connector": setup.connector.core,
        "local_samples": prims.local_samples,
        "curvature_per_m": prims.curvature_per_m,
        "distance_m": prims.dist_m,
        "search_gear": prims.search_gear.astype(float),
        "base_cost": prims.base_cost,
        "length_m": prims.length_m,
        "per_m": prims.per_m,
        "cut": (acts.shortens, acts.cut_levels(k), acts.step_m, acts.min_step_m),
        "cells": (disc.xy_m, disc.num_yaw_bins, disc.tight_factor, config.key_by_gear),
        "grid": (grid.distance_yx_m, grid.origin_x_m, grid.origin_y_m, grid.resolution_m, diagonal),
        "forward": setup.forward,
        "h_scale": setup.h_scale,
        "heuristic_batch": config.heuristic_batch,
        "analytic_every": config.analytic_every,
        "analytic_near_goal_m": config.analytic_near_goal_m,
        "stop_at_first_connection": config.stop_at_first_connection,
        "max_expansions": config.max_expansions,
        "time_limit_s": time_limit_s,
        "root": setup.root_pose,
        "g0": setup.g0,
        "h0": setup.h0,
        "root_key": setup.root_key,
        "target": setup.target,
    }


def finish(
    scenario: Scenario,
    world,
    config: HybridAStarConfig,
    setup: Setup,
    t0: float,
    *,
    expansions: int,
    stop_reason: str,
    visited: np.ndarray,
    lineage: np.ndarray | None,
    shot_path: np.ndarray | None,
    improvements: list[tuple[float, float, int]],
) -> PlanResult:
    """The PlanResult of a search: its lineage [D + 1, 5] (pose, arriving action, sample pieces
    driven; root..the connected node) and goal shot [K, 4] make the path; None: not found."""
    elapsed = time.perf_counter() - t0
    if lineage is None or shot_path is None:
        return not_found(t0, expansions, stop_reason, visited)
    # A budget that ran out after a shot succeeded still returns that path (stop_reason says why
    # the search ended before proving nothing cheaper was left).
    path = _assemble(lineage, setup.prims, shot_path, setup.forward)
    cost = cost_of(path, world, scenario.vehicle, config.cost)
    last_t, _, last_e = improvements[-1]
    # The search's g + shot cost equals C_path up to sampling; report the exact last value.
    return PlanResult(
        found=True, planner=PLANNER, planning_time_s=elapsed, expansions=expansions, path=path,
        cost=cost, time_to_first_s=improvements[0][0],
        improvements=(*improvements[:-1], (last_t, cost.total, last_e)),
        stop_reason=stop_reason, visited_poses=visited, lineage=lineage,
    )  # fmt: skip


def _assemble(
    lineage: np.ndarray, prims: Primitives, shot_path: np.ndarray, forward: bool
) -> np.ndarray:
    """The driving-order path [K, 4]: the tree motions of the lineage and the goal shot."""
    rows = [np.array([[*lineage[0, :3], 1.0]])]
    if len(lineage) > 1:
        actions = lineage[1:, 3].astype(np.int64)
        driven = lineage[1:, 4]
        starts = lineage[:-1, :3]
        samples = prims.motion_samples(starts, actions)  # [D, K, 3]
        # The very poses the expansion checked, cut motions included.
        poses = motion_poses(
            starts, samples, prims.curvature_per_m[actions], prims.dist_m[actions], driven
        )
        per_motion = np.ceil(driven - 1e-9).astype(np.int64)
        gears = np.repeat(prims.search_gear[actions].astype(float), per_motion)
        rows.append(np.column_stack([poses, gears]))
    tree_path = np.concatenate(rows, axis=0)
    if len(tree_path) >= 2:
        tree_path[0, 3] = tree_path[1, 3]
    if forward:
        return join(tree_path, shot_path)
    return join(shot_path, reverse_path(tree_path))
