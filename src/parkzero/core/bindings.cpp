// parkzero._core: the Python face of the compiled planning core (parkzero/_core.pyi types it;
// parkzero.planning.reeds_shepp is the typed facade the planners call).
//
// Input is checked here, once per call, with errors that name the argument: a pose is three
// finite floats, a radius or spacing a positive finite float.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind_common.hpp"
#include "dubins.hpp"
#include "reeds_shepp.hpp"
#include "sampling.hpp"

namespace py = pybind11;
void bind_grid(py::module_& m);  // bind_grid.cpp
void bind_collision(py::module_& m);  // bind_collision.cpp
void bind_features(py::module_& m);  // bind_features.cpp
void bind_planning(py::module_& m);  // bind_planning.cpp
void bind_mcts(py::module_& m);  // bind_mcts.cpp
void bind_net(py::module_& m);  // bind_net.cpp
void bind_mcts_search(py::module_& m);  // bind_mcts_search.cpp
using parkzero::core::Pose;
using parkzero::core::Word;
namespace sampling = parkzero::core::sampling;

namespace {

using parkzero::core::bind::shape_of;

// Bumped whenever a signature or result changes: the facade refuses a stale build.
constexpr int kCoreVersion = 2;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

double positive(double value, const char* name) {
    if (!(std::isfinite(value) && value > 0.0)) {
        throw py::value_error(std::string(name) + " must be positive and finite, got " +
                              std::to_string(value));
    }
    return value;
}

Pose finite_pose(const double* p, const std::string& name) {
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
        throw py::value_error(name + " must be a finite pose (x_m, y_m, yaw_rad), got (" +
                              std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
                              std::to_string(p[2]) + ")");
    }
    return {p[0], p[1], p[2]};
}

// Poses [3] or [N, 3] as a contiguous float64 array (a copy only where the input is not one).
Array pose_rows(py::handle obj, const char* name) {
    Array a = Array::ensure(obj);
    if (!a) {
        PyErr_Clear();
        throw py::type_error(std::string(name) + " must be an array of poses (x_m, y_m, yaw_rad)");
    }
    if (!((a.ndim() == 1 || a.ndim() == 2) && a.shape(a.ndim() - 1) == 3)) {
        throw py::value_error(std::string(name) + " must have shape [3] or [N, 3], got " +
                              shape_of(a));
    }
    return a;
}

std::size_t rows_of(const Array& a) { return a.ndim() == 1 ? 1 : a.shape(0); }

Pose single_pose(py::handle obj, const char* name) {
    // Tuples and lists of three floats are read directly, without a round trip through numpy.
    if ((PyTuple_Check(obj.ptr()) || PyList_Check(obj.ptr())) && py::len(obj) == 3) {
        py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
        const double p[3] = {seq[0].cast<double>(), seq[1].cast<double>(), seq[2].cast<double>()};
        return finite_pose(p, name);
    }
    Array a = pose_rows(obj, name);
    if (a.ndim() != 1) {
        throw py::value_error(std::string(name) + " must have shape [3], got " + shape_of(a));
    }
    return finite_pose(a.data(), name);
}

// Word -> (kinds, signed lengths in metres, driven length): planning.reeds_shepp.Word.
py::list to_python(const std::vector<Word>& words) {
    py::list out(words.size());
    for (std::size_t i = 0; i < words.size(); ++i) {
        const Word& w = words[i];
        py::tuple lengths(w.size);
        for (std::size_t j = 0; j < w.size; ++j) lengths[j] = py::float_(w.lengths_m[j]);
        out[i] = py::make_tuple(py::str(w.kinds.data(), w.size), std::move(lengths), w.length_m);
    }
    return out;
}

template <std::vector<Word> (*Enumerate)(const Pose&, const Pose&, double)>
py::list words(py::handle start, py::handle goal, double radius_m) {
    positive(radius_m, "radius_m");
    return to_python(Enumerate(single_pose(start, "start"), single_pose(goal, "goal"), radius_m));
}

double shortest_length(py::handle start, py::handle goal, double radius_m) {
    positive(radius_m, "radius_m");
    return parkzero::core::reeds_shepp::shortest_length(single_pose(start, "start"),
                                                        single_pose(goal, "goal"), radius_m);
}

