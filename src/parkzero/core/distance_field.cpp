#include "distance_field.hpp"

#include <algorithm>
#include <limits>

namespace parkzero::core::distance_field {
namespace {

// np.searchsorted(sorted, value, side): the first index whose element is >= (left) or > (right)
// the value.
std::ptrdiff_t search_sorted(const double* sorted, std::ptrdiff_t n, double value, bool right) {
    return right ? std::upper_bound(sorted, sorted + n, value) - sorted
                 : std::lower_bound(sorted, sorted + n, value) - sorted;
}

// One polygon over nodes [j0, j1) x [i0, i1): per node the smallest squared distance to an edge
// (the reference's `_segment_distance_sq`: t clipped to [0, 1], the residual squared) and the
// crossing-number toggle of every edge whose y-span holds the node's row and whose crossing lies
// right of the node; then sqrt, the sign, and np.minimum with what the field holds. A node
// outside the polygon's box is at least the box distance from it: where that exceeds what the
// node holds (with room for rounding), the minimum keeps the node's value, so it is skipped.
void min_polygon(double* f, std::ptrdiff_t nx, const double* xs, const double* ys,
                 const collision::Polygon& p, std::ptrdiff_t i0, std::ptrdiff_t i1,
                 std::ptrdiff_t j0, std::ptrdiff_t j1) {
    const double* v = p.xy.data();
    const std::size_t nv = p.size();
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
            for (std::size_t e = 0; e < nv; ++e) {
                const double* a = v + 2 * e;
                const double* b = v + 2 * ((e + 1) % nv);
                const double ex = b[0] - a[0], ey = b[1] - a[1];
                const double dx = x - a[0], dy = y - a[1];
                const double length2 = ex * ex + ey * ey;
                double d2;
                if (length2 == 0.0) {
                    d2 = dx * dx + dy * dy;
                } else {
                    double t = dx * (ex / length2) + dy * (ey / length2);
                    if (t < 0.0) t = 0.0;
                    if (t > 1.0) t = 1.0;
                    const double rx = dx - t * ex, ry = dy - t * ey;
                    d2 = rx * rx + ry * ry;
                }
                if (d2 < best) best = d2;  // np.minimum; no NaN here
                if ((a[1] > y) != (b[1] > y)) {
                    const double x_cross = a[0] + (y - a[1]) * ((b[0] - a[0]) / (b[1] - a[1]));
                    if (x < x_cross) inside = !inside;
                }
            }
            const double d = std::sqrt(best);
            const double sd = inside ? -d : d;
            *w = *w < sd ? *w : sd;  // np.minimum: of equal values (0 and -0) the second
        }
    }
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
    const std::ptrdiff_t nodes = nx * ny;
    for (const collision::Polygon* p : order) {
        double reach = -std::numeric_limits<double>::infinity();  // float(field.max())
        for (std::ptrdiff_t n = 0; n < nodes; ++n) reach = field[n] > reach ? field[n] : reach;
        const std::ptrdiff_t i0 = search_sorted(xs, nx, p->x0 - reach, false);
        const std::ptrdiff_t i1 = search_sorted(xs, nx, p->x1 + reach, true);
        const std::ptrdiff_t j0 = search_sorted(ys, ny, p->y0 - reach, false);
        const std::ptrdiff_t j1 = search_sorted(ys, ny, p->y1 + reach, true);
        if (i0 >= i1 || j0 >= j1) continue;
        min_polygon(field, nx, xs, ys, *p, i0, i1, j0, j1);
    }
}

}  // namespace parkzero::core::distance_field
