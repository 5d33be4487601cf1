// The network's input planes (features.hpp). Comments name the numpy expression each step
// reproduces; the crop's geometry is float32 where numpy's is, so a sample point lands in the
// raster cell, and a cell centre on the side of a bound or footprint edge, that it lands on there.

#include "features.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "angles.hpp"
#include "paths.hpp"

namespace parkzero::core::features {

namespace {

// Channel indices (features.hpp lists the order).
constexpr std::size_t kOutOfBounds = 5, kFootprintCurrent = 6, kFootprintParent = 7,
                      kFootprintTarget = 8, kGear = 9, kSteer = 10, kParentGear = 11,
                      kParentSteer = 12, kTargetDx = 13, kTargetDy = 14, kTargetCos = 15,
                      kTargetSin = 16, kRouteDelta = 17, kRouteToGo = 18;

// np.clip(v, lo, hi) = min(max(v, lo), hi) with numpy's max (a > b ? a : b) and min, so a zero
// keeps the sign numpy gives it; branch-free (maxsd / minsd). Values are never NaN here: the
// binding refuses non-finite input.
template <typename T>
T clip(T v, T lo, T hi) {
    const T lower = v > lo ? v : lo;
    return lower < hi ? lower : hi;
}

// The crop's points in the ego frame: cell centres (float64, and as float32) and the supersample
// points (float32), row-major; row 0 ahead (x), column 0 on the left (y); and scratch rows of the
// supersample points' raster indices and the cells' obstacle bits.
struct Cells {
    std::size_t n = 0, s = 0;
    double r = 0.0;
    std::vector<double> x, y;
    std::vector<float> x32, y32, sub_x, sub_y;
    std::vector<std::int32_t> index;
    std::vector<std::uint8_t> bits;

    void build(std::size_t n_, double r_, std::size_t s_) {
        n = n_, r = r_, s = s_;
        const std::size_t count = n * n;
        std::vector<double> e(n), sub(s);
        // (n / 2 - np.arange(n) - 0.5) * r and ((np.arange(s) + 0.5) / s - 0.5) * r
        for (std::size_t i = 0; i < n; ++i) e[i] = (static_cast<double>(n) / 2.0 - i - 0.5) * r;
        for (std::size_t a = 0; a < s; ++a) sub[a] = ((a + 0.5) / static_cast<double>(s) - 0.5) * r;
        x.resize(count), y.resize(count), x32.resize(count), y32.resize(count), bits.resize(count);
        sub_x.resize(count * s * s), sub_y.resize(count * s * s), index.resize(count * s * s);
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = 0; j < n; ++j) {
                const std::size_t p = i * n + j;
                x[p] = e[i], y[p] = e[j];
                x32[p] = static_cast<float>(e[i]), y32[p] = static_cast<float>(e[j]);
                for (std::size_t a = 0; a < s; ++a) {
                    for (std::size_t b = 0; b < s; ++b) {
                        sub_x[(p * s + a) * s + b] = static_cast<float>(e[i] + sub[a]);
                        sub_y[(p * s + a) * s + b] = static_cast<float>(e[j] + sub[b]);
                    }
                }
            }
        }
    }
};

// The calling thread's cells, rebuilt only when the crop changes: a render allocates nothing.
Cells& cells_for(const Config& config) {
    thread_local Cells cells;
    if (cells.n != config.grid_size || cells.r != config.resolution_m ||
        cells.s != config.supersample) {
        cells.build(config.grid_size, config.resolution_m, config.supersample);
    }
    return cells;
}

// to_ego: `other` in the frame of a pose with cos c, sin s.
Pose to_ego(const double* pose, double c, double s, const double* other) {
    const double dx = other[0] - pose[0], dy = other[1] - pose[1];
    return {c * dx + s * dy, -s * dx + c * dy, py_mod(other[2] - pose[2] + kPi, kTwoPi) - kPi};
}

void fill(float* plane, std::size_t count, float value) { std::fill(plane, plane + count, value); }

