// The network's input planes (parkzero.learning.features): the egocentric crop of each node's
// scene, written into a caller's float32 buffer [N, C, H, W], C = kChannels or kRouteChannels.
//
// Channel order, as features.CHANNEL_NAMES + ROUTE_CHANNELS name them: obstacle bits 0..4 of the
// scene raster, out_of_bounds, footprint_current / _parent / _target, gear, steer, parent_gear,
// parent_steer, target_dx, target_dy, target_cos, target_sin, then route_delta, route_to_go.
//
// Every value is computed with the operations, in the order and at the precision (float32 for the
// crop's geometry, float64 for the constant and route planes, cast at the end) of the numpy
// renderer this replaces (tests/learning/features_reference.py), with the same libm calls and no
// floating-point contraction: the planes equal that renderer's bit for bit, and the raster that
// renderer's numpy rasteriser's.
#pragma once

#include <cstddef>
#include <cstdint>

namespace parkzero::core::features {

inline constexpr std::size_t kObstacleKinds = 5;
inline constexpr std::size_t kChannels = 17;       // without the route planes
inline constexpr std::size_t kRouteChannels = 19;  // with route_delta and route_to_go

// A scene's obstacle bitmask with its one-cell zero border: [rows, cols] = [ny + 2, nx + 2];
// scene cell [i, j] is padded[(i + 1) * cols + j + 1], lower-left corner (x0 + j r, y0 + i r).
struct Raster {
    const std::uint8_t* padded;
    std::size_t rows, cols;
    double x0_m, y0_m, resolution_m;
};

struct Bounds {
    double x_min_m, x_max_m, y_min_m, y_max_m;
};

struct Vehicle {
    double wheelbase_m, front_overhang_m, rear_overhang_m, width_m, max_steer_rad;
};

struct Scene {
    Raster raster;
    Bounds bounds;
    Vehicle vehicle;
};

// Distances [ny, nx] to one target (planning.heuristics.GridHeuristic), inf where unreachable.
struct RouteGrid {
    const double* distance_yx_m;
    std::size_t ny, nx;
    double origin_x_m, origin_y_m, resolution_m;
};

struct Config {
    std::size_t grid_size;     // H = W, even
    double resolution_m;       // crop cell
    std::size_t supersample;   // s x s raster samples per crop cell, OR-ed
    double target_scale_m;     // target_dx / _dy divisor
    bool route;                // write the route planes (C = kRouteChannels)
    double route_scale_m;      // route_delta divisor (route_to_go: twice it)
};

// Node n's scene is scenes[scene[n]], its route grid routes[route[n]] (route unused without
// config.route); poses are [count, 3] (x_m, y_m, yaw_rad) rows, the rest [count].
struct Nodes {
    std::size_t count;
    const std::int64_t* scene;
    const std::int64_t* route;
    const double* pose;
    const double* parent_pose;
    const double* target_pose;
    const double* gear;
    const double* steer_rad;
    const double* parent_gear;
    const double* parent_steer_rad;
};

// A polygon of the scene (count >= 1 vertices [count, 2] (x, y), closed implicitly) and its
// kind's bit in the raster.
struct Polygon {
    const double* xy;
    std::size_t count;
    std::uint8_t bit;
};

// The raster's cell counts over the bounds at resolution_m: max(1, ceil(extent / resolution_m)).
std::size_t raster_cells(double extent_m, double resolution_m);

// features.rasterise_scenario: padded [(ny + 2) * (nx + 2)] (ny, nx: raster_cells of the bounds'
// height and width) gets, in its interior, the OR of the bits of the polygons that cover a cell's
// centre (even-odd rule, per polygon) or whose edge, sampled every half cell, has a point in the
// cell; then grown by a square of dilate_cells on each side; the one-cell border stays 0.
void rasterise(const Bounds& bounds, double resolution_m, const Polygon* polygons,
               std::size_t count, std::size_t dilate_cells, std::uint8_t* padded);

// Writes every element of out [count, C, grid_size, grid_size]. The crop's cell coordinates are
// kept per thread from call to call (rebuilt when the crop changes), so a render allocates nothing.
void render(const Config& config, const Scene* scenes, const RouteGrid* routes, const Nodes& nodes,
            float* out);

}  // namespace parkzero::core::features
