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

BoxGrid::BoxGrid(const std::vector<Box>& boxes, double cell_m) : empty_(boxes.empty()) {
    if (!(std::isfinite(cell_m) && cell_m > 0.0)) {
        throw std::invalid_argument("the index's cell size must be finite and > 0");
    }
    if (boxes.empty()) return;
    gx0_ = gx1_ = boxes[0].x0;
    gy0_ = gy1_ = boxes[0].y0;
    for (const Box& b : boxes) {
        gx0_ = std::fmin(gx0_, b.x0);
        gx1_ = std::fmax(gx1_, b.x1);
        gy0_ = std::fmin(gy0_, b.y0);
        gy1_ = std::fmax(gy1_, b.y1);
    }
    inv_cell_ = 1.0 / cell_m;
    nx_ = static_cast<std::ptrdiff_t>((gx1_ - gx0_) * inv_cell_) + 1;
    ny_ = static_cast<std::ptrdiff_t>((gy1_ - gy0_) * inv_cell_) + 1;
    cells_.resize(static_cast<std::size_t>(nx_ * ny_));
    for (std::size_t k = 0; k < boxes.size(); ++k) {
        const Box& b = boxes[k];
        const Entry e{b, col(b.x0), row(b.y0), static_cast<std::uint32_t>(k)};
        for (std::ptrdiff_t j = row(b.y0); j <= row(b.y1); ++j) {
            for (std::ptrdiff_t i = col(b.x0); i <= col(b.x1); ++i) {
                cells_[j * nx_ + i].push_back(e);
            }
        }
    }
}

namespace {

std::vector<Segment> edges_of(const std::vector<Polygon>& polygons) {
    std::vector<Segment> edges;
    for (const Polygon& p : polygons) {
        const std::size_t n = p.size();
        for (std::size_t k = 0, prev = n - 1; k < n; prev = k++) {
            edges.push_back({p.xy[2 * prev], p.xy[2 * prev + 1], p.xy[2 * k], p.xy[2 * k + 1]});
        }
    }
    return edges;
}

std::vector<Box> boxes_of(const std::vector<Segment>& edges) {
    std::vector<Box> boxes;
    for (const Segment& e : edges) {
        boxes.push_back({std::min(e.ax, e.bx), std::max(e.ax, e.bx), std::min(e.ay, e.by),
                         std::max(e.ay, e.by)});
    }
    return boxes;
}

std::vector<Box> boxes_of(const std::vector<Polygon>& polygons) {
    std::vector<Box> boxes;
    for (const Polygon& p : polygons) boxes.push_back({p.x0, p.x1, p.y0, p.y1});
    return boxes;
}

}  // namespace

Obstacles::Obstacles(std::vector<Polygon> polygons, double cell_m)
    : polygons_(std::move(polygons)), edges_(edges_of(polygons_)),
      edge_grid_(boxes_of(edges_), cell_m), polygon_grid_(boxes_of(polygons_), cell_m) {}

bool segment_meets_rectangle(const Rectangle& r, const Segment& e) {
    const double hl = r.half_length, hw = r.half_width;
    // The end points in the rectangle's frame: centred on it, its heading along +x.
    auto local = [&r](double x, double y, double& u, double& v) {
        const double dx = x - r.cx, dy = y - r.cy;
        u = r.c * dx + r.s * dy;
        v = r.c * dy - r.s * dx;
    };
    double au, av, bu, bv;
    local(e.ax, e.ay, au, av);
    local(e.bx, e.by, bu, bv);
    // The rectangle's axes: the edge's extent against the half extents (std::max/min, not
    // fmax/fmin, which are libm calls: equal here, where nothing is NaN).
    const bool overlaps = std::max(au, bu) >= -hl && std::min(au, bu) <= hl &&
                          std::max(av, bv) >= -hw && std::min(av, bv) <= hw;
    if (!overlaps) return false;
    // The edge's normal (-dv, du): the edge projects to one point there, the rectangle to
    // +-(hl |dv| + hw |du|). A zero-length edge passes (it is a point in the box).
    const double du = bu - au, dv = bv - av;
    return std::fabs(du * av - dv * au) <= hl * std::fabs(dv) + hw * std::fabs(du);
}

bool Obstacles::meet(const Rectangle& r, const Box& box, bool centre_outside) const {
    if (edge_grid_.any(box.x0, box.x1, box.y0, box.y1,
                       [&](std::uint32_t k) { return segment_meets_rectangle(r, edges_[k]); })) {
        return true;
    }
    if (centre_outside) return false;
    // No edge meets it: the rectangle is wholly inside a polygon or outside them all. A centre
    // outside a polygon's box by more than kOutsideBoxM is outside it: no edge crosses its row
    // (above or below the box), or every crossing lies on one side of it (left or right; a
    // crossing is within rounding of its edge's x range), an even number: the crossing test
    // answers false, and need not run.
    return polygon_grid_.any(r.cx - kOutsideBoxM, r.cx + kOutsideBoxM, r.cy - kOutsideBoxM,
                             r.cy + kOutsideBoxM, [&](std::uint32_t k) {
                                 return polygons_[k].contains(r.cx, r.cy);
                             });
}

}  // namespace parkzero::core::collision
