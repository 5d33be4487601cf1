// parkzero._core's collision part: the collision world (CollisionCore) and the distance field's
// build, bound for parkzero.collision (world.py and distance_field.py are their facades;
// _core.pyi types them). Input is checked here, once per call, with errors naming the argument.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bind_common.hpp"
#include "collision.hpp"
#include "distance_field.hpp"

namespace py = pybind11;
namespace collision = parkzero::core::collision;
namespace distance_field = parkzero::core::distance_field;

namespace {

using parkzero::core::bind::counts_tuple;

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;

// `obj` as a C-contiguous float64 array of `ndim` dimensions whose trailing ones are `tail` (-1:
// any), a copy only where it is not one already; `what` names the expected shape in the error.
Doubles float_array(py::handle obj, const char* name, py::ssize_t ndim,
                    std::vector<py::ssize_t> tail, const char* what) {
    Doubles a = Doubles::ensure(obj);
    if (!a) {
        PyErr_Clear();
        throw py::type_error(std::string(name) + " must be a float array of shape " + what);
    }
    bool ok = a.ndim() == ndim;
    for (std::size_t j = 0; ok && j < tail.size(); ++j) {
        const py::ssize_t want = tail[tail.size() - 1 - j];
        ok = want < 0 || a.shape(ndim - 1 - static_cast<py::ssize_t>(j)) == want;
    }
    if (!ok) {
        std::string got = "(";
        for (py::ssize_t i = 0; i < a.ndim(); ++i) {
            got += (i ? ", " : "") + std::to_string(a.shape(i));
        }
        got += a.ndim() == 1 ? ",)" : ")";
        throw py::value_error(std::string(name) + " must have shape " + what + ", got " + got);
    }
    return a;
}

// Poses [..., 3] (the leading dimensions given by `ndim`), every coordinate finite.
Doubles poses_of(py::handle obj, const char* name, py::ssize_t ndim, const char* what) {
    Doubles a = float_array(obj, name, ndim, {3}, what);
    const double* p = a.data();
    const py::ssize_t n = a.size() / 3;
    for (py::ssize_t i = 0; i < n; ++i) {
        if (!(std::isfinite(p[3 * i]) && std::isfinite(p[3 * i + 1]) &&
              std::isfinite(p[3 * i + 2]))) {
            throw py::value_error(std::string(name) +
                                  " must be finite poses (x_m, y_m, yaw_rad); pose " +
                                  std::to_string(i) + " is (" +
                                  std::to_string(p[3 * i]) + ", " + std::to_string(p[3 * i + 1]) +
                                  ", " + std::to_string(p[3 * i + 2]) + ")");
        }
    }
    return a;
}

std::vector<double> values_of(const Doubles& a) { return {a.data(), a.data() + a.size()}; }

std::vector<collision::Polygon> polygons_of(py::handle obj, const char* name) {
    if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj)) {
        throw py::type_error(std::string(name) + " must be a sequence of [V, 2] float arrays");
    }
    std::vector<collision::Polygon> out;
    py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
    for (std::size_t k = 0; k < seq.size(); ++k) {
        const std::string item = std::string(name) + "[" + std::to_string(k) + "]";
        Doubles v = float_array(seq[k], item.c_str(), 2, {2}, "[V, 2]");
        if (v.shape(0) < 1) throw py::value_error(item + " must have at least one vertex");
        for (py::ssize_t i = 0; i < v.size(); ++i) {
            if (!std::isfinite(v.data()[i])) throw py::value_error(item + " must be finite");
        }
        out.emplace_back(values_of(v));
    }
    return out;
}

double finite(double value, const char* name) {
    if (!std::isfinite(value)) {
        throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(value));
    }
    return value;
}

collision::World make_world(py::handle grid, double origin_x_m, double origin_y_m,
                            double resolution_m, std::array<double, 4> bounds, double length_m,
                            double width_m, double centre_offset_m, double bounding_radius_m,
                            double circle_radius_m, py::handle circle_offsets_m,
                            py::handle corners, py::handle edge_points, double tol_m,
                            py::handle obstacles) {
    const Doubles g = float_array(grid, "grid", 2, {}, "[ny, nx]");
    distance_field::Field field;
    field.values = values_of(g);
    field.ny = g.shape(0);
    field.nx = g.shape(1);
    field.origin_x = finite(origin_x_m, "origin_x_m");
    field.origin_y = finite(origin_y_m, "origin_y_m");
    field.resolution = resolution_m;
    if (!(std::isfinite(resolution_m) && resolution_m > 0.0)) {
        throw py::value_error("resolution_m must be finite and > 0, got " +
                              std::to_string(resolution_m));
    }
    if (field.nx < 1 || field.ny < 1) throw py::value_error("grid must not be empty");
    collision::Footprint fp{
        finite(length_m, "length_m"),
        finite(width_m, "width_m"),
        finite(centre_offset_m, "centre_offset_m"),
        finite(bounding_radius_m, "bounding_radius_m"),
        finite(circle_radius_m, "circle_radius_m"),
        values_of(float_array(circle_offsets_m, "circle_offsets_m", 1, {}, "[k]")),
        values_of(float_array(corners, "corners", 2, {4, 2}, "[4, 2]")),
        values_of(float_array(edge_points, "edge_points", 2, {2}, "[P, 2]")),
    };
    if (fp.circle_offsets.empty()) throw py::value_error("circle_offsets_m must not be empty");
    const collision::Bounds b{bounds[0], bounds[1], bounds[2], bounds[3]};
    return collision::World(std::move(field), b, std::move(fp), finite(tol_m, "tol_m"),
                            polygons_of(obstacles, "obstacles"));
}

