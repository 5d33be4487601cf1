// The signed distance field of a scenario's free space on a regular grid: its construction from
// the obstacle polygons, and the one lookup the collision prefilter and clearance bound make.
//
// The field holds at every node g the exact f(g) = min(min_i sd_i(g), wall(g)) (sd_i: signed
// distance to polygon i, negative inside; wall: distance to the nearest bound line, negative
// outside). f is 1-Lipschitz, so f(g) - |p - g| <= f(p) <= f(g) + |p - g| for any point p and
// node g: all the prefilter needs (parkzero/collision/distance_field.py says more).
//
// The arithmetic is tests/collision/oracles.py's numpy reference, operation for operation and in
// its order (no contraction: setup.py), so the values and lookups equal it bit for bit.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "collision_polygon.hpp"

namespace parkzero::core::distance_field {

// The field's nodes: node [iy, ix] sits at (origin_x + ix * resolution, origin_y + iy * resolution)
// and holds values[iy * nx + ix].
struct Field {
    std::vector<double> values;
    std::ptrdiff_t nx = 0, ny = 0;
    double origin_x = 0.0, origin_y = 0.0, resolution = 1.0;
    // 1 / resolution, nx - 1, ny - 1 and nx as doubles: what every lookup would recompute
    // (finish() sets them).
    double inv_resolution = 1.0, u_max = 0.0, v_max = 0.0, row_stride = 0.0;

    void finish() {
        inv_resolution = 1.0 / resolution;
        u_max = static_cast<double>(nx - 1);
        v_max = static_cast<double>(ny - 1);
        row_stride = static_cast<double>(nx);
    }

    // f at the nearest (clamped) node and the distance |p - g| to it: the reference's
    // `nearest_node_xy` step for step (grid units, rint, clip, squared offsets summed, sqrt,
    // times the spacing). x and y must be finite.
    void nearest(double x, double y, double& value, double& gap) const {
        double squared;
        value = nearest_node(x, y, squared);
        gap = gap_of(squared);
    }

    // `nearest` in two steps: f at the nearest node, with the squared offset to it in grid units
    // (squared), and then, only where a test needs it, gap_of(squared) = |p - g|. A test of
    // value + gap < t with value >= t (or value - gap > t with value <= t) is decided without
    // the square root: gap >= 0, and adding it cannot cross t the other way.
    double nearest_node(double x, double y, double& squared) const {
        double u = (x - origin_x) * inv_resolution;
        double v = (y - origin_y) * inv_resolution;
        // np.clip(a, 0, hi) = minimum(maximum(a, 0), hi), branch-free: nothing here is NaN, and
        // of 0 and -0 either may stay (the offset and the index come out the same).
        const double iu = std::min(std::max(std::rint(u), 0.0), u_max);
        const double iv = std::min(std::max(std::rint(v), 0.0), v_max);
        u -= iu;
        v -= iv;
        u *= u;
        v *= v;
        u += v;
        squared = u;
        return values[static_cast<std::ptrdiff_t>(iv * row_stride + iu)];
    }
    double gap_of(double squared) const { return std::sqrt(squared) * resolution; }
};

// field [ny, nx] (row = y, holding the walls' distance) becomes, in place, the minimum of itself
// and every polygon's exact signed distance at the nodes xs [nx] x ys [ny] (even-odd rule inside).
// Largest polygon box first, each over the window of nodes within the field's current maximum of
// its box, and there only over the tiles of nodes (kTile x kTile) that are not farther from it
// than their own maximum: a node farther than its value from the box cannot change (exact, not
// an approximation; the values are the same bits as without either cut).
void min_polygons_signed_distance(double* field, std::ptrdiff_t nx, std::ptrdiff_t ny,
                                  const double* xs, const double* ys,
                                  const std::vector<collision::Polygon>& polygons);

}  // namespace parkzero::core::distance_field
