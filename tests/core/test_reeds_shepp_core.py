"""The compiled Reeds–Shepp / Dubins core against the pure-Python code it replaced.

Equality is exact, not within a tolerance: the core calls the same libm functions in the same
order, with no floating-point contraction, so every word, length and sampled pose is the very
float the reference computed; that is what keeps the planners' decisions unchanged
(scripts/fingerprint_search.py checks those end to end). The one deliberate exception is
`shortest_length`, which is the heuristic's batched arithmetic for one pair (1e-9 from the
reference's scalar sum). The batched reference (`shortest_lengths`) runs numpy's array sin, cos
and arctan2, which numpy dispatches by CPU: on an AVX-512 machine they are numpy's own SIMD
routines, a few ulp from libm, so that comparison allows 1e-13 relative (the core's lengths are
libm's on every machine).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import reeds_shepp_reference as ref

from parkzero import _core
from parkzero.planning import reeds_shepp as rs

RADIUS_M = 4.5


def planner_pairs(rng: np.random.Generator, n: int, reach_m: float = 40.0):
    """N start/goal pairs as the planners pose them: goals 0-reach_m away, any headings, plus
    the degenerate ones where branch thresholds bite (identical, tiny offsets, axis-aligned)."""
    starts = np.column_stack([rng.uniform(-20.0, 20.0, (n, 2)), rng.uniform(-math.pi, math.pi, n)])
    dist, bearing = rng.uniform(0.0, reach_m, n), rng.uniform(-math.pi, math.pi, n)
    goals = np.column_stack(
        [
            starts[:, 0] + dist * np.cos(bearing),
            starts[:, 1] + dist * np.sin(bearing),
            rng.uniform(-math.pi, math.pi, n),
        ]
    )
    k = n // 20
    goals[:k] = starts[:k]
    goals[k : 2 * k] = starts[k : 2 * k] + rng.normal(0.0, 1e-6, (k, 3))
    goals[2 * k : 3 * k, 1:] = starts[2 * k : 3 * k, 1:]  # straight ahead or behind
    goals[3 * k : 4 * k, 2] = starts[3 * k : 4 * k, 2] + math.pi  # reversed heading
    return starts, goals


@pytest.mark.parametrize("radius_m", [RADIUS_M, 1.0])
def test_words_equal_the_reference(rng, radius_m):
    starts, goals = planner_pairs(rng, 2_000)
    n_words = 0
    for s, g in zip(starts, goals, strict=True):
        words = rs.all_words(s, g, radius_m)
        assert words == ref.all_words(s, g, radius_m)
        assert rs.dubins_all_words(s, g, radius_m) == ref.dubins_all_words(s, g, radius_m)
        n_words += len(words)
    # Many words per pair: the comparison covered more than the shortest of each.
    assert n_words > 2_000 * 5


def test_shortest_lengths_equal_the_reference(rng):
    starts, goals = planner_pairs(rng, 20_000)

    def same(got: np.ndarray, want: np.ndarray) -> None:
        # numpy's array trigonometry is CPU-dispatched (module docstring): ulps, not bits
        assert np.array_equal(np.isinf(got), np.isinf(want))
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)

    same(
        rs.shortest_lengths(starts, goals, RADIUS_M), ref.shortest_lengths(starts, goals, RADIUS_M)
    )
    # Either side broadcast from one pose, in both driving orders (the heuristic's two calls).
    goal = goals[7]
    same(rs.shortest_lengths(starts, goal, RADIUS_M), ref.shortest_lengths(starts, goal, RADIUS_M))
    same(rs.shortest_lengths(goal, starts, RADIUS_M), ref.shortest_lengths(goal, starts, RADIUS_M))
    pairs = list(zip(starts[:2_000], goals[:2_000], strict=True))
    np.testing.assert_allclose(
        [rs.shortest_length(s, g, RADIUS_M) for s, g in pairs],
        [ref.shortest_length(s, g, RADIUS_M) for s, g in pairs],
        rtol=0.0,
        atol=1e-9,
    )


def _assert_same_samples(got: list[rs.SampledPath], want: list[rs.SampledPath]) -> None:
    assert len(got) == len(want)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a.poses, b.poses)
        np.testing.assert_array_equal(a.gears, b.gears)
        np.testing.assert_array_equal(a.steer_curvature, b.steer_curvature)
        assert a.gears.dtype == b.gears.dtype == np.int8
        assert a.length_m == b.length_m


def test_sampled_poses_equal_the_reference(rng):
    starts, goals = planner_pairs(rng, 1_000)
    noise = rs.RSPath("LS", (rs.Segment("L", 2.0), rs.Segment("S", 1e-12)), RADIUS_M)
    checked = 0
    for i, (s, g) in enumerate(zip(starts, goals, strict=True)):
        spacing = (0.1, 0.05, 0.37)[i % 3]
        paths = [*rs.all_paths(s, g, RADIUS_M)[:6], *rs.dubins_all_paths(s, g, RADIUS_M)[:2]]
        paths.append(noise)
        _assert_same_samples(
            rs.sample_paths(s, paths, spacing), ref.sample_paths(s, paths, spacing)
        )
        _assert_same_samples(
            [rs.sample_path(s, paths[0], spacing)], [ref.sample_path(s, paths[0], spacing)]
        )
        checked += len(paths)
    # One start per word, as forward goal shots of several nodes pass them.
    per_word = np.stack([starts[:5], goals[:5]]).reshape(-1, 3)
    paths = [
        rs.shortest_path(s, g, RADIUS_M) for s, g in zip(per_word, per_word[::-1], strict=True)
    ]
    _assert_same_samples(rs.sample_paths(per_word, paths), ref.sample_paths(per_word, paths))
    assert checked > 5_000
    assert rs.sample_paths((0.0, 0.0, 0.0), []) == []


def test_goal_shots_coarse_poses_are_every_strideth_row_of_the_full_sampling(rng):
    """The coarse check of a goal shot samples its rows alone: the very floats of the full
    sampling's rows 0, s, 2s, ... (its last row, the exact end, included when on the stride)."""
    starts, goals = planner_pairs(rng, 300)
    # a noise segment inside and one at the end, which moves only the exact end
    noise = rs.RSPath(
        "LSRS",
        (
            rs.Segment("L", 2.0),
            rs.Segment("S", 1e-12),
            rs.Segment("R", -1.3),
            rs.Segment("S", 1e-12),
        ),
        RADIUS_M,
    )
    checked = 0
    for i, (s, g) in enumerate(zip(starts, goals, strict=True)):
        spacing = (0.1, 0.05, 0.37)[i % 3]
        for path in [
            *rs.all_paths(s, g, RADIUS_M)[:4],
            *rs.dubins_all_paths(s, g, RADIUS_M)[:1],
            noise,
        ]:
            full = rs.sample_path(s, path, spacing).poses
            for stride in (1, 2, 5, 7):
                np.testing.assert_array_equal(
                    _core.sample_path_every(s, path, spacing, stride), full[::stride]
                )
                checked += 1
    assert checked > 5_000
    with pytest.raises(ValueError, match=r"^stride must be >= 1, got 0"):
        _core.sample_path_every(starts[0], noise, 0.1, 0)


