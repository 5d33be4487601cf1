#include "grid_heuristic.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <queue>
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

// The exact signed distance from (x, y) to the polygon, as distance_field.polygon_signed_distance
// computes it per node (and _kernels.c's min_polygon): the smallest squared distance to an edge,
// t clipped to [0, 1], and the crossing-number toggle of every edge whose y-span holds y.
double signed_distance(const Polygon& p, double x, double y) {
    const double* v = p.xy;
    double best = std::numeric_limits<double>::infinity();
    bool inside = false;
    for (std::size_t e = 0; e < p.count; ++e) {
        const double* a = v + 2 * e;
        const double* b = v + 2 * ((e + 1) % p.count);
        const double ex = b[0] - a[0], ey = b[1] - a[1];
        const double dx = x - a[0], dy = y - a[1];
        const double length2 = ex * ex + ey * ey;
        double d2;
        if (length2 == 0.0) {
            d2 = dx * dx + dy * dy;
        } else {
            const double t = std::clamp(dx * (ex / length2) + dy * (ey / length2), 0.0, 1.0);
            const double rx = dx - t * ex, ry = dy - t * ey;
            d2 = rx * rx + ry * ry;
        }
        best = std::min(best, d2);
        if ((a[1] > y) != (b[1] > y)) {
            const double x_cross = a[0] + (y - a[1]) * ((b[0] - a[0]) / (b[1] - a[1]));
            if (x < x_cross) inside = !inside;
        }
    }
    const double d = std::sqrt(best);
    return inside ? -d : d;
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
    const double reach2 = reach_m * reach_m;
    for (std::size_t k = 0; k < count; ++k) {
        const Polygon& p = polygons[k];
        double x0 = p.xy[0], x1 = p.xy[0], y0 = p.xy[1], y1 = p.xy[1];
        for (std::size_t e = 1; e < p.count; ++e) {
            x0 = std::min(x0, p.xy[2 * e]);
            x1 = std::max(x1, p.xy[2 * e]);
            y0 = std::min(y0, p.xy[2 * e + 1]);
            y1 = std::max(y1, p.xy[2 * e + 1]);
        }
        const std::size_t i0 = first_at_least(xs, nx, x0 - reach_m);
        const std::size_t i1 = first_above(xs, nx, x1 + reach_m);
        const std::size_t j0 = first_at_least(ys, ny, y0 - reach_m);
        const std::size_t j1 = first_above(ys, ny, y1 + reach_m);
        for (std::size_t j = j0; j < j1; ++j) {
            const double y = ys[j];
            const double gy = std::max({y0 - y, 0.0, y - y1});
            std::uint8_t* row = blocked + j * nx;
            for (std::size_t i = i0; i < i1; ++i) {
                if (row[i]) continue;
                const double x = xs[i];
                const double gx = std::max({x0 - x, 0.0, x - x1});
                if (gx * gx + gy * gy > reach2) continue;
                row[i] = signed_distance(p, x, y) < threshold_m;
            }
        }
    }
}

void distances(const std::uint8_t* blocked, std::size_t ny, std::size_t nx, std::size_t target,
               double resolution_m, double* distances) {
    const double inf = std::numeric_limits<double>::infinity();
    std::fill(distances, distances + ny * nx, inf);
    const double diagonal_m = resolution_m * std::sqrt(2.0);
    using Entry = std::pair<double, std::size_t>;  // (distance, node)
    std::vector<Entry> storage;
    storage.reserve(ny * nx);
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap(
        std::greater<Entry>(), std::move(storage));
    distances[target] = 0.0;
    heap.emplace(0.0, target);
    // No decrease-key: a node is pushed each time its distance drops, stale entries are skipped.
    while (!heap.empty()) {
        const auto [d, n] = heap.top();
        heap.pop();
        if (d > distances[n]) continue;
        const std::size_t j = n / nx, i = n % nx;
        for (std::ptrdiff_t dj = -1; dj <= 1; ++dj) {
            if ((dj < 0 && j == 0) || (dj > 0 && j + 1 == ny)) continue;
            for (std::ptrdiff_t di = -1; di <= 1; ++di) {
                if ((di == 0 && dj == 0) || (di < 0 && i == 0) || (di > 0 && i + 1 == nx)) continue;
                const std::size_t m = static_cast<std::size_t>(
                    static_cast<std::ptrdiff_t>(n) + dj * static_cast<std::ptrdiff_t>(nx) + di);
                if (blocked[m]) continue;
                const double candidate = d + (di != 0 && dj != 0 ? diagonal_m : resolution_m);
                if (candidate < distances[m]) {
                    distances[m] = candidate;
                    heap.emplace(candidate, m);
                }
            }
        }
    }
}

}  // namespace parkzero::core::grid
