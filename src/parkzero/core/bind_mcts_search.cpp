// parkzero._core's MCTS search loop (mcts_search.hpp) as class MctsSearch, which
// parkzero.planning.mcts.search.Search drives with one batched evaluation per round, or runs
// whole in the core with a core leaf evaluator (MctsSearch.run), and the
// path cost (path_cost.hpp) as path_cost, which planning.paths.cost_of reports, and the
// shortcut of a found path (path_shortcut.hpp) as shortcut_path. Leaves, priors and values are
// checked here, with errors naming the argument.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bind_common.hpp"
#include "mcts_search.hpp"
#include "path_cost.hpp"
#include "path_shortcut.hpp"

namespace py = pybind11;
namespace mcts = parkzero::core::mcts;
namespace costs = parkzero::core::costs;
namespace collision = parkzero::core::collision;
namespace analytic = parkzero::core::analytic;
namespace shortcut = parkzero::core::shortcut;
using parkzero::core::bind::counts_tuple;
using parkzero::core::bind::shape_of;

namespace {

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Ids = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// The weights in connection.cost_weights' order (forward_per_m, reverse_per_m, gear_change,
// steer_change_per_rad, safety_per_m, safety_threshold_m).
analytic::Weights path_weights(const std::array<double, 6>& w) {
    return {w[0], w[1], w[2], w[3], {w[4], w[5]}};
}

std::array<double, 3> finite3(const std::array<double, 3>& p, const char* name) {
    for (double v : p) {
        if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be a finite pose");
    }
    return p;
}

py::array_t<double> rows(const std::vector<double>& data, py::ssize_t width) {
    py::array_t<double> out({static_cast<py::ssize_t>(data.size()) / width, width});
    std::copy(data.begin(), data.end(), out.mutable_data());
    return out;
}

// route: (distance_yx_m float64 [ny, nx], origin_x_m, origin_y_m, resolution_m), the features'
// route-grid tuple; distances >= 0 or inf.
parkzero::core::grid::DistanceGrid route_of(const py::tuple& route) {
    if (route.size() != 4) {
        throw py::value_error(
            "route must be (distance_yx_m, origin_x_m, origin_y_m, resolution_m), got " +
            std::to_string(route.size()) + " items");
    }
    const Doubles d = Doubles::ensure(route[0]);
    if (!d || d.ndim() != 2 || d.shape(0) < 1 || d.shape(1) < 1) {
        PyErr_Clear();
        throw py::value_error("route's distance_yx_m must be a non-empty float array [ny, nx]");
    }
    parkzero::core::grid::DistanceGrid r;
    r.ny = d.shape(0);
    r.nx = d.shape(1);
    r.distance_m.assign(d.data(), d.data() + d.size());
    for (double v : r.distance_m) {
        if (!(v >= 0)) throw py::value_error("route's distances must be >= 0 or inf");
    }
    r.origin_x_m = route[1].cast<double>();
    r.origin_y_m = route[2].cast<double>();
    r.resolution_m = route[3].cast<double>();
    if (!std::isfinite(r.origin_x_m) || !std::isfinite(r.origin_y_m) ||
        !(std::isfinite(r.resolution_m) && r.resolution_m > 0)) {
        throw py::value_error("route's origin must be finite and its resolution_m > 0");
    }
    r.offset_m = r.resolution_m * std::sqrt(2.0);  // GridHeuristic.lookup's one diagonal
    return r;
}

shortcut::Settings shortcut_settings(std::int64_t tries, std::int64_t anchor_every,
                                     const std::vector<double>& radius_scales) {
    if (tries < 0) throw py::value_error("shortcut_tries must be >= 0, got " + std::to_string(tries));
    if (anchor_every < 1) {
        throw py::value_error("shortcut_anchor_every must be >= 1, got " +
                              std::to_string(anchor_every));
    }
    if (radius_scales.empty()) throw py::value_error("shortcut_radius_scales must not be empty");
    for (double scale : radius_scales) {
        // a word tighter than the car's turning radius could not be driven
        if (!(std::isfinite(scale) && scale >= 1.0)) {
            throw py::value_error("shortcut_radius_scales must be finite and >= 1, got " +
                                  std::to_string(scale));
        }
    }
    shortcut::Settings out;
    out.max_tries = static_cast<std::size_t>(tries);
    out.anchor_every = static_cast<std::size_t>(anchor_every);
    out.radius_scales = radius_scales;
    return out;
}

mcts::Search make_search(const mcts::Expander& expander, const analytic::Connector& connector,
                         std::array<double, 3> root_pose, std::array<double, 3> target,
                         bool planning, double c_puct, bool fpu_parent, double virtual_loss_value,
                         int leaf_batch, int connect_children, std::int64_t num_paths,
                         std::optional<double> target_cost, std::int64_t max_expansions,
                         double time_limit_s, double value_weight, double cost_scale,
                         bool forward, double wheelbase_m, std::array<double, 6> weights,
                         double steer_change_eps_rad, double cost_to_go_weight,
                         const std::optional<py::tuple>& route, std::int64_t shortcut_tries,
                         std::int64_t shortcut_anchor_every,
                         const std::vector<double>& shortcut_radius_scales, bool prune_dominated,
                         double setup_s) {
    if (!(std::isfinite(c_puct) && c_puct > 0)) {
        throw py::value_error("c_puct must be > 0, got " + std::to_string(c_puct));
    }
    if (leaf_batch < 1) {
        throw py::value_error("leaf_batch must be >= 1, got " + std::to_string(leaf_batch));
    }
    if (connect_children < 0) {
        throw py::value_error("connect_children must be >= 0, got " +
                              std::to_string(connect_children));
    }
    if (!(cost_scale > 0)) {
        throw py::value_error("cost_scale must be > 0, got " + std::to_string(cost_scale));
    }
    if (!(std::isfinite(cost_to_go_weight) && cost_to_go_weight >= 0)) {
        throw py::value_error("cost_to_go_weight must be >= 0, got " +
                              std::to_string(cost_to_go_weight));
    }
    if (cost_to_go_weight > 0 && !route) {
        throw py::value_error("cost_to_go_weight > 0 needs the route distances (route=None)");
    }
    shortcut::Settings cut =
        shortcut_settings(shortcut_tries, shortcut_anchor_every, shortcut_radius_scales);
    if (connector.forward != forward) {
        throw py::value_error("the connector's direction must be the search's (forward=" +
                              std::string(forward ? "True" : "False") + ")");
    }
    if (connector.drive_gear.size() != expander.settings().distance_m.size()) {
        throw py::value_error("connector and expander must have the same number of actions");
    }
    mcts::SearchSettings s;
    s.selection = {c_puct, fpu_parent, virtual_loss_value};
    s.planning = planning;
    s.leaf_batch = leaf_batch;
    s.connect_children = connect_children;
    s.num_paths = num_paths;
    if (target_cost) s.target_cost = *target_cost;
    s.max_expansions = max_expansions;
    s.time_limit_s = time_limit_s;
    s.value_weight = value_weight;
    s.cost_scale = cost_scale;
    s.cost_to_go_weight = cost_to_go_weight;
    if (route) s.route = route_of(*route);
    s.forward = forward;
    s.wheelbase_m = wheelbase_m;
    s.weights = path_weights(weights);
    s.steer_change_eps_rad = steer_change_eps_rad;
    s.shortcut = cut;
    s.prune_dominated = prune_dominated;
    root_pose = finite3(root_pose, "root_pose");
    target = finite3(target, "target");
    if (!(std::isfinite(setup_s) && setup_s >= 0)) {
        throw py::value_error("setup_s must be finite and >= 0, got " + std::to_string(setup_s));
    }
    mcts::Search out(std::move(s), expander, connector, root_pose.data(), target.data());
    out.backdate(setup_s);
    return out;
}

py::tuple collect(mcts::Search& search, const collision::World& world) {
    collision::Counts counts;
    const std::vector<std::int32_t> leaves = search.collect(world, counts);
    py::array_t<std::int64_t> out(static_cast<py::ssize_t>(leaves.size()));
    std::copy(leaves.begin(), leaves.end(), out.mutable_data());
    return py::make_tuple(out, counts_tuple(counts));
}

// The evaluation of the leaves collect returned: priors [n, A] and values [n], finite; each
// leaf's priors non-negative with a positive sum.
py::tuple finish(mcts::Search& search, const collision::World& world, py::handle leaves,
                 py::handle priors, py::handle values) {
    const Ids ids = Ids::ensure(leaves);
    const Doubles p = Doubles::ensure(priors), v = Doubles::ensure(values);
    if (!ids || !p || !v) {
        PyErr_Clear();
        throw py::type_error("leaves, priors and values must be numeric arrays");
    }
    const mcts::Tree& tree = search.tree;
    const auto n = ids.size();
    const int a = tree.num_actions;
    if (ids.ndim() != 1 || p.ndim() != 2 || p.shape(0) != n || p.shape(1) != a ||
        v.ndim() != 1 || v.shape(0) != n) {
        throw py::value_error("for " + std::to_string(n) + " leaves, priors must be [" +
                              std::to_string(n) + ", " + std::to_string(a) +
                              "] and values [" + std::to_string(n) + "], got " + shape_of(p) +
                              " and " + shape_of(v));
    }
    std::vector<std::int32_t> nodes(static_cast<std::size_t>(n));
    for (py::ssize_t i = 0; i < n; ++i) {
        const std::int64_t leaf = ids.data()[i];
        if (leaf < 0 || leaf >= static_cast<std::int64_t>(tree.size) ||
            tree.status[leaf] != mcts::kExplored) {
            throw py::value_error("leaves[" + std::to_string(i) + "] = " + std::to_string(leaf) +
                                  " is not an expanded node awaiting its evaluation");
        }
        nodes[i] = static_cast<std::int32_t>(leaf);
        double total = 0.0;
        for (int j = 0; j < a; ++j) {
            const double x = p.data()[i * a + j];
            if (!(std::isfinite(x) && x >= 0.0)) {
                throw py::value_error("priors[" + std::to_string(i) + ", " + std::to_string(j) +
                                      "] must be finite and >= 0, got " + std::to_string(x));
            }
            total += x;
        }
        if (!(total > 0.0)) {
            throw py::value_error("priors[" + std::to_string(i) + "] must not all be 0");
        }
        if (!std::isfinite(v.data()[i])) {
            throw py::value_error("values[" + std::to_string(i) + "] must be finite, got " +
                                  std::to_string(v.data()[i]));
        }
    }
    collision::Counts counts;
    search.finish(world, nodes.data(), nodes.size(), p.data(), v.data(), counts);
    return counts_tuple(counts);
}

// Search::run to the end, the GIL released but for a check for signals every kRoundsPerCheck
// rounds (Ctrl-C stops a 10 s plan); the collision queries' counts.
py::tuple run(mcts::Search& search, const collision::World& world,
              mcts::LeafEvaluator& evaluator) {
    if (!search.settings().planning) {
        throw py::value_error("run is planning mode's: a training search's root priors get "
                              "Dirichlet noise in Python (Search.finish)");
    }
    if (evaluator.num_actions() != search.tree.num_actions) {
        throw py::value_error("the evaluator gives priors over " +
                              std::to_string(evaluator.num_actions()) + " actions, the tree has " +
                              std::to_string(search.tree.num_actions));
    }
    constexpr std::int64_t kRoundsPerCheck = 64;
    collision::Counts counts;
    for (;;) {
        bool finished = false;
        {
            py::gil_scoped_release release;
            finished = search.run(world, evaluator, kRoundsPerCheck, counts);
        }
        if (finished) break;
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    }
    return counts_tuple(counts);
}

// The candidates from index `start` on: (node, cost, time_s, path [K, 4]) each.
py::list candidates(const mcts::Search& search, std::size_t start) {
    py::list out;
    for (std::size_t i = start; i < search.candidates.size(); ++i) {
        const mcts::Candidate& c = search.candidates[i];
        out.append(py::make_tuple(c.node, c.cost, c.time_s, rows(c.path, 4)));
    }
    return out;
}

// (path [K', 4], cost, words looked for, counts) of path_shortcut's smooth on a copy of path.
py::tuple shortcut_path(const collision::World& world, const analytic::Connector& connector,
                        py::handle path, double cost, std::int64_t max_tries,
                        std::int64_t anchor_every, double wheelbase_m,
                        std::array<double, 6> weights, double steer_change_eps_rad,
                        double slack_m, const std::vector<double>& radius_scales,
                        std::optional<double> target_cost) {
    const Doubles p = Doubles::ensure(path);
    if (!p || p.ndim() != 2 || p.shape(1) != 4) {
        PyErr_Clear();
        throw py::value_error("path must be [K, 4] (x, y, yaw, gear)" +
                              (p ? ", got shape " + shape_of(p) : std::string()));
    }
    for (py::ssize_t i = 0; i < p.size(); ++i) {
        if (!std::isfinite(p.data()[i])) throw py::value_error("path must be finite");
    }
    if (!connector.forward) {
        throw py::value_error("the connector must search forwards (a path runs in driving order)");
    }
    if (!std::isfinite(cost)) throw py::value_error("cost must be finite");
    shortcut::Settings settings = shortcut_settings(max_tries, anchor_every, radius_scales);
    if (target_cost) settings.target_cost = *target_cost;
    std::vector<double> out(p.data(), p.data() + p.size());
    collision::Counts counts;
    const std::size_t tries =
        shortcut::smooth(world, connector, settings,
                          {wheelbase_m, path_weights(weights), steer_change_eps_rad, slack_m}, out,
                          cost, counts);
    return py::make_tuple(rows(out, 4), cost, tries, counts_tuple(counts));
}

py::tuple path_cost(const collision::World& world, py::handle path, double wheelbase_m,
                    std::array<double, 6> weights, double steer_change_eps_rad, double slack_m) {
    const Doubles p = Doubles::ensure(path);
    if (!p || p.ndim() != 2 || p.shape(1) != 4) {
        PyErr_Clear();
        throw py::value_error("path must be [K, 4] (x, y, yaw, gear)" +
                              (p ? ", got shape " + shape_of(p) : std::string()));
    }
    const costs::Breakdown b =
        costs::path_cost(world, p.data(), static_cast<std::size_t>(p.shape(0)), wheelbase_m,
                         path_weights(weights), steer_change_eps_rad, slack_m);
    return py::make_tuple(b.efficiency, b.comfort, b.safety, b.length_m, b.reverse_length_m,
                          b.gear_changes, b.steer_change_rad);
}

}  // namespace

