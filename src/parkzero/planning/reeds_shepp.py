"""Reeds–Shepp and Dubins shortest paths for a car-like robot with a minimum turning radius.

A typed facade over the compiled core (``parkzero._core``, C++ in src/parkzero/core/): the words
of every pair, their lengths, the batched shortest lengths of the heuristic and the sampling of
the goal shots run there; this module holds the path types the planners build from them.

Pose convention: ``(x_m, y_m, yaw_rad)`` of the rear-axle centre. Segment lengths are signed
metres (negative = reverse gear); curvature is positive for a left (counter-clockwise) turn
when driving forward, so heading change = curvature * signed length for every gear.

The core evaluates Reeds & Shepp (1990) as OMPL's ``ReedsSheppStateSpace`` does: 44 candidate
evaluations (eight base formulas under timeflip / reflect, CCC and CCSC also backwards) that
cover every word of the sufficient family. Its results are bit-identical to the pure-Python
implementation it replaced (tests/core/reeds_shepp_reference.py, the tests' oracle).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

try:
    from parkzero import _core
except ImportError as err:  # no build: the planners cannot run without it
    raise ImportError(
        f"parkzero._core (the compiled planning core) does not load ({err}); build it with "
        "`make setup` (pip install -e .) or `python setup.py build_ext --inplace`"
    ) from err

__all__ = [
    "GEAR_EPS_M",
    "RSPath",
    "SampledPath",
    "Segment",
    "Word",
    "all_paths",
    "all_words",
    "dubins_all_paths",
    "dubins_all_words",
    "dubins_shortest_length",
    "sample_path",
    "sample_paths",
    "shortest_length",
    "shortest_lengths",
    "shortest_path",
    "word_path",
]

# The calling convention this module speaks; a build from other sources is refused.
_CORE_VERSION = 2
if getattr(_core, "CORE_VERSION", None) != _CORE_VERSION:
    raise ImportError(
        f"parkzero._core is a stale build (version {getattr(_core, 'CORE_VERSION', None)}, this "
        f"code needs {_CORE_VERSION}): rebuild it with `make setup`"
    )

# Segments shorter than this are treated as absent when counting gear changes (formula noise).
GEAR_EPS_M: float = _core.GEAR_EPS_M

Pose = Sequence[float] | np.ndarray


@dataclass(frozen=True, slots=True)
class Segment:
    """One primitive of a path: an arc ("L"/"R") or straight ("S") with signed length."""

    kind: str
    length_m: float

    @property
    def gear(self) -> int:
        """+1 forward, -1 reverse (a signed zero keeps its sign)."""
        return 1 if math.copysign(1.0, self.length_m) > 0 else -1


@dataclass(frozen=True, slots=True)
class RSPath:
    """A Reeds–Shepp (or Dubins) word with its signed segment lengths in metres."""

    word: str
    segments: tuple[Segment, ...]
    radius_m: float

    @property
    def length_m(self) -> float:
        """Total driven distance: sum of absolute segment lengths."""
        return float(sum(abs(s.length_m) for s in self.segments))

    @property
    def gear_changes(self) -> int:
        """Number of forward/reverse switches between consecutive non-degenerate segments."""
        gears = [s.gear for s in self.segments if abs(s.length_m) > GEAR_EPS_M]
        return sum(1 for a, b in zip(gears, gears[1:], strict=False) if a != b)


@dataclass(frozen=True, slots=True)
class SampledPath:
    """Densely sampled poses along a path with per-pose gear and curvature."""

    poses: np.ndarray
    gears: np.ndarray
    steer_curvature: np.ndarray
    length_m: float


# A candidate word before it becomes an RSPath: (segment kinds, signed lengths in metres, total
# driven length, summed in segment order like RSPath.length_m, so sorting by either gives one
# order). Goal connection ranks a few dozen of these per node and builds paths for the best few
# only: building Segment/RSPath objects costs more than solving the formulas.
Word = tuple[str, tuple[float, ...], float]


def word_path(word: Word, radius_m: float) -> RSPath:
    """The RSPath of a candidate from `all_words` / `dubins_all_words`."""
    kinds, lengths_m, _ = word
    segments = tuple(Segment(k, ln) for k, ln in zip(kinds, lengths_m, strict=True))
    name = "".join(k + ("p" if s.gear > 0 else "m") for k, s in zip(kinds, segments, strict=True))
    return RSPath(name, segments, float(radius_m))


def all_words(start: Pose, goal: Pose, radius_m: float) -> list[Word]:
    """Every feasible Reeds–Shepp candidate (44 evaluations) from start to goal, by length (ties
    in evaluation order), as plain tuples; `all_paths` is the same list as RSPath objects."""
    return _core.rs_words(start, goal, radius_m)


def all_paths(start: Pose, goal: Pose, radius_m: float) -> list[RSPath]:
    """Every feasible Reeds–Shepp candidate (44 evaluations) from start to goal, by length."""
    return [word_path(w, radius_m) for w in all_words(start, goal, radius_m)]


def shortest_path(start: Pose, goal: Pose, radius_m: float) -> RSPath | None:
    """The shortest Reeds–Shepp path from start to goal (None only for degenerate input)."""
    words = all_words(start, goal, radius_m)
    return word_path(words[0], radius_m) if words else None


def shortest_length(start: Pose, goal: Pose, radius_m: float) -> float:
    """Shortest Reeds–Shepp length in metres, as `shortest_lengths` computes it for one pair.

    It can differ from the shortest word's length in the last bit: the heuristic sums each
    family's arcs in its own order (e.g. |t| + 2|u| + |v|), the words in segment order.
    """
    return _core.rs_shortest_length(start, goal, radius_m)


def shortest_lengths(starts: np.ndarray, goals: np.ndarray, radius_m: float) -> np.ndarray:
    """Shortest Reeds–Shepp lengths (m) [N] for N start/goal pairs ([N, 3] each); either side
    may be a single pose [3]."""
    return _core.rs_shortest_lengths(starts, goals, radius_m)


def sample_path(start: Pose, path: RSPath, max_spacing_m: float = 0.1) -> SampledPath:
    """Poses along ``path`` from ``start``, integrated exactly per segment, junctions included.

    Segments of formula noise (|length| <= GEAR_EPS_M) move the pose but emit no samples; the
    first pose takes the gear and curvature of the first real segment; yaw is wrapped.
    """
    return sample_paths(start, [path], max_spacing_m)[0]


def sample_paths(
    start: Pose | np.ndarray, paths: Sequence[RSPath], max_spacing_m: float = 0.1
) -> list[SampledPath]:
    """``sample_path`` for several words in one call to the core.

    `start` is one pose for every word, or one per word [len(paths), 3] (goal shots of several
    nodes searching forward start at the nodes). The results are views of one array per field.
    """
    poses, gears, curvature, bounds = _core.sample_paths(start, paths, max_spacing_m)
    return [
        SampledPath(poses[lo:hi], gears[lo:hi], curvature[lo:hi], path.length_m)
        for (lo, hi), path in zip(pairwise(bounds), paths, strict=True)
    ]


def dubins_all_words(start: Pose, goal: Pose, radius_m: float) -> list[Word]:
    """The feasible forward-only Dubins words (of LSL, RSR, LSR, RSL, LRL, RLR), by length, as
    plain tuples (see `all_words`)."""
    return _core.dubins_words(start, goal, radius_m)


def dubins_all_paths(start: Pose, goal: Pose, radius_m: float) -> list[RSPath]:
    """The feasible forward-only Dubins words (of LSL, RSR, LSR, RSL, LRL, RLR), by length."""
    return [word_path(w, radius_m) for w in dubins_all_words(start, goal, radius_m)]


def dubins_shortest_length(start: Pose, goal: Pose, radius_m: float) -> float:
    """Shortest forward-only Dubins length in metres."""
    words = dubins_all_words(start, goal, radius_m)
    return words[0][2] if words else math.inf
