"""The parking world: poses, bounds, obstacles by kind, and the scenario that holds them."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from parkzero.vehicle import VehicleParams, wrap_angle


class ObstacleKind(str, enum.Enum):
    VEHICLE = "vehicle"
    CURB = "curb"
    WALL = "wall"
    PILLAR = "pillar"
    GENERIC = "generic"


class ParkingKind(str, enum.Enum):
    """The manoeuvre: reversing into a parallel slot, backing into a perpendicular bay, or driving
    forwards into a diagonal one."""

    PARALLEL = "parallel"
    PERPENDICULAR = "perpendicular"
    DIAGONAL = "diagonal"


class SceneLayout(str, enum.Enum):
    """How a generated scene is laid out: `aisle`, the car waiting in a clear aisle a few metres
    from the slot; `lot`, a car park of aisles, rows, islands and dead ends, the start far away."""

    AISLE = "aisle"
    LOT = "lot"


class Level(str, enum.Enum):
    """Difficulty: each level draws its slot, aisle, start and clutter from its own band, normal
    the roomiest and extreme the tightest."""

    NORMAL = "normal"
    COMPLEX = "complex"
    EXTREME = "extreme"


@dataclass(frozen=True, slots=True)
class Pose:
    """Rear-axle centre pose; yaw wrapped to (-pi, pi]."""

    x_m: float
    y_m: float
    yaw_rad: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.yaw_rad], dtype=float)

    @staticmethod
    def from_array(values) -> Pose:
        x, y, yaw = (float(v) for v in values)
        # Keep an in-range heading bit-exact: re-wrapping can move it by one ulp, which would make
        # a saved scenario load back different from itself.
        if not (-math.pi < yaw <= math.pi):
            yaw = float(wrap_angle(yaw))
        return Pose(x, y, yaw)


@dataclass(frozen=True, slots=True)
class Bounds:
    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float

    @property
    def width_m(self) -> float:
        return self.x_max_m - self.x_min_m

    @property
    def height_m(self) -> float:
        return self.y_max_m - self.y_min_m

    def contains(self, points: np.ndarray) -> np.ndarray:
        """bool [...]: points [..., 2] inside the closed box."""
        p = np.asarray(points, dtype=float)
        return (
            (p[..., 0] >= self.x_min_m)
            & (p[..., 0] <= self.x_max_m)
            & (p[..., 1] >= self.y_min_m)
            & (p[..., 1] <= self.y_max_m)
        )


@dataclass(frozen=True, slots=True)
class Obstacle:
    kind: ObstacleKind
    polygon: tuple[tuple[float, float], ...]
    # The polygon as float64 [V, 2], built once and read-only: the raster and the route grid that
    # a plan builds inside its planning time read every polygon, and converting the tuples again
    # costs about 2 us a polygon (0.1 ms a car park) each time.
    _vertices: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        vertices = np.asarray(self.polygon, dtype=float)
        vertices.setflags(write=False)
        object.__setattr__(self, "_vertices", vertices)

    @property
    def vertices(self) -> np.ndarray:
        """The polygon's vertices, float64 [V, 2], read-only."""
        return self._vertices

    def __reduce__(self):
        # Rebuilt through __init__, so a copy from pickle (a Ray task, a bench worker) gets its
        # array read-only again; the array itself does not travel.
        return (Obstacle, (self.kind, self.polygon))


@dataclass(frozen=True, slots=True)
class ScenarioMeta:
    """Where a generated scenario came from; empty for hand-written files."""

    parking_kind: str | None = None
    level: str | None = None
    split: str | None = None
    index: int | None = None
    seed: int | None = None
    layout: str | None = None  # the generator's layout ("aisle", "lot"); None in older files


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    vehicle: VehicleParams
    start: Pose
    goal: Pose
    bounds: Bounds
    obstacles: tuple[Obstacle, ...]
    meta: ScenarioMeta = field(default_factory=ScenarioMeta)

    @property
    def start_goal_distance_m(self) -> float:
        return math.hypot(self.goal.x_m - self.start.x_m, self.goal.y_m - self.start.y_m)

    def obstacles_of(self, kind: ObstacleKind) -> tuple[Obstacle, ...]:
        return tuple(o for o in self.obstacles if o.kind == kind)
