// The obstacle-aware grid heuristic of Hybrid A* (parkzero.planning.heuristics): which nodes of a
// regular grid a rear axle cannot occupy, and the 8-connected shortest distances from a target
// node through the others.
#pragma once

#include <cstddef>
#include <cstdint>

namespace parkzero::core::grid {

// A simple polygon: count >= 1 vertices [count, 2] (x, y), closed implicitly.
struct Polygon {
    const double* xy;
    std::size_t count;
};

struct Bounds {
    double x_min_m, x_max_m, y_min_m, y_max_m;
};

// blocked[j * nx + i] = 1 where the node (xs[i], ys[j]) has a signed distance below threshold_m,
// else 0, with the signed distance as collision/distance_field.py defines it: the minimum of the
// wall term min(x - x_min, x_max - x, y - y_min, y_max - y) and every polygon's exact signed
// distance (negative inside, even-odd rule). Each value is computed with the same operations as
// the field's numpy reference, so the mask equals `field < threshold_m` bit for bit; but a node
// is tested against a polygon only within threshold_m of its box and not blocked yet, and against
// only the edges within |threshold_m| of it (the full field's windows reach its maximum).
void blocked_mask(const double* xs, std::size_t nx, const double* ys, std::size_t ny,
                  const Bounds& bounds, const Polygon* polygons, std::size_t count,
                  double threshold_m, std::uint8_t* blocked);

// Dijkstra from node `target` (not blocked) over the free nodes of a [ny, nx] grid, each joined
// to its free 8-neighbours by edges of resolution_m (axis) and resolution_m * sqrt(2) (diagonal):
// distances[n] is the shortest path length, infinity for blocked and unreachable nodes; equal to
// scipy.sparse.csgraph.dijkstra's on that graph (every node gets min over its neighbours of their
// distance + edge, whatever order ties settle in).
void distances(const std::uint8_t* blocked, std::size_t ny, std::size_t nx, std::size_t target,
               double resolution_m, double* distances);

}  // namespace parkzero::core::grid
