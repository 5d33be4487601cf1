"""What both planners share: the action set, the state discretisation, the direction, the result."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from parkzero.planning.costs import CostBreakdown


class Direction(str, enum.Enum):
    """FORWARD searches start -> goal; FROM_GOAL searches from the parking spot out (the paper's
    deployment). Paths are always returned in driving order."""

    FORWARD = "forward"
    FROM_GOAL = "from_goal"


class Connector(str, enum.Enum):
    REEDS_SHEPP = "reeds_shepp"
    DUBINS = "dubins"


@dataclass(frozen=True, slots=True)
class ActionSet:
    """The paper's action space: uniformly sampled front-wheel angles x travel distances +/-d."""

    num_steer: int = 7
    # 0.5 m: with 1 m, no move out of a parallel slot with ~1 m slack is collision-free.
    step_m: float = 0.5

    def __post_init__(self) -> None:
        if not (
            isinstance(self.num_steer, int) and self.num_steer >= 2 and self.num_steer % 2 == 1
        ):
            raise ValueError(
                f"actions.num_steer must be an odd integer >= 3 (straight included), "
                f"got {self.num_steer!r}"
            )
        if not (math.isfinite(self.step_m) and 0.05 <= self.step_m <= 10.0):
            raise ValueError(f"actions.step_m must be in [0.05, 10], got {self.step_m!r}")

    @property
    def num_actions(self) -> int:
        return 2 * self.num_steer

    def steer_rad(self, max_steer_rad: float) -> np.ndarray:
        """[A] front-wheel angle of each action: forward actions first, then reverse, same angles."""
        steers = np.linspace(-max_steer_rad, max_steer_rad, self.num_steer)
        return np.concatenate([steers, steers])

    def distance_m(self) -> np.ndarray:
        """[A] signed travel distance of each action."""
        return np.concatenate(
            [np.full(self.num_steer, self.step_m), np.full(self.num_steer, -self.step_m)]
        )

    def curvature_per_m(self, max_steer_rad: float, wheelbase_m: float) -> np.ndarray:
        return np.tan(self.steer_rad(max_steer_rad)) / wheelbase_m


@dataclass(frozen=True, slots=True)
class Discretisation:
    """Cell size that makes two states 'the same' (paper: 0.1 m / 0.01 rad)."""

    xy_m: float = 0.1
    yaw_rad: float = 0.01

    def __post_init__(self) -> None:
        if not (math.isfinite(self.xy_m) and self.xy_m > 0):
            raise ValueError(f"discretisation.xy_m must be > 0, got {self.xy_m!r}")
        if not (math.isfinite(self.yaw_rad) and 0 < self.yaw_rad <= math.pi):
            raise ValueError(f"discretisation.yaw_rad must be in (0, pi], got {self.yaw_rad!r}")

    @property
    def label(self) -> str:
        return f"{self.xy_m:g}m/{self.yaw_rad:g}rad"

    @property
    def num_yaw_bins(self) -> int:
        return max(1, round(2 * math.pi / self.yaw_rad))

    def cell_keys(self, poses: np.ndarray, gear: np.ndarray | None = None) -> np.ndarray:
        """int64 [N] key of each pose's cell (and gear, when given): equal keys = repeated state."""
        p = np.asarray(poses, dtype=float)
        ix = np.floor(p[..., 0] / self.xy_m).astype(np.int64) + (1 << 20)
        iy = np.floor(p[..., 1] / self.xy_m).astype(np.int64) + (1 << 20)
        nyaw = self.num_yaw_bins
        iyaw = (
            np.floor(np.mod(p[..., 2], 2 * math.pi) / (2 * math.pi) * nyaw).astype(np.int64) % nyaw
        )
        key = (ix << 42) | (iy << 21) | iyaw
        if gear is not None:
            key = key * 2 + (np.asarray(gear) > 0)
        return key


@dataclass(frozen=True, slots=True)
class PlanResult:
    """What a planner returns; `to_json` is the one-line output of `parkzero-plan`."""

    found: bool
    planner: str
    planning_time_s: float
    expansions: int
    path: np.ndarray  # [K, 4] (x_m, y_m, yaw_rad, gear) in driving order; [0, 4] when not found
    cost: CostBreakdown | None = None
    time_to_first_s: float | None = None
    improvements: tuple[tuple[float, float], ...] = ()  # (time_s, cost) each time the best improved
    stop_reason: str = ""
    visited_poses: np.ndarray | None = field(default=None, repr=False)  # [M, 3], for figures

    @property
    def length_m(self) -> float | None:
        return None if self.cost is None else self.cost.length_m

    @property
    def gear_changes(self) -> int | None:
        return None if self.cost is None else self.cost.gear_changes

    def time_to_cost(self, target_cost: float) -> float | None:
        """First time the best path's cost was <= target_cost (None if never)."""
        for t, c in self.improvements:
            if c <= target_cost + 1e-9:
                return t
        return None

    def to_json(self, *, include_path: bool = True) -> dict:
        doc = {
            "found": self.found,
            "planner": self.planner,
            "planning_time_s": round(self.planning_time_s, 6),
            "cost": None if self.cost is None else round(self.cost.total, 6),
            "length_m": None if self.cost is None else round(self.cost.length_m, 6),
            "gear_changes": self.gear_changes,
            "expansions": int(self.expansions),
            "time_to_first_s": None
            if self.time_to_first_s is None
            else round(self.time_to_first_s, 6),
            "stop_reason": self.stop_reason,
        }
        if self.cost is not None:
            doc["cost_breakdown"] = {k: round(float(v), 6) for k, v in self.cost.to_dict().items()}
        doc["improvements"] = [[round(t, 6), round(c, 6)] for t, c in self.improvements]
        if include_path:
            doc["path"] = [
                [round(float(v), 6) for v in row[:3]] + [int(row[3])] for row in self.path
            ]
        return doc
