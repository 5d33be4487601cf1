#include "mcts_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "mcts_backup.hpp"
#include "path_geometry.hpp"
#include "reeds_shepp.hpp"

namespace parkzero::core::mcts {
namespace {

constexpr double kEps = 1e-9;  // motions._EPS

}  // namespace

Search::Search(SearchSettings settings, Expander expander, analytic::Connector connector,
               const double* root_pose, const double* target)
    : tree(static_cast<int>(expander.settings().distance_m.size())),
      s_(std::move(settings)),
      expander_(std::move(expander)),
      connector_(std::move(connector)),
      shortcut_connector_(connector_),
      target_{target[0], target[1], target[2]},
      t0_(std::chrono::steady_clock::now()) {
    for (double kappa : expander_.settings().curvature_per_m) {
        min_radius_m_ = std::max(min_radius_m_, std::abs(kappa));
    }
    min_radius_m_ = min_radius_m_ > 0 ? 1.0 / min_radius_m_ : 0.0;  // 0: no action turns
    const std::int8_t gear = 0;
    const double zero = 0.0;
    tree.add_nodes(1, root_pose, &gear, &zero, &zero, kNoParent, &kNoAction, &zero);
    shortcut_connector_.forward = true;
}

double Search::elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void Search::backdate(double seconds) {
    t0_ -= std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(seconds));
}

// ---------------------------------------------------------------------------- stop rules

const char* Search::path_stop_reason() const {
    if (!std::isnan(s_.target_cost) && best >= 0 && candidates[best].cost <= s_.target_cost) {
        return "target_cost";
    }
    return static_cast<std::int64_t>(candidates.size()) >= s_.num_paths ? "num_paths" : "";
}

bool Search::done() {
    if (!stop_reason.empty()) return true;
    if (tree.status[kRoot] == kTrimmed) {
        stop_reason = "exhausted";
    } else if (const char* reason = path_stop_reason(); *reason) {
        stop_reason = reason;
    } else if (expansions >= s_.max_expansions) {
        stop_reason = "max_expansions";
    } else if (elapsed_s() >= s_.time_limit_s) {
        stop_reason = "time_limit";
    }
    return !stop_reason.empty();
}

// ---------------------------------------------------------------------------- 2.1) connection

std::vector<double> Search::tree_poses_to(std::int32_t node) const {
    const std::vector<std::int32_t> chain = tree.path_to(node);
    std::vector<double> out(tree.pose.begin(), tree.pose.begin() + 3);
    const ExpansionSettings& e = expander_.settings();
    const std::size_t k = expander_.samples_per_step();
    const double kd = static_cast<double>(k);
    double pose[3];
    for (std::size_t c = 1; c < chain.size(); ++c) {
        const std::int32_t child = chain[c];
        const double* start = &tree.pose[3 * static_cast<std::size_t>(tree.parent[child])];
        const auto act = static_cast<std::size_t>(tree.action[child]);
        const double kappa = e.curvature_per_m[act], d = e.distance_m[act];
        // motions.motion_poses: the first floor(driven) whole-step samples, then the cut end.
        const double driven = tree.driven[child];
        const double whole = std::floor(driven + kEps);
        for (std::size_t j = 0; j < static_cast<std::size_t>(whole); ++j) {
            expansion::advance(start, kappa, d * (static_cast<double>(j + 1) / kd), pose);
            out.insert(out.end(), pose, pose + 3);
        }
        if (driven > whole + kEps) {
            expansion::advance(start, kappa, d * (driven / kd), pose);
            out.insert(out.end(), pose, pose + 3);
        }
    }
    return out;
}

void Search::add_candidate(const collision::World& world, std::int32_t node,
                           const analytic::Shot& shot, collision::Counts& counts) {
    // The shot is in driving order; the tree's poses are in search order, from the root.
    std::vector<double> poses = tree_poses_to(node);
    const std::size_t k = shot.size();
    for (std::size_t i = 1; i < k; ++i) {
        const double* p = &shot.path[4 * (s_.forward ? i : k - 1 - i)];
        poses.insert(poses.end(), p, p + 3);
    }
    std::vector<double> path = paths::gears_from_geometry(poses);
    if (!s_.forward) path = paths::reverse_path(path);
    const double slack_m = expander_.settings().clearance_slack_m;
    const double tree_cost = costs::path_cost(world, path.data(), path.size() / 4,
                                              s_.wheelbase_m, s_.weights,
                                              s_.steer_change_eps_rad, slack_m)
                                 .total();
    tree.connected[node] = 1;
    connected_cost_.resize(tree.size, std::numeric_limits<double>::quiet_NaN());
    connected_cost_[node] = tree_cost;
    double cost = tree_cost;
    const bool cheapest = tree_cost < best_tree_cost_;
    if (cheapest) best_tree_cost_ = tree_cost;
    // (A path that already meets the target cost needs no shortcut: the search stops with it.)
    const bool meets = !std::isnan(s_.target_cost) && tree_cost <= s_.target_cost;
    // Up to max_tries words a path; all paths' together, max_tries plus one a search iteration
    // (a word costs about a tenth of an iteration): the first path gets a whole smoothing, and a
    // long search's later paths one as its iterations pay for it.
    const auto cap = static_cast<std::int64_t>(s_.shortcut.max_tries);
    const std::int64_t allowance = std::min(cap, cap + expansions - shortcut_words_);
    if (s_.planning && allowance > 0 && cheapest && !meets) {
        shortcut::Settings settings = s_.shortcut;
        settings.max_tries = static_cast<std::size_t>(allowance);
        settings.target_cost = s_.target_cost;
        shortcut_words_ += static_cast<std::int64_t>(shortcut::smooth(
            world, shortcut_connector_, settings,
            {s_.wheelbase_m, s_.weights, s_.steer_change_eps_rad, slack_m}, path, cost, counts));
    }
    candidates.push_back({node, cost, elapsed_s(), std::move(path)});
    if (best < 0 || cost < candidates[best].cost) {
        best = static_cast<std::int64_t>(candidates.size()) - 1;
        improvements.push_back({candidates.back().time_s, cost, expansions});
    }
}

