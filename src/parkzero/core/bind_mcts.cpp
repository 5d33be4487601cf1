// parkzero._core's MCTS tree (mcts_tree.hpp) with its selection (mcts_selection.hpp) and backup
// (mcts_backup.hpp) as methods: class MctsTree, which parkzero.planning.mcts.tree re-exports as
// Tree and the core's MctsSearch (bind_mcts_search.cpp) drives. Its arrays are numpy views of the tree's own
// storage (writable; a view is stale once add_nodes grows the tree, so the facade takes a fresh
// one per use). Node ids, priors and values are checked here, with errors naming the argument.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "mcts_backup.hpp"
#include "mcts_batch.hpp"
#include "mcts_expansion.hpp"
#include "mcts_selection.hpp"
#include "mcts_tree.hpp"

namespace py = pybind11;
namespace mcts = parkzero::core::mcts;

namespace {

// A view of `data` shaped [capacity] or [capacity, width], owned by the tree object `self`.
template <typename T>
py::array view(py::handle self, std::vector<T>& data, std::size_t capacity, std::size_t width,
               py::dtype dtype) {
    const auto n = static_cast<py::ssize_t>(capacity);
    if (width == 0) {
        return py::array(dtype, {n}, {static_cast<py::ssize_t>(sizeof(T))}, data.data(), self);
    }
    const auto w = static_cast<py::ssize_t>(width);
    return py::array(dtype, {n, w},
                     {static_cast<py::ssize_t>(sizeof(T)) * w, static_cast<py::ssize_t>(sizeof(T))},
                     data.data(), self);
}

std::int32_t node_id(const mcts::Tree& tree, std::int64_t node, const std::string& name) {
    if (node < 0 || node >= static_cast<std::int64_t>(tree.size)) {
        throw py::index_error(name + " must be a node id in [0, " +
                              std::to_string(tree.size) + "), got " + std::to_string(node));
    }
    return static_cast<std::int32_t>(node);
}

// A per-node argument of add_nodes: one value for all n nodes, or n of them.
template <typename T>
std::vector<T> per_node(py::handle obj, std::size_t n, const char* name) {
    auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(obj);
    if (!a) {
        PyErr_Clear();
        throw py::type_error(std::string(name) + " must be a number or an array of numbers");
    }
    const std::size_t size = static_cast<std::size_t>(a.size());
    if (!(a.ndim() <= 1 && (size == 1 || size == n))) {
        throw py::value_error(std::string(name) + " must be one value or " + std::to_string(n) +
                              " of them, got " + std::to_string(size));
    }
    const T* v = a.data();
    return size == n ? std::vector<T>(v, v + n) : std::vector<T>(n, v[0]);
}

py::array_t<std::int32_t> add_nodes(mcts::Tree& tree, py::handle pose, py::handle gear,
                                    py::handle steer_rad, py::handle cost, std::int64_t parent,
                                    py::handle action, py::handle driven) {
    auto poses = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pose);
    if (!poses || poses.ndim() != 2 || poses.shape(1) != 3) {
        PyErr_Clear();
        throw py::value_error("pose must be an array of poses of shape [n, 3]");
    }
    const auto n = static_cast<std::size_t>(poses.shape(0));
    if (parent != mcts::kNoParent) node_id(tree, parent, "parent");
    const auto actions = per_node<std::int16_t>(action, n, "action");
    for (std::size_t i = 0; i < n; ++i) {
        const bool root = parent == mcts::kNoParent;
        const bool ok = root ? actions[i] == mcts::kNoAction
                             : (actions[i] >= 0 && actions[i] < tree.num_actions);
        if (!ok) {
            throw py::value_error("action[" + std::to_string(i) + "] must be in [0, " +
                                  std::to_string(tree.num_actions) + ") (-1 for a root), got " +
                                  std::to_string(actions[i]));
        }
    }
    const auto gears = per_node<std::int8_t>(gear, n, "gear");
    const auto steers = per_node<double>(steer_rad, n, "steer_rad");
    const auto costs = per_node<double>(cost, n, "cost");
    const auto pieces = per_node<double>(driven, n, "driven");
    const std::int32_t first =
        tree.add_nodes(n, poses.data(), gears.data(), steers.data(), costs.data(),
                       static_cast<std::int32_t>(parent), actions.data(), pieces.data());
    py::array_t<std::int32_t> ids(static_cast<py::ssize_t>(n));
    for (std::size_t i = 0; i < n; ++i) {
        ids.mutable_data()[i] = first + static_cast<std::int32_t>(i);
    }
    return ids;
}

