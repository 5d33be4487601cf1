"""The numpy expansion the compiled core replaced (planning/motions.py's `expand` before
core/expansion.cpp): the tests' oracle, operation for operation what the core computes."""

from __future__ import annotations

import numpy as np

from parkzero.planning.common import ActionSet
from parkzero.planning.motions import Motions
from parkzero.vehicle import advance

_EPS = 1e-9


def expand(world, start, samples, curvature_per_m, distance_m, actions: ActionSet) -> Motions:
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
