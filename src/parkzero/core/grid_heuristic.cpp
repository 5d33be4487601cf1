#include "grid_heuristic.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace parkzero::core::grid {

namespace {

// Headroom over the threshold for skipping a node by its box distance: far above the rounding of
// the exact distance (~1e-14 m at car-park coordinates), far below any spacing that matters.
constexpr double kSkipMarginM = 1e-9;

// The first index whose value is >= value (np.searchsorted(sorted, value, "left")).
std::size_t first_at_least(const double* sorted, std::size_t n, double value) {
    return static_cast<std::size_t>(std::lower_bound(sorted, sorted + n, value) - sorted);
}

// The first index whose value is > value (np.searchsorted(sorted, value, "right")).
std::size_t first_above(const double* sorted, std::size_t n, double value) {
    return static_cast<std::size_t>(std::upper_bound(sorted, sorted + n, value) - sorted);
}

// A polygon edge ab with what every node's distance to it and its crossing test reuse: the same
// quotients distance_field.polygon_signed_distance divides per node, so the same values.
struct Edge {
    double ax, ay, bx, by;
    double ex, ey, length2;  // b - a and |b - a|^2
    double ux, uy;           // ex / length2, ey / length2 (unused when length2 == 0)
    double slope;            // (bx - ax) / (by - ay) (used only when the edge crosses a row)
    double x_lo, x_hi, y_lo, y_hi;
};

Edge make_edge(const double* a, const double* b) {
    Edge e{};
    e.ax = a[0], e.ay = a[1], e.bx = b[0], e.by = b[1];
    e.ex = b[0] - a[0], e.ey = b[1] - a[1];
    e.length2 = e.ex * e.ex + e.ey * e.ey;
    if (e.length2 != 0.0) e.ux = e.ex / e.length2, e.uy = e.ey / e.length2;
    if (e.by != e.ay) e.slope = (b[0] - a[0]) / (b[1] - a[1]);
    e.x_lo = std::min(a[0], b[0]), e.x_hi = std::max(a[0], b[0]);
    e.y_lo = std::min(a[1], b[1]), e.y_hi = std::max(a[1], b[1]);
    return e;
}

// Squared distance from (x, y) to the edge, as _segment_distance_sq: t clipped to [0, 1].
double distance_sq(const Edge& e, double x, double y) {
    const double dx = x - e.ax, dy = y - e.ay;
    if (e.length2 == 0.0) return dx * dx + dy * dy;
    const double t = std::clamp(dx * e.ux + dy * e.uy, 0.0, 1.0);
    const double rx = dx - t * e.ex, ry = dy - t * e.ey;
    return rx * rx + ry * ry;
}

// One polygon's part of the mask over its window of nodes [j0, j1) x [i0, i1).
//
// The field's value is sd = +-sqrt(min_e d2_e), negative where the crossing number is odd, and
// the node is blocked iff sd < t (t = threshold). sqrt is monotone, so outside the polygon that
// holds iff some edge has sqrt(d2_e) < t, and inside iff every edge has sqrt(d2_e) > -t: an edge
// whose box lies farther than |t| from the node decides neither, so the minimum over the nearby
// edges alone gives the same comparison, bit for bit. Inside with t > 0 needs no distance at all.
// The crossing number per node is the parity of the row's crossings right of it, each crossing
// computed once per row with the reference's arithmetic.
void block_polygon(const std::vector<Edge>& edges, double x0, double x1, double y0, double y1,
                   const double* xs, const double* ys, std::size_t nx, std::size_t i0,
                   std::size_t i1, std::size_t j0, std::size_t j1, double threshold_m,
                   std::uint8_t* blocked) {
    const double reach_m = std::max(threshold_m, 0.0) + kSkipMarginM;
    const double reach2 = reach_m * reach_m;
    const double edge_reach_m = std::abs(threshold_m) + kSkipMarginM;
    std::vector<double> crossings;
    std::vector<const Edge*> near;
    for (std::size_t j = j0; j < j1; ++j) {
        const double y = ys[j];
        crossings.clear();
        near.clear();
        for (const Edge& e : edges) {
            if ((e.ay > y) != (e.by > y)) crossings.push_back(e.ax + (y - e.ay) * e.slope);
            if (y >= e.y_lo - edge_reach_m && y <= e.y_hi + edge_reach_m) near.push_back(&e);
        }
        std::sort(crossings.begin(), crossings.end());
        const double gy = std::max({y0 - y, 0.0, y - y1});
        std::uint8_t* row = blocked + j * nx;
        std::size_t passed = 0;  // crossings at or left of x: not right of the node
        for (std::size_t i = i0; i < i1; ++i) {
            const double x = xs[i];
            while (passed < crossings.size() && !(x < crossings[passed])) ++passed;
            if (row[i]) continue;  // blocked already: the minimum only lowers
            const double gx = std::max({x0 - x, 0.0, x - x1});
            if (gx * gx + gy * gy > reach2) continue;
            const bool inside = ((crossings.size() - passed) & 1U) != 0;
            if (inside && threshold_m > 0.0) {
                row[i] = 1;  // sd = -sqrt(.) <= 0 < threshold
                continue;
            }
            if (!inside && threshold_m <= 0.0) continue;  // sd = sqrt(.) >= 0 >= threshold
            double best = std::numeric_limits<double>::infinity();
            for (const Edge* e : near) {
                if (x < e->x_lo - edge_reach_m || x > e->x_hi + edge_reach_m) continue;
                best = std::min(best, distance_sq(*e, x, y));
            }
            const double d = std::sqrt(best);
            row[i] = (inside ? -d : d) < threshold_m;
        }
    }
}

}  // namespace