std::int32_t select_leaf(const mcts::Tree& tree, double c_puct, bool fpu_parent,
                         double virtual_loss_value) {
    if (tree.size == 0) throw py::value_error("the tree has no root: add_nodes it first");
    if (!(std::isfinite(c_puct) && c_puct > 0)) {
        throw py::value_error("c_puct must be > 0, got " + std::to_string(c_puct));
    }
    return mcts::select_leaf(tree, {c_puct, fpu_parent, virtual_loss_value});
}

void set_priors(mcts::Tree& tree, std::int64_t leaf, py::handle priors) {
    const std::int32_t id = node_id(tree, leaf, "leaf");
    auto p = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(priors);
    if (!p || p.ndim() != 1 || p.shape(0) != tree.num_actions) {
        PyErr_Clear();
        throw py::value_error("priors must be a float array of shape [" +
                              std::to_string(tree.num_actions) + "]");
    }
    double total = 0.0;
    for (int a = 0; a < tree.num_actions; ++a) {
        const double v = p.data()[a];
        if (!(std::isfinite(v) && v >= 0.0)) {
            throw py::value_error("priors[" + std::to_string(a) +
                                  "] must be finite and >= 0, got " + std::to_string(v));
        }
        total += v;
    }
    if (!(total > 0.0)) throw py::value_error("priors must not all be 0");
    if (tree.living_actions(id).empty()) {
        throw py::value_error("leaf " + std::to_string(id) + " has no living child to give priors");
    }
    mcts::set_priors(tree, id, p.data());
}

void backpropagate(mcts::Tree& tree, std::int64_t leaf, double value) {
    const std::int32_t id = node_id(tree, leaf, "leaf");
    if (!std::isfinite(value)) {
        throw py::value_error("value must be finite, got " + std::to_string(value));
    }
    mcts::backpropagate(tree, id, value);
}

// NodeBatch arrays of items (trees[tree_index[b]], nodes[b]).
py::tuple node_batch(const std::vector<const mcts::Tree*>& trees, py::handle tree_index,
                     py::handle nodes) {
    using Ids = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
    const Ids index = Ids::ensure(tree_index), ids = Ids::ensure(nodes);
    if (!index || !ids || index.ndim() != 1 || ids.ndim() != 1 || index.size() != ids.size()) {
        PyErr_Clear();
        throw py::value_error("tree_index and nodes must be integer arrays of one length [B]");
    }
    const auto count = static_cast<std::size_t>(ids.size());
    for (std::size_t b = 0; b < count; ++b) {
        const std::int64_t t = index.data()[b];
        if (t < 0 || t >= static_cast<std::int64_t>(trees.size())) {
            throw py::index_error("tree_index[" + std::to_string(b) + "] must be in [0, " +
                                  std::to_string(trees.size()) + "), got " + std::to_string(t));
        }
        node_id(*trees[t], ids.data()[b], "nodes[" + std::to_string(b) + "]");
    }
    const auto n = static_cast<py::ssize_t>(count);
    py::array_t<double> pose({n, py::ssize_t{3}}), parent_pose({n, py::ssize_t{3}});
    py::array_t<double> gear(n), steer(n), parent_gear(n), parent_steer(n);
    mcts::node_batch(trees, index.data(), ids.data(), count,
                     {pose.mutable_data(), parent_pose.mutable_data(), gear.mutable_data(),
                      steer.mutable_data(), parent_gear.mutable_data(),
                      parent_steer.mutable_data()});
    return py::make_tuple(pose, parent_pose, gear, steer, parent_gear, parent_steer);
}

template <typename T>
std::vector<T> per_action(py::handle obj, const char* name) {
    auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(obj);
    if (!a || a.ndim() != 1 || a.size() < 1) {
        PyErr_Clear();
        throw py::value_error(std::string(name) + " must be a non-empty 1-D array [A]");
    }
    return std::vector<T>(a.data(), a.data() + a.size());
}