void bind_mcts_search(py::module_& m) {
    m.def("path_cost", &path_cost, py::arg("world"), py::arg("path"), py::arg("wheelbase_m"),
          py::arg("weights"), py::arg("steer_change_eps_rad"), py::arg("slack_m"));
    m.def("shortcut_path", &shortcut_path, py::arg("world"), py::arg("connector"),
          py::arg("path"), py::arg("cost"), py::arg("max_tries"), py::arg("anchor_every"),
          py::arg("wheelbase_m"), py::arg("weights"), py::arg("steer_change_eps_rad"),
          py::arg("slack_m"), py::arg("radius_scales") = std::vector<double>{1.0},
          py::arg("target_cost") = py::none());
    py::class_<mcts::Search>(m, "MctsSearch")
        .def(py::init(&make_search), py::arg("expander"), py::arg("connector"),
             py::arg("root_pose"), py::arg("target"), py::arg("planning"), py::arg("c_puct"),
             py::arg("fpu_parent"), py::arg("virtual_loss_value"), py::arg("leaf_batch"),
             py::arg("connect_children"), py::arg("num_paths"), py::arg("target_cost"),
             py::arg("max_expansions"), py::arg("time_limit_s"), py::arg("value_weight"),
             py::arg("cost_scale"), py::arg("forward"), py::arg("wheelbase_m"),
             py::arg("weights"), py::arg("steer_change_eps_rad"),
             py::arg("cost_to_go_weight") = 0.0, py::arg("route") = py::none(),
             py::arg("shortcut_tries") = 0, py::arg("shortcut_anchor_every") = 20,
             py::arg("shortcut_radius_scales") = std::vector<double>{1.0},
             py::arg("prune_dominated") = false, py::arg("setup_s") = 0.0)
        // The search's own tree: the wrapper keeps the search alive while it is held.
        .def_property_readonly(
            "tree", [](mcts::Search& s) { return &s.tree; },
            py::return_value_policy::reference_internal)
        .def("collect", &collect, py::arg("world"))
        .def("finish", &finish, py::arg("world"), py::arg("leaves"), py::arg("priors"),
             py::arg("values"))
        .def("run", &run, py::arg("world"), py::arg("evaluator"))
        .def("done", &mcts::Search::done)
        .def("candidates", &candidates, py::arg("start") = 0)
        .def_readonly("best", &mcts::Search::best)
        .def_property_readonly("improvements",
                               [](const mcts::Search& s) {
                                   py::list out;
                                   for (const auto& i : s.improvements) {
                                       out.append(py::make_tuple(i.time_s, i.cost, i.expansions));
                                   }
                                   return out;
                               })
        .def_readonly("expansions", &mcts::Search::expansions)
        .def_readonly("simulations", &mcts::Search::simulations)
        .def_readonly("pruned", &mcts::Search::pruned)
        .def_property_readonly("best_tree_cost", &mcts::Search::best_tree_cost)
        .def_readonly("stop_reason", &mcts::Search::stop_reason)
        .def("elapsed_s", &mcts::Search::elapsed_s)
        .def(
            "tree_poses_to",
            [](const mcts::Search& s, std::int64_t node) {
                if (node < 0 || node >= static_cast<std::int64_t>(s.tree.size)) {
                    throw py::index_error("node must be a node id in [0, " +
                                          std::to_string(s.tree.size) + "), got " +
                                          std::to_string(node));
                }
                return rows(s.tree_poses_to(static_cast<std::int32_t>(node)), 3);
            },
            py::arg("node"));
}
