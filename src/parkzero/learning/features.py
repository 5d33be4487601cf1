"""Node state -> stacked grid tensor, the network's input (Section IV-B, Fig. 4 "Input").

The grid is **egocentric**: a square crop centred on the node's rear axle and rotated to its heading
(row 0 is straight ahead, column 0 is to the left). Why not a fixed, scene-aligned grid over the
bounds: scenario sizes vary (about 30 x 15 m to 40 x 30 m), so a scene grid would change shape or
resolution from scene to scene; and the actions are relative to the car (steer left/right, drive
forward/back), so in the car's frame "an obstacle ahead on the left" looks the same wherever the car
stands and whichever way it points -- the network does not have to learn that invariance from data.
The price is that the crop sees only grid_size * resolution_m around the car (32 m by default, more
than the scenes' aisles and slots), and that the target may lie off the crop: the target's relative
pose is therefore also given as four constant planes.

Channels (``CHANNEL_NAMES``):

- ``obstacle_<kind>`` x 5: occupancy of vehicle / curb / wall / pillar / generic obstacles;
- ``out_of_bounds``: cells outside the scenario bounds (leaving them is a collision);
- ``footprint_current`` / ``footprint_parent`` / ``footprint_target``: the car's rectangle at the
  node's, its parent's and the destination pose (the current one is the same image at every node of
  one vehicle -- kept because the paper lists it and it carries the vehicle's size);
- ``gear``, ``steer``, ``parent_gear``, ``parent_steer``: constant planes in [-1, 1] (gear +1/-1,
  0 at a root; steering divided by the vehicle's max steering angle);
- ``target_dx``, ``target_dy``, ``target_cos``, ``target_sin``: the target pose in the car's frame,
  the offsets divided by target_scale_m and clipped to [-1, 1];
- with ``route`` (the default): ``route_delta``, the obstacle-aware 2-D distance to the target
  (Hybrid A*'s grid heuristic, `planning.heuristics`, at route_resolution_m) at each cell less the
  node's own, over route_scale_m, clipped to [-1, 1] (1 where the target cannot be reached), and
  ``route_to_go``, the node's own distance over 2 x route_scale_m (constant). The crop sees 32 m;
  in a car park the target is often 20-45 m away round rows of cars, and which way leads there
  is what the route planes show: downhill. The grid is built once per scene and target (a few
  ms) and cached.

Obstacles are rasterised once per scenario into a scene-aligned bitmask (one bit per kind) at
static_resolution_m -- a cell is set when a polygon covers its centre or an edge crosses it -- grown
by dilate_cells, and cached by scenario name; each node's crop gathers from it by nearest lookup
(supersample^2 points per cell, OR-ed, if asked). The growth keeps a 5 cm curb from slipping between
the rotated crop's cell centres, at the price of obstacles looking up to one raster cell larger.
Out-of-bounds and footprints are exact point tests at the crop's cell centres.

Both the rasterisation and the per-node rendering run in the compiled core (parkzero._core:
rasterise_obstacles, render_features, src/parkzero/core/features.cpp), the render into a caller's
float32 buffer without the GIL: a planning search renders a node per iteration and the learner
every replay row it trains on, and the network's per-leaf cost is sized against it. This module
keeps the caches and hands the core their arrays; tests/learning/features_reference.py keeps the
numpy implementation the core's planes equal bit for bit.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from parkzero import _core
from parkzero.planning.heuristics import GridHeuristic, route_grid
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.scenario import ObstacleKind, Scenario

OBSTACLE_KINDS: tuple[ObstacleKind, ...] = tuple(ObstacleKind)

CHANNEL_NAMES: tuple[str, ...] = (
    *(f"obstacle_{k.value}" for k in OBSTACLE_KINDS),
    "out_of_bounds",
    "footprint_current",
    "footprint_parent",
    "footprint_target",
    "gear",
    "steer",
    "parent_gear",
    "parent_steer",
    "target_dx",
    "target_dy",
    "target_cos",
    "target_sin",
)
ROUTE_CHANNELS: tuple[str, ...] = ("route_delta", "route_to_go")
_CH = {name: i for i, name in enumerate(CHANNEL_NAMES + ROUTE_CHANNELS)}


@dataclass(frozen=True, slots=True)
class FeatureConfig:
    """How node states become grid tensors (``features.*``)."""

    # The shipped model's input: a coarse 32 m crop keeps a leaf's evaluation cheap.
    grid_size: int = 32  # H = W cells
    resolution_m: float = 1.0  # cell size of the crop
    static_resolution_m: float = 0.25  # cell size of the cached scene raster (<= resolution_m)
    dilate_cells: int = 1  # the cached raster is grown by this many of its cells (conservative)
    supersample: int = 1  # static layers: s x s sample points per crop cell, OR-ed
    target_scale_m: float = 20.0  # target_dx / target_dy = offset / this, clipped to [-1, 1]
    cache_size: int = 512  # scenarios whose static raster is kept
    route: bool = True  # the route planes (route_delta, route_to_go)
    route_resolution_m: float = 1.0  # node spacing of the route grid (the crop's cell by default)
    route_scale_m: float = 16.0  # half the default crop: the largest distance change inside it
    # (scene, target) route grids kept: a learner's replay window holds a few hundred episodes
    route_cache_size: int = 2048

    def __post_init__(self) -> None:
        def positive_int(name: str, minimum: int) -> None:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
                raise ValueError(f"features.{name} must be an integer >= {minimum}, got {v!r}")

        def positive_float(name: str) -> None:
            v = getattr(self, name)
            ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
            if not (ok and v > 0):
                raise ValueError(f"features.{name} must be a finite number > 0, got {v!r}")

        positive_int("grid_size", 4)
        if self.grid_size % 2:
            raise ValueError(f"features.grid_size must be even, got {self.grid_size!r}")
        positive_int("supersample", 1)
        positive_int("dilate_cells", 0)
        positive_int("cache_size", 1)
        positive_int("route_cache_size", 1)
        for name in (
            "resolution_m",
            "static_resolution_m",
            "target_scale_m",
            "route_resolution_m",
            "route_scale_m",
        ):
            positive_float(name)
        if not isinstance(self.route, bool):
            raise ValueError(f"features.route must be true or false, got {self.route!r}")
        if self.static_resolution_m > self.resolution_m:
            raise ValueError(
                f"features.static_resolution_m must be <= resolution_m ({self.resolution_m!r}), "
                f"got {self.static_resolution_m!r}"
            )

    @property
    def channel_names(self) -> tuple[str, ...]:
        return CHANNEL_NAMES + (ROUTE_CHANNELS if self.route else ())

    @property
    def num_channels(self) -> int:
        return len(self.channel_names)

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.__slots__}

    @staticmethod
    def from_dict(doc: dict) -> FeatureConfig:
        """The config a model recorded; models from before the route planes have none."""
        return FeatureConfig(**{"route": False, **doc})


# ---------------------------------------------------------------------------- static raster
@dataclass(frozen=True, slots=True)
class StaticRaster:
    """A scene's obstacles as a scene-aligned bitmask: bit k set = obstacle of OBSTACLE_KINDS[k].

    Stored with a one-cell zero border so lookups need no bounds test: cell [i, j] of the scene is
    padded_yx[i + 1, j + 1], whose lower-left corner is (x0_m + j * r, y0_m + i * r).
    """

    padded_yx: np.ndarray  # uint8 [ny + 2, nx + 2]
    x0_m: float
    y0_m: float
    resolution_m: float

    @property
    def mask_yx(self) -> np.ndarray:
        """uint8 [ny, nx] without the border."""
        return self.padded_yx[1:-1, 1:-1]


def rasterise_scenario(
    scenario: Scenario, resolution_m: float, dilate_cells: int = 0
) -> StaticRaster:
    """The scene's obstacle bitmask: a cell is set if its centre is inside a polygon (even-odd
    rule) or a polygon edge, sampled every half cell, has a point in it (so obstacles thinner
    than a cell still show), then grown by dilate_cells (parkzero._core.rasterise_obstacles).

    It runs on the evaluator's first call for a scene, inside MCTS's planning time.
    """
    b = scenario.bounds
    padded = _core.rasterise_obstacles(
        (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m),
        resolution_m,
        [o.vertices for o in scenario.obstacles],
        [1 << OBSTACLE_KINDS.index(o.kind) for o in scenario.obstacles],
        dilate_cells,
    )
    return StaticRaster(padded, b.x_min_m, b.y_min_m, resolution_m)


class FeatureRenderer:
    """Renders NodeBatches to [B, C, H, W] float32 (parkzero._core.render_features); holds the
    per-scenario static raster and per-(scene, target) route grid caches it renders from."""

    def __init__(self, config: FeatureConfig | None = None) -> None:
        self.config = config if config is not None else FeatureConfig()
        # name -> (scene, raster, the core's scene tuple); (name, x, y) -> (scene, grid, tuple)
        self._cache: OrderedDict[str, tuple[Scenario, StaticRaster, tuple]] = OrderedDict()
        self._routes: OrderedDict[tuple, tuple[Scenario, GridHeuristic, tuple]] = OrderedDict()
        self.cache_misses = 0

    @property
    def channel_names(self) -> tuple[str, ...]:
        return self.config.channel_names

    @property
    def num_channels(self) -> int:
        return self.config.num_channels

    @property
    def shape(self) -> tuple[int, int, int]:
        n = self.config.grid_size
        return (self.num_channels, n, n)

    # ------------------------------------------------------------------ cache
    def static_raster(self, scenario: Scenario) -> StaticRaster:
        """The scene's cached raster, (re)built when its name is new or names another scene."""
        return self._scene_entry(scenario)[1]

    def _scene_entry(self, scenario: Scenario) -> tuple[Scenario, StaticRaster, tuple]:
        hit = self._cache.get(scenario.name)
        if hit is not None and (hit[0] is scenario or hit[0] == scenario):
            self._cache.move_to_end(scenario.name)
            return hit
        raster = rasterise_scenario(
            scenario, self.config.static_resolution_m, self.config.dilate_cells
        )
        self.cache_misses += 1
        b, v = scenario.bounds, scenario.vehicle
        core_scene = (
            raster.padded_yx,
            raster.x0_m,
            raster.y0_m,
            raster.resolution_m,
            (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m),
            (v.wheelbase_m, v.front_overhang_m, v.rear_overhang_m, v.width_m, v.max_steer_rad),
        )
        entry = (scenario, raster, core_scene)
        self._cache[scenario.name] = entry
        while len(self._cache) > self.config.cache_size:
            self._cache.popitem(last=False)
        return entry

    def scene_tuple(self, scenario: Scenario) -> tuple:
        """The scene as the core's render takes it (render_features' `scenes` item), cached."""
        return self._scene_entry(scenario)[2]

    def route_tuple(self, scenario: Scenario, target_xy: np.ndarray) -> tuple:
        """The route grid to target_xy as the core's render takes it (a `routes` item), cached
        under the same key as the grids render_into uses."""
        return self._route_entry(scenario, np.asarray(target_xy, dtype=float))[2]

    def route_grid(self, scenario: Scenario, target_xy: np.ndarray) -> GridHeuristic:
        """The scene's obstacle-aware distance grid to target_xy, cached per scene and target."""
        return self._route_entry(scenario, target_xy)[1]

    def _route_entry(
        self, scenario: Scenario, target_xy: np.ndarray
    ) -> tuple[Scenario, GridHeuristic, tuple]:
        key = (scenario.name, round(float(target_xy[0]), 4), round(float(target_xy[1]), 4))
        hit = self._routes.get(key)
        if hit is not None and (hit[0] is scenario or hit[0] == scenario):
            self._routes.move_to_end(key)
            return hit
        # Built for the target rounded to the key's 0.1 mm, so every target under one key gets
        # the same grid; the process's shared grid, which the MCTS search's cost-to-go reads too.
        grid = route_grid(scenario, target_xy, self.config.route_resolution_m)
        entry = (scenario, grid, grid.core_grid)
        self._routes[key] = entry
        while len(self._routes) > self.config.route_cache_size:
            self._routes.popitem(last=False)
        return entry

    def _route_grids(
        self, scenes: list[Scenario], scene_index: np.ndarray, target: np.ndarray
    ) -> tuple[list[tuple], np.ndarray]:
        """The core's route grids of a batch and each node's index into them: one grid per scene
        and target, the target rounded to 0.1 mm (the cache's key)."""
        xy = target[:, :2]
        # One scene and one target is the rule (a planning search, a lockstep scene): rounding
        # and np.unique over rows would cost more than rendering a single node.
        if len(scenes) == 1 and (len(xy) == 1 or bool((xy == xy[0]).all())):
            return [self._route_entry(scenes[0], xy[0])[2]], np.zeros(len(xy), np.int64)
        rows = np.column_stack([scene_index, np.round(xy, 4)])
        unique, index = np.unique(rows, axis=0, return_inverse=True)
        grids = [self._route_entry(scenes[int(k)], key)[2] for k, *key in unique]
        return grids, index.reshape(-1)

    # ------------------------------------------------------------------ render
    def render(self, batch: NodeBatch) -> np.ndarray:
        """features_nchw [B, C, H, W] float32 of the batch's nodes."""
        out = np.empty((len(batch), *self.shape), dtype=np.float32)
        self.render_into(batch, out)
        return out

    def render_into(self, batch: NodeBatch, out: np.ndarray) -> None:
        """Writes the batch's planes into out: float32 [B, C, H, W], C-contiguous (a caller's
        buffer, reused from call to call; anything else is refused with an error naming it)."""
        cfg = self.config
        scene_index = np.asarray(batch.scene_index)
        # Only the scenes the batch's nodes use are rasterised (and counted as cache misses).
        if len(batch.scenes) == 1 and len(scene_index):
            used, local = np.zeros(1, dtype=np.intp), scene_index
        else:
            used, local = np.unique(scene_index, return_inverse=True)
        scenes = [batch.scenes[int(k)] for k in used]
        routes = route_index = None
        if cfg.route:
            target = np.asarray(batch.target_pose, dtype=float).reshape(-1, 3)
            routes, route_index = (
                self._route_grids(scenes, local, target) if scenes else ([], local)
            )
        _core.render_features(
            out,
            [self._scene_entry(scene)[2] for scene in scenes],
            local,
            batch.pose,
            batch.parent_pose,
            batch.target_pose,
            batch.gear,
            batch.steer_rad,
            batch.parent_gear,
            batch.parent_steer_rad,
            resolution_m=cfg.resolution_m,
            supersample=cfg.supersample,
            target_scale_m=cfg.target_scale_m,
            routes=routes,
            route_index=route_index,
            route_scale_m=cfg.route_scale_m,
        )


__all__ = [
    "CHANNEL_NAMES",
    "OBSTACLE_KINDS",
    "ROUTE_CHANNELS",
    "FeatureConfig",
    "FeatureRenderer",
    "StaticRaster",
    "rasterise_scenario",
]
