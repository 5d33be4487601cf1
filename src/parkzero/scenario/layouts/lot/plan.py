"""The plan of a lot (canonical frame): aisles and rows stacked in y, cross aisles, and the
obstacles fixed before anyone parks: perimeter walls, islands and medians at the row ends, necks,
pillars."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from shapely import STRtree
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from parkzero.scenario.layouts.draft import Retry, uniform
from parkzero.scenario.layouts.levels import DIAGONAL_ANGLE_DEG, band
from parkzero.scenario.layouts.lot.levels import (
    BAY_SLACK_M,
    CROSS_AISLE_WIDTH_M,
    END_ISLAND_M,
    GARAGE_CHANCE,
    MAP_SIZE_M,
    MAX_AISLE_WIDTH_M,
    MAX_OPEN_AREA_M,
    NECK_CHANCE,
    NECK_WIDTH_M,
    PARALLEL_LANE_M,
    PERPENDICULAR_DEPTH_M,
    RIGHT_CROSS_AISLE_CHANCE,
    min_aisle_m,
)
from parkzero.scenario.layouts.lot.shapes import chamfered_box, pilaster_wall, polygons_of
from parkzero.scenario.layouts.shapes import octagon, rect
from parkzero.scenario.model import Level, ObstacleKind, ParkingKind
from parkzero.vehicle import VehicleParams

# ----------------------------------------------------------------------------------------------
# the plan of the lot: aisles, rows, cross aisles (canonical frame)


@dataclass
class Aisle:
    y0: float
    width_m: float
    x0: float = 0.0
    x1: float = 0.0

    @property
    def y1(self) -> float:
        return self.y0 + self.width_m

    @property
    def rect(self) -> Polygon:
        return box(self.x0, self.y0, self.x1, self.y1)


@dataclass
class Row:
    """A row facing one aisle: bays (perpendicular, diagonal) or a lane of parallel spaces."""

    kind: ParkingKind
    aisle: int
    out: int  # -1: the row lies below its aisle (y < aisle.y0), +1: above it
    depth_m: float
    angle_deg: float = 90.0
    lean: int = 1  # diagonal bays are entered driving along +x (1) or -x (-1)
    bay_w: float = 0.0
    edge_y: float = 0.0  # the row's aisle-side line
    x0: float = 0.0
    x1: float = 0.0
    first_x: float = 0.0  # x of bay 0's near-left corner
    n_bays: int = 0

    @property
    def back_y(self) -> float:
        return self.edge_y + self.out * self.depth_m

    @property
    def y_lo(self) -> float:
        return min(self.edge_y, self.back_y)

    @property
    def y_hi(self) -> float:
        return max(self.edge_y, self.back_y)

    @property
    def is_bays(self) -> bool:
        return self.kind != ParkingKind.PARALLEL

    @property
    def pitch_m(self) -> float:
        return self.bay_w / math.sin(math.radians(self.angle_deg))

    @property
    def shift_m(self) -> float:
        """x offset of a bay's back edge against its aisle edge (0 for perpendicular bays)."""
        t = math.radians(self.angle_deg)
        return self.lean * self.depth_m * math.cos(t) / math.sin(t)

    @property
    def axis_yaw(self) -> float:
        """Direction from the aisle into a bay, along its axis."""
        t = math.radians(self.angle_deg)
        return math.atan2(self.out * math.sin(t), self.lean * math.cos(t))

    def bay(self, k: int) -> np.ndarray:
        a, p, s = self.first_x + k * self.pitch_m, self.pitch_m, self.shift_m
        e, b = self.edge_y, self.back_y
        return np.array([(a, e), (a + p, e), (a + p + s, b), (a + s, b)], dtype=float)

    def near_mid(self, k: int) -> np.ndarray:
        return np.array([self.first_x + (k + 0.5) * self.pitch_m, self.edge_y])

    def bay_contains(self, k: int, points: np.ndarray, margin_m: float) -> bool:
        """Whether points [N, 2] lie in bay k at least margin_m inside its four sides.

        Analytic, not shapely: the test runs for every car tried in every bay. The side lines
        are slanted; a point's distance to one is its horizontal offset times sin(angle).
        """
        x, y = points[:, 0], points[:, 1]
        depth = (y - self.edge_y) * self.out  # 0 at the aisle edge, depth_m at the back
        if depth.min() < margin_m or depth.max() > self.depth_m - margin_m:
            return False
        left = self.first_x + k * self.pitch_m + self.shift_m * depth / self.depth_m
        sin_t = math.sin(math.radians(self.angle_deg))
        offset = (x - left) * sin_t
        return bool(offset.min() >= margin_m and offset.max() <= self.bay_w - margin_m)

    def band_contains(self, points: np.ndarray, stand_out_m: float, margin_m: float) -> bool:
        """Whether points [N, 2] lie within the row's x range and depth, margin_m inside, where
        the row reaches stand_out_m into its aisle."""
        x, y = points[:, 0], points[:, 1]
        depth = (y - self.edge_y) * self.out
        return bool(
            depth.min() >= margin_m - stand_out_m
            and depth.max() <= self.depth_m - margin_m
            and x.min() >= self.x0 + margin_m
            and x.max() <= self.x1 - margin_m
        )

    def bay_point(self, k: int, dist_from_edge_m: float, lateral_m: float) -> np.ndarray:
        """Point on bay k's axis dist_from_edge_m from the aisle edge, moved lateral_m across it."""
        t = math.radians(self.angle_deg)
        yaw = self.axis_yaw
        along = dist_from_edge_m / math.sin(t)
        u = np.array([math.cos(yaw), math.sin(yaw)])
        n = np.array([-u[1], u[0]])
        return self.near_mid(k) + along * u + lateral_m * n


