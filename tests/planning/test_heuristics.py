"""The compiled grid heuristic (parkzero._core grid_blocked / grid_distances) against the build it
replaced (grid_heuristic_reference.py: the full distance field and scipy's Dijkstra)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from grid_heuristic_reference import reference_blocked, reference_distances

from field_reference import build_distance_field  # tests/field_reference.py
from parkzero import _core
from parkzero.collision.distance_field import grid_nodes
from parkzero.planning.heuristics import build_grid_heuristic, rear_axle_clearance_m
from parkzero.scenario.generator import generate
from parkzero.scenario.model import Bounds

KINDS = ("parallel", "perpendicular", "diagonal")
LEVELS = ("normal", "complex", "extreme")


def _scenes(layout: str, per_level: int):
    return [
        generate(KINDS[i % 3], level, "val", i // 3, layout=layout)
        for level in LEVELS
        for i in range(per_level)
    ]


def _bounds_tuple(b: Bounds) -> tuple[float, float, float, float]:
    return (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m)


def _blocked(bounds: Bounds, polygons, resolution_m: float, threshold_m: float) -> np.ndarray:
    xs, ys = grid_nodes(bounds, resolution_m)
    return _core.grid_blocked(xs, ys, _bounds_tuple(bounds), polygons, threshold_m)


def _field_blocked(bounds: Bounds, polygons, resolution_m: float, threshold_m: float):
    return build_distance_field(bounds, polygons, resolution_m) < threshold_m


@pytest.mark.parametrize("layout", ["aisle", "lot"])
@pytest.mark.parametrize("resolution_m", [1.0, 0.2])
def test_grid_heuristic_equals_the_field_and_scipy_build(layout, resolution_m):
    for scene in _scenes(layout, 3):
        target_xy = scene.start.as_array()[:2]
        grid = build_grid_heuristic(scene, target_xy, resolution_m)
        threshold_m = rear_axle_clearance_m(scene.vehicle) - resolution_m / math.sqrt(2.0)
        blocked = reference_blocked(scene, resolution_m, threshold_m)
        target = int(grid.node_index(target_xy))
        blocked.ravel()[target] = False
        # The mask is bit-identical to the field's, obstacles and walls both present.
        assert np.array_equal(grid.blocked_yx, blocked), scene.name
        assert blocked.any() and not blocked.all()
        expected = reference_distances(blocked, target, resolution_m)
        # Both Dijkstras settle each node at min over its neighbours of (their distance + edge),
        # the same float sums: equal, not only close.
        np.testing.assert_array_equal(grid.distance_yx_m, expected, err_msg=scene.name)
        assert grid.distance_yx_m.ravel()[target] == 0.0
        assert not grid.distance_yx_m.flags.writeable and not grid.blocked_yx.flags.writeable


BOX = Bounds(-5.0, 5.0, -4.0, 4.0)
HAND_MADE = {
    # An L and a U: reflex vertices, rows crossing the polygon twice.
    "concave": [
        np.array([[-3.0, -2.0], [1.0, -2.0], [1.0, -1.0], [-2.0, -1.0], [-2.0, 2.0], [-3.0, 2.0]]),
        np.array(
            [
                [1.5, 0.0],
                [4.0, 0.0],
                [4.0, 3.0],
                [3.3, 3.0],
                [3.3, 0.7],
                [2.2, 0.7],
                [2.2, 3.0],
                [1.5, 3.0],
            ]
        ),
    ],  # fmt: skip
    # Across and along the bounds: windows clipped at the grid's edge.
    "touching the bounds": [
        np.array([[-6.0, -5.0], [-4.0, -5.0], [-4.0, -3.0], [-6.0, -3.0]]),
        np.array([[3.0, 4.0], [5.0, 4.0], [5.0, 2.5]]),
    ],
    # Smaller than a node spacing, between nodes; a point; a repeated vertex.
    "tiny": [
        np.array([[0.31, 0.27], [0.33, 0.27], [0.32, 0.29]]),
        np.array([[-1.13, 1.41]]),
        np.array([[2.0, -2.0], [2.0, -2.0], [2.4, -2.0], [2.4, -1.6]]),
    ],
    # Clockwise and rotated, vertices off the grid.
    "rotated": [np.array([[0.1, 0.1], [-0.7, 1.3], [-2.1, 0.4], [-1.3, -0.8]])],
}


@pytest.mark.parametrize("case", list(HAND_MADE))
@pytest.mark.parametrize("resolution_m", [0.5, 0.2, 0.13])
@pytest.mark.parametrize("threshold_m", [-0.3, 0.0, 0.21, 0.76, 2.5])
def test_blocked_mask_on_hand_made_polygons(case, resolution_m, threshold_m):
    polygons = HAND_MADE[case]
    got = _blocked(BOX, polygons, resolution_m, threshold_m)
    want = _field_blocked(BOX, polygons, resolution_m, threshold_m)
    assert got.dtype == np.bool_ and got.shape == want.shape
    assert np.array_equal(got, want), (case, int((got != want).sum()))
    # The polygons block something beyond the walls (else the case tests nothing).
    walls_only = _field_blocked(BOX, [], resolution_m, threshold_m)
    assert (want & ~walls_only).any() or case == "tiny" and threshold_m <= 0.0


def test_blocked_mask_on_nodes_exactly_at_the_threshold():
    # Nodes on a 0.25 m lattice exactly 0.5 m from a square's edges: not below, so free.
    square = [np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])]
    got = _blocked(BOX, square, 0.25, 0.5)
    assert np.array_equal(got, _field_blocked(BOX, square, 0.25, 0.5))
    xs, ys = grid_nodes(BOX, 0.25)
    ix, iy = int(np.searchsorted(xs, 1.5)), int(np.searchsorted(ys, 0.0))
    assert xs[ix] == 1.5 and not got[iy, ix] and got[iy, ix - 1]


def test_distances_equal_scipy_on_random_masks(rng):
    for density in (0.0, 0.2, 0.45):
        blocked = rng.random((37, 53)) < density
        target = int(rng.integers(blocked.size))
        blocked.ravel()[target] = False
        got = _core.grid_distances(blocked, target, 0.3)
        expected = reference_distances(blocked, target, 0.3)
        np.testing.assert_array_equal(got, expected)
        assert np.isinf(got[blocked]).all()
    # An open grid: the octile distance, exactly as the sums go (axis steps then diagonals).
    open_grid = _core.grid_distances(np.zeros((4, 6), dtype=bool), 0, 1.0)
    assert open_grid[0, 5] == 5.0 and open_grid[3, 3] == pytest.approx(3 * math.sqrt(2.0))
    assert open_grid[3, 5] == pytest.approx(2.0 + 3 * math.sqrt(2.0))


def test_distances_stop_at_walls_of_blocked_nodes():
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[:, 2] = True  # a full column: no diagonal slips through
    dist = _core.grid_distances(blocked, 0, 1.0)
    assert np.isfinite(dist[:, :2]).all() and np.isinf(dist[:, 2:]).all()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: _core.grid_distances(np.zeros((3, 3), bool), 9, 1.0), "target must be"),
        (lambda: _core.grid_distances(np.ones((3, 3), bool), 4, 1.0), "target node 4 is blocked"),
        (lambda: _core.grid_distances(np.zeros((3, 3), bool), 0, 0.0), "resolution_m must be"),
        (lambda: _core.grid_distances(np.zeros(3, bool), 0, 1.0), "blocked must be"),
        (lambda: _core.grid_blocked([0.0, 1.0], [0.0], (0, 1, 0, 1), [], np.nan), "threshold_m"),
        (lambda: _core.grid_blocked([1.0, 0.0], [0.0], (0, 1, 0, 1), [], 0.1), "xs must be"),
        (lambda: _core.grid_blocked([0.0], [], (0, 1, 0, 1), [], 0.1), "ys must be"),
        (lambda: _core.grid_blocked([0.0], [0.0], (1, 0, 0, 1), [], 0.1), "bounds must be"),
        (
            lambda: _core.grid_blocked([0.0], [0.0], (0, 1, 0, 1), [np.zeros((3, 3))], 0.1),
            r"polygons\[0\] must be",
        ),
    ],
)
def test_bad_input_is_refused_by_name(call, message):
    with pytest.raises(ValueError, match=message):
        call()
