"""Time the per-scene / per-shot kernels of the planners.

    .venv/bin/python benchmarks/bench_kernels.py [--scenes 5] [--repeats 2000] [--field-scenes 10]

- the feature raster of a scene (rasterise_scenario at the features' 0.25 m, dilated by one cell),
  built on the network's first call for a scene, inside MCTS's planning time; over --scenes val
  scenarios per kind x level (normal, complex, extreme);
- sampling the three shortest Reeds-Shepp words of one goal shot at 0.1 m, word by word
  (sample_path) and in one pass (sample_paths, when this checkout has it);
- the signed distance field of a scene at the collision world's resolution (0.1 m: built once
  per scene, with the world, before any plan), and the obstacle-aware grid heuristic
  (parkzero._core: its blocked mask, which needs no field, then its Dijkstra) whole and by step,
  with the field at the same resolution for comparison, at the route planes' 1 m and Hybrid A*'s
  0.2 m, built on every plan inside planning time; median over --field-scenes val scenarios per
  layout x level (kinds round-robin).
"""

from __future__ import annotations

from functools import partial

import harness
import numpy as np

from parkzero import _core
from parkzero.collision import CollisionConfig, build_distance_field
from parkzero.learning.features import rasterise_scenario
from parkzero.planning import reeds_shepp as rs
from parkzero.planning.heuristics import build_grid_heuristic, grid_blocked_yx
from parkzero.scenario.generator import generate

# The collision world's field (CollisionWorld builds it once per scene at this spacing).
WORLD_RESOLUTION_M = CollisionConfig().grid_resolution_m


def _per_call_ms(fn, calls: int) -> float:
    """Mean ms per call over calls calls, after one untimed."""
    return 1e3 * float(np.mean(harness.time_calls(fn, calls)))


def main() -> None:
    parser = harness.parser(__doc__)
    parser.add_argument("--scenes", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=2000)
    parser.add_argument("--field-scenes", type=int, default=10)
    args = parser.parse_args()
    scenes = [
        generate(kind, level, "val", i)
        for kind in ("parallel", "perpendicular", "diagonal")
        for level in ("normal", "complex", "extreme")
        for i in range(args.scenes)
    ]

    def raster_all() -> None:
        for scene in scenes:
            rasterise_scenario(scene, 0.25, 1)

    ms = _per_call_ms(raster_all, 5) / len(scenes)
    print(f"scene raster: {ms:.3f} ms per scene ({len(scenes)} scenes)")
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([8.0, 3.0, 1.0])
    words = rs.all_paths(start, goal, 4.0)[:3]
    one_by_one = _per_call_ms(lambda: [rs.sample_path(start, w, 0.1) for w in words], args.repeats)
    print(f"3 Reeds-Shepp words, sample_path each: {1e3 * one_by_one:.0f} us")
    if hasattr(rs, "sample_paths"):
        together = _per_call_ms(lambda: rs.sample_paths(start, words, 0.1), args.repeats)
        print(f"3 Reeds-Shepp words, sample_paths:     {1e3 * together:.0f} us")
    _fields(args.field_scenes)


def _fields(n: int) -> None:
    """Median ms per scene: the field, the grid heuristic and its two steps."""
    kinds = ("parallel", "perpendicular", "diagonal")
    rows = []
    for layout in ("aisle", "lot"):
        for level in ("normal", "complex", "extreme"):
            scenes = [generate(kinds[i % 3], level, "val", i // 3, layout=layout) for i in range(n)]
            for res in (WORLD_RESOLUTION_M, 1.0, 0.2):
                times: dict[str, list[float]] = {
                    "field": [],
                    "grid": [],
                    "mask": [],
                    "dijkstra": [],
                }
                for scene in scenes:
                    polygons = [o.vertices for o in scene.obstacles]
                    build = partial(build_distance_field, scene.bounds, polygons, res)
                    times["field"].append(_per_call_ms(build, 3))
                    if res == WORLD_RESOLUTION_M:  # no plan builds a heuristic grid this fine
                        continue
                    target = scene.start.as_array()[:2]
                    grid = partial(build_grid_heuristic, scene, target, res)
                    times["grid"].append(_per_call_ms(grid, 3))
                    times["mask"].append(_per_call_ms(partial(grid_blocked_yx, scene, res), 3))
                    built = grid()
                    source = int(built.node_index(target))
                    dijkstra = partial(_core.grid_distances, built.blocked_yx, source, res)
                    times["dijkstra"].append(_per_call_ms(dijkstra, 3))
                med = {k: f"{np.median(v):.2f}" if v else "–" for k, v in times.items()}
                rows.append((layout, level, f"{res:g} m", *(med[k] for k in times)))
    header = ("layout", "level", "resolution", "field ms", "grid heuristic ms", "its mask ms",
              "its Dijkstra ms")  # fmt: skip
    print("\n" + harness.markdown_table(header, rows))


if __name__ == "__main__":
    main()
