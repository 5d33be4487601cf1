// Obstacle polygons and the exact test of an oriented rectangle (the car's footprint) against
// one: the collision world's last stage, for the poses its distance-field prefilter leaves open.
#pragma once

#include <cstddef>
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