// The expander of one search: the action set's arcs, the cut rule, the cell grid and the cost
// weights (forward_per_m, reverse_per_m, gear_change, steer_change_per_rad, safety_per_m,
// safety_threshold_m), the root pose's cell held first.
mcts::Expander make_expander(py::handle curvature_per_m, py::handle distance_m,
                             py::handle steer_rad, py::handle gear, double drive_sign,
                             double spacing_m, std::tuple<bool, int, double, double> cut,
                             std::tuple<double, std::int64_t, std::int64_t> cells,
                             std::array<double, 6> weights, double steer_change_eps_rad,
                             double clearance_slack_m, std::array<double, 3> root_pose) {
    mcts::ExpansionSettings s;
    s.curvature_per_m = per_action<double>(curvature_per_m, "curvature_per_m");
    s.distance_m = per_action<double>(distance_m, "distance_m");
    s.steer_rad = per_action<double>(steer_rad, "steer_rad");
    s.gear = per_action<std::int8_t>(gear, "gear");
    const std::size_t a = s.distance_m.size();
    if (s.curvature_per_m.size() != a || s.steer_rad.size() != a || s.gear.size() != a) {
        throw py::value_error("curvature_per_m, distance_m, steer_rad and gear must all be [A]");
    }
    if (drive_sign != 1.0 && drive_sign != -1.0) {
        throw py::value_error("drive_sign must be +1 or -1, got " + std::to_string(drive_sign));
    }
    if (!(std::isfinite(spacing_m) && spacing_m > 0)) {
        throw py::value_error("spacing_m must be > 0, got " + std::to_string(spacing_m));
    }
    s.drive_sign = drive_sign;
    s.spacing_m = spacing_m;
    const auto [shortens, levels, step_m, min_step_m] = cut;
    if (levels < 0) throw py::value_error("cut_levels must be >= 0, got " + std::to_string(levels));
    s.cut = {shortens, levels, step_m, min_step_m};
    const auto [xy_m, yaw_bins, tight] = cells;
    if (!(xy_m > 0) || yaw_bins < 1 || tight < 1) {
        throw py::value_error("cells must be (xy_m > 0, num_yaw_bins >= 1, tight_factor >= 1)");
    }
    s.cells = {xy_m, yaw_bins, tight, false};
    s.forward_per_m = weights[0];
    s.reverse_per_m = weights[1];
    s.gear_change = weights[2];
    s.steer_change_per_rad = weights[3];
    s.safety = {weights[4], weights[5]};
    s.steer_change_eps_rad = steer_change_eps_rad;
    s.clearance_slack_m = clearance_slack_m;
    return mcts::Expander(std::move(s), root_pose.data());
}

}  // namespace

void bind_mcts(py::module_& m) {
    m.attr("MCTS_ROOT") = mcts::kRoot;
    m.attr("MCTS_NO_CHILD") = mcts::kNoChild;
    m.attr("MCTS_TRIMMED_CHILD") = mcts::kTrimmedChild;
    m.attr("MCTS_UNEXPLORED") = static_cast<int>(mcts::kUnexplored);
    m.attr("MCTS_EXPLORED") = static_cast<int>(mcts::kExplored);
    m.attr("MCTS_TRIMMED") = static_cast<int>(mcts::kTrimmed);
    auto cls = py::class_<mcts::Tree>(m, "MctsTree");
    cls.def(py::init([](int num_actions, std::int64_t capacity) {
                 if (num_actions < 1) {
                     throw py::value_error("num_actions must be >= 1, got " +
                                           std::to_string(num_actions));
                 }
                 if (capacity < 1) {
                     throw py::value_error("capacity must be >= 1, got " +
                                           std::to_string(capacity));
                 }
                 return mcts::Tree(num_actions, static_cast<std::size_t>(capacity));
             }),
             py::arg("num_actions"), py::arg("capacity") = 1024)
        .def_readonly("num_actions", &mcts::Tree::num_actions)
        .def_readonly("size", &mcts::Tree::size)
        .def_readonly("capacity", &mcts::Tree::capacity);
    // The arrays, as numpy views (dtypes as the former numpy tree's).
#define PARKZERO_VIEW(name, width, dtype)                                                    \
    cls.def_property_readonly(#name, [](py::object self) {                                   \
        auto& t = self.cast<mcts::Tree&>();                                                  \
        return view(self, t.name, t.capacity, width, dtype);                                 \
    })
    const std::size_t none = 0;
    PARKZERO_VIEW(pose, 3, py::dtype::of<double>());
    PARKZERO_VIEW(gear, none, py::dtype::of<std::int8_t>());
    PARKZERO_VIEW(steer_rad, none, py::dtype::of<double>());
    PARKZERO_VIEW(cost, none, py::dtype::of<double>());
    PARKZERO_VIEW(parent, none, py::dtype::of<std::int32_t>());
    PARKZERO_VIEW(action, none, py::dtype::of<std::int16_t>());
    PARKZERO_VIEW(driven, none, py::dtype::of<double>());
    PARKZERO_VIEW(status, none, py::dtype::of<std::int8_t>());
    PARKZERO_VIEW(visits, none, py::dtype::of<std::int32_t>());
    PARKZERO_VIEW(value, none, py::dtype::of<double>());
    PARKZERO_VIEW(connected, none, py::dtype::of<bool>());
    PARKZERO_VIEW(in_flight, none, py::dtype::of<bool>());
    // Edge arrays: `t` is the tree inside the macro's lambda.