@dataclass
class Lot:
    """The draft of one lot in the canonical frame, before extras, symmetry and rounding."""

    width_m: float
    height_m: float
    style: str
    aisles: list[Aisle]
    rows: list[Row]
    goal_row: int
    cross: list[tuple[float, float]]  # x ranges of the cross aisles
    drive_y: tuple[float, float]  # y range of the cross aisles
    open_area: Polygon | None
    dead_ends: bool
    obstacles: list[tuple[ObstacleKind, np.ndarray]] = field(default_factory=list)
    blocked: list[Polygon] = field(default_factory=list)  # necks: drivable space taken away
    neck_width_m: float | None = None
    num_islands: int = 0
    num_pillars: int = 0
    num_parked: int = 0
    goal: np.ndarray | None = None  # rear-axle pose [3]
    slot: Polygon | None = None
    approach: Polygon | None = None  # the aisle in front of the goal slot, kept clear
    slot_length_m: float | None = None
    empty_bays: list[tuple[Polygon, float]] = field(default_factory=list)  # (bay, axis yaw)
    dead_end_sites: list[Polygon] = field(default_factory=list)
    edge_sites: list[Polygon] = field(default_factory=list)

    def add(self, kind: ObstacleKind, vertices: np.ndarray) -> None:
        self.obstacles.append((kind, np.asarray(vertices, dtype=float)))

    @property
    def goal_aisle(self) -> Aisle:
        return self.aisles[self.rows[self.goal_row].aisle]


_ROW_KIND_WEIGHTS = (
    (ParkingKind.PERPENDICULAR, ParkingKind.DIAGONAL, ParkingKind.PARALLEL),
    (0.5, 0.25, 0.25),
)


def _row_kind(rng: np.random.Generator, goal_kind: ParkingKind, opposite_goal: bool) -> ParkingKind:
    """A row's kind; the goal aisle's other row is of a kind that needs no wider aisle."""
    if opposite_goal and goal_kind == ParkingKind.PARALLEL:
        return ParkingKind.PARALLEL
    if opposite_goal and goal_kind == ParkingKind.DIAGONAL:
        return ParkingKind.DIAGONAL if rng.random() < 0.7 else ParkingKind.PARALLEL
    kinds, p = _ROW_KIND_WEIGHTS
    return kinds[int(rng.choice(len(kinds), p=p))]


def _row_depth_m(rng: np.random.Generator, row: Row, v: VehicleParams) -> float:
    if row.kind == ParkingKind.PARALLEL:
        return uniform(rng, PARALLEL_LANE_M)
    if row.kind == ParkingKind.PERPENDICULAR:
        return uniform(rng, PERPENDICULAR_DEPTH_M)
    t = math.radians(row.angle_deg)
    return v.length_m * math.sin(t) + v.width_m * math.cos(t) + float(rng.uniform(0.35, 0.8))