void Search::test_connection(const collision::World& world, std::int32_t node,
                             collision::Counts& counts) {
    tested_.resize(tree.size, 0);
    if (tested_[node]) return;
    tested_[node] = 1;
    analytic::Shot shot;
    const double* p = &tree.pose[3 * static_cast<std::size_t>(node)];
    const int action = node == kRoot ? analytic::kRootAction : tree.action[node];
    if (analytic::connect(world, connector_, {p[0], p[1], p[2]}, action, target_,
                          std::numeric_limits<double>::infinity(), shot, counts)) {
        add_candidate(world, node, shot, counts);
    }
}

void Search::test_likely_children(const collision::World& world, const std::int32_t* leaves,
                                  std::size_t n, collision::Counts& counts) {
    // They belong to this iteration even when it used the last of the budget; only a path that
    // already satisfies the stop rule makes them pointless.
    const auto k = static_cast<std::size_t>(s_.connect_children);
    if (k == 0 || *path_stop_reason()) return;
    std::vector<int>& living = living_;
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t leaf = leaves[i];
        tree.living_actions(leaf, living);
        const double* prior = &tree.prior[tree.edge(leaf, 0)];
        // Most probable first; ties keep action order, so the choice is deterministic: the k
        // first of a stable sort by descending prior, picked one at a time (the first maximum
        // of the actions left), as a shot needs only those and a sort allocates its buffer.
        // A shot adds a candidate but changes no prior or child: testing each child as it is
        // picked tests the same nodes in the same order as collecting them all first.
        for (std::size_t j = 0; j < std::min(k, living.size()); ++j) {
            std::size_t top = j;
            for (std::size_t q = j + 1; q < living.size(); ++q) {
                if (prior[living[q]] > prior[living[top]]) top = q;
            }
            std::rotate(living.begin() + j, living.begin() + top, living.begin() + top + 1);
            test_connection(world, tree.child(leaf, living[j]), counts);
        }
    }
}

// ---------------------------------------------------------------------------- one iteration

double Search::value(std::int32_t node, double v) const {
    // eq. (5), a connected node valued as the complete path it closes (r_t = 1); an unconnected
    // one by its cost so far plus the weighted estimate of the rest (cost_to_go_weight).
    // Costs are scaled by the reciprocal, as the Python expression rounds.
    const double per_cost = 1.0 / s_.cost_scale;
    if (!tree.connected[node]) {
        double cost = tree.cost[node];
        if (s_.cost_to_go_weight > 0) {
            const double* p = &tree.pose[3 * static_cast<std::size_t>(node)];
            const double h = s_.route.lookup(p[0], p[1]);
            // No collision-free pose lies in a node the grid cannot reach (heuristics.py).
            if (std::isinf(h)) return -1.0;
            cost += s_.cost_to_go_weight * h;
        }
        return std::clamp(s_.value_weight * v - cost * per_cost, -1.0, 1.0);
    }
    const auto id = static_cast<std::size_t>(node);
    if (id >= connected_cost_.size() || std::isnan(connected_cost_[id])) {
        // Only a hand-edited tree gets here: connected is the search's own mark.
        throw std::invalid_argument("node " + std::to_string(node) +
                                    " is marked connected but closes no path this search found");
    }
    const double value = s_.value_weight * 1.0 - connected_cost_[id] * per_cost;
    return std::clamp(value, -1.0, 1.0);
}

