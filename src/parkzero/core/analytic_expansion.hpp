// Analytic expansion (goal shots), shared by Hybrid A* and MCTS: the cheapest collision-free
// Reeds–Shepp (or Dubins) word between a node and the search's target among the best-ranked few.
//
// The candidate words are ranked by their C_path without the safety term, the junction with the
// tree included (a lower bound of their full cost, connection.GoalConnector.base_cost's rule);
// the best max_words under the budget are, in rank order and only while their bound is below the
// best free word's full cost, sampled and checked coarsely (every 5th pose: most shots collide,
// and a fifth of the poses shows it; those poses spread out first, sampled as they are checked),
// then at every pose; the cheapest free word by full cost
// (base + safety from the clearance bound) is the shot. The arithmetic is
// tests/planning/connection_reference.py's, so shots and costs are bit-identical to it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "collision.hpp"
#include "expansion.hpp"
#include "paths.hpp"

namespace parkzero::core::analytic {

inline constexpr int kRootAction = -1;  // node action of a root (no arriving motion)

// The C_path weights without safety (costs.CostWeights).
struct Weights {
    double forward_per_m = 1.0;
    double reverse_per_m = 1.5;
    double gear_change = 4.0;
    double steer_change_per_rad = 1.0;
    expansion::Safety safety;
};

struct Connector {
    bool forward = false;  // searching start -> goal (else from the goal: words target -> node)
    bool dubins = false;   // Dubins words instead of Reeds–Shepp
    double radius_m = 0.0;
    double max_steer_rad = 0.0;
    std::vector<std::int8_t> drive_gear;  // [A] the gear each action is driven in
    std::vector<double> steer_rad;        // [A] its front-wheel angle
    Weights weights;
    std::size_t max_words = 6;
    double spacing_m = 0.1;
    double max_length_m = std::numeric_limits<double>::infinity();
    double slack_m = 1e-9;  // of the clearance bound
};

// A collision-free connection in driving order: poses with gear [K, 4], and its cost.
struct Shot {
    std::vector<double> path;
    double cost = std::numeric_limits<double>::infinity();
    std::size_t size() const { return path.size() / 4; }
};

// GoalConnector.base_cost: C_path of a word without safety, its junction with the node whose
// arriving action is node_action (kRootAction at a root) included; inf for a word of noise.
double base_cost(const Connector& c, const Word& word, int node_action);

// GoalConnector.connect: the cheapest collision-free shot between pose and target (driving
// order) whose ranked cost is under budget; false when none. Counts accumulate the queries'.
bool connect(const collision::World& world, const Connector& c, const Pose& pose,
             int node_action, const Pose& target, double budget, Shot& out,
             collision::Counts& counts);

}  // namespace parkzero::core::analytic
