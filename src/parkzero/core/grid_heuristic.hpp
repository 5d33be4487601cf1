// The obstacle-aware grid heuristic of Hybrid A* (parkzero.planning.heuristics): which nodes of a
// regular grid a rear axle cannot occupy, and the 8-connected shortest distances from a target
// node through the others.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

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

// A grid of distances (m) to one target, as `distances` fills it (GridHeuristic's fields), read
// by Hybrid A*'s heuristic and MCTS's cost-to-go.
struct DistanceGrid {
    double origin_x_m = 0.0, origin_y_m = 0.0, resolution_m = 0.2;
    double offset_m = 0.0;  // taken off every lookup: one node diagonal (GridHeuristic.lookup)
    std::int64_t nx = 0, ny = 0;
    std::vector<double> distance_m;  // [ny, nx]
    // GridHeuristic.lookup: the nearest node's distance (a point off the grid clamps to its
    // border) less offset_m, at least 0; infinity where the target cannot be reached.
    double lookup(double x, double y) const;
};

}  // namespace parkzero::core::grid
