"""Property tests for the Reeds–Shepp / Dubins module (the compiled core behind its facade), with
OMPL as the external oracle; tests/core/ compares the core with the Python code it replaced."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parkzero.planning.reeds_shepp import (
    RSPath,
    Segment,
    all_paths,
    dubins_all_paths,
    dubins_shortest_length,
    sample_path,
    sample_paths,
    shortest_length,
    shortest_lengths,
    shortest_path,
)
from parkzero.vehicle import wrap_angle

BOX_M = 30.0
RADIUS_M = 4.5


def random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    """N random poses in a BOX_M square with yaw uniform in (-pi, pi]."""
    xy = rng.uniform(0.0, BOX_M, size=(n, 2))
    yaw = wrap_angle(rng.uniform(-math.pi, math.pi, size=n))
    return np.column_stack([xy, yaw])


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240607)


# ---------------------------------------------------------------------------- oracle: OMPL


def _ompl_lengths(space, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    a, b = space.allocState(), space.allocState()
    out = np.empty(len(starts))
    for i, (s, g) in enumerate(zip(starts.tolist(), goals.tolist(), strict=True)):
        a.setX(s[0])
        a.setY(s[1])
        a.setYaw(s[2])
        b.setX(g[0])
        b.setY(g[1])
        b.setYaw(g[2])
        out[i] = space.distance(a, b)
    return out


@pytest.mark.parametrize(("radius_m", "n"), [(RADIUS_M, 10_000), (1.0, 2_000)])
def test_matches_ompl_reeds_shepp(rng, radius_m, n):
    ob = pytest.importorskip("ompl.base")
    starts, goals = random_poses(rng, n), random_poses(rng, n)
    ref = _ompl_lengths(ob.ReedsSheppStateSpace(radius_m), starts, goals)
    scalar = np.array([shortest_length(s, g, radius_m) for s, g in zip(starts, goals, strict=True)])
    vector = shortest_lengths(starts, goals, radius_m)
    np.testing.assert_allclose(scalar, ref, rtol=1e-6, atol=0.0)
    np.testing.assert_allclose(vector, ref, rtol=1e-6, atol=0.0)


def test_dubins_matches_ompl(rng):
    ob = pytest.importorskip("ompl.base")
    n = 2_000
    starts, goals = random_poses(rng, n), random_poses(rng, n)
    ref = _ompl_lengths(ob.DubinsStateSpace(RADIUS_M), starts, goals)
    mine = np.array(
        [dubins_shortest_length(s, g, RADIUS_M) for s, g in zip(starts, goals, strict=True)]
    )
    np.testing.assert_allclose(mine, ref, rtol=1e-6, atol=0.0)


# ------------------------------------------------------------------- vectorised vs scalar


def test_vectorised_equals_scalar(rng):
    n = 2_000
    starts, goals = random_poses(rng, n), random_poses(rng, n)
    # Include near-degenerate pairs (identical / tiny offsets) where branch thresholds bite.
    goals[:50] = starts[:50]
    goals[50:100] = starts[50:100] + rng.normal(0.0, 1e-3, size=(50, 3))
    vector = shortest_lengths(starts, goals, RADIUS_M)
    scalar = np.array([shortest_length(s, g, RADIUS_M) for s, g in zip(starts, goals, strict=True)])
    assert vector.shape == (n,)
    # One arithmetic for one pair and for many: equal to the bit.
    np.testing.assert_array_equal(vector, scalar)


def test_vectorised_broadcasts_single_goal(rng):
    starts = random_poses(rng, 300)
    goal = np.array([12.0, 7.0, 0.3])
    vector = shortest_lengths(starts, goal, RADIUS_M)
    scalar = np.array([shortest_length(s, goal, RADIUS_M) for s in starts])
    assert vector.shape == (300,)
    np.testing.assert_allclose(vector, scalar, rtol=0.0, atol=1e-9)


def test_shortest_path_is_min_of_all_paths_and_matches_length(rng):
    for s, g in zip(random_poses(rng, 200), random_poses(rng, 200), strict=True):
        paths = all_paths(s, g, RADIUS_M)
        lengths = [p.length_m for p in paths]
        assert lengths == sorted(lengths)
        best = shortest_path(s, g, RADIUS_M)
        assert best is not None
        assert abs(best.length_m - lengths[0]) < 1e-12
        assert abs(best.length_m - shortest_length(s, g, RADIUS_M)) < 1e-9


# ----------------------------------------------------------------------------- sampling


def _check_sampled(start, goal, path: RSPath, spacing_m: float) -> None:
    sp = sample_path(start, path, max_spacing_m=spacing_m)
    k = len(sp.poses)
    assert sp.poses.shape == (k, 3)
    assert sp.gears.shape == (k,)
    assert sp.steer_curvature.shape == (k,)
    assert sp.gears.dtype == np.int8
    assert set(np.unique(sp.gears).tolist()) <= {-1, 1}
    np.testing.assert_allclose(sp.poses[0], [start[0], start[1], wrap_angle(start[2])], atol=1e-12)
    # Ends at the goal.
    assert math.hypot(*(sp.poses[-1, :2] - goal[:2])) < 1e-6, path
    assert abs(wrap_angle(sp.poses[-1, 2] - goal[2])) < 1e-6, path
    # Yaw is wrapped.
    assert np.all(sp.poses[:, 2] > -math.pi)
    assert np.all(sp.poses[:, 2] <= math.pi)
    # Length bookkeeping.
    assert abs(sp.length_m - sum(abs(s.length_m) for s in path.segments)) < 1e-9
    assert abs(sp.length_m - path.length_m) < 1e-9
    # Spacing: chord <= arc length <= max spacing.
    step = np.diff(sp.poses[:, :2], axis=0)
    chord = np.hypot(step[:, 0], step[:, 1])
    assert np.all(chord <= spacing_m + 1e-9)
    # Summed per-step arc length reproduces the path length (no gaps, no double counting).
    kappa = sp.steer_curvature[1:]
    dth = wrap_angle(np.diff(sp.poses[:, 2]))
    abs_k = np.abs(kappa)
    on_arc = abs_k > 0.0
    arc = chord.copy()
    # Arc length recovered from the chord of a circle of radius 1/|kappa|.
    arc[on_arc] = 2.0 * np.arcsin(np.clip(chord[on_arc] * abs_k[on_arc] / 2.0, 0.0, 1.0))
    arc[on_arc] /= abs_k[on_arc]
    assert abs(arc.sum() - sp.length_m) < 1e-6
    # Curvature consistency: heading change == curvature * signed distance on every step.
    signed = sp.gears[1:].astype(float) * arc
    np.testing.assert_allclose(dth, kappa * signed, atol=1e-9)
    # Motion direction agrees with the gear (mid-step heading vs displacement).
    th_mid = sp.poses[:-1, 2] + 0.5 * dth
    along = step[:, 0] * np.cos(th_mid) + step[:, 1] * np.sin(th_mid)
    moving = chord > 1e-9
    assert np.all(np.sign(along[moving]) == sp.gears[1:][moving])


def test_sampled_paths_reach_goal_for_every_word(rng):
    n_words = 0
    for s, g in zip(random_poses(rng, 150), random_poses(rng, 150), strict=True):
        for path in all_paths(s, g, RADIUS_M):
            _check_sampled(s, g, path, spacing_m=0.25)
            n_words += 1
    # Several words are feasible per pair; make sure the loop actually exercised many.
    assert n_words > 150 * 5


def test_sampled_dubins_paths_reach_goal(rng):
    for s, g in zip(random_poses(rng, 100), random_poses(rng, 100), strict=True):
        paths = dubins_all_paths(s, g, RADIUS_M)
        assert paths, "LSL and RSR are always feasible"
        for path in paths:
            assert all(seg.length_m >= 0.0 for seg in path.segments)
            _check_sampled(s, g, path, spacing_m=0.3)


def test_sample_spacing_and_junctions_exact():
    path = RSPath(
        "LpSmRp",
        (Segment("L", 1.0), Segment("S", -0.35), Segment("R", 2.0)),
        radius_m=2.0,
    )
    sp = sample_path((1.0, -2.0, 0.4), path, max_spacing_m=0.1)
    # 10 + 4 + 20 samples plus the start pose; junction poses are part of the output.
    assert len(sp.poses) == 1 + 10 + 4 + 20
    assert sp.gears.tolist() == [1] * 11 + [-1] * 4 + [1] * 20
    np.testing.assert_allclose(sp.steer_curvature[1:11], 0.5)
    np.testing.assert_allclose(sp.steer_curvature[11:15], 0.0)
    np.testing.assert_allclose(sp.steer_curvature[15:], -0.5)
    # First junction: after a 1 m left arc at radius 2 the heading turned by 0.5 rad.
    assert abs(sp.poses[10, 2] - (0.4 + 0.5)) < 1e-12


def test_first_pose_takes_first_segment_gear():
    path = RSPath("RmSp", (Segment("R", -1.0), Segment("S", 1.0)), radius_m=3.0)
    sp = sample_path((0.0, 0.0, 0.0), path, max_spacing_m=0.5)
    assert sp.gears[0] == -1
    assert sp.steer_curvature[0] == pytest.approx(-1.0 / 3.0)


# ---------------------------------------------------------------------- metric properties


def test_lower_bound_symmetry_and_dubins(rng):
    n = 1_000
    starts, goals = random_poses(rng, n), random_poses(rng, n)
    ab = shortest_lengths(starts, goals, RADIUS_M)
    ba = shortest_lengths(goals, starts, RADIUS_M)
    euclid = np.hypot(*(goals[:, :2] - starts[:, :2]).T)
    assert np.all(ab >= euclid - 1e-9)
    np.testing.assert_allclose(ab, ba, rtol=0.0, atol=1e-9)
    dub = np.array(
        [dubins_shortest_length(s, g, RADIUS_M) for s, g in zip(starts, goals, strict=True)]
    )
    assert np.all(dub >= ab - 1e-9)
    # Reversing must actually help somewhere, otherwise the comparison is vacuous.
    assert np.mean(dub > ab + 1e-6) > 0.3


def test_same_pose_has_zero_length(rng):
    for p in random_poses(rng, 20):
        assert shortest_length(p, p, RADIUS_M) == pytest.approx(0.0, abs=1e-9)
        best = shortest_path(p, p, RADIUS_M)
        assert best is not None
        assert best.length_m == pytest.approx(0.0, abs=1e-9)
        assert best.gear_changes == 0
        assert dubins_shortest_length(p, p, RADIUS_M) == pytest.approx(0.0, abs=1e-9)
    same = random_poses(rng, 30)
    np.testing.assert_allclose(shortest_lengths(same, same, RADIUS_M), 0.0, atol=1e-9)


def test_straight_moves():
    fwd = shortest_path((0.0, 0.0, 0.0), (5.0, 0.0, 0.0), RADIUS_M)
    back = shortest_path((0.0, 0.0, 0.0), (-5.0, 0.0, 0.0), RADIUS_M)
    assert fwd is not None
    assert back is not None
    assert fwd.length_m == pytest.approx(5.0, abs=1e-9)
    assert back.length_m == pytest.approx(5.0, abs=1e-9)
    assert fwd.gear_changes == 0
    assert back.gear_changes == 0
    live = [s for s in back.segments if abs(s.length_m) > 1e-9]
    assert [(s.kind, s.gear) for s in live] == [("S", -1)]


def test_pure_sideways_shift_needs_gear_changes():
    # A lateral 1 m shift at a 4.5 m radius cannot be done forward-only in a short path.
    best = shortest_path((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), RADIUS_M)
    assert best is not None
    assert best.gear_changes >= 1
    assert best.length_m < dubins_shortest_length((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), RADIUS_M)


def test_length_scales_with_radius(rng):
    # Scaling the world and the radius together scales every length by the same factor.
    starts, goals = random_poses(rng, 200), random_poses(rng, 200)
    base = shortest_lengths(starts, goals, 2.0)
    scaled_s, scaled_g = starts.copy(), goals.copy()
    scaled_s[:, :2] *= 3.0
    scaled_g[:, :2] *= 3.0
    np.testing.assert_allclose(shortest_lengths(scaled_s, scaled_g, 6.0), 3.0 * base, rtol=1e-9)


def test_gear_changes_counts_switches():
    path = RSPath(
        "LpRmSmLp",
        (Segment("L", 1.0), Segment("R", -1.0), Segment("S", -0.5), Segment("L", 2.0)),
        radius_m=1.0,
    )
    assert path.gear_changes == 2
    assert path.length_m == pytest.approx(4.5)
    noisy = RSPath("LmSpLp", (Segment("L", -0.0), Segment("S", 3.0), Segment("L", 1e-15)), 1.0)
    assert noisy.gear_changes == 0


def test_sample_paths_equals_sample_path_word_by_word():
    rng = np.random.default_rng(11)
    degenerate = [
        RSPath("L", (Segment("L", 1e-12),), 4.0),  # formula noise only: one pose, moved to the end
        RSPath("LS", (Segment("L", 2.0), Segment("S", 1e-12)), 4.0),
    ]
    checked = 0
    for trial in range(300):
        a, b = rng.uniform(-10, 10, 3), rng.uniform(-10, 10, 3)
        words = all_paths(a, b, 4.0) if trial % 2 else dubins_all_paths(a, b, 4.0)
        words = [*words[: int(rng.integers(1, 8))], *degenerate]
        spacing = float(rng.choice([0.1, 0.37, 1.0]))
        for ref, got in zip(
            [sample_path(a, w, spacing) for w in words],
            sample_paths(a, words, spacing),
            strict=True,
        ):
            np.testing.assert_array_equal(got.poses, ref.poses)
            np.testing.assert_array_equal(got.gears, ref.gears)
            np.testing.assert_array_equal(got.steer_curvature, ref.steer_curvature)
            assert got.length_m == ref.length_m
            checked += 1
    assert checked > 1000
    assert sample_paths((0.0, 0.0, 0.0), []) == []
