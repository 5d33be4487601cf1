"""Poses checked per second: python-fcl alone vs the staged checker (bounds, distance field, the
exact footprint-polygon test; all in the compiled core).

    .venv/bin/python benchmarks/bench_collision.py [--n 100000] [--repeats 3] [--seed 0]

Scenarios come from ``parkzero.scenario.generator`` (extreme level, one of each parking kind) when
it imports, plus two hand-made ones (an open lot with L/U/star obstacles, and a deep U corridor).
Pose sets, n poses each:

    random     uniform over the bounds, uniform yaw
    realistic  near the free space: a free pose moved up to 2 m (uniform in a disk) and turned by
               N(0, 0.3 rad), as a planner's children are; about half of them collide
    motions    arcs of 1-3 m (0.1 m apart) from free poses, checked with ``motion_collides``

Times are the best of --repeats runs (fcl's objects are built before, outside the timing); the
staged answer is checked against fcl's on every pose.
"""

from __future__ import annotations

import math

import harness
import numpy as np

from parkzero.collision import CollisionWorld
from parkzero.scenario import Bounds, Obstacle, ObstacleKind, Pose, Scenario
from parkzero.vehicle import VehicleParams, arc_samples


def _hand_made() -> list[Scenario]:
    def scenario(name, bounds, polygons):
        obstacles = tuple(
            Obstacle(ObstacleKind.GENERIC, tuple((float(x), float(y)) for x, y in p))
            for p in polygons
        )
        return Scenario(
            name, VehicleParams(), Pose(0, 0, 0), Pose(0, 0, 0), Bounds(*bounds), obstacles
        )

    angles = np.arange(12) * math.pi / 6
    radii = [2.5, 1.0] * 6
    star = [
        (-6 + r * math.cos(t), -6 + r * math.sin(t)) for r, t in zip(radii, angles, strict=True)
    ]
    lot = scenario(
        "hand-lot",
        (-15, 25, -15, 15),
        [
            [(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)],
            [
                (8, -6),
                (14, -6),
                (14, -1),
                (12.5, -1),
                (12.5, -4.5),
                (9.5, -4.5),
                (9.5, -1),
                (8, -1),
            ],
            star,
            [(-10, 5), (-5.3, 5), (-5.3, 7), (-10, 7)],
        ],
    )
    corridor = scenario(
        "hand-corridor",
        (-9, 15, -8, 9),
        [
            [(-6, -6), (12, -6), (12, 6), (11, 6), (11, -5), (-5, -5), (-5, 6), (-6, 6)],
            [(2, -1), (5, -1), (5, 0), (3, 0), (3, 3), (2, 3)],
        ],
    )
    return [lot, corridor]


def _scenarios() -> list[Scenario]:
    out = []
    try:
        from parkzero.scenario.generator import generate

        for kind in ("parallel", "perpendicular", "diagonal"):
            out.append(generate(kind, "extreme", "val", 0))
    except Exception as err:  # the generator is optional here: report and go on without it
        print(f"(generator unavailable: {type(err).__name__}: {err}; hand-made scenarios only)")
    return out + _hand_made()


def _random_poses(rng: np.random.Generator, b: Bounds, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(b.x_min_m, b.x_max_m, n), rng.uniform(b.y_min_m, b.y_max_m, n),
         rng.uniform(-math.pi, math.pi, n)]
    )  # fmt: skip


def _free_poses(world: CollisionWorld, rng: np.random.Generator, n: int) -> np.ndarray:
    free = np.empty((0, 3))
    while len(free) < n:
        p = _random_poses(rng, world.scenario.bounds, 4 * n)
        free = np.concatenate([free, p[~world.collides(p)]])
    return free[:n]


def _realistic_poses(world: CollisionWorld, rng: np.random.Generator, n: int) -> np.ndarray:
    p = _free_poses(world, rng, n)
    r = 2.0 * np.sqrt(rng.uniform(size=n))
    t = rng.uniform(-math.pi, math.pi, n)
    p[:, 0] += r * np.cos(t)
    p[:, 1] += r * np.sin(t)
    p[:, 2] += rng.normal(0.0, 0.3, n)
    return p


def _motions(world: CollisionWorld, rng: np.random.Generator, n_poses: int) -> np.ndarray:
    k = 20  # 2 m at 0.1 m: the arcs below are scaled to exactly this many poses
    n = max(1, n_poses // k)
    start = _free_poses(world, rng, n)
    kappa = rng.uniform(-1, 1, n) * world.scenario.vehicle.max_curvature_per_m
    dist = rng.choice([-1.0, 1.0], n) * 2.0
    return arc_samples(start, kappa, dist, max_spacing_m=0.1)


def _best_s(fn, repeats: int) -> tuple[float, object]:
    """The best of repeats timed calls, and the answer."""
    runs = [harness.timed(fn) for _ in range(repeats)]
    return min(t for t, _ in runs), runs[-1][1]


def _measure(world: CollisionWorld, kind: str, poses: np.ndarray, repeats: int) -> tuple:
    """One table row's numbers for one pose set: fcl alone, then staged, on the same poses."""
    n_poses = int(np.prod(poses.shape[:-1]))
    fcl_s, reference = _best_s(lambda: world.collides_fcl(poses), repeats)
    staged_query = world.motion_collides if kind == "motions" else world.collides
    world.stats.reset()
    staged_s, staged = _best_s(lambda: staged_query(poses), repeats)
    if kind == "motions":
        reference = reference.any(axis=1)
    st = world.stats
    return (
        kind,
        n_poses,
        f"{np.mean(reference):.2f}",
        f"{n_poses / fcl_s:,.0f}",
        f"{n_poses / staged_s:,.0f}",
        f"{fcl_s / staged_s:.1f}x",
        f"{st.sent_to_exact / st.poses_checked:.3f}",
        int(np.count_nonzero(staged != reference)),
    )


def main() -> None:
    parser = harness.parser(__doc__)
    parser.add_argument("--n", type=int, default=100_000, help="poses per pose set")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)

    rows = []
    for scenario in _scenarios():
        build_s, world = harness.timed(lambda scenario=scenario: CollisionWorld(scenario))
        build_ms = f"{build_s * 1e3:.0f}"
        world.collides_fcl(np.zeros((1, 3)))  # builds fcl's objects (on first use)
        sets = {
            "random": _random_poses(rng, scenario.bounds, args.n),
            "realistic": _realistic_poses(world, rng, args.n),
            "motions": _motions(world, rng, args.n),
        }
        for kind, poses in sets.items():
            row = _measure(world, kind, poses, args.repeats)
            rows.append((scenario.name, len(scenario.obstacles), build_ms, *row))
            print(f"  {scenario.name} / {kind}: done", flush=True)

    header = ("scenario", "obstacles", "build ms", "poses", "n", "colliding", "fcl poses/s",
              "staged poses/s", "speed-up", "to exact", "mismatches")  # fmt: skip
    print("\n" + harness.markdown_table(header, rows))
    print(
        "\n'colliding': share of the poses (motions: of the motions) that collide; 'to exact':"
        " share of the poses the prefilter left to the exact test; 'mismatches': staged != fcl"
        " (0 but for poses touching an obstacle to within fcl's tolerance)."
    )


if __name__ == "__main__":
    main()