// _rect_mask: 1 where a cell centre lies in the car's rectangle at the ego pose rel.
void footprint(const Cells& cells, const Vehicle& v, const Pose& rel, float* plane) {
    const double c = std::cos(rel.yaw), s = std::sin(rel.yaw);
    const double front = v.wheelbase_m + v.front_overhang_m;
    const double mid = 0.5 * (front - v.rear_overhang_m);
    const auto u0 = static_cast<float>(c * rel.x + s * rel.y + mid);
    const auto v0 = static_cast<float>(-s * rel.x + c * rel.y);
    const auto c32 = static_cast<float>(c), s32 = static_cast<float>(s);
    const double length = v.wheelbase_m + v.front_overhang_m + v.rear_overhang_m;
    const auto half_length = static_cast<float>(0.5 * length);
    const auto half_width = static_cast<float>(0.5 * v.width_m);
    for (std::size_t p = 0; p < cells.x32.size(); ++p) {
        const float gx = cells.x32[p], gy = cells.y32[p];
        const float u = c32 * gx + s32 * gy - u0;
        const float w = c32 * gy - s32 * gx - v0;
        plane[p] = static_cast<float>((std::fabs(u) <= half_length) & (std::fabs(w) <= half_width));
    }
}

// _static_layers: the five obstacle planes (nearest raster cell of each sample point, OR-ed over
// a cell's samples) and out_of_bounds (exact test of the cell centres, in float32).
void static_layers(Cells& cells, std::size_t ss, const Scene& scene, const double* pose, double c,
                   double s, float* out) {
    const Raster& r = scene.raster;
    const double inv_r = 1.0 / r.resolution_m;
    const auto col0 = static_cast<float>((pose[0] - r.x0_m) * inv_r);
    const auto row0 = static_cast<float>((pose[1] - r.y0_m) * inv_r);
    const auto cr = static_cast<float>(c * inv_r), sr = static_cast<float>(s * inv_r);
    // np.clip(f + 1.0, 0.0, n + 1.0).astype(np.int32): the padded cell, the border beyond.
    const auto col_max = static_cast<float>(static_cast<double>(r.cols - 2) + 1.0);
    const auto row_max = static_cast<float>(static_cast<double>(r.rows - 2) + 1.0);
    const auto cols = static_cast<std::int32_t>(r.cols);
    const std::size_t count = cells.x32.size();
    // The samples' raster indices first, in a loop of float arithmetic the compiler vectorises,
    // then the lookups (a gather it would not): one loop of both ran scalar.
    const float* __restrict sub_x = cells.sub_x.data();
    const float* __restrict sub_y = cells.sub_y.data();
    std::int32_t* __restrict index = cells.index.data();
    for (std::size_t q = 0; q < count * ss; ++q) {
        const float fx = col0 + cr * sub_x[q] - sr * sub_y[q];
        const float fy = row0 + sr * sub_x[q] + cr * sub_y[q];
        const auto jj = static_cast<std::int32_t>(clip(fx + 1.0f, 0.0f, col_max));
        const auto ii = static_cast<std::int32_t>(clip(fy + 1.0f, 0.0f, row_max));
        index[q] = ii * cols + jj;
    }
    // Sample a of every cell in turn, OR-ed into its cell: no inner loop of ss (mostly 1) per cell.
    std::uint8_t* __restrict bits = cells.bits.data();
    for (std::size_t p = 0; p < count; ++p) bits[p] = r.padded[index[p * ss]];
    for (std::size_t a = 1; a < ss; ++a) {
        for (std::size_t p = 0; p < count; ++p) bits[p] |= r.padded[index[p * ss + a]];
    }
    for (std::size_t k = 0; k < kObstacleKinds; ++k) {
        float* plane = out + k * count;
        for (std::size_t p = 0; p < count; ++p) plane[p] = static_cast<float>((bits[p] >> k) & 1u);
    }
    const Bounds& b = scene.bounds;
    const auto x_min = static_cast<float>(b.x_min_m), x_max = static_cast<float>(b.x_max_m);
    const auto y_min = static_cast<float>(b.y_min_m), y_max = static_cast<float>(b.y_max_m);
    const auto c32 = static_cast<float>(c), s32 = static_cast<float>(s);
    const auto px = static_cast<float>(pose[0]), py = static_cast<float>(pose[1]);
    // Restrict pointers and a select of floats: so written, the loop is vectorised (it ran scalar).
    float* __restrict oob = out + kOutOfBounds * count;
    const float* __restrict x32 = cells.x32.data();
    const float* __restrict y32 = cells.y32.data();
    for (std::size_t p = 0; p < count; ++p) {
        const float cx = px + c32 * x32[p] - s32 * y32[p];
        const float cy = py + s32 * x32[p] + c32 * y32[p];
        const bool inside = (cx >= x_min) & (cx <= x_max) & (cy >= y_min) & (cy <= y_max);
        oob[p] = inside ? 0.0f : 1.0f;
    }
}