#define PARKZERO_EDGES static_cast<std::size_t>(t.num_actions)
    PARKZERO_VIEW(children, PARKZERO_EDGES, py::dtype::of<std::int32_t>());
    PARKZERO_VIEW(prior, PARKZERO_EDGES, py::dtype::of<double>());
    PARKZERO_VIEW(edge_visits, PARKZERO_EDGES, py::dtype::of<std::int32_t>());
    PARKZERO_VIEW(q, PARKZERO_EDGES, py::dtype::of<double>());
    PARKZERO_VIEW(virtual_visits, PARKZERO_EDGES, py::dtype::of<std::int32_t>());
#undef PARKZERO_EDGES
#undef PARKZERO_VIEW
    cls.def("add_nodes", &add_nodes, py::arg("pose"), py::arg("gear"), py::arg("steer_rad"),
            py::arg("cost"), py::arg("parent"), py::arg("action"), py::arg("driven") = 0.0)
        .def("path_to",
             [](const mcts::Tree& t, std::int64_t node) {
                 return t.path_to(node_id(t, node, "node"));
             },
             py::arg("node"))
        .def("living_actions",
             [](const mcts::Tree& t, std::int64_t node) {
                 const auto living = t.living_actions(node_id(t, node, "node"));
                 py::array_t<std::int64_t> out(static_cast<py::ssize_t>(living.size()));
                 for (std::size_t i = 0; i < living.size(); ++i) out.mutable_data()[i] = living[i];
                 return out;
             },
             py::arg("node"))
        .def("select", &select_leaf, py::arg("c_puct"), py::arg("fpu_parent"),
             py::arg("virtual_loss_value"))
        .def("add_virtual_loss",
             [](mcts::Tree& t, std::int64_t leaf, int count) {
                 mcts::add_virtual_loss(t, node_id(t, leaf, "leaf"), count);
             },
             py::arg("leaf"), py::arg("count"))
        .def("set_priors", &set_priors, py::arg("leaf"), py::arg("priors"))
        .def("backpropagate", &backpropagate, py::arg("leaf"), py::arg("value"))
        .def("trim",
             [](mcts::Tree& t, std::int64_t node) { mcts::trim(t, node_id(t, node, "node")); },
             py::arg("node"))
        .def_static("node_batch", &node_batch, py::arg("trees"), py::arg("tree_index"),
                    py::arg("nodes"));
    py::class_<mcts::Expander>(m, "MctsExpander")
        .def(py::init(&make_expander), py::arg("curvature_per_m"), py::arg("distance_m"),
             py::arg("steer_rad"), py::arg("gear"), py::arg("drive_sign"), py::arg("spacing_m"),
             py::arg("cut"), py::arg("cells"), py::arg("weights"),
             py::arg("steer_change_eps_rad"), py::arg("clearance_slack_m"), py::arg("root_pose"))
        .def(
            "expand",
            [](mcts::Expander& e, mcts::Tree& tree, const parkzero::core::collision::World& world,
               std::int64_t leaf) {
                const std::int32_t id = node_id(tree, leaf, "leaf");
                if (tree.status[id] != mcts::kUnexplored) {
                    throw py::value_error("leaf " + std::to_string(id) + " is not UNEXPLORED");
                }
                parkzero::core::collision::Counts c;
                const bool living = e.expand(tree, world, id, c);
                return py::make_tuple(living, py::make_tuple(c.free, c.outside, c.hit, c.exact,
                                                             c.skipped));
            },
            py::arg("tree"), py::arg("world"), py::arg("leaf"));
}
