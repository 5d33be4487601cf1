#include "collision_polygon.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace parkzero::core::collision {
namespace {

// Far above the rounding of a crossing's x (~1e-14 m at car-park coordinates).
constexpr double kOutsideBoxM = 1e-9;

}  // namespace

Polygon::Polygon(std::vector<double> vertices_xy) : xy(std::move(vertices_xy)) {
    if (xy.size() < 2 || xy.size() % 2 != 0) {
        throw std::invalid_argument("a polygon needs at least one vertex (x, y)");
    }
    x0 = x1 = xy[0];
    y0 = y1 = xy[1];
    for (std::size_t e = 1; e < size(); ++e) {
        x0 = std::fmin(x0, xy[2 * e]);
        x1 = std::fmax(x1, xy[2 * e]);
        y0 = std::fmin(y0, xy[2 * e + 1]);
        y1 = std::fmax(y1, xy[2 * e + 1]);
    }
}

bool Polygon::contains(double x, double y) const {
    bool inside = false;
    const std::size_t n = size();
    for (std::size_t j = 0, i = n - 1; j < n; i = j++) {
        const double ax = xy[2 * i], ay = xy[2 * i + 1], bx = xy[2 * j], by = xy[2 * j + 1];
        if ((ay > y) != (by > y)) {
            const double x_cross = ax + (y - ay) * ((bx - ax) / (by - ay));
            if (x < x_cross) inside = !inside;
        }
    }
    return inside;
}

PolygonIndex::PolygonIndex(std::vector<Polygon> polygons, double cell_m)
    : polygons_(std::move(polygons)) {
    if (!(std::isfinite(cell_m) && cell_m > 0.0)) {
        throw std::invalid_argument("the index's cell size must be finite and > 0");
    }
    if (polygons_.empty()) return;
    gx0_ = gx1_ = polygons_[0].x0;
    gy0_ = gy1_ = polygons_[0].y0;
    for (const Polygon& p : polygons_) {
        gx0_ = std::fmin(gx0_, p.x0);
        gx1_ = std::fmax(gx1_, p.x1);
        gy0_ = std::fmin(gy0_, p.y0);
        gy1_ = std::fmax(gy1_, p.y1);
    }
    inv_cell_ = 1.0 / cell_m;
    nx_ = static_cast<std::ptrdiff_t>((gx1_ - gx0_) * inv_cell_) + 1;
    ny_ = static_cast<std::ptrdiff_t>((gy1_ - gy0_) * inv_cell_) + 1;
    cells_.resize(static_cast<std::size_t>(nx_ * ny_));
    for (std::size_t k = 0; k < polygons_.size(); ++k) {
        const Polygon& p = polygons_[k];
        first_col_.push_back(col(p.x0));
        first_row_.push_back(row(p.y0));
        for (std::ptrdiff_t j = row(p.y0); j <= row(p.y1); ++j) {
            for (std::ptrdiff_t i = col(p.x0); i <= col(p.x1); ++i) {
                cells_[j * nx_ + i].push_back(static_cast<std::uint32_t>(k));
            }
        }
    }
}

// The cell of a coordinate along one axis of n cells from `origin`, clamped to the grid: monotonic,
// so a box's cells are a range.
std::ptrdiff_t PolygonIndex::cell(double v, double origin, std::ptrdiff_t n) const {
    const double u = std::floor((v - origin) * inv_cell_);
    if (u <= 0.0) return 0;
    return u >= static_cast<double>(n - 1) ? n - 1 : static_cast<std::ptrdiff_t>(u);
}

bool rectangle_meets_polygon(const Rectangle& r, const Polygon& p) {
    const double hl = r.half_length, hw = r.half_width;
    const std::size_t n = p.size();
    // Vertices in the rectangle's frame: centred on it, its heading along +x.
    auto local = [&r, &p](std::size_t k, double& u, double& v) {
        const double dx = p.xy[2 * k] - r.cx, dy = p.xy[2 * k + 1] - r.cy;
        u = r.c * dx + r.s * dy;
        v = r.c * dy - r.s * dx;
    };
    double au, av;
    local(n - 1, au, av);
    for (std::size_t k = 0; k < n; ++k) {
        double bu, bv;
        local(k, bu, bv);
        // The rectangle's axes: the edge's extent against the half extents (std::max/min, not
        // fmax/fmin, which are libm calls: equal here, where nothing is NaN).
        const bool overlaps = std::max(au, bu) >= -hl && std::min(au, bu) <= hl &&
                              std::max(av, bv) >= -hw && std::min(av, bv) <= hw;
        if (overlaps) {
            // The edge's normal (-dv, du): the edge projects to one point there, the rectangle
            // to +-(hl |dv| + hw |du|). A zero-length edge passes (it is a point in the box).
            const double du = bu - au, dv = bv - av;
            if (std::fabs(du * av - dv * au) <= hl * std::fabs(dv) + hw * std::fabs(du)) {
                return true;
            }
        }
        au = bu;
        av = bv;
    }
    // No edge meets it: the rectangle is wholly inside the polygon or wholly outside. A centre
    // outside the polygon's box by more than kOutsideBoxM is outside it: no edge crosses its
    // row (above or below the box), or every crossing lies on one side of it (left or right;
    // a crossing is within rounding of its edge's x range), an even number: the crossing test
    // answers false, and need not run.
    if (r.cx < p.x0 - kOutsideBoxM || r.cx > p.x1 + kOutsideBoxM ||
        r.cy < p.y0 - kOutsideBoxM || r.cy > p.y1 + kOutsideBoxM) {
        return false;
    }
    return p.contains(r.cx, r.cy);
}

}  // namespace parkzero::core::collision
