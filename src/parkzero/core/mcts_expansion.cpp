#include "mcts_expansion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace parkzero::core::mcts {

Expander::Expander(ExpansionSettings settings, const double* root_pose)
    : s_(std::move(settings)) {
    const std::size_t a = s_.distance_m.size();
    if (a == 0 || s_.curvature_per_m.size() != a || s_.steer_rad.size() != a ||
        s_.gear.size() != a) {
        throw std::invalid_argument("every action array must have one entry per action (A > 0)");
    }
    double longest = 0.0;
    for (double d : s_.distance_m) longest = std::max(longest, std::fabs(d));
    // vehicle.arc_samples: K = ceil(max|d| / spacing) equal pieces, at least one.
    k_ = static_cast<std::size_t>(std::max(1.0, std::ceil(longest / s_.spacing_m - 1e-9)));
    // Every leaf drives the same arcs: their pose-free part once, here.
    const double kd = static_cast<double>(k_);
    arcs_.resize(a * k_);
    for (std::size_t i = 0; i < a; ++i) {
        for (std::size_t j = 0; j < k_; ++j) {
            const double fraction = static_cast<double>(j + 1) / kd;
            arcs_[i * k_ + j] = expansion::arc(s_.curvature_per_m[i], s_.distance_m[i] * fraction);
        }
    }
    held_.set(cells::cell_key(s_.cells, root_pose, 0.0, false), kRoot);
}

bool Expander::expand(Tree& tree, const collision::World& world, std::int32_t leaf,
                      collision::Counts& counts) {
    const std::size_t a = s_.distance_m.size(), k = k_;
    const double* pose = &tree.pose[3 * static_cast<std::size_t>(leaf)];
    samples_.resize(a * k * 3);
    const double kd = static_cast<double>(k);
    expansion::expand(world, pose, arcs_.data(), samples_.data(), a, k, s_.curvature_per_m.data(),
                      s_.distance_m.data(), s_.cut, motions_, counts);
    // A motion into a cell the tree already holds is trimmed; the first to reach a cell keeps it.
    std::vector<std::size_t>& living = living_;
    living.clear();
    for (std::size_t m = 0; m < motions_.size(); ++m) {
        const bool tight = motions_.driven[m] < kd;
        // the node it becomes: the tree's next id after the living motions before it
        const auto node = static_cast<std::int64_t>(tree.size + living.size());
        if (held_.claim(cells::cell_key(s_.cells, motions_.end(m), 0.0, tight), node)) {
            living.push_back(m);
        }
    }
    std::fill_n(tree.children.begin() + tree.edge(leaf, 0), a, kTrimmedChild);
    if (living.empty()) return false;
    clearance_.resize(living.size() * k);
    // The poses' trig and field lookups are expand's (the bound would recompute the same
    // std::cos/std::sin and read the same nodes), and a clearance at or above the safety
    // threshold rates 0 whatever its value (safety_rate), so the bound stops at the one circle
    // once that proves it.
    for (std::size_t i = 0; i < living.size(); ++i) {
        const std::size_t row = living[i] * k;
        world.clearance_lower_bound(&motions_.poses[row * 3], &motions_.cos[row],
                                    &motions_.sin[row], k, s_.clearance_slack_m,
                                    &clearance_[i * k], s_.safety.threshold_m,
                                    &motions_.one[row], &motions_.circles[row]);
    }
    for (double& c : clearance_) c = expansion::safety_rate(c, s_.safety);
    const double prev_gear = tree.gear[leaf] * s_.drive_sign;
    const double prev_steer = tree.steer_rad[leaf];
    const double base = tree.cost[leaf];
    const std::size_t n = living.size();
    std::vector<double>&poses = poses_, &steers = steers_, &costs = costs_, &driven = driven_;
    poses.resize(3 * n);
    steers.resize(n);
    costs.resize(n);
    driven.resize(n);
    std::vector<std::int8_t>& gears = gears_;
    gears.resize(n);
    std::vector<std::int16_t>& actions = actions_;
    actions.resize(n);
    for (std::size_t i = 0; i < living.size(); ++i) {
        const std::size_t m = living[i];
        const auto act = static_cast<std::size_t>(motions_.actions[m]);
        // costs.motion_cost, term by term.
        const double d = s_.distance_m[act] * s_.drive_sign * (motions_.driven[m] / kd);
        const double gear = d > 0 ? 1.0 : (d < 0 ? -1.0 : 0.0);
        const double length = std::fabs(d);
        const double efficiency = (gear < 0 ? s_.reverse_per_m : s_.forward_per_m) * length;
        const bool gear_change = prev_gear != 0 && prev_gear != gear;
        double steer_change = std::fabs(s_.steer_rad[act] - prev_steer);
        if (!(steer_change > s_.steer_change_eps_rad)) steer_change = 0.0;
        const double comfort = s_.gear_change * (gear_change ? 1.0 : 0.0) +
                               s_.steer_change_per_rad * steer_change;
        const double safety =
            expansion::driven_mean(&clearance_[i * k], k, motions_.driven[m]) * length;
        costs[i] = base + (efficiency + comfort + safety);
        std::copy_n(motions_.end(m), 3, &poses[3 * i]);
        gears[i] = s_.gear[act];
        steers[i] = s_.steer_rad[act];
        actions[i] = static_cast<std::int16_t>(act);
        driven[i] = motions_.driven[m];
    }
    const std::int32_t first = tree.add_nodes(living.size(), poses.data(), gears.data(),
                                              steers.data(), costs.data(), leaf, actions.data(),
                                              driven.data());
    for (std::size_t i = 0; i < living.size(); ++i) {
        tree.children[tree.edge(leaf, actions[i])] = first + static_cast<std::int32_t>(i);
    }
    return true;
}

}  // namespace parkzero::core::mcts
