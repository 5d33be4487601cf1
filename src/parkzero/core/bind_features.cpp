// parkzero._core's feature rendering (features.hpp): rasterise_obstacles, which
// parkzero.learning.features.rasterise_scenario calls once per scene, and render_features, which
// FeatureRenderer.render_into calls with its cached scene rasters and route grids. Arguments are
// checked here, with errors that name them; the planes are written without the GIL into the
// caller's buffer, which is never reallocated or copied. Also LeafEvaluator (leaf_evaluator.hpp),
// the render and the network's forward pass of one planning search's leaves, which its whole
// loop runs in the core with (MctsSearch.run); it takes the same scene and route tuples.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind_common.hpp"
#include "features.hpp"
#include "leaf_evaluator.hpp"
#include "net_forward.hpp"

namespace py = pybind11;
namespace features = parkzero::core::features;
namespace mcts = parkzero::core::mcts;
namespace net = parkzero::core::net;

namespace {

using parkzero::core::bind::shape_of;

using Floats = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Indices = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
using Bits = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>;

// Messages are built only on failure: a render of one node is a few microseconds.
[[noreturn]] void fail(const char* group, std::size_t k, const char* field, const char* must,
                       double v) {
    throw py::value_error(std::string(group) + "[" + std::to_string(k) + "] " + field +
                          " must be " + must + ", got " + std::to_string(v));
}

double finite(double v, const char* group, std::size_t k, const char* field) {
    if (!std::isfinite(v)) fail(group, k, field, "finite", v);
    return v;
}

double positive(double v, const char* group, std::size_t k, const char* field) {
    if (!(std::isfinite(v) && v > 0.0)) fail(group, k, field, "positive and finite", v);
    return v;
}

double positive(double v, const char* name) {
    if (!(std::isfinite(v) && v > 0.0)) {
        throw py::value_error(std::string(name) + " must be positive and finite, got " +
                              std::to_string(v));
    }
    return v;
}

// A per-node array of float64: shape [count] (columns 0) or [count, columns], all finite.
Floats node_floats(const py::handle& obj, const char* name, py::ssize_t count,
                   py::ssize_t columns) {
    Floats a = Floats::ensure(obj);
    if (!a) {
        PyErr_Clear();
        throw py::type_error(std::string(name) + " must be an array of floats");
    }
    const bool ok = columns == 0 ? (a.ndim() == 1 && a.shape(0) == count)
                                 : (a.ndim() == 2 && a.shape(0) == count && a.shape(1) == columns);
    if (!ok) {
        const std::string want = columns == 0 ? "[" + std::to_string(count) + "]"
                                              : "[" + std::to_string(count) + ", " +
                                                    std::to_string(columns) + "]";
        throw py::value_error(std::string(name) + " must have shape " + want + ", got " +
                              shape_of(a));
    }
    const double* v = a.data();
    for (py::ssize_t i = 0; i < a.size(); ++i) {
        if (!std::isfinite(v[i])) {
            throw py::value_error(std::string(name) + " must be finite; element " +
                                  std::to_string(i) + " holds " + std::to_string(v[i]));
        }
    }
    return a;
}

// Indices [count], each in [0, size): which scene / route grid a node uses.
Indices node_indices(const py::handle& obj, const char* name, py::ssize_t count, std::size_t size) {
    Indices a = Indices::ensure(obj);
    if (!a || a.ndim() != 1 || a.shape(0) != count) {
        PyErr_Clear();
        throw py::value_error(std::string(name) + " must be an integer array of shape [" +
                              std::to_string(count) + "]");
    }
    const std::int64_t* v = a.data();
    for (py::ssize_t i = 0; i < count; ++i) {
        if (v[i] < 0 || static_cast<std::size_t>(v[i]) >= size) {
            throw py::value_error(std::string(name) + "[" + std::to_string(i) + "] = " +
                                  std::to_string(v[i]) + " is not in [0, " +
                                  std::to_string(size) + ")");
        }
    }
    return a;
}

// group[k] as a tuple of `size` items, laid out as `layout` says.
py::tuple tuple_of(const py::handle& obj, std::size_t size, const char* group, std::size_t k,
                   const char* layout) {
    if (!py::isinstance<py::tuple>(obj) || py::len(obj) != size) {
        throw py::value_error(std::string(group) + "[" + std::to_string(k) +
                              "] must be a tuple " + layout);
    }
    return py::reinterpret_borrow<py::tuple>(obj);
}

// group[k]'s array item: 2-D, at least min_side on each side, else `what` is the message.
template <typename Array>
Array grid_of(const py::handle& obj, py::ssize_t min_side, const char* group, std::size_t k,
              const char* what) {
    Array a = Array::ensure(obj);
    if (!a || a.ndim() != 2 || a.shape(0) < min_side || a.shape(1) < min_side) {
        PyErr_Clear();
        throw py::value_error(std::string(group) + "[" + std::to_string(k) + "] " + what);
    }
    return a;
}

// A scene-aligned array's shape and where it lies: items 1-3 of its tuple, (x0, y0, resolution).
struct Placed {
    std::size_t rows, cols;
    double x0, y0, resolution;
};

Placed placed(const py::array& a, const py::tuple& t, const char* group, std::size_t k,
              const char* x0, const char* y0) {
    return {static_cast<std::size_t>(a.shape(0)), static_cast<std::size_t>(a.shape(1)),
            finite(t[1].cast<double>(), group, k, x0), finite(t[2].cast<double>(), group, k, y0),
            positive(t[3].cast<double>(), group, k, "resolution_m")};
}

// scenes[k]: (padded_yx uint8 [ny + 2, nx + 2], x0_m, y0_m, resolution_m,
//  (x_min_m, x_max_m, y_min_m, y_max_m),
//  (wheelbase_m, front_overhang_m, rear_overhang_m, width_m, max_steer_rad))
features::Scene scene_of(const py::handle& obj, std::size_t k, std::vector<Bits>& held) {
    constexpr const char* g = "scenes";
    const py::tuple t =
        tuple_of(obj, 6, g, k, "(padded_yx, x0_m, y0_m, resolution_m, bounds, vehicle)");
    Bits padded = grid_of<Bits>(t[0], 3, g, k,
                                "padded_yx must be a uint8 array [ny + 2, nx + 2], ny, nx >= 1");
    const auto b = t[4].cast<std::array<double, 4>>();
    const auto v = t[5].cast<std::array<double, 5>>();
    const features::Bounds bounds{finite(b[0], g, k, "x_min_m"), finite(b[1], g, k, "x_max_m"),
                                  finite(b[2], g, k, "y_min_m"), finite(b[3], g, k, "y_max_m")};
    const features::Vehicle vehicle{
        positive(v[0], g, k, "wheelbase_m"), finite(v[1], g, k, "front_overhang_m"),
        finite(v[2], g, k, "rear_overhang_m"), positive(v[3], g, k, "width_m"),
        positive(v[4], g, k, "max_steer_rad")};
    const Placed at = placed(padded, t, g, k, "x0_m", "y0_m");
    const features::Raster raster{padded.data(), at.rows, at.cols, at.x0, at.y0, at.resolution};
    held.push_back(std::move(padded));
    return {raster, bounds, vehicle};
}

// routes[k]: (distance_yx_m float64 [ny, nx], origin_x_m, origin_y_m, resolution_m)
features::RouteGrid route_of(const py::handle& obj, std::size_t k, std::vector<Floats>& held) {
    constexpr const char* g = "routes";
    const py::tuple t =
        tuple_of(obj, 4, g, k, "(distance_yx_m, origin_x_m, origin_y_m, resolution_m)");
    Floats d =
        grid_of<Floats>(t[0], 1, g, k, "distance_yx_m must be a non-empty float array [ny, nx]");
    const Placed at = placed(d, t, g, k, "origin_x_m", "origin_y_m");
    const features::RouteGrid grid{d.data(), at.rows, at.cols, at.x0, at.y0, at.resolution};
    held.push_back(std::move(d));
    return grid;
}

// The render's settings, checked (the grid side already checked by the caller): what
// render_features and LeafEvaluator.network pass to features::render.
features::Config render_config(std::size_t side, double resolution_m, py::ssize_t supersample,
                               double target_scale_m, bool route, double route_scale_m) {
    positive(resolution_m, "resolution_m");
    positive(target_scale_m, "target_scale_m");
    if (supersample < 1) {
        throw py::value_error("supersample must be >= 1, got " + std::to_string(supersample));
    }
    if (route) positive(route_scale_m, "route_scale_m");
    return {side, resolution_m, static_cast<std::size_t>(supersample), target_scale_m, route,
            route_scale_m};
}

void render_features(py::array out, const py::list& scenes, const py::handle& scene_index,
                     const py::handle& pose, const py::handle& parent_pose,
                     const py::handle& target_pose, const py::handle& gear,
                     const py::handle& steer_rad, const py::handle& parent_gear,
                     const py::handle& parent_steer_rad, double resolution_m,
                     py::ssize_t supersample, double target_scale_m,
                     const std::optional<py::list>& routes, const py::handle& route_index,
                     double route_scale_m) {
    const bool route = routes.has_value();
    const std::size_t channels = route ? features::kRouteChannels : features::kChannels;
    // The buffer is written in place: no conversion, so a wrong one is an error, not a copy.
    if (!out.dtype().is(py::dtype::of<float>())) {
        throw py::type_error("out must be a float32 array, got dtype " +
                             py::str(out.dtype()).cast<std::string>());
    }
    // N, the node count, is pose's: the other per-node arrays and out's rows must match it.
    const Floats probe = Floats::ensure(pose);
    if (!probe || probe.ndim() != 2 || probe.shape(1) != 3) {
        PyErr_Clear();
        throw py::value_error("pose must be an array of poses [N, 3] (x_m, y_m, yaw_rad)");
    }
    const py::ssize_t count = probe.shape(0);
    if (out.ndim() != 4 || out.shape(0) != count ||
        out.shape(1) != static_cast<py::ssize_t>(channels) || out.shape(2) != out.shape(3) ||
        out.shape(2) < 4 || out.shape(2) % 2) {
        throw py::value_error("out must have shape [N, " + std::to_string(channels) +
                              ", H, H] with N = " + std::to_string(count) +
                              " nodes and H even and >= 4, got " + shape_of(out));
    }
    if (!(out.flags() & py::array::c_style)) {
        throw py::value_error("out must be C-contiguous");
    }
    if (!out.writeable()) throw py::value_error("out must be writeable");
    const features::Config config =
        render_config(static_cast<std::size_t>(out.shape(2)), resolution_m, supersample,
                      target_scale_m, route, route_scale_m);

    std::vector<Bits> held_rasters;
    std::vector<features::Scene> scene_list;
    for (std::size_t k = 0; k < scenes.size(); ++k) {
        scene_list.push_back(scene_of(scenes[k], k, held_rasters));
    }
    const Indices scene_rows = node_indices(scene_index, "scene_index", count, scene_list.size());
    const Floats p = node_floats(probe, "pose", count, 3);
    const Floats pp = node_floats(parent_pose, "parent_pose", count, 3);
    const Floats tp = node_floats(target_pose, "target_pose", count, 3);
    const Floats g = node_floats(gear, "gear", count, 0);
    const Floats st = node_floats(steer_rad, "steer_rad", count, 0);
    const Floats pg = node_floats(parent_gear, "parent_gear", count, 0);
    const Floats ps = node_floats(parent_steer_rad, "parent_steer_rad", count, 0);

    std::vector<Floats> held_routes;
    std::vector<features::RouteGrid> route_list;
    Indices route_rows;
    if (route) {
        for (std::size_t k = 0; k < routes->size(); ++k) {
            route_list.push_back(route_of((*routes)[k], k, held_routes));
        }
        route_rows = node_indices(route_index, "route_index", count, route_list.size());
    }
    const features::Nodes nodes{static_cast<std::size_t>(count),
                                scene_rows.data(),
                                route ? route_rows.data() : nullptr,
                                p.data(),
                                pp.data(),
                                tp.data(),
                                g.data(),
                                st.data(),
                                pg.data(),
                                ps.data()};
    auto* buffer = static_cast<float*>(out.mutable_data());
    py::gil_scoped_release release;
    features::render(config, scene_list.data(), route_list.data(), nodes, buffer);
}

py::array_t<std::uint8_t> rasterise_obstacles(const std::array<double, 4>& bounds,
                                              double resolution_m, const py::list& polygons,
                                              const std::vector<int>& bits,
                                              py::ssize_t dilate_cells) {
    const features::Bounds box{bounds[0], bounds[1], bounds[2], bounds[3]};
    if (!(std::isfinite(box.x_min_m) && std::isfinite(box.x_max_m) &&
          std::isfinite(box.y_min_m) && std::isfinite(box.y_max_m) &&
          box.x_min_m < box.x_max_m && box.y_min_m < box.y_max_m)) {
        throw py::value_error("bounds must be finite (x_min_m, x_max_m, y_min_m, y_max_m) with "
                              "x_min_m < x_max_m and y_min_m < y_max_m");
    }
    positive(resolution_m, "resolution_m");
    if (dilate_cells < 0) {
        throw py::value_error("dilate_cells must be >= 0, got " + std::to_string(dilate_cells));
    }
    if (bits.size() != polygons.size()) {
        throw py::value_error("bits must hold one bit per polygon: " + std::to_string(bits.size()) +
                              " for " + std::to_string(polygons.size()));
    }
    for (std::size_t k = 0; k < bits.size(); ++k) {
        if (bits[k] < 1 || bits[k] > 255) {
            throw py::value_error("bits[" + std::to_string(k) + "] must be in [1, 255], got " +
                                  std::to_string(bits[k]));
        }
    }
    std::vector<Floats> held;  // keeps converted vertex arrays alive while the core reads them
    std::vector<features::Polygon> shapes;
    constexpr const char* vertices = "must be an array of vertices of shape [V, 2], V >= 1";
    for (std::size_t k = 0; k < polygons.size(); ++k) {
        Floats v = grid_of<Floats>(polygons[k], 1, "polygons", k, vertices);
        if (v.shape(1) != 2) {
            throw py::value_error("polygons[" + std::to_string(k) + "] " + vertices);
        }
        for (py::ssize_t n = 0; n < v.size(); ++n) finite(v.data()[n], "polygons", k, "vertex");
        const auto bit = static_cast<std::uint8_t>(bits[k]);
        shapes.push_back({v.data(), static_cast<std::size_t>(v.shape(0)), bit});
        held.push_back(std::move(v));
    }
    const std::size_t nx = features::raster_cells(box.x_max_m - box.x_min_m, resolution_m);
    const std::size_t ny = features::raster_cells(box.y_max_m - box.y_min_m, resolution_m);
    py::array_t<std::uint8_t> padded(
        {static_cast<py::ssize_t>(ny + 2), static_cast<py::ssize_t>(nx + 2)});
    std::uint8_t* out = padded.mutable_data();
    {
        py::gil_scoped_release release;
        features::rasterise(box, resolution_m, shapes.data(), shapes.size(),
                            static_cast<std::size_t>(dilate_cells), out);
    }
    return padded;
}

// LeafEvaluator.network: the render's settings as FeatureRenderer.render_into passes them, the
// scene and route tuples of render_features, the search's target.
mcts::LeafEvaluator network_leaves(std::shared_ptr<net::Network> network, const py::handle& scene,
                                   const py::object& route, py::ssize_t grid_size,
                                   double resolution_m, py::ssize_t supersample,
                                   double target_scale_m, double route_scale_m,
                                   const std::array<double, 3>& target) {
    if (!network) throw py::type_error("network must be a PolicyValueNetwork");
    if (grid_size < 4 || grid_size % 2) {
        throw py::value_error("grid_size must be even and >= 4, got " + std::to_string(grid_size));
    }
    const bool with_route = !route.is_none();
    const auto side = static_cast<std::size_t>(grid_size);
    const features::Config config = render_config(side, resolution_m, supersample,
                                                  target_scale_m, with_route, route_scale_m);
    for (double v : target) {
        if (!std::isfinite(v)) throw py::value_error("target must be a finite pose");
    }
    const std::size_t channels = with_route ? features::kRouteChannels : features::kChannels;
    if (network->in_channels != channels) {
        throw py::value_error("the network takes " + std::to_string(network->in_channels) +
                              " input planes, the features have " + std::to_string(channels));
    }
    std::size_t bh = 0, bw = 0;
    try {
        net::backbone_size(*network, side, side, bh, bw);
    } catch (const std::invalid_argument& err) {
        throw py::value_error(err.what());
    }
    std::vector<Bits> held_raster;
    const features::Scene parsed = scene_of(scene, 0, held_raster);
    std::vector<Floats> held_route;
    std::optional<features::RouteGrid> grid;
    if (with_route) grid = route_of(route, 0, held_route);
    return mcts::LeafEvaluator(std::move(network), config, parsed, grid, target.data());
}

}  // namespace

