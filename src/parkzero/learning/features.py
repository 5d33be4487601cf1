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
Everything is vectorised over nodes and cells; the only Python loops run over scenes in a batch and
over polygon edges when a scene is first rasterised.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from parkzero.planning.heuristics import GridHeuristic, build_grid_heuristic
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.scenario import ObstacleKind, Scenario
from parkzero.vehicle import VehicleParams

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


def _edges(polygons: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every edge of every polygon: start points [E, 2], end points [E, 2], polygon index [E]."""
    a = np.concatenate(polygons)
    sizes = np.array([len(v) for v in polygons])
    first = np.cumsum(sizes) - sizes
    following = np.arange(1, len(a) + 1)
    following[first + sizes - 1] = first  # each polygon's last vertex closes onto its first
    return a, a[following], np.repeat(np.arange(len(polygons)), sizes)


def _inside_words(cx: np.ndarray, cy: np.ndarray, a, b, owner) -> np.ndarray:
    """uint64 [ny, nx]: bit p set where cell centre (cx[j], cy[i]) lies inside polygon p, for the
    edges a -> b of polygons owner (0 .. 63; the even-odd rule, any winding).

    A scanline fill, vectorised over every edge of every polygon at once: an edge of polygon p
    crossing row i at x toggles bit p of the cells whose centre lies strictly left of x, i.e. of
    the first searchsorted(cx, x) cells of the row; a suffix XOR over columns applies the toggles.
    """
    toggles = np.zeros((len(cy), len(cx) + 1), dtype=np.uint64)
    crosses = (a[:, 1:2] > cy) != (b[:, 1:2] > cy)  # [E, ny]; a horizontal edge crosses no row
    edge, row = np.nonzero(crosses)
    ax, ay, bx, by = a[edge, 0], a[edge, 1], b[edge, 0], b[edge, 1]
    x_at = ax + (cy[row] - ay) * (bx - ax) / (by - ay)
    col = np.searchsorted(cx, x_at, side="left")
    np.bitwise_xor.at(
        toggles, (row, col), np.left_shift(np.uint64(1), owner[edge].astype(np.uint64))
    )
    # Cell j is toggled by every crossing whose column index is > j.
    return np.bitwise_xor.accumulate(toggles[:, :0:-1], axis=1)[:, ::-1]


def _edge_points(a, b, owner, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points [N, 2] along the edges a -> b, <= spacing_m apart, ends included, and the polygon
    index (owner) of each [N]."""
    lengths = np.linalg.norm(b - a, axis=1)
    steps = np.maximum(2, np.ceil(lengths / spacing_m).astype(np.int64) + 1)
    rep = np.repeat(np.arange(len(a)), steps)
    # t = i / (n - 1) as np.linspace(0, 1, n) computes it, the last point exactly 1.
    first = np.cumsum(steps) - steps
    i = np.arange(len(rep)) - first[rep]
    t = i * (1.0 / (steps[rep] - 1))
    t[first + steps - 1] = 1.0
    return a[rep] + t[:, None] * (b - a)[rep], owner[rep]


def rasterise_scenario(
    scenario: Scenario, resolution_m: float, dilate_cells: int = 0
) -> StaticRaster:
    """The scene's obstacle bitmask: a cell is set if its centre is inside a polygon or a polygon
    edge passes through it (so obstacles thinner than a cell still show), then grown by
    dilate_cells.

    Vectorised over all polygons (a few dozen per scene, a few thousand cells): this runs on the
    evaluator's first call for a scene, inside MCTS's planning time.
    """
    b = scenario.bounds
    nx = max(1, math.ceil(b.width_m / resolution_m))
    ny = max(1, math.ceil(b.height_m / resolution_m))
    mask = np.zeros((ny, nx), dtype=np.uint8)
    if scenario.obstacles:
        polygons = [np.asarray(o.vertices, dtype=float) for o in scenario.obstacles]
        bits = np.array(
            [1 << OBSTACLE_KINDS.index(o.kind) for o in scenario.obstacles], dtype=np.uint8
        )
        cx = b.x_min_m + (np.arange(nx) + 0.5) * resolution_m
        cy = b.y_min_m + (np.arange(ny) + 0.5) * resolution_m
        a, e, owner = _edges(polygons)
        for lo in range(0, len(polygons), 64):
            sel = (owner >= lo) & (owner < lo + 64)
            words = _inside_words(cx, cy, a[sel], e[sel], owner[sel] - lo)
            chunk = bits[lo : lo + 64]
            for bit in np.unique(chunk):
                members = np.flatnonzero(chunk == bit).astype(np.uint64)
                of_kind = np.bitwise_or.reduce(np.left_shift(np.uint64(1), members))
                mask[(words & of_kind) != 0] |= bit
        # Edges, sampled at half a cell, mark the cells they pass through.
        pts, owner = _edge_points(a, e, owner, 0.5 * resolution_m)
        jj = np.floor((pts[:, 0] - b.x_min_m) / resolution_m).astype(np.int64)
        ii = np.floor((pts[:, 1] - b.y_min_m) / resolution_m).astype(np.int64)
        ok = (jj >= 0) & (jj < nx) & (ii >= 0) & (ii < ny)
        np.bitwise_or.at(mask, (ii[ok], jj[ok]), bits[owner[ok]])
    padded = np.pad(mask, dilate_cells + 1)
    if dilate_cells:
        # Square max filter, per bit: OR of the shifted masks.
        grown = np.zeros_like(padded)
        d, (h, w) = dilate_cells, padded.shape
        for di in range(-d, d + 1):
            for dj in range(-d, d + 1):
                grown[d + di : h - d + di, d + dj : w - d + dj] |= padded[d : h - d, d : w - d]
        padded = grown[d:-d, d:-d]
        # Lookups beyond the raster are clipped onto its border, so the border must stay empty
        # (what lies outside the bounds is the out_of_bounds layer's business).
        padded[[0, -1], :] = 0
        padded[:, [0, -1]] = 0
    return StaticRaster(padded, b.x_min_m, b.y_min_m, resolution_m)


# ---------------------------------------------------------------------------- footprints
def _rect_mask(
    gx: np.ndarray, gy: np.ndarray, rel: np.ndarray, vehicle: VehicleParams
) -> np.ndarray:
    """bool [B, P]: which ego points (gx, gy) [P] lie in the car's rectangle at ego poses rel."""
    c, s = np.cos(rel[:, 2:3]), np.sin(rel[:, 2:3])
    # Into the footprint's own frame, centred on the rectangle's middle: |u| <= L/2, |v| <= W/2.
    front = vehicle.wheelbase_m + vehicle.front_overhang_m
    mid = 0.5 * (front - vehicle.rear_overhang_m)
    u0 = (c * rel[:, 0:1] + s * rel[:, 1:2] + mid).astype(np.float32)
    v0 = (-s * rel[:, 0:1] + c * rel[:, 1:2]).astype(np.float32)
    c, s = c.astype(np.float32), s.astype(np.float32)
    u = c * gx + s * gy
    u -= u0
    inside = np.abs(u, out=u) <= np.float32(0.5 * vehicle.length_m)
    v = c * gy - s * gx
    v -= v0
    inside &= np.abs(v, out=v) <= np.float32(0.5 * vehicle.width_m)
    return inside


def to_ego(pose: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Poses other [B, 3] expressed in the frames of poses pose [B, 3] (x ahead, y left)."""
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    dx, dy = other[:, 0] - pose[:, 0], other[:, 1] - pose[:, 1]
    dyaw = np.mod(other[:, 2] - pose[:, 2] + np.pi, 2 * np.pi) - np.pi
    return np.stack([c * dx + s * dy, -s * dx + c * dy, dyaw], axis=1)


class FeatureRenderer:
    """Renders NodeBatches to [B, C, H, W] float32; holds the per-scenario static raster cache."""

    def __init__(self, config: FeatureConfig | None = None) -> None:
        self.config = config if config is not None else FeatureConfig()
        cfg = self.config
        n, r = cfg.grid_size, cfg.resolution_m
        # Cell centres in the ego frame, row-major [H * W]: row 0 ahead, column 0 on the left.
        ex = (n / 2 - np.arange(n) - 0.5) * r
        ey = (n / 2 - np.arange(n) - 0.5) * r
        gx, gy = np.meshgrid(ex, ey, indexing="ij")
        self.cell_x_m, self.cell_y_m = gx.ravel(), gy.ravel()
        # Supersample points [H * W * s * s] for the static layers.
        s = cfg.supersample
        sub = ((np.arange(s) + 0.5) / s - 0.5) * r
        ox, oy = np.meshgrid(sub, sub, indexing="ij")
        self._sub_x = (self.cell_x_m[:, None] + ox.ravel()[None, :]).ravel().astype(np.float32)
        self._sub_y = (self.cell_y_m[:, None] + oy.ravel()[None, :]).ravel().astype(np.float32)
        self._cell_x32 = self.cell_x_m.astype(np.float32)
        self._cell_y32 = self.cell_y_m.astype(np.float32)
        self._cache: OrderedDict[str, tuple[Scenario, StaticRaster]] = OrderedDict()
        self._routes: OrderedDict[tuple, tuple[Scenario, GridHeuristic]] = OrderedDict()
        self._own_footprints: dict[VehicleParams, np.ndarray] = {}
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
        hit = self._cache.get(scenario.name)
        if hit is not None and (hit[0] is scenario or hit[0] == scenario):
            self._cache.move_to_end(scenario.name)
            return hit[1]
        raster = rasterise_scenario(
            scenario, self.config.static_resolution_m, self.config.dilate_cells
        )
        self.cache_misses += 1
        self._cache[scenario.name] = (scenario, raster)
        self._cache.move_to_end(scenario.name)
        while len(self._cache) > self.config.cache_size:
            self._cache.popitem(last=False)
        return raster

    def route_grid(self, scenario: Scenario, target_xy: np.ndarray) -> GridHeuristic:
        """The scene's obstacle-aware distance grid to target_xy, cached per scene and target."""
        key = (scenario.name, round(float(target_xy[0]), 4), round(float(target_xy[1]), 4))
        hit = self._routes.get(key)
        if hit is not None and (hit[0] is scenario or hit[0] == scenario):
            self._routes.move_to_end(key)
            return hit[1]
        grid = build_grid_heuristic(scenario, target_xy, self.config.route_resolution_m)
        self._routes[key] = (scenario, grid)
        while len(self._routes) > self.config.route_cache_size:
            self._routes.popitem(last=False)
        return grid

    def _route_layers(self, scene: Scenario, pose: np.ndarray, target: np.ndarray, out, rows):
        """route_delta and route_to_go of nodes `rows` (poses [m, 3], targets [m, 3]) of a scene."""
        scale = self.config.route_scale_m
        c, s = np.cos(pose[:, 2:3]), np.sin(pose[:, 2:3])
        gx, gy = self.cell_x_m, self.cell_y_m
        cells = np.stack(
            [pose[:, 0:1] + c * gx - s * gy, pose[:, 1:2] + s * gx + c * gy], axis=-1
        )  # [m, H * W, 2]
        # In lockstep batches nodes of one scene share a target; group them by it all the same.
        keys = np.round(target[:, :2], 4)
        # One target is the rule (a planning search, a lockstep scene): np.unique over rows costs
        # more than the rest of the layer for a single node.
        one = bool(np.all(keys == keys[0]))
        for key in keys[:1] if one else np.unique(keys, axis=0):
            sel = np.arange(len(keys)) if one else np.flatnonzero(np.all(keys == key, axis=1))
            grid = self.route_grid(scene, key)
            d_node = grid.lookup(pose[sel, :2])  # [k]
            d_cell = grid.lookup(cells[sel])  # [k, H * W]
            with np.errstate(invalid="ignore"):
                delta = np.where(
                    np.isfinite(d_cell) & np.isfinite(d_node[:, None]),
                    (d_cell - d_node[:, None]) / scale,
                    1.0,
                )
            out[rows[sel], _CH["route_delta"]] = np.clip(delta, -1.0, 1.0)
            to_go = np.where(np.isfinite(d_node), d_node / (2.0 * scale), 1.0)
            out[rows[sel], _CH["route_to_go"]] = np.clip(to_go, 0.0, 1.0)[:, None]

    def _own_footprint(self, vehicle: VehicleParams) -> np.ndarray:
        """footprint_current: the car at the crop's centre, the same image at every node."""
        mask = self._own_footprints.get(vehicle)
        if mask is None:
            mask = _rect_mask(self._cell_x32, self._cell_y32, np.zeros((1, 3)), vehicle)
            self._own_footprints[vehicle] = mask
        return mask

    # ------------------------------------------------------------------ render
    def render(self, batch: NodeBatch) -> np.ndarray:
        """features_nchw [B, C, H, W] float32 of the batch's nodes."""
        cfg = self.config
        b, n, channels = len(batch), cfg.grid_size, cfg.num_channels
        out = np.zeros((b, channels, n * n), dtype=np.float32)
        if b == 0:
            return out.reshape(b, channels, n, n)
        pose = np.asarray(batch.pose, dtype=float)
        scene_index = np.asarray(batch.scene_index)
        rel_parent = to_ego(pose, np.asarray(batch.parent_pose, dtype=float))
        rel_target = to_ego(pose, np.asarray(batch.target_pose, dtype=float))
        max_steer = np.empty(b)
        for k, scene in enumerate(batch.scenes):
            rows = np.flatnonzero(scene_index == k)
            if rows.size == 0:
                continue
            vehicle = scene.vehicle
            max_steer[rows] = vehicle.max_steer_rad
            self._static_layers(scene, pose[rows], out, rows)
            gx, gy = self._cell_x32, self._cell_y32
            out[rows, _CH["footprint_current"]] = self._own_footprint(vehicle)
            out[rows, _CH["footprint_parent"]] = _rect_mask(gx, gy, rel_parent[rows], vehicle)
            out[rows, _CH["footprint_target"]] = _rect_mask(gx, gy, rel_target[rows], vehicle)
            if cfg.route:
                target = np.asarray(batch.target_pose, dtype=float)[rows]
                self._route_layers(scene, pose[rows], target, out, rows)
        scale = cfg.target_scale_m
        planes = {
            "gear": np.clip(np.asarray(batch.gear, dtype=float), -1, 1),
            "steer": np.clip(np.asarray(batch.steer_rad, dtype=float) / max_steer, -1, 1),
            "parent_gear": np.clip(np.asarray(batch.parent_gear, dtype=float), -1, 1),
            "parent_steer": np.clip(
                np.asarray(batch.parent_steer_rad, dtype=float) / max_steer, -1, 1
            ),
            "target_dx": np.clip(rel_target[:, 0] / scale, -1, 1),
            "target_dy": np.clip(rel_target[:, 1] / scale, -1, 1),
            "target_cos": np.cos(rel_target[:, 2]),
            "target_sin": np.sin(rel_target[:, 2]),
        }
        for name, value in planes.items():
            out[:, _CH[name]] = value[:, None]
        return out.reshape(b, channels, n, n)

    def _static_layers(self, scene: Scenario, pose: np.ndarray, out: np.ndarray, rows) -> None:
        """Obstacle and out-of-bounds layers of nodes `rows` (poses [m, 3]) of one scene."""
        raster = self.static_raster(scene)
        padded = raster.padded_yx
        ny, nx = padded.shape[0] - 2, padded.shape[1] - 2
        inv_r = 1.0 / raster.resolution_m
        c, s = np.cos(pose[:, 2:3]), np.sin(pose[:, 2:3])
        # Fractional raster column / row of every sample point: affine in the ego coordinates.
        col0 = ((pose[:, 0:1] - raster.x0_m) * inv_r).astype(np.float32)
        row0 = ((pose[:, 1:2] - raster.y0_m) * inv_r).astype(np.float32)
        cr, sr = (c * inv_r).astype(np.float32), (s * inv_r).astype(np.float32)
        sx, sy = self._sub_x, self._sub_y
        fx = col0 + cr * sx - sr * sy
        fy = row0 + sr * sx + cr * sy
        # +1 for the zero border of the padded mask; clipping to the border and truncating = floor
        # for every value >= -1, and everything below lands on the border anyway.
        jj = np.clip(fx + 1.0, 0.0, nx + 1.0, out=fx).astype(np.int32)
        ii = np.clip(fy + 1.0, 0.0, ny + 1.0, out=fy).astype(np.int32)
        bits = padded[ii, jj]  # [m, P * s * s]
        ss = self.config.supersample**2
        if ss > 1:
            bits = np.bitwise_or.reduce(bits.reshape(len(pose), -1, ss), axis=2)
        for k in range(len(OBSTACLE_KINDS)):
            out[rows, k] = (bits >> k) & 1
        # Out of bounds: exact test of the cell centres.
        bnd = scene.bounds
        gx, gy = self._cell_x32, self._cell_y32
        c32, s32 = c.astype(np.float32), s.astype(np.float32)
        px, py = pose[:, 0:1].astype(np.float32), pose[:, 1:2].astype(np.float32)
        cx = px + c32 * gx - s32 * gy
        inside = (cx >= bnd.x_min_m) & (cx <= bnd.x_max_m)
        cy = py + s32 * gx + c32 * gy
        inside &= (cy >= bnd.y_min_m) & (cy <= bnd.y_max_m)
        out[rows, _CH["out_of_bounds"]] = ~inside


__all__ = [
    "CHANNEL_NAMES",
    "OBSTACLE_KINDS",
    "ROUTE_CHANNELS",
    "FeatureConfig",
    "FeatureRenderer",
    "StaticRaster",
    "rasterise_scenario",
    "to_ego",
]
