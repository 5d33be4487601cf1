"""Path cost C_path (the paper's eq. (2)): efficiency + comfort + safety, lower is better.

Both planners accumulate the same per-motion terms while searching (`motion_cost`) and report
the C_path of the final path computed from its poses alone (`paths.cost_of`, the compiled core's
path_cost), so their reported costs are the same quantity whatever produced the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Curvature differences below this (1/m) are sampling noise along one arc, not a steering change.
STEER_CHANGE_EPS_RAD = 1e-3


@dataclass(frozen=True, slots=True)
class CostWeights:
    """Weights of C_path; names say what one unit of each term costs."""

    forward_per_m: float = 1.0
    reverse_per_m: float = 1.5
    gear_change: float = 4.0
    steer_change_per_rad: float = 1.0
    safety_per_m: float = 4.0  # per metre driven at zero clearance; falls to 0 at the threshold
    safety_threshold_m: float = 0.3

    def __post_init__(self) -> None:
        for name in (
            "forward_per_m",
            "reverse_per_m",
            "gear_change",
            "steer_change_per_rad",
            "safety_per_m",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"cost.{name} must be a finite number >= 0, got {value!r}")
        if not (math.isfinite(self.safety_threshold_m) and self.safety_threshold_m > 0):
            raise ValueError(
                f"cost.safety_threshold_m must be > 0, got {self.safety_threshold_m!r}"
            )


@dataclass(frozen=True, slots=True)
class CostBreakdown:
    efficiency: float
    comfort: float
    safety: float
    length_m: float
    reverse_length_m: float
    gear_changes: int
    steer_change_rad: float

    @property
    def total(self) -> float:
        return self.efficiency + self.comfort + self.safety

    @property
    def reversed_share(self) -> float:
        """The share of the path's length driven in reverse (0 for a path of no length)."""
        return self.reverse_length_m / self.length_m if self.length_m > 0 else 0.0

    def to_dict(self) -> dict[str, float]:
        return {
            "total": self.total,
            "efficiency": self.efficiency,
            "comfort": self.comfort,
            "safety": self.safety,
            "length_m": self.length_m,
            "reverse_length_m": self.reverse_length_m,
            "gear_changes": self.gear_changes,
            "steer_change_rad": self.steer_change_rad,
        }


def safety_rate(clearance_m: np.ndarray, weights: CostWeights) -> np.ndarray:
    """Safety cost per metre driven at the given clearance: quadratic, 0 beyond the threshold."""
    shortfall = np.clip(
        1.0 - np.asarray(clearance_m, dtype=float) / weights.safety_threshold_m, 0.0, 1.0
    )
    return weights.safety_per_m * shortfall**2


def motion_cost(
    distance_m: np.ndarray,
    steer_rad: np.ndarray,
    prev_gear: np.ndarray,
    prev_steer_rad: np.ndarray,
    sample_clearance_m: np.ndarray,
    weights: CostWeights,
    driven: np.ndarray | None = None,
) -> np.ndarray:
    """Cost [N] of N motions of signed distance (reverse < 0) and steering after a previous state.

    prev_gear 0 means "no previous motion" (the root), which changes no gear.
    sample_clearance_m [N, K]: clearance at the K evenly spaced poses along each motion; with
    driven [N] (sample pieces, `motions.Motions.driven`), motion i is a cut motion of that many
    pieces, its poses the first ones of the row (distance_m is then the cut motion's own).
    """
    d = np.asarray(distance_m, dtype=float)
    gear = np.sign(d)
    length = np.abs(d)
    efficiency = np.where(gear < 0, weights.reverse_per_m, weights.forward_per_m) * length
    prev_gear = np.asarray(prev_gear)
    gear_change = (prev_gear != 0) & (prev_gear != gear)
    steer_change = np.abs(
        np.asarray(steer_rad, dtype=float) - np.asarray(prev_steer_rad, dtype=float)
    )
    steer_change = np.where(steer_change > STEER_CHANGE_EPS_RAD, steer_change, 0.0)
    comfort = weights.gear_change * gear_change + weights.steer_change_per_rad * steer_change
    clearance = np.atleast_2d(np.asarray(sample_clearance_m, dtype=float))
    rate = safety_rate(clearance, weights)
    mean_rate = rate.mean(axis=-1) if driven is None else driven_mean(rate, driven)
    safety = mean_rate * length
    return efficiency + comfort + safety


def driven_mean(values_nk: np.ndarray, driven: np.ndarray) -> np.ndarray:
    """Mean [N] of per-pose values [N, K] over the driven part of each motion, each pose weighted
    by the piece of motion it ends: whole pieces for the first floor(driven) poses, the remaining
    fraction for the cut end after them. A whole step (driven = K) gets exactly `mean`, so whole
    motions cost what they always have, and a cut motion's safety is what `paths.cost_of` charges."""
    v = np.asarray(values_nk, dtype=float)
    d = np.asarray(driven, dtype=float)
    k = v.shape[-1]
    pos = np.arange(k)
    weight = np.clip(d[:, None] - pos, 0.0, 1.0)  # 1, .., 1, fraction, 0, ..
    partial = (weight * v).sum(axis=-1) / np.maximum(d, 1e-12)
    return np.where(d >= k, v.mean(axis=-1), partial)
