"""The numpy C_path of a whole path that the compiled core's path_cost (planning.paths.cost_of)
replaced: the tests' oracle, term by term."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from parkzero.planning.costs import STEER_CHANGE_EPS_RAD, CostBreakdown, CostWeights, safety_rate


def path_steering(path: np.ndarray, wheelbase_m: float) -> np.ndarray:
    """Front-wheel angle [K-1] of each step of a path [K, >=3], from its heading change per metre."""
    p = np.asarray(path, dtype=float)
    step = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
    dyaw = np.angle(np.exp(1j * np.diff(p[:, 2])))
    with np.errstate(invalid="ignore", divide="ignore"):
        curvature = np.where(step > 1e-9, dyaw / np.maximum(step, 1e-12), 0.0)
    if p.shape[1] > 3:
        # A reversing car turns the other way for the same wheel angle.
        curvature = curvature * np.where(p[1:, 3] < 0, -1.0, 1.0)
    return np.arctan(curvature * wheelbase_m)


def path_cost(
    path: np.ndarray,
    clearance_fn: Callable[[np.ndarray], np.ndarray],
    wheelbase_m: float,
    weights: CostWeights,
) -> CostBreakdown:
    """C_path of a path [K, 4] = (x_m, y_m, yaw_rad, gear) in driving order, from its poses alone.

    The gear of pose k is the gear of the step arriving at it (pose 0 takes step 1's gear).
    """
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 4:
        raise ValueError(f"path must be [K, 4] (x, y, yaw, gear), got shape {p.shape}")
    if len(p) < 2:
        return CostBreakdown(0.0, 0.0, 0.0, 0.0, 0.0, 0, 0.0)
    step = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
    gear = p[1:, 3]
    reverse = gear < 0
    length = float(step.sum())
    reverse_length = float(step[reverse].sum())
    efficiency = (
        weights.forward_per_m * (length - reverse_length) + weights.reverse_per_m * reverse_length
    )
    gear_changes = int(np.count_nonzero(np.diff(gear) != 0))
    steer = path_steering(p, wheelbase_m)
    # The car starts with straight wheels, as the planners' roots do.
    steer_steps = np.abs(np.diff(np.concatenate([[0.0], steer])))
    steer_change = float(steer_steps[steer_steps > STEER_CHANGE_EPS_RAD].sum())
    comfort = weights.gear_change * gear_changes + weights.steer_change_per_rad * steer_change
    clearance = np.asarray(clearance_fn(p[1:, :3]), dtype=float)
    safety = float((safety_rate(clearance, weights) * step).sum())
    return CostBreakdown(
        efficiency, comfort, safety, length, reverse_length, gear_changes, steer_change
    )
