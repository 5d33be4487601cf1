"""Time Reeds–Shepp / Dubins calls: the compiled core (parkzero._core through
parkzero.planning.reeds_shepp) against the pure-Python code it replaced (tests/core/
reeds_shepp_reference.py, the tests' oracle), and OMPL's distance where ompl is installed.

    .venv/bin/python benchmarks/bench_reeds_shepp.py [--pairs 300] [--repeats 3] [--out DIR]

On --pairs random pairs as the planners pose them (goal 0-40 m away, any headings, radius 4.5 m):
µs per all_words / dubins_all_words / shortest_length call; per pair of one shortest_lengths call
on batches of 32 (a node's children) and of all pairs; per sample_paths call on the three
cheapest words of a pair at 0.1 m (a goal shot's max_connect_words), and a whole goal shot's
enumeration (all_words, RSPath of the three shortest, sample_paths). Best of --repeats passes
after one untimed pass (harness.time_calls). Also checks that both give the same words, lengths and
poses (the tests do so at length). Writes DIR/reeds_shepp.json and DIR/reeds_shepp.md, and prints
the table.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path
from types import ModuleType

import harness
import numpy as np

from parkzero.planning import reeds_shepp as core

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "core"))
import reeds_shepp_reference as oracle  # noqa: E402

RADIUS_M = 4.5
SPACING_M = 0.1
WORDS_PER_SHOT = 3


def _pairs(n: int, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    starts = np.column_stack([rng.uniform(0.0, 60.0, (n, 2)), rng.uniform(-math.pi, math.pi, n)])
    dist, bearing = rng.uniform(0.0, 40.0, n), rng.uniform(-math.pi, math.pi, n)
    goals = starts + np.column_stack(
        [dist * np.cos(bearing), dist * np.sin(bearing), rng.uniform(-math.pi, math.pi, n)]
    )
    return starts, goals


def _best_us(fn: Callable[[], object], calls: int, repeats: int) -> float:
    """µs per call: the best of `repeats` timed passes of `fn` (which makes `calls` calls)."""
    return 1e6 * min(harness.time_calls(fn, repeats)) / calls


def _shot(rs, start: np.ndarray, goal: np.ndarray) -> list:
    """A goal shot's Reeds–Shepp work: every word, paths of the shortest few, their samples."""
    words = rs.all_words(start, goal, RADIUS_M)[:WORDS_PER_SHOT]
    return rs.sample_paths(start, [core.word_path(w, RADIUS_M) for w in words], SPACING_M)


def _check_equal(starts: np.ndarray, goals: np.ndarray) -> None:
    for s, g in zip(starts, goals, strict=True):
        assert core.all_words(s, g, RADIUS_M) == oracle.all_words(s, g, RADIUS_M)
        for a, b in zip(_shot(core, s, g), _shot(oracle, s, g), strict=True):
            assert np.array_equal(a.poses, b.poses) and np.array_equal(a.gears, b.gears)
    lengths = core.shortest_lengths(starts, goals, RADIUS_M)
    assert np.array_equal(lengths, oracle.shortest_lengths(starts, goals, RADIUS_M))


def _ompl_us(starts: np.ndarray, goals: np.ndarray, repeats: int) -> float | None:
    try:
        from ompl import base as ob
    except ImportError:
        return None
    space = ob.ReedsSheppStateSpace(RADIUS_M)

    def state(pose: list[float]):
        st = space.allocState()
        st.setXY(pose[0], pose[1])
        st.setYaw(pose[2])
        return st

    # States made beforehand: the timed loop is the distance calls alone, as a C++ caller's.
    pairs = [(state(s), state(g)) for s, g in zip(starts.tolist(), goals.tolist(), strict=True)]

    def run() -> None:
        for a, b in pairs:
            space.distance(a, b)

    return _best_us(run, len(pairs), repeats)


def main(argv: list[str] | None = None) -> None:
    parser = harness.parser(__doc__)
    parser.add_argument("--pairs", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default="bench-out/reeds_shepp")
    args = parser.parse_args(argv)
    if args.pairs < 1 or args.repeats < 1:
        parser.error(f"--pairs and --repeats must be >= 1, got {args.pairs}, {args.repeats}")
    starts, goals = _pairs(args.pairs)
    n = len(starts)
    _check_equal(starts, goals)
    pairs = list(zip(starts, goals, strict=True))
    shots = [
        [core.word_path(w, RADIUS_M) for w in core.all_words(s, g, RADIUS_M)[:WORDS_PER_SHOT]]
        for s, g in pairs
    ]
    batches = [(starts[i : i + 32], goals[i : i + 32]) for i in range(0, n, 32)]
    # One pass over every pair (or batch) with a module, either the oracle or the core.
    passes: dict[str, Callable[[ModuleType], object]] = {
        "all_words, per pair": lambda rs: [rs.all_words(s, g, RADIUS_M) for s, g in pairs],
        "dubins_all_words, per pair": lambda rs: [
            rs.dubins_all_words(s, g, RADIUS_M) for s, g in pairs
        ],
        "shortest_length, per pair": lambda rs: [
            rs.shortest_length(s, g, RADIUS_M) for s, g in pairs
        ],
        "shortest_lengths, batches of 32, per pair": lambda rs: [
            rs.shortest_lengths(s, g, RADIUS_M) for s, g in batches
        ],
        f"shortest_lengths, one batch of {n}, per pair": lambda rs: rs.shortest_lengths(
            starts, goals, RADIUS_M
        ),
        f"sample_paths, {WORDS_PER_SHOT} words at {SPACING_M} m, per call": lambda rs: [
            rs.sample_paths(s, w, SPACING_M) for s, w in zip(starts, shots, strict=True)
        ],
        f"goal shot (all_words + {WORDS_PER_SHOT} paths sampled), per shot": lambda rs: [
            _shot(rs, s, g) for s, g in pairs
        ],
    }
    title = f"{n} pairs, 0-40 m, radius {RADIUS_M} m; best of {args.repeats}; identical results"
    timings = []
    for label, one_pass in passes.items():
        py_us = _best_us(partial(one_pass, oracle), n, args.repeats)
        core_us = _best_us(partial(one_pass, core), n, args.repeats)
        timings.append({"call": label, "python_us": py_us, "core_us": core_us})
    rows = [
        [
            t["call"],
            f"{t['python_us']:.2f}",
            f"{t['core_us']:.2f}",
            f"{t['python_us'] / t['core_us']:.0f}x",
        ]
        for t in timings
    ]
    text = (
        title + "\n\n" + harness.markdown_table(["call", "Python µs", "core µs", "speed-up"], rows)
    )
    ompl = _ompl_us(starts, goals, args.repeats)
    if ompl is not None:
        text += (
            f"\n\nOMPL ReedsSheppStateSpace.distance (called from Python), per pair: {ompl:.2f} µs"
        )
    settings = {"pairs": n, "repeats": args.repeats, "radius_m": RADIUS_M, "spacing_m": SPACING_M}
    doc = {"settings": settings, "timings": timings, "ompl_distance_us": ompl}
    harness.write_results(args.out, "reeds_shepp", doc, text)


if __name__ == "__main__":
    main()
