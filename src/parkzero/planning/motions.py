"""The motions both planners expand a node with: every action's arc, a colliding one cut back.

An action is a front-wheel angle and a direction; its motion is the whole step (`ActionSet.step_m`)
when that is collision-free. When it collides and the action set shortens (`min_step_m < step_m`),
the motion is cut back to its longest collision-free prefix: first in whole sample spacings
(`CollisionWorld.free_prefix`, one staged check of all samples), then refined by bisection to
`ActionSet.cut_resolution_m` (one more pose per colliding motion and level). A parallel slot of
L + 0.5 m is left in 0.1-0.45 m moves up to the neighbours' bumpers; 0.1 m granularity alone
does not leave it (measured: `tests/planning/test_motions.py`).

A motion is identified by how many sample pieces of the whole step it drives (`driven`, a float:
K for a whole step, 2.5 for a quarter of a 0.5 m step sampled every 0.1 m). Its poses are the
first floor(driven) samples of the whole step, plus the pose at `driven` itself when that is not
a sample: exactly the poses that were checked, whoever rebuilds them (`motion_poses`).

The expansion runs in the compiled core (core/expansion.cpp, shared with its Hybrid A* loop);
tests/planning/motions_reference.py is the numpy oracle it equals bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parkzero import _core
from parkzero.planning.common import ActionSet
from parkzero.vehicle import advance

if not hasattr(_core, "hybrid_astar_search"):  # built from sources older than the planning core's
    raise ImportError(
        "parkzero._core is a stale build without expand_motions / GoalConnectorCore / "
        "hybrid_astar_search: rebuild it with `make setup` (pip install -e .) or "
        "`python setup.py build_ext --inplace`"
    )

_EPS = 1e-9


@dataclass(frozen=True, slots=True)
class Motions:
    """The living motions from one node, [M] unless noted (M <= A)."""

    actions: np.ndarray  # action ids
    driven: np.ndarray  # sample pieces driven (K for a whole step), float
    poses: np.ndarray  # [M, K, 3]: the motion's poses, the end pose repeated after its last one
    num_poses: np.ndarray  # poses of each motion (<= K), int

    @property
    def ends(self) -> np.ndarray:
        """[M, 3] end pose of each motion."""
        return self.poses[np.arange(len(self.actions)), self.num_poses - 1]

    def fraction(self, num_samples: int) -> np.ndarray:
        """[M] share of the whole step each motion drives."""
        return self.driven / num_samples


def expand(
    world,
    start: np.ndarray,
    samples: np.ndarray,
    curvature_per_m: np.ndarray,
    distance_m: np.ndarray,
    actions: ActionSet,
) -> Motions:
    """The living motions of every action from `start` [3], given the whole steps' samples
    [A, K, 3] (end included, start excluded) and each action's curvature and signed distance [A].

    Runs in the compiled core (core/expansion.cpp), against the world's collision core; the
    world's stats count its queries."""
    samples = np.asarray(samples, dtype=float)
    if samples.ndim != 3 or samples.shape[1] < 1:
        raise ValueError(f"samples must have shape [A, K >= 1, 3], got {samples.shape}")
    alive, driven, poses, num_poses, counts = _core.expand_motions(
        world.core,
        start,
        samples,
        curvature_per_m,
        distance_m,
        actions.shortens,
        actions.cut_levels(samples.shape[1]),
        actions.step_m,
        actions.min_step_m,
    )
    world.stats.add(counts)
    return Motions(alive, driven, poses, num_poses)


def motion_poses(
    starts: np.ndarray,
    samples: np.ndarray,
    curvature_per_m: np.ndarray,
    distance_m: np.ndarray,
    driven: np.ndarray,
) -> np.ndarray:
    """The poses [P, 3] of D consecutive motions, in order: each motion's first floor(driven)
    whole-step samples [D, K, 3], then its cut end when driven is not a whole number of samples.

    starts [D, 3], curvature_per_m [D] and distance_m [D] (the whole step's) rebuild the cut ends
    exactly as `expand` made them."""
    d, k = samples.shape[:2]
    whole = np.floor(np.asarray(driven, dtype=float) + _EPS).astype(np.int64)
    refined = np.flatnonzero(driven > whole + _EPS)
    out = samples.copy()
    if refined.size:
        out[refined, whole[refined]] = advance(
            starts[refined], curvature_per_m[refined], distance_m[refined] * (driven[refined] / k)
        )
    kept = np.arange(k) < (whole + (driven > whole + _EPS))[:, None]
    return out[kept]


__all__ = ["Motions", "expand", "motion_poses"]