py::tuple prefilter(const collision::World& w, py::handle poses, std::size_t poses_per_motion,
                    bool prefix) {
    const Doubles p = poses_of(poses, "poses", 2, "[N, 3]");
    const auto n = static_cast<std::size_t>(p.shape(0));
    if (poses_per_motion > 0 && n % poses_per_motion != 0) {
        throw py::value_error("poses_per_motion must divide the number of poses (" +
                              std::to_string(n) + "), got " + std::to_string(poses_per_motion));
    }
    py::array_t<std::int8_t> verdict(p.shape(0));
    const collision::Counts c =
        w.prefilter(p.data(), n, poses_per_motion, prefix, verdict.mutable_data());
    return py::make_tuple(verdict, counts_tuple(c));
}

py::tuple collides(const collision::World& w, py::handle poses) {
    const Doubles p = poses_of(poses, "poses", 2, "[N, 3]");
    py::array_t<bool> out(p.shape(0));
    const collision::Counts c =
        w.collides(p.data(), static_cast<std::size_t>(p.shape(0)), out.mutable_data());
    return py::make_tuple(out, counts_tuple(c));
}

py::tuple first_hits(const collision::World& w, py::handle poses_nk3, bool prefix) {
    const Doubles p = poses_of(poses_nk3, "poses_nk3", 3, "[N, K, 3]");
    py::array_t<std::int64_t> first(p.shape(0));
    const collision::Counts c =
        w.first_hits(p.data(), static_cast<std::size_t>(p.shape(0)),
                     static_cast<std::size_t>(p.shape(1)), prefix, first.mutable_data());
    return py::make_tuple(first, counts_tuple(c));
}

py::array_t<bool> collides_exact(const collision::World& w, py::handle poses) {
    const Doubles p = poses_of(poses, "poses", 2, "[N, 3]");
    py::array_t<bool> out(p.shape(0));
    w.collides_exact(p.data(), static_cast<std::size_t>(p.shape(0)), out.mutable_data());
    return out;
}

py::array_t<double> clearance_lower_bound(const collision::World& w, py::handle poses,
                                          double slack_m) {
    const Doubles p = poses_of(poses, "poses", 2, "[N, 3]");
    py::array_t<double> out(p.shape(0));
    w.clearance_lower_bound(p.data(), static_cast<std::size_t>(p.shape(0)),
                            finite(slack_m, "slack_m"), out.mutable_data());
    return out;
}

py::array_t<double> min_polygons_signed_distance(py::handle field, py::handle xs, py::handle ys,
                                                 py::handle polygons) {
    const Doubles x = float_array(xs, "xs", 1, {}, "[nx]");
    const Doubles y = float_array(ys, "ys", 1, {}, "[ny]");
    const Doubles f =
        float_array(field, "field", 2, {y.shape(0), x.shape(0)}, "[len(ys), len(xs)]");
    const std::vector<collision::Polygon> polys = polygons_of(polygons, "polygons");
    py::array_t<double> out({f.shape(0), f.shape(1)});
    double* o = out.mutable_data();
    std::copy(f.data(), f.data() + f.size(), o);
    distance_field::min_polygons_signed_distance(o, x.shape(0), y.shape(0), x.data(), y.data(),
                                                 polys);
    return out;
}

}  // namespace

void bind_collision(py::module_& m) {
    py::class_<collision::World>(m, "CollisionCore")
        .def(py::init(&make_world), py::arg("grid"), py::arg("origin_x_m"), py::arg("origin_y_m"),
             py::arg("resolution_m"), py::arg("bounds"), py::arg("length_m"), py::arg("width_m"),
             py::arg("centre_offset_m"), py::arg("bounding_radius_m"), py::arg("circle_radius_m"),
             py::arg("circle_offsets_m"), py::arg("corners"), py::arg("edge_points"),
             py::arg("tol_m"), py::arg("obstacles"))
        .def("prefilter", &prefilter, py::arg("poses"), py::arg("poses_per_motion") = 0,
             py::arg("prefix") = false)
        .def("collides", &collides, py::arg("poses"))
        .def("first_hits", &first_hits, py::arg("poses_nk3"), py::arg("prefix"))
        .def("collides_exact", &collides_exact, py::arg("poses"))
        .def("clearance_lower_bound", &clearance_lower_bound, py::arg("poses"),
             py::arg("slack_m"))
        .def_property_readonly("shape_yx", [](const collision::World& w) {
            return py::make_tuple(w.field().ny, w.field().nx);
        });
    m.def("min_polygons_signed_distance", &min_polygons_signed_distance, py::arg("field"),
          py::arg("xs"), py::arg("ys"), py::arg("polygons"));
}
