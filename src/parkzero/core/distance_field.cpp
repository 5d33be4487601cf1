#include "distance_field.hpp"

#include <algorithm>
#include <limits>
#include <vector>

namespace parkzero::core::distance_field {
namespace {

// np.searchsorted(sorted, value, side): the first index whose element is >= (left) or > (right)
// the value.
std::ptrdiff_t search_sorted(const double* sorted, std::ptrdiff_t n, double value, bool right) {
    return right ? std::upper_bound(sorted, sorted + n, value) - sorted
                 : std::lower_bound(sorted, sorted + n, value) - sorted;
}

// One polygon's edges (start, end's y, vector) with what the per-node arithmetic divides by,
// divided once, so no node's loop wraps an index or divides: the quotients
// are the same doubles the reference computes per node (a division is exactly rounded), so the
// values keep their bits.
struct Edges {
    std::vector<double> ax, ay, by, ex, ey, length2, qx, qy, slope;

    explicit Edges(const collision::Polygon& p) {
        const double* v = p.xy.data();
        const std::size_t nv = p.size();
        for (std::size_t e = 0; e < nv; ++e) {
            const double* a = v + 2 * e;
            const double* b = v + 2 * ((e + 1) % nv);
            const double x = b[0] - a[0], y = b[1] - a[1];
            const double l2 = x * x + y * y;
            ax.push_back(a[0]);
            ay.push_back(a[1]);
            by.push_back(b[1]);
            ex.push_back(x);
            ey.push_back(y);
            length2.push_back(l2);
            qx.push_back(l2 == 0.0 ? 0.0 : x / l2);
            qy.push_back(l2 == 0.0 ? 0.0 : y / l2);
            // Used only for an edge whose y-span holds a node's row, so b[1] != a[1] there.
            slope.push_back(b[1] == a[1] ? 0.0 : (b[0] - a[0]) / (b[1] - a[1]));
        }
    }
    std::size_t size() const { return ax.size(); }
};

// One polygon over nodes [j0, j1) x [i0, i1): per node the smallest squared distance to an edge
// (the reference's `_segment_distance_sq`: t clipped to [0, 1], the residual squared) and the
// crossing-number toggle of every edge whose y-span holds the node's row and whose crossing lies
// right of the node; then sqrt, the sign, and np.minimum with what the field holds. A node
// outside the polygon's box is at least the box distance from it: where that exceeds what the
// node holds (with room for rounding), the minimum keeps the node's value, so it is skipped.
void min_polygon(double* f, std::ptrdiff_t nx, const double* xs, const double* ys,
                 const collision::Polygon& p, const Edges& edges, std::ptrdiff_t i0,
                 std::ptrdiff_t i1, std::ptrdiff_t j0, std::ptrdiff_t j1) {
    const std::size_t ne = edges.size();
    for (std::ptrdiff_t j = j0; j < j1; ++j) {
        const double y = ys[j];
        const double gy = std::fmax(std::fmax(p.y0 - y, 0.0), y - p.y1);
        for (std::ptrdiff_t i = i0; i < i1; ++i) {
            const double x = xs[i];
            double* w = f + j * nx + i;
            const double gx = std::fmax(std::fmax(p.x0 - x, 0.0), x - p.x1);
            const double box2 = gx * gx + gy * gy;
            if (box2 > 0.0 && (*w <= 0.0 || box2 > (*w + 1e-9) * (*w + 1e-9))) continue;
            double best = std::numeric_limits<double>::infinity();
            bool inside = false;
            for (std::size_t e = 0; e < ne; ++e) {
                const double ex = edges.ex[e], ey = edges.ey[e];
                const double dx = x - edges.ax[e], dy = y - edges.ay[e];
                double d2;
                if (edges.length2[e] == 0.0) {
                    d2 = dx * dx + dy * dy;
                } else {
                    double t = dx * edges.qx[e] + dy * edges.qy[e];
                    if (t < 0.0) t = 0.0;
                    if (t > 1.0) t = 1.0;
                    const double rx = dx - t * ex, ry = dy - t * ey;
                    d2 = rx * rx + ry * ry;
                }
                if (d2 < best) best = d2;  // np.minimum; no NaN here
                const double ay = edges.ay[e], by = edges.by[e];
                if ((ay > y) != (by > y)) {
                    const double x_cross = edges.ax[e] + (y - ay) * edges.slope[e];
                    if (x < x_cross) inside = !inside;
                }
            }
            const double d = std::sqrt(best);
            const double sd = inside ? -d : d;
            *w = *w < sd ? *w : sd;  // np.minimum: of equal values (0 and -0) the second
        }
    }
}

// The field's nodes in square tiles of kTile x kTile, each with the largest value it holds: the
// field's maximum is the largest tile maximum, and a polygon skips a whole tile when the tile is
// farther from its box than the tile's maximum (every node in it would skip itself, see
// min_polygon), so a car park's polygons each visit the few tiles around them instead of every
// node of their windows.
constexpr std::ptrdiff_t kTile = 16;

struct Tiles {
    std::ptrdiff_t nx, ny, cols, rows;
    std::vector<double> max;