py::array_t<double> shortest_lengths(py::handle starts, py::handle goals, double radius_m) {
    positive(radius_m, "radius_m");
    const Array s = pose_rows(starts, "starts"), g = pose_rows(goals, "goals");
    const std::size_t ns = rows_of(s), ng = rows_of(g);
    if (ns != ng && ns != 1 && ng != 1) {
        throw py::value_error("starts [" + std::to_string(ns) + ", 3] and goals [" +
                              std::to_string(ng) + ", 3] do not broadcast");
    }
    const std::size_t n = ns == 1 ? ng : ns;
    py::array_t<double> out(static_cast<py::ssize_t>(n));
    double* o = out.mutable_data();
    const double* sp = s.data();
    const double* gp = g.data();
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t si = ns == 1 ? 0 : i, gi = ng == 1 ? 0 : i;
        o[i] = parkzero::core::reeds_shepp::shortest_length(
            finite_pose(sp + 3 * si, "starts[" + std::to_string(si) + "]"),
            finite_pose(gp + 3 * gi, "goals[" + std::to_string(gi) + "]"), radius_m);
    }
    return out;
}

// Every path's segments read from its Python object (anything with .radius_m and .segments,
// each with .kind and .length_m: planning.reeds_shepp.RSPath), then sampled into one array.
py::tuple sample_paths(py::handle starts, py::sequence paths, double spacing_m) {
    positive(spacing_m, "max_spacing_m");
    const std::size_t count = py::len(paths);
    const Array s = pose_rows(starts, "start");
    const std::size_t ns = rows_of(s);
    if (ns != 1 && ns != count) {
        throw py::value_error("start must be one pose or one per path (" + std::to_string(count) +
                              "), got " + shape_of(s));
    }
    std::vector<sampling::Segment> segments;
    std::vector<std::size_t> first_segment{0};
    std::vector<double> radii;
    std::vector<std::int64_t> bounds{0};
    for (std::size_t p = 0; p < count; ++p) {
        py::handle path = paths[p];
        radii.push_back(positive(path.attr("radius_m").cast<double>(), "radius_m"));
        for (py::handle seg : path.attr("segments")) {
            const std::string kind = seg.attr("kind").cast<std::string>();
            if (kind.size() != 1) {
                throw py::value_error("unknown segment kind '" + kind + "'");
            }
            segments.push_back({kind[0], seg.attr("length_m").cast<double>()});
        }
        first_segment.push_back(segments.size());
        const std::size_t rows = sampling::rows(segments.data() + first_segment[p],
                                                first_segment[p + 1] - first_segment[p],
                                                radii[p], spacing_m);
        bounds.push_back(bounds.back() + static_cast<std::int64_t>(rows));
    }
    const auto total = static_cast<py::ssize_t>(bounds.back());
    py::array_t<double> poses({total, py::ssize_t{3}});
    py::array_t<std::int8_t> gears(total);
    py::array_t<double> curvatures(total);
    for (std::size_t p = 0; p < count; ++p) {
        const std::size_t row = bounds[p];
        sampling::sample(finite_pose(s.data() + 3 * (ns == 1 ? 0 : p), "start"),
                         segments.data() + first_segment[p],
                         first_segment[p + 1] - first_segment[p], radii[p], spacing_m,
                         poses.mutable_data() + 3 * row, gears.mutable_data() + row,
                         curvatures.mutable_data() + row);
    }
    py::list rows(bounds.size());
    for (std::size_t i = 0; i < bounds.size(); ++i) rows[i] = py::int_(bounds[i]);
    return py::make_tuple(poses, gears, curvatures, rows);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
    m.doc() = "parkzero's compiled planning core: Reeds–Shepp and Dubins words, lengths, sampling";
    m.attr("CORE_VERSION") = kCoreVersion;
    m.attr("GEAR_EPS_M") = sampling::kGearEpsM;
    m.def("rs_words", &words<parkzero::core::reeds_shepp::all_words>, py::arg("start"),
          py::arg("goal"), py::arg("radius_m"));
    m.def("dubins_words", &words<parkzero::core::dubins::all_words>, py::arg("start"),
          py::arg("goal"), py::arg("radius_m"));
    m.def("rs_shortest_length", &shortest_length, py::arg("start"), py::arg("goal"),
          py::arg("radius_m"));
    m.def("rs_shortest_lengths", &shortest_lengths, py::arg("starts"), py::arg("goals"),
          py::arg("radius_m"));
    m.def("sample_paths", &sample_paths, py::arg("starts"), py::arg("paths"),
          py::arg("max_spacing_m"));
    bind_grid(m);
    bind_collision(m);
    bind_features(m);
    bind_planning(m);
    bind_mcts(m);
    bind_net(m);
    bind_mcts_search(m);
}
