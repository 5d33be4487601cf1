"""Types of the compiled planning core built from src/parkzero/core/ (see bindings.cpp there;
parkzero.planning.reeds_shepp is its typed facade)."""

from collections.abc import Sequence
from typing import Any

import numpy as np

CORE_VERSION: int
GEAR_EPS_M: float

def rs_words(
    start: Any, goal: Any, radius_m: float
) -> list[tuple[str, tuple[float, ...], float]]: ...
def dubins_words(
    start: Any, goal: Any, radius_m: float
) -> list[tuple[str, tuple[float, ...], float]]: ...
def rs_shortest_length(start: Any, goal: Any, radius_m: float) -> float: ...
def rs_shortest_lengths(starts: Any, goals: Any, radius_m: float) -> np.ndarray: ...
def sample_paths(
    starts: Any, paths: Sequence[Any], max_spacing_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]: ...
def grid_blocked(
    xs: Any,
    ys: Any,
    bounds: tuple[float, float, float, float],
    polygons: Sequence[Any],
    threshold_m: float,
) -> np.ndarray: ...
def grid_distances(blocked: Any, target: int, resolution_m: float) -> np.ndarray: ...

# Collision (core/collision.hpp, core/distance_field.hpp, bound in core/bind_collision.cpp;
# parkzero.collision.world and .distance_field are the facades). Counts of a query:
# (free, outside, hit, exact tests, skipped).
class CollisionCore:
    shape_yx: tuple[int, int]
    def __init__(
        self,
        grid: Any,
        origin_x_m: float,
        origin_y_m: float,
        resolution_m: float,
        bounds: tuple[float, float, float, float],
        length_m: float,
        width_m: float,
        centre_offset_m: float,
        bounding_radius_m: float,
        circle_radius_m: float,
        circle_offsets_m: Any,
        corners: Any,
        edge_points: Any,
        tol_m: float,
        obstacles: Sequence[Any],
    ) -> None: ...
    def prefilter(
        self, poses: Any, poses_per_motion: int = 0, prefix: bool = False
    ) -> tuple[np.ndarray, tuple[int, int, int, int, int]]: ...
    def collides(self, poses: Any) -> tuple[np.ndarray, tuple[int, int, int, int, int]]: ...
    def first_hits(
        self, poses_nk3: Any, prefix: bool
    ) -> tuple[np.ndarray, tuple[int, int, int, int, int]]: ...
    def collides_exact(self, poses: Any) -> np.ndarray: ...
    def clearance_lower_bound(self, poses: Any, slack_m: float) -> np.ndarray: ...

def min_polygons_signed_distance(
    field: Any, xs: Any, ys: Any, polygons: Sequence[Any]
) -> np.ndarray: ...

# MCTS tree (core/mcts_tree.hpp, mcts_selection.hpp, mcts_backup.hpp, bound in core/bind_mcts.cpp;
# parkzero.planning.mcts.tree is the facade). The arrays are writable views at the capacity.
MCTS_ROOT: int
MCTS_NO_CHILD: int
MCTS_TRIMMED_CHILD: int
MCTS_UNEXPLORED: int
MCTS_EXPLORED: int
MCTS_TRIMMED: int

class MctsTree:
    num_actions: int
    size: int
    capacity: int
    pose: np.ndarray
    gear: np.ndarray
    steer_rad: np.ndarray
    cost: np.ndarray
    parent: np.ndarray
    action: np.ndarray
    driven: np.ndarray
    status: np.ndarray
    visits: np.ndarray
    value: np.ndarray
    connected: np.ndarray
    in_flight: np.ndarray
    children: np.ndarray
    prior: np.ndarray
    edge_visits: np.ndarray
    q: np.ndarray
    virtual_visits: np.ndarray
    def __init__(self, num_actions: int, capacity: int = 1024) -> None: ...
    def add_nodes(
        self,
        pose: Any,
        gear: Any,
        steer_rad: Any,
        cost: Any,
        parent: int,
        action: Any,
        driven: Any = 0.0,
    ) -> np.ndarray: ...
    def path_to(self, node: int) -> list[int]: ...
    def living_actions(self, node: int) -> np.ndarray: ...
    def select(self, c_puct: float, fpu_parent: bool, virtual_loss_value: float) -> int: ...
    def add_virtual_loss(self, leaf: int, count: int) -> None: ...
    def set_priors(self, leaf: int, priors: Any) -> None: ...
    def backpropagate(self, leaf: int, value: float) -> None: ...
    def trim(self, node: int) -> None: ...
    @staticmethod
    def node_batch(
        trees: Sequence[MctsTree], tree_index: Any, nodes: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...