bool Search::dominated(std::int32_t node) const {
    // Against the cheapest path's own cost, not its shortcut's: C_path so far is the tree's
    // own, which weaves, and a tree path no cheaper than that one may still shortcut to less.
    if (!(s_.planning && s_.prune_dominated && best >= 0)) return false;
    const double room = best_tree_cost_ - tree.cost[node];  // what the rest may cost
    if (room <= 0) return true;
    const double per_m = std::min(s_.weights.forward_per_m, s_.weights.reverse_per_m);
    if (per_m <= 0) return false;
    const double need = room / per_m;  // the rest must be at least this long to be dominated
    const double* p = &tree.pose[3 * static_cast<std::size_t>(node)];
    if (std::hypot(p[0] - target_.x, p[1] - target_.y) >= need) return true;
    if (!(min_radius_m_ > 0)) return false;
    // The shortest Reeds-Shepp length at the tightest action's radius bounds every way the
    // tree's motions can drive there; it may stop at the first family shorter than need.
    const Pose from{p[0], p[1], p[2]};
    const double shorter = std::nextafter(need, -std::numeric_limits<double>::infinity());
    return reeds_shepp::shortest_length(from, target_, min_radius_m_, shorter) >= need;
}

bool Search::prepare(const collision::World& world, std::int32_t leaf,
                     collision::Counts& counts) {
    if (tree.status[leaf] == kUnexplored && dominated(leaf)) {
        // No expansion, no shot, no evaluation: its value is eq. (5)'s without the network's
        // term, backed up as an evaluated leaf's is, so that its ancestors learn the region
        // is worth less (trimming alone leaves their Q as it was, and the search kept coming
        // back: lot val, docs/results.md).
        backpropagate(tree, leaf, value(leaf, 0.0));
        trim(tree, leaf);
        ++pruned;
        return false;
    }
    expansions += 1;
    if (tree.status[leaf] != kUnexplored) return false;  // the root itself was trimmed
    test_connection(world, leaf, counts);
    if (!expander_.expand(tree, world, leaf, counts)) {
        // A connected leaf with no room to move is still a solution; value it, then trim it.
        if (tree.connected[leaf]) backpropagate(tree, leaf, value(leaf, 0.0));
        trim(tree, leaf);
        return false;
    }
    tree.status[leaf] = kExplored;
    return true;
}

std::vector<std::int32_t> Search::collect(const collision::World& world,
                                          collision::Counts& counts) {
    // Planning mode: up to leaf_batch leaves under virtual loss; training mode: one. Collecting
    // stops early at the stop rule, or when a selection lands on a leaf already waiting (the
    // batch has run out of distinct leaves worth selecting).
    const std::size_t k = s_.planning ? static_cast<std::size_t>(s_.leaf_batch) : 1;
    std::vector<std::int32_t> leaves;
    while (leaves.size() < k && !(!leaves.empty() && done())) {
        const std::int32_t leaf = select_leaf(tree, s_.selection);
        if (tree.in_flight[leaf]) break;
        const bool waits = prepare(world, leaf, counts);
        if (waits) {
            leaves.push_back(leaf);
            add_virtual_loss(tree, leaf, 1);
        }
        if (planning_done() || tree.status[kRoot] == kTrimmed) break;
        if (!waits && leaves.empty()) return {};  // nothing to evaluate: the next round selects
    }
    for (std::int32_t leaf : leaves) add_virtual_loss(tree, leaf, -1);
    // A planning search whose paths already satisfy its stop rule gains nothing from them.
    if (planning_done()) leaves.clear();
    return leaves;
}

bool Search::run(const collision::World& world, LeafEvaluator& evaluator,
                 std::int64_t max_rounds, collision::Counts& counts) {
    const auto a = static_cast<std::size_t>(tree.num_actions);
    for (std::int64_t round = 0; round < max_rounds; ++round) {
        if (done()) return true;
        const std::vector<std::int32_t> leaves = collect(world, counts);
        if (leaves.empty()) continue;  // the round evaluates nothing, as _round's
        priors_.resize(leaves.size() * a);
        values_.resize(leaves.size());
        evaluator.evaluate(tree, leaves.data(), leaves.size(), priors_.data(), values_.data());
        finish(world, leaves.data(), leaves.size(), priors_.data(), values_.data(), counts);
    }
    return done();
}

void Search::finish(const collision::World& world, const std::int32_t* leaves, std::size_t n,
                    const double* priors, const double* values, collision::Counts& counts) {
    // No waiting leaf can have been trimmed meanwhile: selection stops at waiting leaves, so no
    // later leaf lies below one, and trimming climbs only from a dead leaf upwards.
    const auto a = static_cast<std::size_t>(tree.num_actions);
    for (std::size_t i = 0; i < n; ++i) {
        set_priors(tree, leaves[i], priors + i * a);
        backpropagate(tree, leaves[i], value(leaves[i], values[i]));
        simulations += 1;
    }
    // The likeliest children's shots in one round, after every leaf has its priors.
    test_likely_children(world, leaves, n, counts);
}

}  // namespace parkzero::core::mcts
