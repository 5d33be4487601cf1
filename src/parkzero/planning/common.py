"""What both planners share: the action set, the state discretisation, the direction, the result."""

from __future__ import annotations

import enum
import functools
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
    # 2 m: a car-park path is 20-70 m, and a search over 0.5 m moves needs 40-140 levels for it
    # (MCTS found no lot path past 50 m with them; README, Results). Tight slots keep their short
    # moves: a colliding motion is cut back to its free prefix (min_step_m below).
    step_m: float = 2.0
    # A motion whose full step collides is cut back to its longest collision-free prefix (whole
    # sample spacings), when that is at least this long: no 0.5 m move leaves a parallel slot of
    # L + 0.5 m, but 0.1-0.4 m moves up to the neighbours' bumpers do. Equal to step_m: every
    # motion is the full step (the paper's fixed set). The action ids, and so the network's
    # action head, stay steer x direction either way; a shortened motion is the same action.
    min_step_m: float = 0.1
    # A cut motion's length is found to this resolution (bisection below the sample spacing):
    # 0.1 m steps do not leave a slot of L + 0.5 m, 0.05 m steps do.
    cut_resolution_m: float = 0.05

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
        if not (
            isinstance(self.min_step_m, (int, float))
            and math.isfinite(self.min_step_m)
            and 0 < self.min_step_m <= self.step_m
        ):
            raise ValueError(
                f"actions.min_step_m must be in (0, step_m = {self.step_m!r}], "
                f"got {self.min_step_m!r}"
            )
        if not (
            isinstance(self.cut_resolution_m, (int, float))
            and math.isfinite(self.cut_resolution_m)
            and 0.005 <= self.cut_resolution_m <= self.step_m
        ):
            raise ValueError(
                f"actions.cut_resolution_m must be in [0.005, step_m = {self.step_m!r}], "
                f"got {self.cut_resolution_m!r}"
            )

    @property
    def shortens(self) -> bool:
        """Whether a colliding motion may be cut back to a free prefix (min_step_m < step_m)."""
        return self.min_step_m < self.step_m

    def cut_levels(self, num_samples: int) -> int:
        """Bisection levels that refine a cut motion's length from the sample piece
        (step_m / num_samples) to cut_resolution_m or finer."""
        piece_m = self.step_m / num_samples
        if self.cut_resolution_m >= piece_m:
            return 0
        return math.ceil(math.log2(piece_m / self.cut_resolution_m) - 1e-9)

    def to_dict(self) -> dict:
        """What identifies the action set: a network trained on one predicts for exactly it."""
        return {
            "num_steer": self.num_steer,
            "step_m": self.step_m,
            "min_step_m": self.min_step_m,
            "cut_resolution_m": self.cut_resolution_m,
        }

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


@functools.lru_cache(maxsize=16)
def action_arrays(
    actions: ActionSet, max_steer_rad: float, wheelbase_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each action's front-wheel angle, signed distance, curvature and search gear (int8), built
    once per (action set, vehicle) and read-only: both planners' set-ups count in their planning
    times, and these depend on no scene."""
    steer = actions.steer_rad(max_steer_rad)
    distance = actions.distance_m()
    curvature = actions.curvature_per_m(max_steer_rad, wheelbase_m)
    gear = np.sign(distance).astype(np.int8)
    for arr in (steer, distance, curvature, gear):
        arr.setflags(write=False)
    return steer, distance, curvature, gear


@dataclass(frozen=True, slots=True)
class Discretisation:
    """Cell size that makes two states 'the same' (paper: 0.1 m / 0.01 rad)."""

    xy_m: float = 0.1
    yaw_rad: float = 0.01
    # States reached by a cut (shortened) motion are told apart on a grid this many times finer:
    # boxed in a tight slot, a few centimetres decide whether the next move fits, and one state
    # per 0.1 m cell prunes the wiggles that leave it (TPCAP Case 7, L + 0.5 m). 1 = no refinement.
    tight_factor: int = 4

    def __post_init__(self) -> None:
        if not (math.isfinite(self.xy_m) and self.xy_m > 0):
            raise ValueError(f"discretisation.xy_m must be > 0, got {self.xy_m!r}")
        if not (math.isfinite(self.yaw_rad) and 0 < self.yaw_rad <= math.pi):
            raise ValueError(f"discretisation.yaw_rad must be in (0, pi], got {self.yaw_rad!r}")
        f = self.tight_factor
        if isinstance(f, bool) or not isinstance(f, int) or not 1 <= f <= 64:
            raise ValueError(
                f"discretisation.tight_factor must be an integer in [1, 64], got {f!r}"
            )

    @property
    def label(self) -> str:
        return f"{self.xy_m:g}m/{self.yaw_rad:g}rad"

    @property
    def num_yaw_bins(self) -> int:
        return max(1, round(2 * math.pi / self.yaw_rad))

    def cell_keys(
        self, poses: np.ndarray, gear: np.ndarray | None = None, tight: np.ndarray | None = None
    ) -> np.ndarray:
        """int64 [N] key of each pose's cell (and gear, when given): equal keys = repeated state.

        tight [N] bool marks states reached by a cut motion: they get keys of the tight_factor
        times finer grid, negative, so they never equal a normal cell's key."""
        key = self._keys(poses, self.xy_m, self.num_yaw_bins, gear)
        if tight is None or self.tight_factor == 1 or not np.any(tight):
            return key
        f = self.tight_factor
        fine = -1 - self._keys(poses, self.xy_m / f, self.num_yaw_bins * f, gear)
        return np.where(np.asarray(tight, dtype=bool), fine, key)

    @staticmethod
    def _keys(poses, xy_m: float, nyaw: int, gear) -> np.ndarray:
        p = np.asarray(poses, dtype=float)
        # 21 bits a coordinate: +-1e6 cells, +-25 km on the finest grid.
        ix = np.floor(p[..., 0] / xy_m).astype(np.int64) + (1 << 20)
        iy = np.floor(p[..., 1] / xy_m).astype(np.int64) + (1 << 20)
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
    # (time_s, cost, expansions) each time the best path improved
    improvements: tuple[tuple[float, float, int], ...] = ()
    stop_reason: str = ""
    visited_poses: np.ndarray | None = field(default=None, repr=False)  # [M, 3], for figures
    # Hybrid A*: the tree nodes root .. connected node in search order, [D + 1, 5] rows of
    # (x_m, y_m, yaw_rad, arriving action (-1 at the root), sample pieces driven): the path as
    # actions of the shared set, so it can teach a policy over them (learning/samples.py).
    lineage: np.ndarray | None = field(default=None, repr=False)

    @property
    def length_m(self) -> float | None:
        return None if self.cost is None else self.cost.length_m

    @property
    def gear_changes(self) -> int | None:
        return None if self.cost is None else self.cost.gear_changes

    def time_to_cost(self, target_cost: float) -> float | None:
        """First time the best path's cost was <= target_cost (None if never)."""
        for t, c, _ in self.improvements:
            if c <= target_cost + 1e-9:
                return t
        return None

    def expansions_to_cost(self, target_cost: float) -> int | None:
        """Expansions (MCTS: iterations) done when the best path's cost first was <= target_cost
        (None if never)."""
        for _, c, e in self.improvements:
            if c <= target_cost + 1e-9:
                return int(e)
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
        doc["improvements"] = [[round(t, 6), round(c, 6), int(e)] for t, c, e in self.improvements]
        if include_path:
            doc["path"] = [
                [round(float(v), 6) for v in row[:3]] + [int(row[3])] for row in self.path
            ]
        return doc
