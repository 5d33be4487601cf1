// Obstacle polygons and the exact test of an oriented rectangle (the car's footprint) against
// one: the collision world's last stage, for the poses its distance-field prefilter leaves open.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace parkzero::core::collision {

// A simple polygon (convex or not, either orientation; the even-odd rule decides inside) and its
// axis-aligned box.
struct Polygon {
    std::vector<double> xy;  // [V, 2], V >= 1
    double x0 = 0.0, x1 = 0.0, y0 = 0.0, y1 = 0.0;

    // Takes the vertices [V, 2] (V >= 1) and computes the box.
    explicit Polygon(std::vector<double> vertices_xy);

    std::size_t size() const { return xy.size() / 2; }
    double box_area() const { return (x1 - x0) * (y1 - y0); }

    // Crossing-number test of a point (a point on the boundary may go either way).
    bool contains(double x, double y) const;
};

// The polygons on a coarse uniform grid of their boxes: a query box visits only the polygons
// listed in the cells it covers, each once, instead of all of them (a car park has ~100).
class PolygonIndex {
public:
    // cell_m > 0: about the query boxes' size, so that a query covers a few cells.
    PolygonIndex(std::vector<Polygon> polygons, double cell_m);

    // Calls hit(polygon) for each polygon whose box meets the closed box [x0, x1] x [y0, y1],
    // until one returns true; returns whether one did.
    template <class Hit>
    bool any(double x0, double x1, double y0, double y1, Hit&& hit) const {
        if (polygons_.empty() || x1 < gx0_ || y1 < gy0_ || x0 > gx1_ || y0 > gy1_) return false;
        const std::ptrdiff_t i0 = col(x0), i1 = col(x1), j0 = row(y0), j1 = row(y1);
        for (std::ptrdiff_t j = j0; j <= j1; ++j) {
            for (std::ptrdiff_t i = i0; i <= i1; ++i) {
                for (const std::uint32_t k : cells_[j * nx_ + i]) {
                    const Polygon& p = polygons_[k];
                    // Once per query: in the first cell of the query the polygon's box is in.
                    const bool first = i == std::max(i0, first_col_[k]) &&
                                       j == std::max(j0, first_row_[k]);
                    if (!first) continue;
                    if (p.x1 < x0 || p.x0 > x1 || p.y1 < y0 || p.y0 > y1) continue;
                    if (hit(p)) return true;
                }
            }
        }
        return false;
    }

    const std::vector<Polygon>& polygons() const { return polygons_; }

private:
    std::ptrdiff_t cell(double v, double origin, std::ptrdiff_t n) const;
    std::ptrdiff_t col(double x) const { return cell(x, gx0_, nx_); }
    std::ptrdiff_t row(double y) const { return cell(y, gy0_, ny_); }

    std::vector<Polygon> polygons_;
    double gx0_ = 0.0, gy0_ = 0.0, gx1_ = 0.0, gy1_ = 0.0, inv_cell_ = 1.0;
    std::ptrdiff_t nx_ = 0, ny_ = 0;
    std::vector<std::vector<std::uint32_t>> cells_;  // [ny * nx]: polygons whose box meets it
    std::vector<std::ptrdiff_t> first_col_, first_row_;  // per polygon: its box's first cell
};

// An oriented rectangle: centre, unit heading (c, s) and half extents along and across it.
struct Rectangle {
    double cx, cy, c, s, half_length, half_width;
};

// Does the closed rectangle meet the closed polygon: does an edge of the polygon meet the
// rectangle (separating axes: the rectangle's two and the edge's normal), or, failing that, is
// the rectangle wholly inside (its centre is)? Exact up to the rounding of the rectangle's frame
// (~1e-15 relative), so it errs only where the two touch to within that.
bool rectangle_meets_polygon(const Rectangle& r, const Polygon& p);

}  // namespace parkzero::core::collision