    Tiles(const double* field, std::ptrdiff_t nx_, std::ptrdiff_t ny_)
        : nx(nx_), ny(ny_), cols((nx_ + kTile - 1) / kTile), rows((ny_ + kTile - 1) / kTile),
          max(static_cast<std::size_t>(cols * rows)) {
        for (std::ptrdiff_t r = 0; r < rows; ++r)
            for (std::ptrdiff_t c = 0; c < cols; ++c) refresh(field, c, r);
    }

    // The tile's maximum recomputed from its nodes (after a polygon lowered some of them).
    void refresh(const double* field, std::ptrdiff_t c, std::ptrdiff_t r) {
        double m = -std::numeric_limits<double>::infinity();
        for (std::ptrdiff_t j = r * kTile; j < std::min((r + 1) * kTile, ny); ++j)
            for (std::ptrdiff_t i = c * kTile; i < std::min((c + 1) * kTile, nx); ++i)
                m = field[j * nx + i] > m ? field[j * nx + i] : m;
        max[static_cast<std::size_t>(r * cols + c)] = m;
    }

    double field_max() const {
        double m = -std::numeric_limits<double>::infinity();
        for (double v : max) m = v > m ? v : m;
        return m;
    }
};

// Whether every node of [i0, i1) x [j0, j1), whose largest value is m, would skip polygon p in
// min_polygon: the range's box distance is at most each node's (the same monotone arithmetic on
// the range's nearest coordinates), so the node test holds for all of them when it holds here.
bool skips(const collision::Polygon& p, const double* xs, const double* ys, std::ptrdiff_t i0,
           std::ptrdiff_t i1, std::ptrdiff_t j0, std::ptrdiff_t j1, double m) {
    const double gx = std::fmax(std::fmax(p.x0 - xs[i1 - 1], 0.0), xs[i0] - p.x1);
    const double gy = std::fmax(std::fmax(p.y0 - ys[j1 - 1], 0.0), ys[j0] - p.y1);
    const double box2 = gx * gx + gy * gy;
    return box2 > 0.0 && (m <= 0.0 || box2 > (m + 1e-9) * (m + 1e-9));
}

}  // namespace

void min_polygons_signed_distance(double* field, std::ptrdiff_t nx, std::ptrdiff_t ny,
                                  const double* xs, const double* ys,
                                  const std::vector<collision::Polygon>& polygons) {
    // Largest box first (they lower the field most, which narrows the later windows); equal
    // boxes in their given order, as Python's stable sort leaves them.
    std::vector<const collision::Polygon*> order;
    order.reserve(polygons.size());
    for (const auto& p : polygons) order.push_back(&p);
    std::stable_sort(order.begin(), order.end(), [](const auto* a, const auto* b) {
        return a->box_area() > b->box_area();
    });
    if (nx <= 0 || ny <= 0) return;
    Tiles tiles(field, nx, ny);
    for (const collision::Polygon* p : order) {
        const double reach = tiles.field_max();  // float(field.max())
        const std::ptrdiff_t i0 = search_sorted(xs, nx, p->x0 - reach, false);
        const std::ptrdiff_t i1 = search_sorted(xs, nx, p->x1 + reach, true);
        const std::ptrdiff_t j0 = search_sorted(ys, ny, p->y0 - reach, false);
        const std::ptrdiff_t j1 = search_sorted(ys, ny, p->y1 + reach, true);
        if (i0 >= i1 || j0 >= j1) continue;
        const Edges edges(*p);
        for (std::ptrdiff_t r = j0 / kTile; r <= (j1 - 1) / kTile; ++r) {
            const std::ptrdiff_t b0 = std::max(j0, r * kTile), b1 = std::min(j1, (r + 1) * kTile);
            for (std::ptrdiff_t c = i0 / kTile; c <= (i1 - 1) / kTile; ++c) {
                const std::ptrdiff_t a0 = std::max(i0, c * kTile);
                const std::ptrdiff_t a1 = std::min(i1, (c + 1) * kTile);
                const double m = tiles.max[static_cast<std::size_t>(r * tiles.cols + c)];
                if (skips(*p, xs, ys, a0, a1, b0, b1, m)) continue;
                min_polygon(field, nx, xs, ys, *p, edges, a0, a1, b0, b1);
                tiles.refresh(field, c, r);
            }
        }
    }
}

}  // namespace parkzero::core::distance_field
