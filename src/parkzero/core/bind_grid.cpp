// parkzero._core's grid heuristic functions (grid_heuristic.hpp): grid_blocked and
// grid_distances, which parkzero.planning.heuristics.build_grid_heuristic calls in turn.
// Arguments are checked here, with errors that name them; the computation runs without the GIL.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "grid_heuristic.hpp"

namespace py = pybind11;
namespace grid = parkzero::core::grid;

namespace {

using Floats = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Flags = py::array_t<bool, py::array::c_style | py::array::forcecast>;

// Node coordinates along one axis: a non-empty, finite, ascending float64 vector.
Floats axis_nodes(const py::handle& obj, const char* name) {
    Floats a = Floats::ensure(obj);
    if (!a || a.ndim() != 1 || a.shape(0) < 1) {
        PyErr_Clear();
        throw py::value_error(std::string(name) + " must be a non-empty 1-D array of floats");
    }
    const double* v = a.data();
    for (py::ssize_t i = 0; i < a.shape(0); ++i) {
        if (!std::isfinite(v[i]) || (i > 0 && v[i] < v[i - 1])) {
            throw py::value_error(std::string(name) + " must be finite and ascending; index " +
                                  std::to_string(i) + " holds " + std::to_string(v[i]));
        }
    }
    return a;
}

py::array_t<bool> grid_blocked(const py::handle& xs_obj, const py::handle& ys_obj,
                               const std::array<double, 4>& bounds,
                               const std::vector<py::handle>& polygons, double threshold_m) {
    const Floats xs = axis_nodes(xs_obj, "xs"), ys = axis_nodes(ys_obj, "ys");
    const grid::Bounds box{bounds[0], bounds[1], bounds[2], bounds[3]};
    if (!(box.x_min_m < box.x_max_m && box.y_min_m < box.y_max_m && std::isfinite(box.x_min_m) &&
          std::isfinite(box.x_max_m) && std::isfinite(box.y_min_m) && std::isfinite(box.y_max_m))) {
        throw py::value_error("bounds must be finite (x_min_m, x_max_m, y_min_m, y_max_m) with "
                              "x_min_m < x_max_m and y_min_m < y_max_m");
    }
    if (!std::isfinite(threshold_m)) {
        throw py::value_error("threshold_m must be finite, got " + std::to_string(threshold_m));
    }
    std::vector<Floats> held;  // keeps converted vertex arrays alive while the core reads them
    std::vector<grid::Polygon> shapes;
    held.reserve(polygons.size());
    for (std::size_t k = 0; k < polygons.size(); ++k) {
        Floats v = Floats::ensure(polygons[k]);
        if (!v || v.ndim() != 2 || v.shape(1) != 2 || v.shape(0) < 1) {
            PyErr_Clear();
            throw py::value_error("polygons[" + std::to_string(k) +
                                  "] must be an array of vertices of shape [V, 2], V >= 1");
        }
        const double* p = v.data();
        for (py::ssize_t n = 0; n < v.size(); ++n) {
            if (!std::isfinite(p[n])) {
                throw py::value_error("polygons[" + std::to_string(k) + "] must be finite");
            }
        }
        shapes.push_back({p, static_cast<std::size_t>(v.shape(0))});
        held.push_back(std::move(v));
    }
    const auto nx = static_cast<std::size_t>(xs.shape(0));
    const auto ny = static_cast<std::size_t>(ys.shape(0));
    py::array_t<bool> blocked({ys.shape(0), xs.shape(0)});
    auto* out = reinterpret_cast<std::uint8_t*>(blocked.mutable_data());
    {
        py::gil_scoped_release release;
        grid::blocked_mask(xs.data(), nx, ys.data(), ny, box, shapes.data(), shapes.size(),
                           threshold_m, out);
    }
    return blocked;
}

py::array_t<double> grid_distances(const py::handle& blocked_obj, py::ssize_t target,
                                   double resolution_m) {
    const Flags blocked = Flags::ensure(blocked_obj);
    if (!blocked || blocked.ndim() != 2 || blocked.size() < 1) {
        PyErr_Clear();
        throw py::value_error("blocked must be a non-empty 2-D array of booleans [ny, nx]");
    }
    if (target < 0 || target >= blocked.size()) {
        throw py::value_error("target must be a flat node index in [0, " +
                              std::to_string(blocked.size()) + "), got " + std::to_string(target));
    }
    if (blocked.data()[target]) {
        throw py::value_error("target node " + std::to_string(target) + " is blocked");
    }
    if (!(std::isfinite(resolution_m) && resolution_m > 0.0)) {
        throw py::value_error("resolution_m must be positive and finite, got " +
                              std::to_string(resolution_m));
    }
    py::array_t<double> dist({blocked.shape(0), blocked.shape(1)});
    const auto* flags = reinterpret_cast<const std::uint8_t*>(blocked.data());
    double* out = dist.mutable_data();
    {
        py::gil_scoped_release release;
        grid::distances(flags, static_cast<std::size_t>(blocked.shape(0)),
                        static_cast<std::size_t>(blocked.shape(1)),
                        static_cast<std::size_t>(target), resolution_m, out);
    }
    return dist;
}

}  // namespace

void bind_grid(py::module_& m) {
    m.def("grid_blocked", &grid_blocked, py::arg("xs"), py::arg("ys"), py::arg("bounds"),
          py::arg("polygons"), py::arg("threshold_m"),
          "bool [len(ys), len(xs)]: nodes whose signed distance (walls and polygons, as "
          "collision.distance_field defines it) is below threshold_m, bit for bit.");
    m.def("grid_distances", &grid_distances, py::arg("blocked"), py::arg("target"),
          py::arg("resolution_m"),
          "float64 [ny, nx]: 8-connected shortest distances from the flat node target through "
          "the nodes not blocked (edges resolution_m and resolution_m * sqrt(2)); inf elsewhere.");
}
