// parkzero._core's planning part: node expansion (expand_motions), goal shots
// (GoalConnectorCore, and their coarse sampling: sample_path_every) and the Hybrid A* search
// (hybrid_astar_search), bound for
// parkzero.planning (motions.py, connection.py and hybrid_astar.py are their facades; _core.pyi
// types them). Input is checked here, once per call, with errors naming the argument.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "analytic_expansion.hpp"
#include "bind_common.hpp"
#include "collision.hpp"
#include "expansion.hpp"
#include "hybrid_astar.hpp"
#include "sampling.hpp"

namespace py = pybind11;
namespace collision = parkzero::core::collision;
namespace expansion = parkzero::core::expansion;
namespace analytic = parkzero::core::analytic;
namespace hybrid_astar = parkzero::core::hybrid_astar;
namespace sampling = parkzero::core::sampling;
using parkzero::core::Pose;

namespace {

using parkzero::core::bind::counts_tuple;

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;

// `obj` as a C-contiguous float64 array of the given shape (-1: any size), every value finite
// unless inf_ok (then only NaN is refused).
Doubles checked(py::handle obj, const std::string& name, const std::vector<py::ssize_t>& shape,
                bool inf_ok = false) {
    std::string want = "[";
    for (std::size_t i = 0; i < shape.size(); ++i) {
        want += (i ? ", " : "") + (shape[i] < 0 ? std::string("N") : std::to_string(shape[i]));
    }
    want += "]";
    Doubles a = Doubles::ensure(obj);
    if (!a) {
        PyErr_Clear();
        throw py::type_error(name + " must be a float array of shape " + want);
    }
    bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
    for (std::size_t i = 0; ok && i < shape.size(); ++i) {
        ok = shape[i] < 0 || a.shape(static_cast<py::ssize_t>(i)) == shape[i];
    }
    if (!ok) {
        std::string got = "[";
        for (py::ssize_t i = 0; i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
        throw py::value_error(name + " must have shape " + want + ", got " + got + "]");
    }
    for (py::ssize_t i = 0; i < a.size(); ++i) {
        const double v = a.data()[i];
        if (inf_ok ? std::isnan(v) : !std::isfinite(v)) {
            throw py::value_error(name + " must be " + (inf_ok ? "free of NaN" : "finite") +
                                  ", got " + std::to_string(v) + " at flat index " +
                                  std::to_string(i));
        }
    }
    return a;
}

std::vector<double> vec(const Doubles& a) { return {a.data(), a.data() + a.size()}; }

Pose pose_of(py::handle obj, const char* name) {
    const Doubles p = checked(obj, name, {3});
    return {p.data()[0], p.data()[1], p.data()[2]};
}

double positive(double v, const char* name) {
    if (!(std::isfinite(v) && v > 0.0)) {
        throw py::value_error(std::string(name) + " must be finite and > 0, got " +
                              std::to_string(v));
    }
    return v;
}

expansion::CutRule cut_rule(bool shortens, int levels, double step_m, double min_step_m) {
    if (levels < 0) throw py::value_error("cut_levels must be >= 0, got " + std::to_string(levels));
    return {shortens, levels, positive(step_m, "step_m"), positive(min_step_m, "min_step_m")};
}

// A goal shot's coarse poses (sampling::sample_every) for one word (anything with .radius_m and
// .segments, each with .kind and .length_m: planning.reeds_shepp.RSPath): rows 0, stride,
// 2 stride, ... of its sampling [N, 3], which the tests set against the full sampling's.
py::array_t<double> sample_path_every(py::handle start, py::handle path, double spacing_m,
                                      long long stride) {
    const Pose p = pose_of(start, "start");
    positive(spacing_m, "max_spacing_m");
    if (stride < 1) throw py::value_error("stride must be >= 1, got " + std::to_string(stride));
    const double radius_m = positive(path.attr("radius_m").cast<double>(), "radius_m");
    std::vector<sampling::Segment> segments;
    for (py::handle seg : path.attr("segments")) {
        const std::string kind = seg.attr("kind").cast<std::string>();
        if (kind.size() != 1) throw py::value_error("unknown segment kind '" + kind + "'");
        segments.push_back({kind[0], seg.attr("length_m").cast<double>()});
    }
    const auto every = static_cast<std::size_t>(stride);
    const std::size_t rows = sampling::rows(segments.data(), segments.size(), radius_m, spacing_m);
    py::array_t<double> poses({static_cast<py::ssize_t>((rows + every - 1) / every),
                               py::ssize_t{3}});
    sampling::sample_every(p, segments.data(), segments.size(), radius_m, spacing_m, every,
                           poses.mutable_data());
    return poses;
}

// motions.expand: (actions, driven, poses [M, K, 3], num_poses, counts).
py::tuple expand_motions(const collision::World& world, py::handle start, py::handle samples,
                         py::handle curvature_per_m, py::handle distance_m, bool shortens,
                         int cut_levels, double step_m, double min_step_m) {
    const Pose p = pose_of(start, "start");
    const Doubles s = checked(samples, "samples", {-1, -1, 3});
    const py::ssize_t a = s.shape(0), k = s.shape(1);
    if (k < 1) throw py::value_error("samples must have at least one sample per motion");
    const Doubles kappa = checked(curvature_per_m, "curvature_per_m", {a});
    const Doubles dist = checked(distance_m, "distance_m", {a});
    const double pose[3] = {p.x, p.y, p.yaw};
    expansion::Motions out;
    collision::Counts counts;
    expansion::expand(world, pose, s.data(), a, k, kappa.data(), dist.data(),
                      cut_rule(shortens, cut_levels, step_m, min_step_m), out, counts);
    const auto m = static_cast<py::ssize_t>(out.size());
    py::array_t<double> poses({m, k, py::ssize_t{3}});
    std::copy(out.poses.begin(), out.poses.end(), poses.mutable_data());
    return py::make_tuple(py::array_t<std::int64_t>(m, out.actions.data()),
                          py::array_t<double>(m, out.driven.data()), poses,
                          py::array_t<std::int64_t>(m, out.num_poses.data()),
                          counts_tuple(counts));
}

analytic::Weights weights_of(std::tuple<double, double, double, double, double, double> w) {
    analytic::Weights out{std::get<0>(w), std::get<1>(w), std::get<2>(w), std::get<3>(w),
                          {std::get<4>(w), std::get<5>(w)}};
    const double values[6] = {out.forward_per_m, out.reverse_per_m, out.gear_change,
                              out.steer_change_per_rad, out.safety.per_m, out.safety.threshold_m};
    for (double v : values) {
        if (!(std::isfinite(v) && v >= 0.0)) {
            throw py::value_error("cost weights must be finite and >= 0, got " + std::to_string(v));
        }
    }
    positive(out.safety.threshold_m, "cost.safety_threshold_m");
    return out;
}

analytic::Connector make_connector(bool forward, bool dubins, double radius_m,
                                   double max_steer_rad, py::handle drive_gear,
                                   py::handle steer_rad,
                                   std::tuple<double, double, double, double, double, double> w,
                                   std::size_t max_words, double spacing_m, double max_length_m,
                                   double slack_m) {
    const Doubles gear = checked(drive_gear, "drive_gear", {-1});
    const Doubles steer = checked(steer_rad, "steer_rad", {gear.shape(0)});
    analytic::Connector c;
    c.forward = forward;
    c.dubins = dubins;
    c.radius_m = positive(radius_m, "radius_m");
    c.max_steer_rad = positive(max_steer_rad, "max_steer_rad");
    for (py::ssize_t i = 0; i < gear.size(); ++i) {
        const double g = gear.data()[i];
        if (g != 1.0 && g != -1.0) {
            throw py::value_error("drive_gear must be +1 or -1, got " + std::to_string(g));
        }
        c.drive_gear.push_back(static_cast<std::int8_t>(g));
    }
    c.steer_rad = vec(steer);
    c.weights = weights_of(w);
    if (max_words < 1) throw py::value_error("max_words must be >= 1");
    c.max_words = max_words;
    c.spacing_m = positive(spacing_m, "spacing_m");
    if (!(max_length_m > 0.0)) {
        throw py::value_error("max_length_m must be > 0, got " + std::to_string(max_length_m));
    }
    c.max_length_m = max_length_m;
    c.slack_m = slack_m;
    return c;
}

int node_action_of(const analytic::Connector& c, int node_action) {
    if (node_action < analytic::kRootAction ||
        node_action >= static_cast<int>(c.drive_gear.size())) {
        throw py::value_error("node_action must be -1 (a root) or an action id < " +
                              std::to_string(c.drive_gear.size()) + ", got " +
                              std::to_string(node_action));
    }
    return node_action;
}

py::array_t<double> shot_path(const analytic::Shot& shot) {
    py::array_t<double> path({static_cast<py::ssize_t>(shot.size()), py::ssize_t{4}});
    std::copy(shot.path.begin(), shot.path.end(), path.mutable_data());
    return path;
}

// GoalConnector.connect: (path [K, 4] or None, cost, counts).
py::tuple connect(const analytic::Connector& c, const collision::World& world, py::handle pose,
                  int node_action, py::handle target, double budget) {
    if (std::isnan(budget)) throw py::value_error("budget must not be NaN");
    analytic::Shot shot;
    collision::Counts counts;
    const bool found = analytic::connect(world, c, pose_of(pose, "pose"),
                                         node_action_of(c, node_action),
                                         pose_of(target, "target"), budget, shot, counts);
    if (!found) return py::make_tuple(py::none(), shot.cost, counts_tuple(counts));
    return py::make_tuple(shot_path(shot), shot.cost, counts_tuple(counts));
}

double base_cost(const analytic::Connector& c, std::tuple<std::string, std::vector<double>,
                                                          double> word, int node_action) {
    const std::string& kinds = std::get<0>(word);
    const std::vector<double>& lengths = std::get<1>(word);
    if (kinds.size() != lengths.size() || kinds.size() > parkzero::core::Word::kMaxSegments) {
        throw py::value_error("word must have as many kinds as lengths, at most 5");
    }
    parkzero::core::Word w;
    w.size = kinds.size();
    for (std::size_t i = 0; i < w.size; ++i) {
        w.kinds[i] = kinds[i];
        w.lengths_m[i] = lengths[i];
    }
    w.length_m = std::get<2>(word);
    return analytic::base_cost(c, w, node_action_of(c, node_action));
}

// The Hybrid A* search; a dict the facade turns into a PlanResult.
py::dict search(const collision::World& world, const analytic::Connector& connector,
                py::handle local_samples, py::handle curvature_per_m, py::handle distance_m,
                py::handle search_gear, py::handle base_cost_m, py::handle length_m,
                py::handle per_m, std::tuple<bool, int, double, double> cut,
                std::tuple<double, std::int64_t, std::int64_t, bool> cells,
                std::tuple<py::handle, double, double, double, double> grid, bool forward,
                double h_scale, std::size_t heuristic_batch, std::int64_t analytic_every,
                double analytic_near_goal_m, bool stop_at_first_connection,
                std::int64_t max_expansions, double time_limit_s, py::handle root, double g0,
                double h0, std::int64_t root_key, py::handle target) {
    hybrid_astar::Settings s;
    const Doubles local = checked(local_samples, "local_samples", {-1, -1, 3});
    s.a = local.shape(0);
    s.k = local.shape(1);
    if (s.a != connector.drive_gear.size()) {
        throw py::value_error("local_samples must have one motion per connector action (" +
                              std::to_string(connector.drive_gear.size()) + "), got " +
                              std::to_string(s.a));
    }
    const auto a = static_cast<py::ssize_t>(s.a);
    s.local = vec(local);
    s.curvature = vec(checked(curvature_per_m, "curvature_per_m", {a}));
    s.distance = vec(checked(distance_m, "distance_m", {a}));
    s.search_gear = vec(checked(search_gear, "search_gear", {a}));
    s.base_cost = vec(checked(base_cost_m, "base_cost", {a + 1, a}));
    s.length_m = vec(checked(length_m, "length_m", {a}));
    s.per_m = vec(checked(per_m, "per_m", {a}));
    s.cut = cut_rule(std::get<0>(cut), std::get<1>(cut), std::get<2>(cut), std::get<3>(cut));
    s.safety = connector.weights.safety;
    s.slack_m = connector.slack_m;
    s.cells = {positive(std::get<0>(cells), "xy_m"), std::get<1>(cells), std::get<2>(cells),
               std::get<3>(cells)};
    if (s.cells.num_yaw_bins < 1 || s.cells.tight_factor < 1) {
        throw py::value_error("num_yaw_bins and tight_factor must be >= 1");
    }
    const Doubles dist = checked(std::get<0>(grid), "grid distance_yx_m", {-1, -1}, true);
    s.grid.ny = dist.shape(0);
    s.grid.nx = dist.shape(1);
    if (s.grid.nx < 1 || s.grid.ny < 1) throw py::value_error("grid distance_yx_m is empty");
    s.grid.distance_m = vec(dist);
    s.grid.origin_x_m = std::get<1>(grid);
    s.grid.origin_y_m = std::get<2>(grid);
    s.grid.resolution_m = positive(std::get<3>(grid), "grid resolution_m");
    s.grid.offset_m = std::get<4>(grid);
    s.connector = connector;
    s.forward = forward;
    if (forward != connector.forward) {
        throw py::value_error("the connector's direction must be the search's");
    }
    s.h_scale = h_scale;
    if (heuristic_batch < 1 || analytic_every < 1 || max_expansions < 1) {
        throw py::value_error("heuristic_batch, analytic_every, max_expansions must be >= 1");
    }
    s.heuristic_batch = heuristic_batch;
    s.analytic_every = analytic_every;
    s.analytic_near_goal_m = analytic_near_goal_m;
    s.stop_at_first_connection = stop_at_first_connection;
    s.max_expansions = max_expansions;
    s.time_limit_s = time_limit_s;
    const Pose r = pose_of(root, "root"), t = pose_of(target, "target");
    hybrid_astar::Result res;
    {
        py::gil_scoped_release release;
        res = hybrid_astar::search(world, s, r, g0, h0, root_key, t);
    }
    py::dict out;
    out["found"] = res.found;
    out["stop_reason"] = res.stop_reason;
    out["expansions"] = res.expansions;
    const auto e = static_cast<py::ssize_t>(res.visited.size() / 3);
    py::array_t<double> visited({e, py::ssize_t{3}});
    std::copy(res.visited.begin(), res.visited.end(), visited.mutable_data());
    out["visited"] = visited;
    const auto d = static_cast<py::ssize_t>(res.lineage.size() / 5);
    py::array_t<double> lineage({d, py::ssize_t{5}});
    std::copy(res.lineage.begin(), res.lineage.end(), lineage.mutable_data());
    out["lineage"] = lineage;
    out["shot_path"] = res.found ? py::object(shot_path(res.shot)) : py::object(py::none());
    out["shot_cost"] = res.shot.cost;
    py::list improvements;
    for (const auto& imp : res.improvements) {
        improvements.append(py::make_tuple(imp.time_s, imp.cost, imp.expansions));
    }
    out["improvements"] = improvements;
    out["counts"] = counts_tuple(res.counts);
    out["seconds"] = res.seconds;
    py::dict phases;
    for (std::size_t p = 0; p < hybrid_astar::kNumPhases; ++p) {
        phases[hybrid_astar::kPhaseNames[p]] = res.phase_seconds[p];
    }
    out["phase_seconds"] = phases;
    return out;
}

}  // namespace

void bind_planning(py::module_& m) {
    py::tuple phases(static_cast<std::size_t>(hybrid_astar::kNumPhases));
    for (std::size_t p = 0; p < hybrid_astar::kNumPhases; ++p) {
        phases[p] = py::str(hybrid_astar::kPhaseNames[p]);
    }
    m.attr("HYBRID_ASTAR_PHASES") = phases;
    m.def("sample_path_every", &sample_path_every, py::arg("start"), py::arg("path"),
          py::arg("max_spacing_m"), py::arg("stride"));
    m.def("expand_motions", &expand_motions, py::arg("world"), py::arg("start"),
          py::arg("samples"), py::arg("curvature_per_m"), py::arg("distance_m"),
          py::arg("shortens"), py::arg("cut_levels"), py::arg("step_m"), py::arg("min_step_m"));
    py::class_<analytic::Connector>(m, "GoalConnectorCore")
        .def(py::init(&make_connector), py::arg("forward"), py::arg("dubins"),
             py::arg("radius_m"), py::arg("max_steer_rad"), py::arg("drive_gear"),
             py::arg("steer_rad"), py::arg("weights"), py::arg("max_words"),
             py::arg("spacing_m"), py::arg("max_length_m"), py::arg("slack_m"))
        .def("connect", &connect, py::arg("world"), py::arg("pose"), py::arg("node_action"),
             py::arg("target"), py::arg("budget"))
        .def("base_cost", &base_cost, py::arg("word"), py::arg("node_action"));
    m.def("hybrid_astar_search", &search, py::arg("world"), py::arg("connector"),
          py::arg("local_samples"), py::arg("curvature_per_m"), py::arg("distance_m"),
          py::arg("search_gear"), py::arg("base_cost"), py::arg("length_m"), py::arg("per_m"),
          py::arg("cut"), py::arg("cells"), py::arg("grid"), py::arg("forward"),
          py::arg("h_scale"), py::arg("heuristic_batch"), py::arg("analytic_every"),
          py::arg("analytic_near_goal_m"), py::arg("stop_at_first_connection"),
          py::arg("max_expansions"), py::arg("time_limit_s"), py::arg("root"), py::arg("g0"),
          py::arg("h0"), py::arg("root_key"), py::arg("target"));
}