void blocked_mask(const double* xs, std::size_t nx, const double* ys, std::size_t ny,
                  const Bounds& bounds, const Polygon* polygons, std::size_t count,
                  double threshold_m, std::uint8_t* blocked) {
    for (std::size_t j = 0; j < ny; ++j) {
        const double dy = std::min(ys[j] - bounds.y_min_m, bounds.y_max_m - ys[j]);
        for (std::size_t i = 0; i < nx; ++i) {
            const double dx = std::min(xs[i] - bounds.x_min_m, bounds.x_max_m - xs[i]);
            blocked[j * nx + i] = std::min(dx, dy) < threshold_m;
        }
    }
    // A node whose distance to a polygon's box exceeds max(threshold, 0) is at least that far from
    // the polygon and outside it: the polygon cannot block it. Only the box's window of nodes
    // within that reach can be blocked, and a node blocked already stays blocked (a minimum).
    const double reach_m = std::max(threshold_m, 0.0) + kSkipMarginM;
    std::vector<Edge> edges;
    for (std::size_t k = 0; k < count; ++k) {
        const Polygon& p = polygons[k];
        edges.clear();
        for (std::size_t e = 0; e < p.count; ++e) {
            edges.push_back(make_edge(p.xy + 2 * e, p.xy + 2 * ((e + 1) % p.count)));
        }
        double x0 = p.xy[0], x1 = p.xy[0], y0 = p.xy[1], y1 = p.xy[1];
        for (const Edge& e : edges) {
            x0 = std::min(x0, e.x_lo), x1 = std::max(x1, e.x_hi);
            y0 = std::min(y0, e.y_lo), y1 = std::max(y1, e.y_hi);
        }
        const std::size_t i0 = first_at_least(xs, nx, x0 - reach_m);
        const std::size_t i1 = first_above(xs, nx, x1 + reach_m);
        const std::size_t j0 = first_at_least(ys, ny, y0 - reach_m);
        const std::size_t j1 = first_above(ys, ny, y1 + reach_m);
        block_polygon(edges, x0, x1, y0, y1, xs, ys, nx, i0, i1, j0, j1, threshold_m, blocked);
    }
}

void distances(const std::uint8_t* blocked, std::size_t ny, std::size_t nx, std::size_t target,
               double resolution_m, double* distances) {
    // On a copy of the grid framed by blocked nodes every neighbour is one fixed offset away:
    // no bounds tests in the loop.
    const std::size_t w = nx + 2;
    const auto sw = static_cast<std::ptrdiff_t>(w);
    std::vector<std::uint8_t> free((ny + 2) * w, 0);
    for (std::size_t j = 0; j < ny; ++j) {
        for (std::size_t i = 0; i < nx; ++i) free[(j + 1) * w + i + 1] = !blocked[j * nx + i];
    }
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> dist((ny + 2) * w, inf);
    const double diagonal_m = resolution_m * std::sqrt(2.0);
    // Around the ring, diagonal and axis neighbours alternate (even k diagonal).
    const std::ptrdiff_t offsets[8] = {-sw - 1, -sw, -sw + 1, 1, sw + 1, sw, sw - 1, -1};
    // Two edge lengths, so two FIFO queues replace the heap: nodes settle in non-decreasing
    // distance, hence each queue, fed settled distance + its own edge length, is sorted, and the
    // smaller of the two heads is the heap's minimum. A node is queued each time its distance
    // drops; stale entries are skipped. Any order Dijkstra may settle ties in gives every node
    // min over its neighbours of (their distance + edge), the same float sums: scipy's values.
    using Entry = std::pair<double, std::size_t>;  // (distance, framed node)
    std::vector<Entry> axis, diagonal;
    axis.reserve(ny * nx);
    diagonal.reserve(ny * nx);
    std::size_t axis_head = 0, diagonal_head = 0;
    const std::size_t source = (target / nx + 1) * w + target % nx + 1;
    dist[source] = 0.0;
    axis.emplace_back(0.0, source);
    while (axis_head < axis.size() || diagonal_head < diagonal.size()) {
        const bool from_axis =
            diagonal_head == diagonal.size() ||
            (axis_head < axis.size() && axis[axis_head].first <= diagonal[diagonal_head].first);
        const auto [d, n] = from_axis ? axis[axis_head++] : diagonal[diagonal_head++];
        if (d > dist[n]) continue;
        for (int k = 0; k < 8; ++k) {
            const auto m = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(n) + offsets[k]);
            const bool is_diagonal = (k & 1) == 0;
            const double candidate = d + (is_diagonal ? diagonal_m : resolution_m);
            if (free[m] && candidate < dist[m]) {
                dist[m] = candidate;
                (is_diagonal ? diagonal : axis).emplace_back(candidate, m);
            }
        }
    }
    for (std::size_t j = 0; j < ny; ++j) {
        std::copy_n(dist.begin() + static_cast<std::ptrdiff_t>((j + 1) * w + 1), nx,
                    distances + j * nx);
    }
}

double DistanceGrid::lookup(double x, double y) const {
    const double inv = 1.0 / resolution_m;
    const double fx = std::clamp(std::nearbyint((x - origin_x_m) * inv), 0.0,
                                 static_cast<double>(nx - 1));
    const double fy = std::clamp(std::nearbyint((y - origin_y_m) * inv), 0.0,
                                 static_cast<double>(ny - 1));
    const double d = distance_m[static_cast<std::size_t>(fy) * nx + static_cast<std::size_t>(fx)];
    return std::max(d - offset_m, 0.0);
}

}  // namespace parkzero::core::grid