// np.clip(np.rint(v), 0, hi) for an integer hi < 2**52, without a libm call: v + 2**52 rounds
// to the nearest integer, ties to even, as rint does; anything below 1/2 clips to 0.
double node(double v, double hi) {
    if (!(v > 0.0)) return 0.0;
    if (v >= hi) return hi;
    constexpr double kShift = 4503599627370496.0;  // 2**52
    return (v + kShift) - kShift;
}

// GridHeuristic.lookup: the nearest node's distance less one diagonal spacing, at least 0; its
// constants worked out once per node, not per cell.
struct RouteLookup {
    const RouteGrid& g;
    const double inv = 1.0 / g.resolution_m;
    const double x_max = g.nx - 1.0, y_max = g.ny - 1.0;
    const double spacing = g.resolution_m * std::sqrt(2.0);

    double operator()(double x, double y) const {
        const auto ix = static_cast<std::size_t>(node((x - g.origin_x_m) * inv, x_max));
        const auto iy = static_cast<std::size_t>(node((y - g.origin_y_m) * inv, y_max));
        return std::max(g.distance_yx_m[iy * g.nx + ix] - spacing, 0.0);
    }
};

// _route_layers: route_delta at every cell centre (float64 world points), route_to_go constant.
void route_layers(const Cells& cells, const RouteGrid& grid, double scale, const double* pose,
                  double c, double s, float* out) {
    const std::size_t count = cells.x.size();
    const RouteLookup lookup{grid};
    const double d_node = lookup(pose[0], pose[1]);
    float* delta = out + kRouteDelta * count;
    if (std::isfinite(d_node)) {
        for (std::size_t p = 0; p < count; ++p) {
            const double gx = cells.x[p], gy = cells.y[p];
            const double d = lookup(pose[0] + c * gx - s * gy, pose[1] + s * gx + c * gy);
            const double v = std::isfinite(d) ? (d - d_node) / scale : 1.0;
            delta[p] = static_cast<float>(clip(v, -1.0, 1.0));
        }
    } else {
        fill(delta, count, 1.0f);  // no route from the node: 1 everywhere
    }
    const double to_go = std::isfinite(d_node) ? d_node / (2.0 * scale) : 1.0;
    fill(out + kRouteToGo * count, count, static_cast<float>(clip(to_go, 0.0, 1.0)));
}

