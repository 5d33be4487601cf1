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

# Features (core/features.hpp, bound in core/bind_features.cpp; parkzero.learning.features is the
# facade).
FEATURE_CHANNELS: tuple[str, ...]

def render_features(
    out: np.ndarray,
    scenes: Sequence[
        tuple[
            np.ndarray,
            float,
            float,
            float,
            tuple[float, float, float, float],
            tuple[float, float, float, float, float],
        ]
    ],
    scene_index: Any,
    pose: Any,
    parent_pose: Any,
    target_pose: Any,
    gear: Any,
    steer_rad: Any,
    parent_gear: Any,
    parent_steer_rad: Any,
    *,
    resolution_m: float,
    supersample: int,
    target_scale_m: float,
    routes: Sequence[tuple[np.ndarray, float, float, float]] | None = None,
    route_index: Any = None,
    route_scale_m: float = 1.0,
) -> None: ...
def rasterise_obstacles(
    bounds: tuple[float, float, float, float],
    resolution_m: float,
    polygons: Sequence[Any],
    bits: Sequence[int],
    dilate_cells: int,
) -> np.ndarray: ...

# Planning (core/expansion.hpp, core/analytic_expansion.hpp, core/hybrid_astar.hpp, bound in
# core/bind_planning.cpp; parkzero.planning.motions, .connection and .hybrid_astar are the
# facades). Counts as CollisionCore's.
HYBRID_ASTAR_PHASES: tuple[str, ...]  # the phases hybrid_astar_search times, in order

def sample_path_every(start: Any, path: Any, max_spacing_m: float, stride: int) -> np.ndarray: ...
def expand_motions(
    world: CollisionCore,
    start: Any,
    samples: Any,
    curvature_per_m: Any,
    distance_m: Any,
    shortens: bool,
    cut_levels: int,
    step_m: float,
    min_step_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[int, int, int, int, int]]: ...

class GoalConnectorCore:
    def __init__(
        self,
        forward: bool,
        dubins: bool,
        radius_m: float,
        max_steer_rad: float,
        drive_gear: Any,
        steer_rad: Any,
        weights: tuple[float, float, float, float, float, float],
        max_words: int,
        spacing_m: float,
        max_length_m: float,
        slack_m: float,
    ) -> None: ...
    def connect(
        self, world: CollisionCore, pose: Any, node_action: int, target: Any, budget: float
    ) -> tuple[np.ndarray | None, float, tuple[int, int, int, int, int]]: ...
    def base_cost(self, word: tuple[str, tuple[float, ...], float], node_action: int) -> float: ...

def hybrid_astar_search(
    world: CollisionCore,
    connector: GoalConnectorCore,
    local_samples: Any,
    curvature_per_m: Any,
    distance_m: Any,
    search_gear: Any,
    base_cost: Any,
    length_m: Any,
    per_m: Any,
    cut: tuple[bool, int, float, float],
    cells: tuple[float, int, int, bool],
    grid: tuple[Any, float, float, float, float],
    forward: bool,
    h_scale: float,
    heuristic_batch: int,
    analytic_every: int,
    analytic_near_goal_m: float,
    stop_at_first_connection: bool,
    max_expansions: int,
    time_limit_s: float,
    root: Any,
    g0: float,
    h0: float,
    root_key: int,
    target: Any,
) -> dict[str, Any]: ...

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

class MctsExpander:
    def __init__(
        self,
        curvature_per_m: Any,
        distance_m: Any,
        steer_rad: Any,
        gear: Any,
        drive_sign: float,
        spacing_m: float,
        cut: tuple[bool, int, float, float],
        cells: tuple[float, int, int],
        weights: tuple[float, float, float, float, float, float],
        steer_change_eps_rad: float,
        clearance_slack_m: float,
        root_pose: tuple[float, float, float],
    ) -> None: ...
    def expand(
        self, tree: MctsTree, world: CollisionCore, leaf: int
    ) -> tuple[bool, tuple[int, int, int, int, int]]: ...

# (weight float32 [out, in, k, k], bias [out], stride, padding); a block's skip conv or None.
_Conv = tuple[np.ndarray, np.ndarray, int, int]
_Linear = tuple[np.ndarray, np.ndarray]  # (weight float32 [out, in], bias [out])