def plan(rng: np.random.Generator, kind: ParkingKind, level: Level, v: VehicleParams) -> Lot:
    """1) the lot's plan: aisles and rows stacked in y, cross aisles and row ends in x."""
    style = "garage" if rng.random() < GARAGE_CHANCE else "surface"
    n_aisles = int(rng.choice([1, 2, 3], p=[0.2, 0.5, 0.3]))
    # Every aisle has a row or an open area on both sides, never the perimeter: the cross aisles
    # run on past the outermost aisles, so every corner is a T, not an L (a car leaving a narrow
    # aisle at an L-corner has to hit one exact sweep, which today's planners rarely find).
    top = str(rng.choice(["row", "open"], p=[0.8, 0.2]))
    # 1.1) rows as (aisle, side), bottom to top
    sides: list[tuple[int, int]] = [(0, -1)]
    for i in range(n_aisles - 1):
        sides += [(i, +1), (i + 1, -1)]
    if top == "row":
        sides.append((n_aisles - 1, +1))
    goal_row = int(rng.integers(len(sides)))
    goal_aisle = sides[goal_row][0]
    angles = [uniform(rng, DIAGONAL_ANGLE_DEG) for _ in range(n_aisles)]
    leans = [1 if rng.random() < 0.5 else -1 for _ in range(n_aisles)]
    bay_lo, bay_hi = BAY_SLACK_M[level]
    bay_band = (v.width_m + bay_lo, v.width_m + bay_hi)
    rows: list[Row] = []
    for j, (a, out) in enumerate(sides):
        row_kind = kind if j == goal_row else _row_kind(rng, kind, a == goal_aisle)
        row = Row(row_kind, a, out, 0.0, angle_deg=90.0, lean=leans[a])
        if row_kind == ParkingKind.DIAGONAL:
            row.angle_deg = angles[a]
        row.depth_m = _row_depth_m(rng, row, v)
        if row.is_bays:
            row.bay_w = uniform(rng, bay_band)
        rows.append(row)
    # 1.2) aisle widths: the level's third of [A_min, 6.5], A_min of the most demanding row
    widths = []
    for a in range(n_aisles):
        facing = [r for r in rows if r.aisle == a]
        a_min = max((min_aisle_m(r.kind, r.angle_deg) for r in facing), default=3.5)
        widths.append(uniform(rng, band(a_min, MAX_AISLE_WIDTH_M, level)))
    # 1.3) stack in y: perimeter, bottom row, aisle, (row, spine, row, aisle)*, top row / open
    wall_t = float(rng.uniform(0.2, 0.3))
    y = wall_t
    aisles: list[Aisle] = []
    row_iter = iter(rows)
    spines: list[tuple[float, float, str]] = []  # (y0, y1, kind) between back-to-back rows
    r = next(row_iter)
    r.edge_y = y + r.depth_m
    y += r.depth_m
    for a in range(n_aisles):
        aisles.append(Aisle(y, widths[a]))
        y += widths[a]
        if a == n_aisles - 1:
            break
        lower, upper = next(row_iter), next(row_iter)
        lower.edge_y = y
        y += lower.depth_m
        spine = _spine_kind(rng, style)
        if spine == "none" and ParkingKind.PARALLEL in (lower.kind, upper.kind):
            spine = "kerb"  # parallel spaces run along a kerb
        t = _spine_thickness_m(rng, spine)
        spines.append((y, y + t, spine))
        y += t
        upper.edge_y = y + upper.depth_m
        y += upper.depth_m
    back_kerb: tuple[float, float] | None = None
    if top == "row":
        r = next(row_iter)
        r.edge_y = y
        y += r.depth_m
    open_y0: float | None = None
    if top == "open":
        open_y0 = y
        y += float(rng.uniform(7.0, 12.0))
    if y + wall_t < MAP_SIZE_M[0]:
        # too small a lot: an open paved area on top makes up the rest
        if open_y0 is None:
            if top == "row":  # a kerb closes the top row off from it
                back_kerb = (y, y + 0.2)
                y += 0.2
            open_y0 = y
        y = max(MAP_SIZE_M[0] - wall_t + float(rng.uniform(0.0, 3.0)), open_y0 + 4.0)
    if open_y0 is not None and y - open_y0 > MAX_OPEN_AREA_M:
        raise Retry("too few rows for the map: the open area would be most of it")
    # On the file's 1e-4 m grid, so that mirroring keeps grid points on the grid.
    height = round(y + wall_t, 4)
    if height > MAP_SIZE_M[1]:
        raise Retry("lot too tall")
    # 1.4) x: perimeter (+ pilasters), cross aisle, end island, rows, [end island, cross aisle]
    pilaster_m = float(rng.uniform(0.25, 0.4)) if style == "garage" and rng.random() < 0.6 else 0.0
    cross_l = uniform(rng, CROSS_AISLE_WIDTH_M[level])
    right = bool(rng.random() < RIGHT_CROSS_AISLE_CHANCE)
    cross_r = uniform(rng, CROSS_AISLE_WIDTH_M[level]) if right else 0.0
    island_l = uniform(rng, END_ISLAND_M)
    island_r = uniform(rng, END_ISLAND_M) if right else 0.0
    gap_r = 0.0 if right else float(rng.uniform(0.0, 0.6))
    xr0 = wall_t + pilaster_m + cross_l + island_l
    fixed_right = (island_r + cross_r + pilaster_m + wall_t) if right else (gap_r + wall_t)
    longest_pitch = max([r.pitch_m + abs(r.shift_m) for r in rows if r.is_bays], default=0.0)
    # room for the goal between two neighbours: five bays, or a slot and two long cars
    min_rows_m = max(18.0 if kind == ParkingKind.PARALLEL else 14.0, 5 * longest_pitch)
    width = round(max(float(rng.uniform(26.0, 58.0)), xr0 + min_rows_m + fixed_right), 4)
    if width > MAP_SIZE_M[1]:
        raise Retry("lot too wide")
    xr1 = width - fixed_right
    cross = [(wall_t + pilaster_m, wall_t + pilaster_m + cross_l)]
    if right:
        cross.append((width - wall_t - pilaster_m - cross_r, width - wall_t - pilaster_m))
    aisle_x1 = cross[1][0] if right else width - wall_t
    for aisle in aisles:
        aisle.x0, aisle.x1 = cross[0][1], aisle_x1
    for r in rows:
        r.x0, r.x1 = xr0, xr1
        if r.is_bays:
            room = xr1 - xr0 - abs(r.shift_m)
            r.n_bays = int(room // r.pitch_m)
            leftover = room - r.n_bays * r.pitch_m
            r.first_x = xr0 + max(0.0, -r.shift_m) + float(rng.uniform(0.0, 1.0)) * leftover
    open_area = None
    if open_y0 is not None:
        open_area = box(wall_t + pilaster_m, open_y0, width - wall_t, height - wall_t)
    lot = Lot(
        width_m=width,
        height_m=height,
        style=style,
        aisles=aisles,
        rows=rows,
        goal_row=goal_row,
        cross=cross,
        drive_y=(wall_t, height - wall_t),
        open_area=open_area,
        dead_ends=not right,
    )
    _add_perimeter(lot, rng, wall_t, pilaster_m)
    _add_row_ends(lot, rng, spines, back_kerb, island_l, island_r)
    _add_neck(lot, rng, level, spines)
    return lot


def _spine_kind(rng: np.random.Generator, style: str) -> str:
    if style == "garage":
        return str(rng.choice(["none", "wall", "kerb"], p=[0.4, 0.4, 0.2]))
    return str(rng.choice(["none", "kerb", "median"], p=[0.2, 0.4, 0.4]))


def _spine_thickness_m(rng: np.random.Generator, spine: str) -> float:
    return {
        "none": 0.0,
        "kerb": float(rng.uniform(0.15, 0.3)),
        "wall": float(rng.uniform(0.2, 0.3)),
        "median": float(rng.uniform(1.0, 2.5)),
    }[spine]


# ----------------------------------------------------------------------------------------------
# fixed obstacles: perimeter, row ends and medians, necks, pillars, tree islands


def _add_perimeter(lot: Lot, rng: np.random.Generator, wall_t: float, pilaster_m: float) -> None:
    """Walls (garage) or kerbs (surface lot) inside the bounds; pilasters beside cross aisles."""
    kind = ObstacleKind.WALL if lot.style == "garage" else ObstacleKind.CURB
    w, h = lot.width_m, lot.height_m
    lot.add(kind, rect(w / 2, wall_t / 2, w, wall_t, 0.0))
    lot.add(kind, rect(w / 2, h - wall_t / 2, w, wall_t, 0.0))
    for side in (0, 1):
        beside_cross = side == 0 or not lot.dead_ends
        if pilaster_m > 0 and beside_cross:
            spacing = float(rng.uniform(5.0, 8.0))
            first = wall_t + float(rng.uniform(1.0, spacing))
            centres = list(np.arange(first, h - wall_t - 0.5, spacing))
            width_p = float(rng.uniform(0.4, 0.6))
            comb = pilaster_wall(wall_t, h - wall_t, 0.0, wall_t, centres, width_p, pilaster_m)
            # the comb is drawn along u with its face towards +v: (x, y) = (v, u) on the left
            verts = comb[:, ::-1].copy()
            if side == 1:
                verts[:, 0] = w - verts[:, 0]
            lot.add(kind, verts)
        else:
            x = wall_t / 2 if side == 0 else w - wall_t / 2
            lot.add(kind, rect(x, h / 2, wall_t, h - 2 * wall_t, 0.0))


def _row_end_pieces(row: Row) -> tuple[list[Polygon], list[Polygon]]:
    """The parts of the row outside its bays at its left and right ends (diagonal rows' triangles,
    the bit left over past the last bay)."""
    if not row.is_bays or row.n_bays == 0:
        return [], []
    e, b, s = row.edge_y, row.back_y, row.shift_m
    a0 = row.first_x
    a1 = row.first_x + row.n_bays * row.pitch_m
    left = Polygon([(row.x0, e), (a0, e), (a0 + s, b), (row.x0, b)])
    right = Polygon([(a1, e), (row.x1, e), (row.x1, b), (a1 + s, b)])

    def kept(piece: Polygon) -> list[Polygon]:
        return [piece] if piece.is_valid and piece.area > 0.02 else []

    return kept(left), kept(right)


def _add_row_ends(
    lot: Lot,
    rng: np.random.Generator,
    spines: list[tuple[float, float, str]],
    back_kerb: tuple[float, float] | None,
    island_l: float,
    island_r: float,
) -> None:
    """Islands at both ends of every band of rows, merged with the band's kerbs and medians."""
    kind_wall = ObstacleKind.WALL
    bands: list[tuple[list[Row], tuple[float, float, str] | None]] = []
    rows = list(lot.rows)
    # group the rows into bands: a row alone against the perimeter, or two back to back
    i, s = 0, 0
    while i < len(rows):
        r = rows[i]
        if r.out == 1 and i + 1 < len(rows) and rows[i + 1].out == -1:
            bands.append(([r, rows[i + 1]], spines[s]))
            s += 1
            i += 2
        else:
            bands.append(([r], None))
            i += 1
    x_l = lot.cross[0][1]
    x_r = lot.cross[1][0] if len(lot.cross) > 1 else None
    for band_rows, spine in bands:
        y0 = min(r.y_lo for r in band_rows)
        y1 = max(r.y_hi for r in band_rows)
        if spine is not None:
            y0, y1 = min(y0, spine[0]), max(y1, spine[1])
        aisle_below = any(r.out == 1 for r in band_rows)
        aisle_above = any(r.out == -1 for r in band_rows)
        lefts: list[Polygon] = []
        rights: list[Polygon] = []
        for r in band_rows:
            lp, rp = _row_end_pieces(r)
            lefts += lp
            rights += rp
        middle: list[Polygon] = []
        xr0, xr1 = band_rows[0].x0, band_rows[0].x1
        if spine is not None and spine[1] - spine[0] > 0:
            piece = box(xr0, spine[0], xr1, spine[1])
            if spine[2] == "wall":
                lot.add(kind_wall, np.asarray(piece.exterior.coords)[:-1])
            else:
                middle.append(piece)
        if back_kerb is not None and band_rows[-1] is lot.rows[-1] and band_rows[-1].out == 1:
            y1 = max(y1, back_kerb[1])
            middle.append(box(xr0, back_kerb[0], xr1, back_kerb[1]))
        # 2.1) the islands' noses towards the aisles are chamfered or rounded: the turning corner
        rounded = bool(rng.random() < 0.7)
        cut_b = float(rng.uniform(1.0, 2.5)) if aisle_below else 0.0
        cut_t = float(rng.uniform(1.0, 2.5)) if aisle_above else 0.0
        left = Polygon(
            chamfered_box(x_l, y0, x_l + island_l, y1, (cut_b, 0.2 * cut_b, 0.2 * cut_t, cut_t),
                          rounded=rounded)
        )  # fmt: skip
        if lot.style == "surface" and y1 - y0 > 4.0 and rng.random() < 0.3:
            # a footpath notched into the island's face: concave
            mid = float(rng.uniform(y0 + 1.5, y1 - 1.5))
            half = float(rng.uniform(0.4, 0.75))
            depth = min(0.5, 0.35 * island_l)
            left = left.difference(box(x_l - 0.1, mid - half, x_l + depth, mid + half))
        pieces_l: list[Polygon] = [left, *lefts]
        pieces_r: list[Polygon] = list(rights)
        if x_r is not None:
            right_island = Polygon(
                chamfered_box(x_r - island_r, y0, x_r, y1, (0.2 * cut_b, cut_b, cut_t, 0.2 * cut_t),
                              rounded=rounded)
            )  # fmt: skip
            pieces_r.append(right_island)
        # a median touches both ends' islands: one polygon for the whole band
        groups = [pieces_l + pieces_r + middle] if middle else [pieces_l, pieces_r]
        for g in groups:
            for verts in polygons_of(unary_union(g)):
                lot.add(ObstacleKind.CURB, verts)
                lot.num_islands += 1


def _add_neck(
    lot: Lot, rng: np.random.Generator, level: Level, spines: list[tuple[float, float, str]]
) -> None:
    """A cross aisle narrowed between two junctions: a wall or kerb on its outer side."""
    if not spines or rng.random() >= NECK_CHANCE[level]:
        return
    i = int(rng.integers(len(spines)))
    y_lo = lot.aisles[i].y1
    y_hi = lot.aisles[i + 1].y0
    # Full width within this of a junction: a car comes out of its turn before the neck begins.
    margin = float(rng.uniform(4.0, 4.5))
    if y_hi - y_lo - 2 * margin < 1.0:
        return
    side = int(rng.integers(len(lot.cross)))
    cx0, cx1 = lot.cross[side]
    neck = uniform(rng, NECK_WIDTH_M[level])
    depth = (cx1 - cx0) - neck
    if depth <= 0.3:
        return
    x0, x1 = (cx0, cx0 + depth) if side == 0 else (cx1 - depth, cx1)
    y0, y1 = y_lo + margin, y_hi - margin
    cut = min(0.6, depth / 2)
    # the ends towards the junctions are chamfered on the aisle side
    cuts = (0.0, cut, cut, 0.0) if side == 0 else (cut, 0.0, 0.0, cut)
    kind = ObstacleKind.WALL if lot.style == "garage" else ObstacleKind.CURB
    verts = chamfered_box(x0, y0, x1, y1, cuts)
    lot.add(kind, verts)
    lot.blocked.append(Polygon(verts))
    lot.neck_width_m = neck


def add_pillars(lot: Lot, rng: np.random.Generator, goal_k: int) -> list[list[Polygon]]:
    """Garage pillars on the bay lines near the back of the rows; none beside the goal bay.

    Returns per row the polygons cars of that row must avoid (pillars, tree islands).
    """
    blockers: list[list[Polygon]] = [[] for _ in lot.rows]
    if lot.style != "garage":
        return blockers
    fixed = [Polygon(p) for _, p in lot.obstacles]
    tree = STRtree(fixed)
    for j, row in enumerate(lot.rows):
        if not row.is_bays or row.n_bays < 3:
            continue
        every = int(rng.integers(2, 4))
        phase = int(rng.integers(every))
        size = float(rng.uniform(0.4, 0.6))
        octagonal = bool(rng.random() < 0.3)
        frac = float(rng.uniform(0.82, 0.9))
        for line in range(row.n_bays + 1):
            if (line - phase) % every:
                continue
            if j == lot.goal_row and line in (goal_k, goal_k + 1):
                continue
            x = row.first_x + line * row.pitch_m + frac * row.shift_m
            y = row.edge_y + row.out * frac * row.depth_m
            verts = octagon(x, y, size / 2, 0.0) if octagonal else rect(x, y, size, size, 0.0)
            shape = Polygon(verts)
            if tree.query(shape.buffer(0.05), predicate="intersects").size:
                continue
            lot.add(ObstacleKind.PILLAR, verts)
            lot.num_pillars += 1
            blockers[j].append(shape)
    return blockers