// One node's planes into planes [C, H, W].
void render_node(const Config& config, Cells& cells, const Scene& scene,
                 const RouteGrid* routes, const Nodes& nodes, std::size_t n, float* planes) {
    const std::size_t count = cells.x.size();
    const double scale = config.target_scale_m;
    const double* pose = nodes.pose + 3 * n;
    const double c = std::cos(pose[2]), s = std::sin(pose[2]);
    static_layers(cells, config.supersample * config.supersample, scene, pose, c, s, planes);
    const Vehicle& v = scene.vehicle;
    footprint(cells, v, {0.0, 0.0, 0.0}, planes + kFootprintCurrent * count);
    footprint(cells, v, to_ego(pose, c, s, nodes.parent_pose + 3 * n),
              planes + kFootprintParent * count);
    const Pose target = to_ego(pose, c, s, nodes.target_pose + 3 * n);
    footprint(cells, v, target, planes + kFootprintTarget * count);
    const double max_steer = v.max_steer_rad;
    const auto constant = [&](std::size_t channel, double value) {
        fill(planes + channel * count, count, static_cast<float>(value));
    };
    constant(kGear, clip(nodes.gear[n], -1.0, 1.0));
    constant(kSteer, clip(nodes.steer_rad[n] / max_steer, -1.0, 1.0));
    constant(kParentGear, clip(nodes.parent_gear[n], -1.0, 1.0));
    constant(kParentSteer, clip(nodes.parent_steer_rad[n] / max_steer, -1.0, 1.0));
    constant(kTargetDx, clip(target.x / scale, -1.0, 1.0));
    constant(kTargetDy, clip(target.y / scale, -1.0, 1.0));
    constant(kTargetCos, std::cos(target.yaw));
    constant(kTargetSin, std::sin(target.yaw));
    if (config.route) {
        route_layers(cells, routes[nodes.route[n]], config.route_scale_m, pose, c, s, planes);
    }
}

// std::lower_bound(centres, value) over the cell centres centres[j] = origin + (j + 0.5) r
// (increasing): the count of centres below value. Worked out from the spacing, then moved to the
// exact answer by comparing with the centres themselves, so it equals the search bit for bit.
std::size_t centres_below(const std::vector<double>& centres, double origin, double r,
                          double value) {
    const std::size_t n = centres.size();
    const double guess = std::ceil((value - origin) / r - 0.5);
    std::size_t j = guess <= 0.0 ? 0 : guess >= static_cast<double>(n) ? n
                                                                         : static_cast<std::size_t>(guess);
    while (j > 0 && !(centres[j - 1] < value)) --j;
    while (j < n && centres[j] < value) ++j;
    return j;
}

}  // namespace

std::size_t raster_cells(double extent_m, double resolution_m) {
    return std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(extent_m / resolution_m)));
}