class PolicyValueNetwork:
    in_channels: int
    num_actions: int
    def __init__(
        self,
        in_channels: int,
        stem: _Conv,
        blocks: Sequence[tuple[_Conv, _Conv, _Conv | None]],
        pool_size: int,
        feature: _Linear,
        policy_hidden: _Linear,
        policy_out: _Linear,
        value_hidden: _Linear,
        value_out: _Linear,
    ) -> None: ...
    def forward(
        self,
        features: np.ndarray,
        priors: np.ndarray | None = None,
        values: np.ndarray | None = None,
        logits: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]: ...

# MCTS search loop (core/mcts_search.hpp, bound in core/bind_mcts_search.cpp; parkzero.planning.
# mcts.search.Search is the facade): one search's tree, expander, goal shots, candidates and stop
# rules, advanced by collect / finish around one batched evaluation.
class LeafEvaluator:
    num_actions: int
    @staticmethod
    def uniform(num_actions: int, value: float) -> LeafEvaluator: ...
    @staticmethod
    def network(
        network: PolicyValueNetwork,
        scene: tuple,
        route: tuple[np.ndarray, float, float, float] | None,
        grid_size: int,
        resolution_m: float,
        supersample: int,
        target_scale_m: float,
        route_scale_m: float,
        target: tuple[float, float, float],
    ) -> LeafEvaluator: ...

class MctsSearch:
    tree: MctsTree
    best: int  # index into candidates(); -1 while none
    improvements: list[tuple[float, float, int]]
    expansions: int
    simulations: int
    pruned: int  # selected leaves trimmed as dominated (prune_dominated), not iterations
    best_tree_cost: float  # the cheapest found path's own cost, before its shortcut; inf: none
    stop_reason: str
    def __init__(
        self,
        *,
        expander: MctsExpander,
        connector: GoalConnectorCore,
        root_pose: tuple[float, float, float],
        target: tuple[float, float, float],
        planning: bool,
        c_puct: float,
        fpu_parent: bool,
        virtual_loss_value: float,
        leaf_batch: int,
        connect_children: int,
        num_paths: int,
        target_cost: float | None,
        max_expansions: int,
        time_limit_s: float,
        value_weight: float,
        cost_scale: float,
        forward: bool,
        wheelbase_m: float,
        weights: tuple[float, float, float, float, float, float],
        steer_change_eps_rad: float,
        cost_to_go_weight: float = 0.0,
        route: tuple[np.ndarray, float, float, float] | None = None,
        shortcut_tries: int = 0,
        shortcut_anchor_every: int = 20,
        shortcut_radius_scales: list[float] = ...,
        prune_dominated: bool = False,
        setup_s: float = 0.0,  # the caller's set-up before it: counted in every time and the limit
    ) -> None: ...
    def collect(
        self, world: CollisionCore
    ) -> tuple[np.ndarray, tuple[int, int, int, int, int]]: ...
    def run(
        self, world: CollisionCore, evaluator: LeafEvaluator
    ) -> tuple[int, int, int, int, int]: ...
    def finish(
        self, world: CollisionCore, leaves: Any, priors: Any, values: Any
    ) -> tuple[int, int, int, int, int]: ...
    def done(self) -> bool: ...
    def candidates(self, start: int = 0) -> list[tuple[int, float, float, np.ndarray]]: ...
    def elapsed_s(self) -> float: ...
    def tree_poses_to(self, node: int) -> np.ndarray: ...

# C_path of a path [K, 4] (core/path_cost.hpp): (efficiency, comfort, safety, length_m,
# reverse_length_m, gear_changes, steer_change_rad), as planning.paths.cost_of reports it.
def shortcut_path(
    world: CollisionCore,
    connector: GoalConnectorCore,
    path: Any,
    cost: float,
    max_tries: int,
    anchor_every: int,
    wheelbase_m: float,
    weights: tuple[float, float, float, float, float, float],
    steer_change_eps_rad: float,
    slack_m: float,
    radius_scales: list[float] = ...,
    target_cost: float | None = None,
) -> tuple[np.ndarray, float, int, tuple[int, int, int, int, int]]: ...
def path_cost(
    world: CollisionCore,
    path: Any,
    wheelbase_m: float,
    weights: tuple[float, float, float, float, float, float],
    steer_change_eps_rad: float,
    slack_m: float,
) -> tuple[float, float, float, float, float, int, float]: ...
