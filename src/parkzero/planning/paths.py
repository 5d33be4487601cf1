"""Path utilities shared by the planners: driving order, costing, and an independent validity check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parkzero import _core
from parkzero.planning.connection import cost_weights
from parkzero.planning.costs import STEER_CHANGE_EPS_RAD, CostBreakdown, CostWeights
from parkzero.vehicle import VehicleParams, wrap_angle


def reverse_path(path: np.ndarray) -> np.ndarray:
    """A path searched from the goal, in driving order: poses reversed, every step's gear flipped.

    Gear k belongs to the step arriving at pose k; driving that step backwards in time swaps gear.
    """
    p = np.asarray(path, dtype=float)[::-1].copy()
    if len(p) >= 2:
        gears = -np.asarray(path, dtype=float)[1:, 3][::-1]
        p[1:, 3] = gears
        p[0, 3] = gears[0]
    return p


def join(*pieces: np.ndarray) -> np.ndarray:
    """Concatenate path pieces [Ki, 4] that share their junction pose (drops the repeat)."""
    out = [pieces[0]]
    for piece in pieces[1:]:
        if len(piece):
            out.append(piece[1:])
    p = np.concatenate(out, axis=0)
    if len(p) >= 2:
        p[0, 3] = p[1, 3]
    return p


def cost_of(path: np.ndarray, world, vehicle: VehicleParams, weights: CostWeights) -> CostBreakdown:
    """C_path of a final path, with the clearance every planner uses (the distance-field bound):
    the core's path_cost (core/path_cost.cpp, which MCTS ranks its candidates by), equal to
    the numpy oracle (tests/costs_reference.py) with world.clearance_lower_bound."""
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 4:
        raise ValueError(f"path must be [K, 4] (x, y, yaw, gear), got shape {p.shape}")
    terms = _core.path_cost(
        world.core,
        p,
        vehicle.wheelbase_m,
        cost_weights(weights),
        STEER_CHANGE_EPS_RAD,
        world.clearance_slack_m,
    )
    return CostBreakdown(*terms)


def shortcut(
    path: np.ndarray,
    cost: float,
    world,
    vehicle: VehicleParams,
    weights: CostWeights,
    connector,
    max_tries: int,
    anchor_every: int,
    radius_scales: tuple[float, ...] = (1.0,),
    target_cost: float | None = None,
) -> tuple[np.ndarray, float, int]:
    """A found path [K, 4] with stretches replaced by cheaper collision-free words between their
    ends (the core's path_shortcut smooth, which MCTS's planning mode runs on its paths): the
    path, its C_path (cost_of's total; `cost` is the input's) and the number of words looked
    for. `connector` is a GoalConnector searching forwards; a stretch ends every anchor_every
    poses, at a gear change or at the end. One pass per radius scale (times the connector's
    turning radius, each >= 1), cycled while a cycle lowers the cost, up to max_tries words in
    all; it stops once the cost is at most target_cost. The path comes back unchanged unless
    its cost falls."""
    if not connector.forward:
        raise ValueError("shortcut needs a GoalConnector searching forwards (driving order)")
    out, new_cost, tries, counts = _core.shortcut_path(
        world.core,
        connector.core,
        np.asarray(path, dtype=float),
        float(cost),
        int(max_tries),
        int(anchor_every),
        vehicle.wheelbase_m,
        cost_weights(weights),
        STEER_CHANGE_EPS_RAD,
        world.clearance_slack_m,
        [float(x) for x in radius_scales],
        target_cost,
    )
    world.stats.add(counts)
    return out, new_cost, tries


@dataclass(frozen=True, slots=True)
class PathCheck:
    ok: bool
    problems: tuple[str, ...]


def check_path(
    path: np.ndarray,
    world,
    vehicle: VehicleParams,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    max_spacing_m: float = 0.1,
    tolerance_m: float = 1e-3,
) -> PathCheck:
    """Independent check of a returned path: endpoints, spacing, collisions, curvature, gear."""
    problems: list[str] = []
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 4 or len(p) < 2:
        return PathCheck(False, (f"path must be [K>=2, 4], got {p.shape}",))
    if (
        np.hypot(*(p[0, :2] - start[:2])) > tolerance_m
        or abs(wrap_angle(p[0, 2] - start[2])) > 1e-3
    ):
        problems.append("does not begin at the start pose")
    if (
        np.hypot(*(p[-1, :2] - goal[:2])) > tolerance_m
        or abs(wrap_angle(p[-1, 2] - goal[2])) > 1e-3
    ):
        problems.append("does not end at the goal pose")
    step = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
    if step.max() > max_spacing_m + 1e-6:
        problems.append(f"poses {step.max():.3f} m apart (> {max_spacing_m} m)")
    if not np.all(np.isin(p[:, 3], (-1.0, 1.0))):
        problems.append("gear not in {-1, +1}")
    # Each step must move along the heading in the direction of its gear (no sideways jumps).
    heading = np.column_stack([np.cos(p[:-1, 2]), np.sin(p[:-1, 2])])
    along = (np.diff(p[:, :2], axis=0) * heading).sum(axis=1)
    moving = step > 1e-6
    if np.any(np.sign(along[moving]) != p[1:, 3][moving]):
        problems.append("a step moves against its gear")
    dyaw = np.abs(wrap_angle(np.diff(p[:, 2])))
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(moving, dyaw / np.maximum(step, 1e-12), 0.0)
    if np.any(curvature[moving] > vehicle.max_curvature_per_m * 1.02 + 1e-6):
        problems.append(
            f"curvature {curvature.max():.3f}/m above max {vehicle.max_curvature_per_m:.3f}/m"
        )
    hits = world.collides_fcl(p[:, :3])
    if np.any(hits):
        problems.append(f"{int(hits.sum())} poses collide")
    return PathCheck(not problems, tuple(problems))


def max_curvature_ok(curvature_per_m: np.ndarray, vehicle: VehicleParams) -> bool:
    return bool(np.all(np.abs(curvature_per_m) <= vehicle.max_curvature_per_m * (1 + 1e-9)))


__all__ = [
    "PathCheck",
    "check_path",
    "cost_of",
    "gears_from_geometry",
    "join",
    "max_curvature_ok",
    "reverse_path",
]


def gears_from_geometry(poses: np.ndarray) -> np.ndarray:
    """Path [K, 4] from poses [K, 3]: each step's gear is the sign of its motion along the heading.

    Repeated poses (zero-length steps at segment junctions) are dropped first.
    """
    p = np.asarray(poses, dtype=float)[:, :3]
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1])) > 1e-9
    p = p[keep]
    out = np.empty((len(p), 4))
    out[:, :3] = p
    if len(p) < 2:
        out[:, 3] = 1.0
        return out
    heading = np.column_stack([np.cos(p[:-1, 2]), np.sin(p[:-1, 2])])
    along = (np.diff(p[:, :2], axis=0) * heading).sum(axis=1)
    out[1:, 3] = np.where(along >= 0, 1.0, -1.0)
    out[0, 3] = out[1, 3]
    return out
