// Obstacle polygons and the exact test of an oriented rectangle (the car's footprint) against
// one: the collision world's last stage, for the poses its distance-field prefilter leaves open.
#pragma once

#include <algorithm>
#include <cmath>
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

// An axis-aligned box [x0, x1] x [y0, y1].
struct Box {
    double x0, x1, y0, y1;
};

// Items (by their index) on a coarse uniform grid of their boxes: a query box visits only the
// items listed in the cells it covers, each once, instead of all of them.
class BoxGrid {
public:
    // cell_m > 0: about the query boxes' size, so that a query covers a few cells.
    BoxGrid(const std::vector<Box>& boxes, double cell_m);

    // Calls hit(index) for each item whose box meets the closed box [x0, x1] x [y0, y1], until
    // one returns true; returns whether one did.
    template <class Hit>
    bool any(double x0, double x1, double y0, double y1, Hit&& hit) const {
        if (empty_ || x1 < gx0_ || y1 < gy0_ || x0 > gx1_ || y0 > gy1_) return false;
        const std::ptrdiff_t i0 = col(x0), i1 = col(x1), j0 = row(y0), j1 = row(y1);
        for (std::ptrdiff_t j = j0; j <= j1; ++j) {
            for (std::ptrdiff_t i = i0; i <= i1; ++i) {
                for (const Entry& e : cells_[j * nx_ + i]) {
                    const Box& b = e.box;
                    if (b.x1 < x0 || b.x0 > x1 || b.y1 < y0 || b.y0 > y1) continue;
                    // Once per query: in the first cell of the query the item's box is in.
                    const bool first = i == std::max(i0, e.first_col) &&
                                       j == std::max(j0, e.first_row);
                    if (first && hit(e.index)) return true;
                }
            }
        }
        return false;
    }

private:
    // The cell of a coordinate along one axis of n cells from `origin`, clamped to the grid:
    // monotonic, so a box's cells are a range.
    std::ptrdiff_t cell(double v, double origin, std::ptrdiff_t n) const {
        const double u = std::floor((v - origin) * inv_cell_);
        if (u <= 0.0) return 0;
        return u >= static_cast<double>(n - 1) ? n - 1 : static_cast<std::ptrdiff_t>(u);
    }
    std::ptrdiff_t col(double x) const { return cell(x, gx0_, nx_); }
    std::ptrdiff_t row(double y) const { return cell(y, gy0_, ny_); }

    // An item in a cell's list, with what a query reads of it at hand (no lookup elsewhere).
    struct Entry {
        Box box;
        std::ptrdiff_t first_col, first_row;  // its box's first cell
        std::uint32_t index;
    };

    bool empty_ = true;
    double gx0_ = 0.0, gy0_ = 0.0, gx1_ = 0.0, gy1_ = 0.0, inv_cell_ = 1.0;
    std::ptrdiff_t nx_ = 0, ny_ = 0;
    std::vector<std::vector<Entry>> cells_;  // [ny * nx]: items whose box meets it
};

// An oriented rectangle: centre, unit heading (c, s) and half extents along and across it.
struct Rectangle {
    double cx, cy, c, s, half_length, half_width;
};

// An edge of a polygon, from a to b (a == b for a one-vertex polygon's).
struct Segment {
    double ax, ay, bx, by;
};

// Does the closed segment meet the closed rectangle (separating axes: the rectangle's two and the
// segment's normal)? Exact up to the rounding of the rectangle's frame (~1e-15 relative), so it
// errs only where the two touch to within that.
bool segment_meets_rectangle(const Rectangle& r, const Segment& e);

// The obstacle polygons for the exact test of a rectangle: their edges and the polygons
// themselves, each on a BoxGrid.
class Obstacles {
public:
    // cell_m > 0: about the query rectangles' size.
    Obstacles(std::vector<Polygon> polygons, double cell_m);

    // Does the closed rectangle meet a closed polygon: does an edge of one meet it, or, failing
    // that, is it wholly inside one (its centre is)? box: the rectangle's axis-aligned box,
    // grown by more than the rounding of the frame (an edge whose box misses it is separated
    // from the rectangle by more than that, and no edge test would find them touching).
    // centre_outside: the caller knows the centre outside every polygon (by more than the
    // rounding of the crossing test), so the containment test need not run.
    bool meet(const Rectangle& r, const Box& box, bool centre_outside) const;

private:
    std::vector<Polygon> polygons_;
    std::vector<Segment> edges_;
    BoxGrid edge_grid_, polygon_grid_;
};

}  // namespace parkzero::core::collision
