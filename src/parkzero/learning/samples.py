"""Training samples from a finished training-mode search (Section IV-B).

Good nodes lie on a found path (``Search.good_nodes()``), bad nodes are the other expanded nodes;
only nodes with a defined policy target (some child visited) are kept. Farthest Point Sampling in
pose space picks the same number of each (the smaller count, capped per episode), so the samples
spread over the tree instead of piling up near the root. Labels: policy eq. (6) with temperature
tau, value r = 1 for good and 0 for bad nodes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from parkzero.planning.common import ActionSet
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.planning.mcts.tree import ROOT, TRIMMED, UNEXPLORED
from parkzero.scenario import Scenario, dumps


@dataclass(frozen=True, slots=True)
class SampleConfig:
    """How samples are drawn from a finished tree (``samples.*``)."""

    temperature: float = 1.0  # tau of eq. (6); <= 1e-6 means argmax (one-hot on the most visited)
    max_per_class: int = 64  # good and bad samples per episode, each at most this many
    heading_scale_m: float = 2.0  # FPS distance: (x, y, r cos yaw, r sin yaw) with r = this
    # Visits of an action whose child was later trimmed (a dead end, not on a found path) are
    # dropped before eq. (6): the label should not point into a subtree the search proved dead.
    mask_trimmed: bool = True
    # A self-play search that finds no path gives no good nodes, so no samples at all: in car
    # parks, most of them early on. With this, such an episode is completed by the tuned Hybrid
    # A*'s path on the same scene (`demonstrator` block): its states are the good samples (policy
    # one-hot on the action it took), the tree's nodes the bad ones.
    demonstrations: bool = True
    # A search that did find a path is also taught by the demonstration when its path costs less
    # than (1 - this) x the tree's best: in car parks the tree's first routes are often reversed
    # down a whole aisle (reverse costs 1.5 / m), and its own labels would teach that route again.
    # None: demonstrations only complete searches that found nothing.
    demonstrate_cheaper_by: float | None = 0.05
    # The tuned Hybrid A* with weight 2 backs down a whole aisle as often as the tree does (it
    # reverses a median 39 m of lot approaches >= 35 m; unweighted, 8 m): when the best path so far
    # (the tree's, or the demonstration that replaced it) is reversed for more than this share of
    # its length, the `forward_demonstrator` block (the tuned one unweighted, which drives past
    # the slot and reverses into it) is shown too, and teaches when cheaper by the same margin.
    # None: never (an unweighted plan costs ~20x a weighted one).
    forward_demonstration_above: float | None = 0.5

    def __post_init__(self) -> None:
        t = self.temperature
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
            raise ValueError(f"samples.temperature must be a finite number >= 0, got {t!r}")
        m = self.max_per_class
        if isinstance(m, bool) or not isinstance(m, int) or m < 1:
            raise ValueError(f"samples.max_per_class must be an integer >= 1, got {m!r}")
        r = self.heading_scale_m
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not math.isfinite(r) or r < 0:
            raise ValueError(f"samples.heading_scale_m must be a finite number >= 0, got {r!r}")
        c = self.demonstrate_cheaper_by
        if c is not None and (
            isinstance(c, bool) or not isinstance(c, (int, float)) or not 0 <= c < 1
        ):
            raise ValueError(
                f"samples.demonstrate_cheaper_by must be a number in [0, 1) or null, got {c!r}"
            )
        f = self.forward_demonstration_above
        if f is not None and (
            isinstance(f, bool) or not isinstance(f, (int, float)) or not 0 <= f < 1
        ):
            raise ValueError(
                f"samples.forward_demonstration_above must be a number in [0, 1) or null, got {f!r}"
            )

    def asks_demonstration(self, tree_best_cost: float | None) -> bool:
        """Whether a finished search (its best path's cost, None if it found none) is shown a
        demonstration at all: it found nothing, or a cheaper one could teach it."""
        return self.demonstrations and (
            tree_best_cost is None or self.demonstrate_cheaper_by is not None
        )

    def teaches(self, demonstration_cost: float, tree_best_cost: float | None) -> bool:
        """Whether a demonstration of this cost replaces the tree's own good nodes."""
        if tree_best_cost is None:
            return True
        c = self.demonstrate_cheaper_by
        return c is not None and demonstration_cost < (1.0 - c) * tree_best_cost

    def asks_forward_demonstration(self, reversed_share: float | None) -> bool:
        """Whether the best path so far, reversed for this share of its length (None: there is
        none), is shown the forward demonstrator too."""
        f = self.forward_demonstration_above
        return (
            self.demonstrations
            and self.demonstrate_cheaper_by is not None
            and f is not None
            and reversed_share is not None
            and reversed_share > f
        )


# ---------------------------------------------------------------------------- FPS
def fps(
    points: np.ndarray, k: int, rng: np.random.Generator | None = None, start: int | None = None
) -> np.ndarray:
    """Farthest Point Sampling: k distinct indices into points [N, D], O(N k) time, O(N) memory.

    The first index is `start` (or drawn from rng, or 0); each next one maximises the Euclidean
    distance to the nearest point already picked (ties: the lowest index). k >= N returns all N.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise ValueError(f"points must have shape [N, D], got {p.shape}")
    n = len(p)
    k = min(int(k), n)
    if k <= 0:
        return np.zeros(0, dtype=np.int64)
    if start is None:
        start = int(rng.integers(n)) if rng is not None else 0
    picked = np.empty(k, dtype=np.int64)
    picked[0] = start
    nearest = np.sum((p - p[start]) ** 2, axis=1)  # squared distance to the nearest pick
    nearest[start] = -1.0  # picked points stay at -1 (min with d >= 0), below any fresh duplicate
    for i in range(1, k):
        nxt = int(np.argmax(nearest))
        picked[i] = nxt
        np.minimum(nearest, np.sum((p - p[nxt]) ** 2, axis=1), out=nearest)
        nearest[nxt] = -1.0
    return picked


def pose_points(pose: np.ndarray, heading_scale_m: float) -> np.ndarray:
    """[N, 4] points (x, y, r cos yaw, r sin yaw) in which Euclidean distance compares poses."""
    pose = np.asarray(pose, dtype=float)
    r = heading_scale_m
    return np.stack(
        [pose[:, 0], pose[:, 1], r * np.cos(pose[:, 2]), r * np.sin(pose[:, 2])], axis=1
    )


# ---------------------------------------------------------------------------- samples
@dataclass(frozen=True, slots=True)
class SampleSet:
    """N samples: the compact state of each node (rendered to features by the learner) and labels.

    scenarios[scene_index[i]] is sample i's scenario. visit_counts are the raw N(n, a) the policy
    label was made of, so a learner may relabel with another temperature.
    """

    scenarios: tuple[Scenario, ...]
    scene_index: np.ndarray  # [N] int32
    pose: np.ndarray  # [N, 3] float32
    parent_pose: np.ndarray  # [N, 3] float32 (the node's own pose at a root)
    target_pose: np.ndarray  # [N, 3] float32
    gear: np.ndarray  # [N] int8, +1 / -1, 0 at a root
    steer_rad: np.ndarray  # [N] float32
    parent_gear: np.ndarray  # [N] int8
    parent_steer_rad: np.ndarray  # [N] float32
    visit_counts: np.ndarray  # [N, A] int32, N(n, a)
    policy: np.ndarray  # [N, A] float32, eq. (6)
    value: np.ndarray  # [N] float32, r: 1 good, 0 bad
    weights_version: np.ndarray  # [N] int32, the weights that played the episode (-1: unknown)

    # Per-sample array fields, in storage order.
    ARRAYS = (
        "scene_index",
        "pose",
        "parent_pose",
        "target_pose",
        "gear",
        "steer_rad",
        "parent_gear",
        "parent_steer_rad",
        "visit_counts",
        "policy",
        "value",
        "weights_version",
    )

    def __len__(self) -> int:
        return len(self.value)

    @property
    def num_actions(self) -> int:
        return self.policy.shape[1]

    @staticmethod
    def empty(num_actions: int) -> SampleSet:
        return SampleSet(
            (),
            np.zeros(0, np.int32),
            np.zeros((0, 3), np.float32),
            np.zeros((0, 3), np.float32),
            np.zeros((0, 3), np.float32),
            np.zeros(0, np.int8),
            np.zeros(0, np.float32),
            np.zeros(0, np.int8),
            np.zeros(0, np.float32),
            np.zeros((0, num_actions), np.int32),
            np.zeros((0, num_actions), np.float32),
            np.zeros(0, np.float32),
            np.zeros(0, np.int32),
        )

    def subset(self, index) -> SampleSet:
        """The samples at `index` (any numpy index), sharing the scenario tuple."""
        return SampleSet(
            self.scenarios, **{name: getattr(self, name)[index] for name in self.ARRAYS}
        )

    @staticmethod
    def concat(sets: Sequence[SampleSet]) -> SampleSet:
        """One set of all samples, scenarios deduplicated by name (the first of a name is kept)."""
        sets = list(sets)
        if not sets:
            raise ValueError("SampleSet.concat needs at least one set")
        scenes: list[Scenario] = []
        by_name: dict[str, int] = {}
        parts: dict[str, list[np.ndarray]] = {name: [] for name in SampleSet.ARRAYS}
        for s in sets:
            remap = np.empty(len(s.scenarios), dtype=np.int32)
            for i, sc in enumerate(s.scenarios):
                if sc.name not in by_name:
                    by_name[sc.name] = len(scenes)
                    scenes.append(sc)
                remap[i] = by_name[sc.name]
            for name in SampleSet.ARRAYS:
                value = getattr(s, name)
                parts[name].append(remap[value] if name == "scene_index" and len(value) else value)
        arrays = {name: np.concatenate(v) for name, v in parts.items()}
        arrays["scene_index"] = arrays["scene_index"].astype(np.int32)
        return SampleSet(tuple(scenes), **arrays)

    def relabel(self, temperature: float) -> SampleSet:
        """The same samples with policy labels eq. (6) recomputed from visit_counts at tau."""
        policy = policy_from_counts(self.visit_counts, temperature).astype(np.float32)
        return SampleSet(
            self.scenarios,
            **{name: (policy if name == "policy" else getattr(self, name)) for name in self.ARRAYS},
        )

    def node_batch(self, index=None) -> NodeBatch:
        """The samples (all, or at `index`) as the NodeBatch the feature renderer takes."""
        s = self if index is None else self.subset(index)
        f64 = lambda a: np.asarray(a, dtype=float)  # noqa: E731
        return NodeBatch(
            self.scenarios,
            s.scene_index.astype(np.int64),
            f64(s.pose),
            f64(s.parent_pose),
            f64(s.target_pose),
            f64(s.gear),
            f64(s.steer_rad),
            f64(s.parent_gear),
            f64(s.parent_steer_rad),
        )

    def scenario_json(self) -> list[str]:
        return [dumps(sc) for sc in self.scenarios]

    def equals(self, other: SampleSet) -> bool:
        """Exactly equal arrays (dtype included) and scenarios."""
        if self.scenarios != other.scenarios:
            return False
        for name in self.ARRAYS:
            a, b = getattr(self, name), getattr(other, name)
            if a.dtype != b.dtype or a.shape != b.shape or not np.array_equal(a, b):
                return False
        return True


def policy_from_counts(counts: np.ndarray, temperature: float) -> np.ndarray:
    """eq. (6) row-wise on counts [N, A]: N(n,a)^(1/tau) / sum_b N(n,b)^(1/tau); tau -> 0 = argmax
    (ties share). Rows must have a positive count."""
    c = np.asarray(counts, dtype=float)
    top = c.max(axis=1, keepdims=True)
    if np.any(top <= 0):
        raise ValueError("policy_from_counts: a row has no visited action")
    # Normalised by the row maximum before the power: no overflow for small tau.
    out = (c == top).astype(float) if temperature <= 1e-6 else (c / top) ** (1.0 / temperature)
    return out / out.sum(axis=1, keepdims=True)


@dataclass(frozen=True, slots=True)
class NodeSplit:
    """Candidate nodes of one finished tree: with a policy target, on a found path or not."""

    good: np.ndarray  # node ids
    bad: np.ndarray


def label_counts(search, mask_trimmed: bool) -> np.ndarray:
    """int32 [size, A]: the visit counts N(n, a) eq. (6) is taken of, for every node of the tree.

    With mask_trimmed, an action whose child is TRIMMED and not on a found path counts 0. (The tree
    overwrites a trimmed child's id in `children`, so children are found by their parent/action.)
    """
    tree = search.tree
    n = tree.size
    counts = tree.edge_visits[:n].astype(np.int32)
    if mask_trimmed and n > 1:
        good = np.zeros(n, dtype=bool)
        good[np.asarray(search.good_nodes(), dtype=np.int64)] = True
        child = np.arange(1, n)
        dead = (tree.status[child] == TRIMMED) & ~good[child]
        counts[tree.parent[child[dead]], tree.action[child[dead]]] = 0
    return counts


def split_nodes(search, mask_trimmed: bool = True) -> NodeSplit:
    """Good (on a found path) and bad (other expanded) nodes that have a policy target."""
    tree = search.tree
    n = tree.size
    has_target = label_counts(search, mask_trimmed).sum(axis=1) > 0
    expanded = tree.status[:n] != UNEXPLORED
    good_mask = np.zeros(n, dtype=bool)
    good_mask[np.asarray(search.good_nodes(), dtype=np.int64)] = True
    keep = has_target & expanded
    return NodeSplit(np.flatnonzero(keep & good_mask), np.flatnonzero(keep & ~good_mask))


def select_nodes(search, cfg: SampleConfig, rng: np.random.Generator) -> NodeSplit:
    """FPS picks min(#good, #bad, max_per_class) nodes of each class."""
    split = split_nodes(search, cfg.mask_trimmed)
    k = min(len(split.good), len(split.bad), cfg.max_per_class)
    pose = search.tree.pose
    out = []
    for ids in (split.good, split.bad):
        pick = fps(pose_points(pose[ids], cfg.heading_scale_m), k, rng)
        out.append(np.sort(ids[pick]))
    return NodeSplit(out[0], out[1])


def samples_of_nodes(
    search,
    good: np.ndarray,
    bad: np.ndarray,
    temperature: float,
    weights_version: int = -1,
    mask_trimmed: bool = True,
) -> SampleSet:
    """SampleSet of the given nodes of a search: state, eq. (6) policy, value 1 good / 0 bad."""
    tree = search.tree
    nodes = np.concatenate([np.asarray(good, np.int64), np.asarray(bad, np.int64)])
    value = np.concatenate([np.ones(len(good)), np.zeros(len(bad))]).astype(np.float32)
    parent = np.where(nodes == ROOT, nodes, tree.parent[nodes]).astype(np.int64)
    counts = label_counts(search, mask_trimmed)[nodes]
    if len(nodes):
        policy = policy_from_counts(counts, temperature).astype(np.float32)
    else:
        policy = np.zeros((0, tree.num_actions), np.float32)
    target = np.broadcast_to(np.asarray(search.target, dtype=np.float32), (len(nodes), 3)).copy()
    return SampleSet(
        scenarios=(search.scenario,),
        scene_index=np.zeros(len(nodes), np.int32),
        pose=tree.pose[nodes].astype(np.float32),
        parent_pose=tree.pose[parent].astype(np.float32),
        target_pose=target,
        gear=tree.gear[nodes].astype(np.int8),
        steer_rad=tree.steer_rad[nodes].astype(np.float32),
        parent_gear=tree.gear[parent].astype(np.int8),
        parent_steer_rad=tree.steer_rad[parent].astype(np.float32),
        visit_counts=counts,
        policy=policy,
        value=value,
        weights_version=np.full(len(nodes), weights_version, np.int32),
    )


def demonstration_samples(
    scenario: Scenario,
    target: np.ndarray,
    lineage: np.ndarray,
    actions: ActionSet,
    weights_version: int = -1,
) -> SampleSet:
    """Good samples from a demonstration: the tree path of another planner over the same action
    set, in the same search direction (`PlanResult.lineage` of Hybrid A*). State i's policy is
    one-hot on the action that led to state i + 1, its value 1 (it lies on a found path)."""
    lin = np.asarray(lineage, dtype=float)
    n = max(0, len(lin) - 1)  # the last state's next move is the goal shot, not an action
    num_actions = actions.num_actions
    steer = actions.steer_rad(scenario.vehicle.max_steer_rad)
    gear_of = np.sign(actions.distance_m()).astype(np.int8)
    arriving = lin[:n, 3].astype(np.int64)  # -1 at the root
    chosen = lin[1 : n + 1, 3].astype(np.int64)
    parent = np.maximum(np.arange(n) - 1, 0)
    root = arriving < 0
    gear = np.where(root, 0, gear_of[np.maximum(arriving, 0)]).astype(np.int8)
    steer_rad = np.where(root, 0.0, steer[np.maximum(arriving, 0)])
    counts = np.zeros((n, num_actions), np.int32)
    counts[np.arange(n), chosen] = 1
    return SampleSet(
        scenarios=(scenario,),
        scene_index=np.zeros(n, np.int32),
        pose=lin[:n, :3].astype(np.float32),
        parent_pose=lin[parent, :3].astype(np.float32),
        target_pose=np.broadcast_to(np.asarray(target, np.float32), (n, 3)).copy(),
        gear=gear,
        steer_rad=steer_rad.astype(np.float32),
        parent_gear=gear[parent],
        parent_steer_rad=steer_rad[parent].astype(np.float32),
        visit_counts=counts,
        policy=counts.astype(np.float32),
        value=np.ones(n, np.float32),
        weights_version=np.full(n, weights_version, np.int32),
    )


def demonstrated_episode_samples(
    search,
    lineage: np.ndarray,
    cfg: SampleConfig,
    rng: np.random.Generator,
    weights_version: int = -1,
) -> SampleSet:
    """A search that found no path (or only a costlier one), completed by a demonstration: FPS
    picks as many of the demonstration's states (good) as of the tree's expanded nodes off its
    own paths (bad), at most max_per_class. The tree's own path nodes are neither: feasible, yet
    not the route to teach."""
    demo = demonstration_samples(
        search.scenario, search.target, lineage, search.config.actions, weights_version
    )
    bad = split_nodes(search, cfg.mask_trimmed).bad
    k = min(len(demo), len(bad), cfg.max_per_class)
    if k == 0:
        return SampleSet.empty(search.tree.num_actions)
    pose = search.tree.pose
    good_pick = np.sort(fps(pose_points(demo.pose.astype(float), cfg.heading_scale_m), k, rng))
    bad_pick = np.sort(bad[fps(pose_points(pose[bad], cfg.heading_scale_m), k, rng)])
    tree_bad = samples_of_nodes(
        search, np.zeros(0, np.int64), bad_pick, cfg.temperature, weights_version, cfg.mask_trimmed
    )
    return SampleSet.concat([demo.subset(good_pick), tree_bad])


def episode_samples(
    search, cfg: SampleConfig, rng: np.random.Generator, weights_version: int = -1
) -> SampleSet:
    """The balanced, FPS-spread samples of one finished training-mode search."""
    chosen = select_nodes(search, cfg, rng)
    return samples_of_nodes(
        search, chosen.good, chosen.bad, cfg.temperature, weights_version, cfg.mask_trimmed
    )


__all__ = [
    "NodeSplit",
    "SampleConfig",
    "SampleSet",
    "demonstrated_episode_samples",
    "demonstration_samples",
    "episode_samples",
    "fps",
    "label_counts",
    "policy_from_counts",
    "pose_points",
    "samples_of_nodes",
    "select_nodes",
    "split_nodes",
]