void bind_features(py::module_& m) {
    m.def("rasterise_obstacles", &rasterise_obstacles, py::arg("bounds"), py::arg("resolution_m"),
          py::arg("polygons"), py::arg("bits"), py::arg("dilate_cells"),
          "uint8 [ny + 2, nx + 2]: the scene's obstacle bitmask with its zero border, as "
          "parkzero.learning.features.rasterise_scenario defines it.");
    m.def("render_features", &render_features, py::arg("out"), py::arg("scenes"),
          py::arg("scene_index"), py::arg("pose"), py::arg("parent_pose"), py::arg("target_pose"),
          py::arg("gear"), py::arg("steer_rad"), py::arg("parent_gear"),
          py::arg("parent_steer_rad"), py::kw_only(), py::arg("resolution_m"),
          py::arg("supersample"), py::arg("target_scale_m"), py::arg("routes") = py::none(),
          py::arg("route_index") = py::none(), py::arg("route_scale_m") = 1.0,
          "Writes the input planes of N nodes into out (float32 [N, C, H, H], C-contiguous; "
          "C = 19 with routes, 17 without), as parkzero.learning.features defines them.");
    py::list names;
    for (const char* name :
         {"obstacle_vehicle", "obstacle_curb", "obstacle_wall", "obstacle_pillar",
          "obstacle_generic", "out_of_bounds", "footprint_current", "footprint_parent",
          "footprint_target", "gear", "steer", "parent_gear", "parent_steer", "target_dx",
          "target_dy", "target_cos", "target_sin", "route_delta", "route_to_go"}) {
        names.append(name);
    }
    m.attr("FEATURE_CHANNELS") = py::tuple(names);
    py::class_<mcts::LeafEvaluator>(
        m, "LeafEvaluator",
        "The leaf evaluation of one planning search in the core (MctsSearch.run): untrained "
        "MCTS's uniform priors, or the render and the network's forward pass on one scene.")
        .def_static(
            "uniform",
            [](int num_actions, double value) {
                if (num_actions < 1) {
                    throw py::value_error("num_actions must be >= 1, got " +
                                          std::to_string(num_actions));
                }
                if (!std::isfinite(value)) {
                    throw py::value_error("value must be finite, got " + std::to_string(value));
                }
                return mcts::LeafEvaluator(num_actions, value);
            },
            py::arg("num_actions"), py::arg("value"),
            "UniformEvaluator's: priors 1 / num_actions and `value` for every leaf.")
        .def_static("network", &network_leaves, py::arg("network"), py::arg("scene"),
                    py::arg("route"), py::arg("grid_size"), py::arg("resolution_m"),
                    py::arg("supersample"), py::arg("target_scale_m"), py::arg("route_scale_m"),
                    py::arg("target"),
                    "NetworkEvaluator's on one scene: render_features' scene tuple and route "
                    "tuple (None without the route planes), the renderer's settings, the "
                    "search's target pose.")
        .def_property_readonly("num_actions", &mcts::LeafEvaluator::num_actions);
}
