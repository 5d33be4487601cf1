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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parkzero.planning.common import ActionSet
from parkzero.vehicle import advance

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
    [A, K, 3] (end included, start excluded) and each action's curvature and signed distance [A]."""
    a, k = samples.shape[:2]
    if not actions.shortens:
        free = np.flatnonzero(~world.motion_collides(samples))
        return Motions(free, np.full(len(free), float(k)), samples[free], np.full(len(free), k))
    whole = world.free_prefix(samples)  # [A] leading free samples
    driven = whole.astype(float)
    poses = samples.copy()
    # Bisect each cut motion between its last free sample and its first colliding one.
    cut = np.flatnonzero(whole < k)
    lo, hi = driven[cut], driven[cut] + 1.0
    for _ in range(actions.cut_levels(k)):
        mid = 0.5 * (lo + hi)
        probe = advance(start, curvature_per_m[cut], distance_m[cut] * (mid / k))
        ok = ~world.collides(probe)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    driven[cut] = lo
    refined = cut[lo > whole[cut] + _EPS]
    if refined.size:
        # The refined end replaces the first colliding sample, so the poses stay <= spacing apart.
        poses[refined, whole[refined]] = advance(
            start, curvature_per_m[refined], distance_m[refined] * (driven[refined] / k)
        )
    num_poses = whole + (driven > whole + _EPS)
    alive = np.flatnonzero(driven * (actions.step_m / k) >= actions.min_step_m - _EPS)
    poses = poses[alive]
    num = num_poses[alive]
    # Pad after each motion's end with the end pose: later batched queries see no stray poses.
    after = np.arange(k) >= num[:, None]
    if after.any():
        poses[after] = np.repeat(poses[np.arange(len(alive)), num - 1], k - num, axis=0)
    return Motions(alive, driven[alive], poses, num)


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