void rasterise(const Bounds& bounds, double resolution_m, const Polygon* polygons,
               std::size_t count, std::size_t dilate_cells, std::uint8_t* padded) {
    const double r = resolution_m;
    const std::size_t nx = raster_cells(bounds.x_max_m - bounds.x_min_m, r);
    const std::size_t ny = raster_cells(bounds.y_max_m - bounds.y_min_m, r);
    // The mask with a zero margin of d cells on every side, so the growth needs no bounds tests:
    // scene cell [i, j] is mask[(i + d) * stride + j + d].
    const std::size_t d = dilate_cells, stride = nx + 2 * d;
    std::vector<std::uint8_t> mask((ny + 2 * d) * stride, 0);
    const auto cell = [&](std::size_t i, std::size_t j) -> std::uint8_t& {
        return mask[(i + d) * stride + j + d];
    };
    // Cell centres: b.x_min_m + (np.arange(nx) + 0.5) * resolution_m.
    std::vector<double> cx(nx), cy(ny);
    for (std::size_t j = 0; j < nx; ++j) cx[j] = bounds.x_min_m + (j + 0.5) * r;
    for (std::size_t i = 0; i < ny; ++i) cy[i] = bounds.y_min_m + (i + 0.5) * r;
    std::vector<std::size_t> cols;
    for (std::size_t k = 0; k < count; ++k) {
        const Polygon& poly = polygons[k];
        const double* v = poly.xy;
        double y_lo = v[1], y_hi = v[1];
        for (std::size_t e = 1; e < poly.count; ++e) {
            y_lo = std::min(y_lo, v[2 * e + 1]), y_hi = std::max(y_hi, v[2 * e + 1]);
        }
        // Inside: an edge crossing row i at x_at toggles the cells whose centre lies left of
        // x_at, i.e. the first searchsorted(cx, x_at) of them; a closed polygon crosses a row an
        // even number of times, so with the columns sorted the odd spans [c0, c1), [c2, c3) ...
        // are the cells toggled an odd number of times. Edges cross only the rows with
        // y_lo <= cy < y_hi.
        const std::size_t first = centres_below(cy, bounds.y_min_m, r, y_lo);
        const std::size_t last = centres_below(cy, bounds.y_min_m, r, y_hi);
        for (std::size_t i = first; i < last; ++i) {
            cols.clear();
            for (std::size_t e = 0; e < poly.count; ++e) {
                const double* a = v + 2 * e;
                const double* b = v + 2 * ((e + 1) % poly.count);
                if ((a[1] > cy[i]) == (b[1] > cy[i])) continue;
                const double x_at = a[0] + (cy[i] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                cols.push_back(centres_below(cx, bounds.x_min_m, r, x_at));
            }
            std::sort(cols.begin(), cols.end());
            for (std::size_t c = 0; c + 1 < cols.size(); c += 2) {
                for (std::size_t j = cols[c]; j < cols[c + 1]; ++j) cell(i, j) |= poly.bit;
            }
        }
        // Edges: n = max(2, ceil(length / (r / 2)) + 1) points t = i / (n - 1), the last 1.
        for (std::size_t e = 0; e < poly.count; ++e) {
            const double* a = v + 2 * e;
            const double* b = v + 2 * ((e + 1) % poly.count);
            const double dx = b[0] - a[0], dy = b[1] - a[1];
            const double length = std::sqrt(dx * dx + dy * dy);
            const auto spans = static_cast<std::int64_t>(std::ceil(length / (0.5 * r)));
            const std::int64_t steps = std::max<std::int64_t>(2, spans + 1);
            const double step = 1.0 / static_cast<double>(steps - 1);
            for (std::int64_t n = 0; n < steps; ++n) {
                const double t = n == steps - 1 ? 1.0 : n * step;
                // The cell is floor() of these; a point left of or below the bounds has no
                // cell, and for the others floor is the truncation (no libm call).
                const double jj = (a[0] + t * dx - bounds.x_min_m) / r;
                const double ii = (a[1] + t * dy - bounds.y_min_m) / r;
                if (jj >= 0 && jj < static_cast<double>(nx) && ii >= 0 &&
                    ii < static_cast<double>(ny)) {
                    cell(static_cast<std::size_t>(ii), static_cast<std::size_t>(jj)) |= poly.bit;
                }
            }
        }
    }
    // Grown by a (2 d + 1)^2 square: the OR along rows (into wide, margin rows kept), then along
    // columns, into the interior of the padded raster; its border stays 0.
    std::vector<std::uint8_t> wide((ny + 2 * d) * nx, 0);
    for (std::size_t i = 0; i < ny + 2 * d; ++i) {
        const std::uint8_t* src = mask.data() + i * stride;
        std::uint8_t* dst = wide.data() + i * nx;
        for (std::size_t q = 0; q <= 2 * d; ++q) {
            for (std::size_t j = 0; j < nx; ++j) dst[j] |= src[j + q];
        }
    }
    const std::size_t cols_padded = nx + 2;
    std::fill(padded, padded + (ny + 2) * cols_padded, std::uint8_t{0});
    for (std::size_t i = 0; i < ny; ++i) {
        std::uint8_t* dst = padded + (i + 1) * cols_padded + 1;
        for (std::size_t q = 0; q <= 2 * d; ++q) {
            const std::uint8_t* src = wide.data() + (i + q) * nx;
            for (std::size_t j = 0; j < nx; ++j) dst[j] |= src[j];
        }
    }
}

void render(const Config& config, const Scene* scenes, const RouteGrid* routes, const Nodes& nodes,
            float* out) {
    Cells& cells = cells_for(config);
    const std::size_t stride = (config.route ? kRouteChannels : kChannels) * cells.x.size();
    for (std::size_t n = 0; n < nodes.count; ++n) {
        render_node(config, cells, scenes[nodes.scene[n]], routes, nodes, n, out + n * stride);
    }
}

}  // namespace parkzero::core::features
