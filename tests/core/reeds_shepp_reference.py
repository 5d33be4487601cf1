"""The pure-Python Reeds–Shepp and Dubins implementation the compiled core replaced: its oracle.

parkzero.planning.reeds_shepp (over parkzero._core) must return what this returns, bit for bit:
the same words in the same order with the same lengths, the same batched shortest lengths
(`shortest_lengths`) and the same sampled poses, so that a planner on the core decides as it did
on this code (tests/core/test_reeds_shepp_core.py checks it). The types are the facade's.

The formulation follows Reeds & Shepp (1990) in the form popularised by OMPL's
``ReedsSheppStateSpace``: the goal is expressed in the start frame and scaled by ``1/radius``,
then eight base formulas (families CSC, CCC, CCCC, CCSC, CCSCC) are evaluated under the
timeflip / reflect / timeflip+reflect transforms, and CCC and CCSC additionally "backwards".

Two evaluators of the same maths: plain scalar functions (``_scalar_*``, for ``all_words`` and
``shortest_length``) and numpy functions (``_vec_*``) that evaluate every family across ``N``
pose pairs at once for ``shortest_lengths``, the planners' heuristic. Their length sums round
differently (e.g. |t| + |u| + |-u| + |v| against |t| + 2|u| + |v|): the core's words follow the
first, its shortest lengths, one pair or many, the second (within 1e-9 of ``shortest_length``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from parkzero.planning.reeds_shepp import GEAR_EPS_M, Pose, RSPath, SampledPath, Segment, Word
from parkzero.vehicle import wrap_angle

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
# Feasibility slack on the sign constraints of t/u/v; same value as OMPL so results agree there.
_ZERO = 10.0 * np.finfo(float).eps
# Dubins arcs this close to a full turn are snapped to zero; fp noise would add a 2*pi loop.
_DUBINS_SNAP_RAD = 1e-10


# --------------------------------------------------------------------------------------------
# Scalar reference formulas (normalised: radius 1, start at origin facing +x).
# Each returns (t, u, v) or None. Names follow Reeds & Shepp: p/m = forward/backward, u = arc
# that shares its length with a neighbour.
# --------------------------------------------------------------------------------------------


def _mod2pi(x: float) -> float:
    """Wrap to [-pi, pi] the way OMPL does (fmod based), so feasibility tests match it."""
    v = math.fmod(x, _TWO_PI)
    if v < -_PI:
        v += _TWO_PI
    elif v > _PI:
        v -= _TWO_PI
    return v


def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _mod2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _mod2pi(t1 + _PI) if t2 < 0 else _mod2pi(t1)
    return tau, _mod2pi(tau - u + v - phi)


def _scalar_lpsplp(x: float, y: float, phi: float):
    """Formula 8.1: L+ S+ L+."""
    xi, eta = x - math.sin(phi), y - 1.0 + math.cos(phi)
    u, t = math.sqrt(xi * xi + eta * eta), math.atan2(eta, xi)
    if t >= -_ZERO:
        v = _mod2pi(phi - t)
        if v >= -_ZERO:
            return t, u, v
    return None


def _scalar_lpsprp(x: float, y: float, phi: float):
    """Formula 8.2: L+ S+ R+."""
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    u1 = xi * xi + eta * eta
    if u1 >= 4.0:
        u = math.sqrt(u1 - 4.0)
        t = _mod2pi(math.atan2(eta, xi) + math.atan2(2.0, u))
        v = _mod2pi(t - phi)
        if t >= -_ZERO and v >= -_ZERO:
            return t, u, v
    return None


def _scalar_lprml(x: float, y: float, phi: float):
    """Formulas 8.3/8.4: L+ R- L(either gear)."""
    xi, eta = x - math.sin(phi), y - 1.0 + math.cos(phi)
    u1 = math.sqrt(xi * xi + eta * eta)
    if u1 <= 4.0:
        u = -2.0 * math.asin(0.25 * u1)
        t = _mod2pi(math.atan2(eta, xi) + 0.5 * u + _PI)
        v = _mod2pi(phi - t + u)
        if t >= -_ZERO and u <= _ZERO:
            return t, u, v
    return None


def _scalar_lpruplumrm(x: float, y: float, phi: float):
    """Formula 8.7: L+ R+u L-u R-."""
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = 0.25 * (2.0 + math.sqrt(xi * xi + eta * eta))
    if rho <= 1.0:
        u = math.acos(rho)
        t, v = _tau_omega(u, -u, xi, eta, phi)
        if t >= -_ZERO and v <= _ZERO:
            return t, u, v
    return None


def _scalar_lprumlumrp(x: float, y: float, phi: float):
    """Formula 8.8: L+ R-u L-u R+."""
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if 0.0 <= rho <= 1.0:
        u = -math.acos(rho)
        if u >= -_HALF_PI:
            t, v = _tau_omega(u, u, xi, eta, phi)
            if t >= -_ZERO and v >= -_ZERO:
                return t, u, v
    return None


def _scalar_lprmsmlm(x: float, y: float, phi: float):
    """Formula 8.9: L+ R-(pi/2) S- L-."""
    xi, eta = x - math.sin(phi), y - 1.0 + math.cos(phi)
    rho = math.sqrt(xi * xi + eta * eta)
    if rho >= 2.0:
        r = math.sqrt(rho * rho - 4.0)
        u = 2.0 - r
        t = _mod2pi(math.atan2(eta, xi) + math.atan2(r, -2.0))
        v = _mod2pi(phi - _HALF_PI - t)
        if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
            return t, u, v
    return None


def _scalar_lprmsmrm(x: float, y: float, phi: float):
    """Formula 8.10: L+ R-(pi/2) S- R-."""
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = math.sqrt(eta * eta + xi * xi)
    if rho >= 2.0:
        t = math.atan2(xi, -eta)
        u = 2.0 - rho
        v = _mod2pi(t + _HALF_PI - phi)
        if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
            return t, u, v
    return None


def _scalar_lprmslmrp(x: float, y: float, phi: float):
    """Formula 8.11: L+ R-(pi/2) S- L-(pi/2) R+."""
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = math.sqrt(xi * xi + eta * eta)
    if rho >= 2.0:
        u = 4.0 - math.sqrt(rho * rho - 4.0)
        if u <= _ZERO:
            t = _mod2pi(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
            v = _mod2pi(t - phi)
            if t >= -_ZERO and v >= -_ZERO:
                return t, u, v
    return None


@dataclass(frozen=True, slots=True)
class _Family:
    """A base formula, its segment kinds and how (t, u, v) map to normalised segment lengths."""

    name: str
    solve: Callable[[float, float, float], tuple[float, float, float] | None]
    kinds: str
    lengths: Callable[[float, float, float], tuple[float, ...]]
    backwards: bool


_FAMILIES: tuple[_Family, ...] = (
    _Family("LpSpLp", _scalar_lpsplp, "LSL", lambda t, u, v: (t, u, v), False),
    _Family("LpSpRp", _scalar_lpsprp, "LSR", lambda t, u, v: (t, u, v), False),
    _Family("LpRmL", _scalar_lprml, "LRL", lambda t, u, v: (t, u, v), True),
    _Family("LpRupLumRm", _scalar_lpruplumrm, "LRLR", lambda t, u, v: (t, u, -u, v), False),
    _Family("LpRumLumRp", _scalar_lprumlumrp, "LRLR", lambda t, u, v: (t, u, u, v), False),
    _Family("LpRmSmLm", _scalar_lprmsmlm, "LRSL", lambda t, u, v: (t, -_HALF_PI, u, v), True),
    _Family("LpRmSmRm", _scalar_lprmsmrm, "LRSR", lambda t, u, v: (t, -_HALF_PI, u, v), True),
    _Family(
        "LpRmSLmRp",
        _scalar_lprmslmrp,
        "LRSLR",
        lambda t, u, v: (t, -_HALF_PI, u, -_HALF_PI, v),
        False,
    ),
)

_SWAP_LR = str.maketrans("LR", "RL")


def _normalise(start: Pose, goal: Pose, radius_m: float) -> tuple[float, float, float]:
    """Goal in the start frame, scaled to a unit turning radius."""
    x1, y1, th1 = (float(v) for v in start)
    x2, y2, th2 = (float(v) for v in goal)
    dx, dy = x2 - x1, y2 - y1
    c, s = math.cos(th1), math.sin(th1)
    return (c * dx + s * dy) / radius_m, (-s * dx + c * dy) / radius_m, th2 - th1


def _transformed_inputs(x: float, y: float, phi: float, backwards: bool):
    """Yield (x, y, phi, timeflip, reflect, backwards) for every transform of one family."""
    sets = [(x, y, False)]
    if backwards:
        # Reversing the word maps the goal into its own frame, mirrored (OMPL's xb/yb).
        c, s = math.cos(phi), math.sin(phi)
        sets.append((x * c + y * s, x * s - y * c, True))
    for bx, by, back in sets:
        yield bx, by, phi, False, False, back
        yield -bx, by, -phi, True, False, back
        yield bx, -by, -phi, False, True, back
        yield -bx, -by, phi, True, True, back


def _candidate(kinds: str, lengths_norm: Sequence[float], radius_m: float) -> Word:
    lengths_m = tuple(ln * radius_m for ln in lengths_norm)
    # Summed in segment order, left to right as the core sums (sum() compensates from Python
    # 3.12 on, which would make the two differ in the last bit there).
    total = 0.0
    for ln in lengths_m:
        total += abs(ln)
    return kinds, lengths_m, total


def all_words(start: Pose, goal: Pose, radius_m: float) -> list[Word]:
    """Every feasible Reeds–Shepp candidate (44 evaluations) from start to goal, by length."""
    x, y, phi = _normalise(start, goal, radius_m)
    words: list[Word] = []
    for fam in _FAMILIES:
        for tx, ty, tphi, timeflip, reflect, back in _transformed_inputs(x, y, phi, fam.backwards):
            sol = fam.solve(tx, ty, tphi)
            if sol is None:
                continue
            lengths = fam.lengths(*sol)
            kinds = fam.kinds
            if back:
                lengths, kinds = lengths[::-1], kinds[::-1]
            if reflect:
                kinds = kinds.translate(_SWAP_LR)
            if timeflip:
                lengths = tuple(-ln for ln in lengths)
            words.append(_candidate(kinds, lengths, radius_m))
    words.sort(key=lambda w: w[2])
    return words


def _family_norm_length(fam: _Family, t: float, u: float, v: float) -> float:
    return sum(abs(ln) for ln in fam.lengths(t, u, v))


def shortest_length(start: Pose, goal: Pose, radius_m: float) -> float:
    """Shortest Reeds–Shepp length in metres (scalar reference, no path objects built)."""
    x, y, phi = _normalise(start, goal, radius_m)
    best = math.inf
    for fam in _FAMILIES:
        for tx, ty, tphi, _, _, _ in _transformed_inputs(x, y, phi, fam.backwards):
            sol = fam.solve(tx, ty, tphi)
            if sol is not None:
                best = min(best, _family_norm_length(fam, *sol))
    return best * radius_m


# --------------------------------------------------------------------------------------------
# Vectorised formulas: same maths on arrays of any shape. Inputs are clamped before sqrt /
# asin / acos so infeasible entries stay finite; each returns the normalised length with inf
# where the candidate is infeasible.
# --------------------------------------------------------------------------------------------


def _vmod2pi(x: np.ndarray) -> np.ndarray:
    v = np.fmod(x, _TWO_PI)
    v = np.where(v < -_PI, v + _TWO_PI, v)
    return np.where(v > _PI, v - _TWO_PI, v)


def _vtau_omega(u, v, xi, eta, phi):
    delta = _vmod2pi(u - v)
    a = np.sin(u) - np.sin(delta)
    b = np.cos(u) - np.cos(delta) - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (np.cos(delta) - np.cos(v) - np.cos(u)) + 3.0
    tau = _vmod2pi(np.where(t2 < 0, t1 + _PI, t1))
    return tau, _vmod2pi(tau - u + v - phi)


def _vlen(valid: np.ndarray, length: np.ndarray) -> np.ndarray:
    return np.where(valid, length, np.inf)


def _vec_lpsplp(x, y, phi, sphi, cphi):
    xi, eta = x - sphi, y - 1.0 + cphi
    u, t = np.sqrt(xi * xi + eta * eta), np.arctan2(eta, xi)
    v = _vmod2pi(phi - t)
    return _vlen((t >= -_ZERO) & (v >= -_ZERO), np.abs(t) + u + np.abs(v))


def _vec_lpsprp(x, y, phi, sphi, cphi):
    xi, eta = x + sphi, y - 1.0 - cphi
    u1 = xi * xi + eta * eta
    u = np.sqrt(np.maximum(u1 - 4.0, 0.0))
    t = _vmod2pi(np.arctan2(eta, xi) + np.arctan2(2.0, u))
    v = _vmod2pi(t - phi)
    return _vlen((u1 >= 4.0) & (t >= -_ZERO) & (v >= -_ZERO), np.abs(t) + u + np.abs(v))


def _vec_lprml(x, y, phi, sphi, cphi):
    xi, eta = x - sphi, y - 1.0 + cphi
    u1 = np.sqrt(xi * xi + eta * eta)
    u = -2.0 * np.arcsin(np.minimum(0.25 * u1, 1.0))
    t = _vmod2pi(np.arctan2(eta, xi) + 0.5 * u + _PI)
    v = _vmod2pi(phi - t + u)
    return _vlen((u1 <= 4.0) & (t >= -_ZERO) & (u <= _ZERO), np.abs(t) + np.abs(u) + np.abs(v))


def _vec_lpruplumrm(x, y, phi, sphi, cphi):
    xi, eta = x + sphi, y - 1.0 - cphi
    rho = 0.25 * (2.0 + np.sqrt(xi * xi + eta * eta))
    u = np.arccos(np.minimum(rho, 1.0))
    t, v = _vtau_omega(u, -u, xi, eta, phi)
    valid = (rho <= 1.0) & (t >= -_ZERO) & (v <= _ZERO)
    return _vlen(valid, np.abs(t) + 2.0 * np.abs(u) + np.abs(v))


def _vec_lprumlumrp(x, y, phi, sphi, cphi):
    xi, eta = x + sphi, y - 1.0 - cphi
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    u = -np.arccos(np.clip(rho, 0.0, 1.0))
    t, v = _vtau_omega(u, u, xi, eta, phi)
    valid = (rho >= 0.0) & (rho <= 1.0) & (u >= -_HALF_PI) & (t >= -_ZERO) & (v >= -_ZERO)
    return _vlen(valid, np.abs(t) + 2.0 * np.abs(u) + np.abs(v))


def _vec_lprmsmlm(x, y, phi, sphi, cphi):
    xi, eta = x - sphi, y - 1.0 + cphi
    rho = np.sqrt(xi * xi + eta * eta)
    r = np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    u = 2.0 - r
    t = _vmod2pi(np.arctan2(eta, xi) + np.arctan2(r, -2.0))
    v = _vmod2pi(phi - _HALF_PI - t)
    valid = (rho >= 2.0) & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO)
    return _vlen(valid, np.abs(t) + np.abs(u) + np.abs(v) + _HALF_PI)


def _vec_lprmsmrm(x, y, phi, sphi, cphi):
    xi, eta = x + sphi, y - 1.0 - cphi
    rho = np.sqrt(eta * eta + xi * xi)
    t = np.arctan2(xi, -eta)
    u = 2.0 - rho
    v = _vmod2pi(t + _HALF_PI - phi)
    valid = (rho >= 2.0) & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO)
    return _vlen(valid, np.abs(t) + np.abs(u) + np.abs(v) + _HALF_PI)


def _vec_lprmslmrp(x, y, phi, sphi, cphi):
    xi, eta = x + sphi, y - 1.0 - cphi
    rho = np.sqrt(xi * xi + eta * eta)
    u = 4.0 - np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    t = _vmod2pi(np.arctan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _vmod2pi(t - phi)
    valid = (rho >= 2.0) & (u <= _ZERO) & (t >= -_ZERO) & (v >= -_ZERO)
    return _vlen(valid, np.abs(t) + np.abs(u) + np.abs(v) + _PI)


# (vectorised formula, evaluate on backwards transforms too)
_VEC_FAMILIES = (
    (_vec_lpsplp, False),
    (_vec_lpsprp, False),
    (_vec_lprml, True),
    (_vec_lpruplumrm, False),
    (_vec_lprumlumrp, False),
    (_vec_lprmsmlm, True),
    (_vec_lprmsmrm, True),
    (_vec_lprmslmrp, False),
)


def _as_pose_array(p, name: str) -> np.ndarray:
    a = np.asarray(p, dtype=float)
    if a.shape[-1:] != (3,) or a.ndim > 2:
        raise ValueError(f"{name} must have shape [3] or [N, 3], got {a.shape}")
    return a.reshape(-1, 3)


def shortest_lengths(starts: np.ndarray, goals: np.ndarray, radius_m: float) -> np.ndarray:
    """Shortest Reeds–Shepp lengths (m) for N start/goal pairs; either side may be a single pose."""
    s = _as_pose_array(starts, "starts")
    g = _as_pose_array(goals, "goals")
    s, g = np.broadcast_arrays(s, g)
    dx, dy = g[:, 0] - s[:, 0], g[:, 1] - s[:, 1]
    c, sn = np.cos(s[:, 2]), np.sin(s[:, 2])
    x = (c * dx + sn * dy) / radius_m
    y = (-sn * dx + c * dy) / radius_m
    phi = g[:, 2] - s[:, 2]
    sphi, cphi = np.sin(phi), np.cos(phi)
    xb = x * cphi + y * sphi
    yb = x * sphi - y * cphi
    # Rows: identity, timeflip, reflect, timeflip+reflect; then the same four for "backwards".
    # sin(-phi) = -sin(phi) and cos(-phi) = cos(phi), so trig is computed once.
    xs = np.stack([x, -x, x, -x, xb, -xb, xb, -xb])
    ys = np.stack([y, y, -y, -y, yb, yb, -yb, -yb])
    ps = np.stack([phi, -phi, -phi, phi] * 2)
    ss = np.stack([sphi, -sphi, -sphi, sphi] * 2)
    cs = np.broadcast_to(cphi, xs.shape)
    best = np.full(x.shape, np.inf)
    for fn, backwards in _VEC_FAMILIES:
        rows = slice(None) if backwards else slice(0, 4)
        lengths = fn(xs[rows], ys[rows], ps[rows], ss[rows], cs[rows])
        np.minimum(best, lengths.min(axis=0), out=best)
    return best * radius_m


# --------------------------------------------------------------------------------------------
# Sampling
# --------------------------------------------------------------------------------------------


def _curvature(kind: str, radius_m: float) -> float:
    if kind == "L":
        return 1.0 / radius_m
    if kind == "R":
        return -1.0 / radius_m
    if kind == "S":
        return 0.0
    raise ValueError(f"unknown segment kind {kind!r}")


def _advance(x0: float, y0: float, th0: float, s: np.ndarray, kappa: float):
    """Exact pose after signed arc length(s) ``s`` on a constant-curvature segment."""
    if kappa == 0.0:
        return x0 + s * math.cos(th0), y0 + s * math.sin(th0), np.full(np.shape(s), th0)
    th = th0 + kappa * s
    return x0 + (np.sin(th) - math.sin(th0)) / kappa, y0 - (np.cos(th) - math.cos(th0)) / kappa, th


def sample_path(start: Pose, path: RSPath, max_spacing_m: float = 0.1) -> SampledPath:
    """Poses along ``path`` from ``start``, integrated exactly per segment, junctions included."""
    if max_spacing_m <= 0:
        raise ValueError("max_spacing_m must be positive")
    x0, y0, th0 = (float(v) for v in start)
    xs, ys, ths = [np.array([x0])], [np.array([y0])], [np.array([th0])]
    live = [s for s in path.segments if abs(s.length_m) > GEAR_EPS_M]
    first = live[0] if live else (path.segments[0] if path.segments else Segment("S", 0.0))
    gears = [np.array([first.gear], dtype=np.int8)]
    kappas = [np.array([_curvature(first.kind, path.radius_m)])]
    for seg in path.segments:
        length_m = seg.length_m
        kappa = _curvature(seg.kind, path.radius_m)
        if abs(length_m) <= GEAR_EPS_M:
            # Formula-noise segments still move the pose (keeps the end exact) but emit no
            # samples, so they cannot inject a spurious one-pose gear or steering flip.
            x1, y1, th1 = _advance(x0, y0, th0, np.array([length_m]), kappa)
            x0, y0, th0 = float(x1[0]), float(y1[0]), float(th1[0])
            continue
        n = max(1, math.ceil(abs(length_m) / max_spacing_m))
        # k/n is exactly 1 at k = n, so the segment end is hit exactly rather than approximately.
        x, y, th = _advance(x0, y0, th0, length_m * (np.arange(1, n + 1) / n), kappa)
        xs.append(x)
        ys.append(y)
        ths.append(th)
        gears.append(np.full(n, seg.gear, dtype=np.int8))
        kappas.append(np.full(n, kappa))
        # Continue from the exact segment end; unwrapped yaw avoids wrap jumps inside arcs.
        x0, y0, th0 = float(x[-1]), float(y[-1]), float(th[-1])
    poses = np.column_stack([np.concatenate(xs), np.concatenate(ys), np.concatenate(ths)])
    # Trailing noise segments were folded into the pose only; land the last sample on the end.
    poses[-1] = (x0, y0, th0)
    poses[:, 2] = wrap_angle(poses[:, 2])
    return SampledPath(
        poses=poses,
        gears=np.concatenate(gears),
        steer_curvature=np.concatenate(kappas),
        length_m=path.length_m,
    )


def sample_paths(
    start: Pose | np.ndarray, paths: Sequence[RSPath], max_spacing_m: float = 0.1
) -> list[SampledPath]:
    """``sample_path`` for several words, vectorised over all their samples.

    `start` is one pose for every word, or one per word [len(paths), 3] (goal shots of several
    nodes searching forward start at the nodes).

    Connection tests sample a few words per node; per word and segment the scalar version pays a
    handful of small numpy calls. Here a scalar pass walks the segment ends (a few dozen floats),
    then one batch of array operations fills every sample of every word. Equal to ``sample_path``
    word by word up to rounding (the tests check it).
    """
    if max_spacing_m <= 0:
        raise ValueError("max_spacing_m must be positive")
    if not paths:
        return []
    starts = np.broadcast_to(np.asarray(start, dtype=float), (len(paths), 3))
    # Per emitted segment: start pose, its sin/cos, curvature, signed length, sample count, gear.
    seg_x, seg_y, seg_th, seg_k, seg_len, seg_n, seg_gear = [], [], [], [], [], [], []
    ends, first_gear, first_kappa, seg_count = [], [], [], []
    for path, (x0, y0, th0) in zip(paths, starts.tolist(), strict=True):
        live = [g for g in path.segments if abs(g.length_m) > GEAR_EPS_M]
        first = live[0] if live else (path.segments[0] if path.segments else Segment("S", 0.0))
        first_gear.append(first.gear)
        first_kappa.append(_curvature(first.kind, path.radius_m))
        emitted = 0
        for seg in path.segments:
            length_m = seg.length_m
            kappa = _curvature(seg.kind, path.radius_m)
            if abs(length_m) > GEAR_EPS_M:
                seg_x.append(x0)
                seg_y.append(y0)
                seg_th.append(th0)
                seg_k.append(kappa)
                seg_len.append(length_m)
                seg_n.append(max(1, math.ceil(abs(length_m) / max_spacing_m)))
                seg_gear.append(seg.gear)
                emitted += 1
            # The segment end, exactly as _advance computes it (noise segments still move it).
            if kappa == 0.0:
                x0, y0 = x0 + length_m * math.cos(th0), y0 + length_m * math.sin(th0)
            else:
                th1 = th0 + kappa * length_m
                x0 = x0 + (math.sin(th1) - math.sin(th0)) / kappa
                y0 = y0 - (math.cos(th1) - math.cos(th0)) / kappa
                th0 = th1
        ends.append((x0, y0, th0))
        seg_count.append(emitted)
    n = np.asarray(seg_n, dtype=np.int64)
    total = int(n.sum())
    owner = np.repeat(np.arange(len(n)), n)  # owning segment of every sample
    k = np.arange(1, total + 1) - np.repeat(np.cumsum(n) - n, n)  # 1 .. n within its segment
    s_kappa = np.asarray(seg_k)[owner]
    sl = np.asarray(seg_len)[owner] * (k / n[owner])
    s_th0 = np.asarray(seg_th)[owner]
    s_x0, s_y0 = np.asarray(seg_x)[owner], np.asarray(seg_y)[owner]
    straight = s_kappa == 0.0
    th = s_th0 + s_kappa * sl
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(
            straight, s_x0 + sl * np.cos(s_th0), s_x0 + (np.sin(th) - np.sin(s_th0)) / s_kappa
        )
        y = np.where(
            straight, s_y0 + sl * np.sin(s_th0), s_y0 - (np.cos(th) - np.cos(s_th0)) / s_kappa
        )
    # Every word's rows in one array: its start pose, then its samples, the last row its end.
    word_of_segment = np.repeat(np.arange(len(paths)), seg_count)
    rows = 1 + np.bincount(word_of_segment, weights=n, minlength=len(paths)).astype(np.int64)
    first_row = np.cumsum(rows) - rows
    is_sample = np.ones(int(rows.sum()), dtype=bool)
    is_sample[first_row] = False
    poses = np.empty((len(is_sample), 3))
    poses[is_sample, 0], poses[is_sample, 1], poses[is_sample, 2] = x, y, th
    poses[first_row] = starts
    poses[first_row + rows - 1] = ends  # trailing noise segments move only the end pose
    poses[:, 2] = wrap_angle(poses[:, 2])
    gears = np.empty(len(is_sample), dtype=np.int8)
    gears[is_sample] = np.asarray(seg_gear, dtype=np.int8)[owner]
    gears[first_row] = first_gear
    curvature = np.empty(len(is_sample))
    curvature[is_sample] = s_kappa
    curvature[first_row] = first_kappa
    bounds = np.append(first_row, len(is_sample)).tolist()
    return [
        SampledPath(
            poses=poses[lo:hi], gears=gears[lo:hi], steer_curvature=curvature[lo:hi],
            length_m=path.length_m,
        )
        for lo, hi, path in zip(bounds[:-1], bounds[1:], paths, strict=True)
    ]  # fmt: skip


# --------------------------------------------------------------------------------------------
# Dubins (forward only)
# --------------------------------------------------------------------------------------------


def _mod2pi_pos(a: float) -> float:
    """Wrap to [0, 2*pi), snapping values a hair below 2*pi to 0."""
    v = a % _TWO_PI
    return 0.0 if v > _TWO_PI - _DUBINS_SNAP_RAD else v


def _dubins_lsl(x: float, y: float, phi: float):
    xi, eta = x - math.sin(phi), y - 1.0 + math.cos(phi)
    u = math.sqrt(xi * xi + eta * eta)
    t = _mod2pi_pos(math.atan2(eta, xi))
    return t, u, _mod2pi_pos(phi - t)


def _dubins_lsr(x: float, y: float, phi: float):
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    d2 = xi * xi + eta * eta
    if d2 < 4.0:
        return None
    u = math.sqrt(d2 - 4.0)
    t = _mod2pi_pos(math.atan2(eta, xi) + math.atan2(2.0, u))
    return t, u, _mod2pi_pos(t - phi)


def _dubins_lrl(x: float, y: float, phi: float):
    # Centres of the first and last left circles are |d| apart; the middle right circle touches
    # both, so its arc u satisfies d = 4 sin(u/2). Take the long (u >= pi) branch as Dubins does.
    xi, eta = x - math.sin(phi), y - 1.0 + math.cos(phi)
    d = math.sqrt(xi * xi + eta * eta)
    if d > 4.0:
        return None
    u = _TWO_PI - 2.0 * math.asin(0.25 * d)
    t = _mod2pi_pos(math.atan2(eta, xi) + 0.5 * u)
    return t, u, _mod2pi_pos(phi - t + u)


# (final kinds, L-based solver, mirror the problem across the x axis)
_DUBINS_WORDS = (
    ("LSL", _dubins_lsl, False),
    ("RSR", _dubins_lsl, True),
    ("LSR", _dubins_lsr, False),
    ("RSL", _dubins_lsr, True),
    ("LRL", _dubins_lrl, False),
    ("RLR", _dubins_lrl, True),
)


def dubins_all_words(start: Pose, goal: Pose, radius_m: float) -> list[Word]:
    """The feasible forward-only Dubins words (of LSL, RSR, LSR, RSL, LRL, RLR), by length."""
    x, y, phi = _normalise(start, goal, radius_m)
    words = []
    for kinds, solve, reflect in _DUBINS_WORDS:
        # Reflected words solve the mirrored problem with the L-based formula.
        sol = solve(x, -y, -phi) if reflect else solve(x, y, phi)
        if sol is not None:
            words.append(_candidate(kinds, sol, radius_m))
    words.sort(key=lambda w: w[2])
    return words
