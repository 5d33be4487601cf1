"""The numpy feature renderer that parkzero._core.render_features replaced: the oracle the
compiled planes are tested against (test_features.py), every value bit for bit.

It shares the product's caches (scene rasters, route grids) and renders from them with numpy,
vectorised over nodes and cells: the crop's geometry in float32, the constant and route planes in
float64 cast to float32 at the end, exactly as the core computes them.
"""

from __future__ import annotations

import math

import numpy as np

from parkzero.learning.features import (
    CHANNEL_NAMES,
    OBSTACLE_KINDS,
    ROUTE_CHANNELS,
    FeatureRenderer,
    StaticRaster,
)
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.scenario import Scenario
from parkzero.vehicle import VehicleParams

_CH = {name: i for i, name in enumerate(CHANNEL_NAMES + ROUTE_CHANNELS)}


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


def reference_rasterise(
    scenario: Scenario, resolution_m: float, dilate_cells: int = 0
) -> StaticRaster:
    """features.rasterise_scenario in numpy, vectorised over all polygons: the compiled
    rasteriser's oracle."""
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


class ReferenceRenderer(FeatureRenderer):
    """FeatureRenderer with the numpy render: same config, caches and output, another code path."""

    def __init__(self, config=None) -> None:
        super().__init__(config)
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

    def render(self, batch: NodeBatch) -> np.ndarray:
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
            own = _rect_mask(gx, gy, np.zeros((1, 3)), vehicle)
            out[rows, _CH["footprint_current"]] = own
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

    def _route_layers(self, scene: Scenario, pose: np.ndarray, target: np.ndarray, out, rows):
        """route_delta and route_to_go of nodes `rows` (poses [m, 3], targets [m, 3]) of a scene."""
        scale = self.config.route_scale_m
        c, s = np.cos(pose[:, 2:3]), np.sin(pose[:, 2:3])
        gx, gy = self.cell_x_m, self.cell_y_m
        cells = np.stack(
            [pose[:, 0:1] + c * gx - s * gy, pose[:, 1:2] + s * gx + c * gy], axis=-1
        )  # [m, H * W, 2]
        keys = np.round(target[:, :2], 4)
        for key in np.unique(keys, axis=0):
            sel = np.flatnonzero(np.all(keys == key, axis=1))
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
