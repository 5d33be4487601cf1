// C_path of a final path (the paper's eq. (2)) from its poses alone: what planning.paths.cost_of
// reports for both planners, and what an MCTS candidate is ranked by. planning.costs.path_cost
// is the numpy expression it follows operation for operation (numpy's pairwise sums included),
// with the clearance every planner uses, the world's distance-field lower bound.
#pragma once

#include <cstddef>
#include <cstdint>

#include "analytic_expansion.hpp"
#include "collision.hpp"

namespace parkzero::core::costs {

// costs.CostBreakdown.
struct Breakdown {
    double efficiency = 0.0, comfort = 0.0, safety = 0.0;
    double length_m = 0.0, reverse_length_m = 0.0;
    std::int64_t gear_changes = 0;
    double steer_change_rad = 0.0;
    double total() const { return efficiency + comfort + safety; }
};

// The path [k, 4] = (x_m, y_m, yaw_rad, gear) in driving order; gear k is the gear of the step
// arriving at pose k. Weights are costs.CostWeights (the goal shots' own), steering steps at most
// steer_change_eps_rad count as sampling noise (costs.STEER_CHANGE_EPS_RAD); clearance is
// world.clearance_lower_bound less slack_m.
Breakdown path_cost(const collision::World& world, const double* path, std::size_t k,
                    double wheelbase_m, const analytic::Weights& w, double steer_change_eps_rad,
                    double slack_m);

// One step of a path, pose a to pose b (path rows): its length and the front-wheel angle that
// drives it (costs.path_steering), which both functions here charge the same way.
struct Step {
    double length_m = 0.0, steer_rad = 0.0;
};
Step step_of(const double* a, const double* b, double wheelbase_m);

// What path_cost charges each of steps [first, last) of a path (step i runs from pose i to pose
// i + 1), its junction with the step before it included, into out [last - first]: a sum of them
// is what replacing those steps changes (summed as the caller likes, not numpy's pairwise
// order: they rank replacements, and the path that results is costed by path_cost).
void step_costs(const collision::World& world, const double* path, std::size_t first,
                std::size_t last, double wheelbase_m, const analytic::Weights& w,
                double steer_change_eps_rad, double slack_m, double* out);

}  // namespace parkzero::core::costs