# ------------------------------------------------------------------------- malformed input


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: rs.all_words((0.0, 0.0), (1.0, 0.0, 0.0), RADIUS_M), r"start must have shape \[3\]"),
        (lambda: rs.all_words(np.zeros((2, 3)), (1.0, 0.0, 0.0), RADIUS_M), r"start must have shape \[3\], got \(2, 3\)"),
        (lambda: rs.all_words((0.0, 0.0, 0.0), (math.nan, 0.0, 0.0), RADIUS_M), "goal must be a finite pose"),
        (lambda: rs.dubins_all_words((0.0, math.inf, 0.0), (1.0, 0.0, 0.0), RADIUS_M), "start must be a finite pose"),
        (lambda: rs.all_words((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.0), "radius_m must be positive"),
        (lambda: rs.shortest_length((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -1.0), "radius_m must be positive"),
        (lambda: rs.shortest_lengths(np.zeros((4, 2)), np.zeros(3), RADIUS_M), r"starts must have shape \[3\] or \[N, 3\], got \(4, 2\)"),
        (lambda: rs.shortest_lengths(np.zeros((4, 3)), np.zeros((3, 3)), RADIUS_M), "do not broadcast"),
        (lambda: rs.shortest_lengths(np.zeros(3), np.array([[0.0, 0.0, 0.0], [1.0, math.nan, 0.0]]), RADIUS_M), r"goals\[1\] must be a finite pose"),
        (lambda: rs.shortest_lengths(np.zeros(3), np.zeros(3), math.nan), "radius_m must be positive"),
        (lambda: rs.sample_path((0.0, 0.0, 0.0), rs.RSPath("Sp", (rs.Segment("S", 1.0),), RADIUS_M), 0.0), "max_spacing_m must be positive"),
        (lambda: rs.sample_path((0.0, 0.0, 0.0), rs.RSPath("Xp", (rs.Segment("X", 1.0),), RADIUS_M)), "unknown segment kind 'X'"),
        (lambda: rs.sample_path((0.0, 0.0, 0.0), rs.RSPath("Sp", (rs.Segment("S", math.inf),), RADIUS_M)), "segment length_m must be finite"),
        (lambda: rs.sample_path((0.0, 0.0, 0.0), rs.RSPath("Lp", (rs.Segment("L", 1.0),), 0.0)), "radius_m must be positive"),
        (lambda: rs.sample_path((0.0, 0.0, 0.0), rs.RSPath("Sp", (rs.Segment("S", 1e12),), RADIUS_M), 1e-6), "more than 1e9 samples"),
        (lambda: rs.sample_path((math.nan, 0.0, 0.0), rs.RSPath("Sp", (rs.Segment("S", 1.0),), RADIUS_M)), "start must be a finite pose"),
        (lambda: rs.sample_paths(np.zeros((3, 3)), [rs.RSPath("Sp", (rs.Segment("S", 1.0),), RADIUS_M)] * 2), r"one per path \(2\), got \(3, 3\)"),
    ],
)  # fmt: skip
def test_malformed_input_is_refused_by_name(call, message):
    with pytest.raises(ValueError, match=message):
        call()
