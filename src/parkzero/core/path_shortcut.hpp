// Anytime improvement of a found path (MCTS's planning mode): stretches of the path replaced by
// the cheapest collision-free Reeds–Shepp (or Dubins) word between their ends wherever that costs
// less, the way a smoother shortcuts a sampled path. A tree's path is made of whole 2 m motions
// at a few wheel angles, so it weaves and steers more than it needs; one word over the same
// stretch does not. The path stays in the tree's collision-free world: every word is checked at
// every pose (analytic_expansion's connect), and the rest of the path is the tree's own.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "analytic_expansion.hpp"
#include "collision.hpp"

namespace parkzero::core::shortcut {

struct Settings {
    std::size_t max_tries = 0;      // words looked for per path (connect calls); 0: off
    std::size_t anchor_every = 20;  // a stretch ends at every this-many-th pose (2 m at 0.1 m)
    // smooth's passes, in order and then again: each looks for words at this multiple of the
    // connector's turning radius (>= 1: no tighter than the car can turn).
    std::vector<double> radius_scales{1.0};
    // Stop as soon as the path costs at most this (NaN: never): it already meets the quality.
    double target_cost = std::numeric_limits<double>::quiet_NaN();
};

// How a path is costed (path_cost's arguments).
struct CostModel {
    double wheelbase_m = 2.8;
    analytic::Weights weights;
    double steer_change_eps_rad = 1e-3;
    double slack_m = 0.0;
};

// Improves path [k, 4] (x, y, yaw, gear in driving order) in place: from its start, stretches
// from pose i to the farthest anchor pose j (a multiple of anchor_every, a gear change or the
// end) that a cheaper word replaces, first taken; then on from the word's end, or from the next
// anchor when none did. `connector` must search forwards (words from pose i to pose j); the
// words' junctions are costed where they join. cost is the path's C_path on entry (path_cost's
// total) and on return; the path changes only when its path_cost total falls. Returns the
// number of words looked for; counts accumulate the collision queries'.
// One pass; settings.radius_scales is not read (the connector's radius is the pass's).
std::size_t improve(const collision::World& world, const analytic::Connector& connector,
                    const Settings& settings, const CostModel& model, std::vector<double>& path,
                    double& cost, collision::Counts& counts);

// The connector with its turning radius scale times as large, its arcs' wheel angle to match.
analytic::Connector at_radius(const analytic::Connector& connector, double scale);

// improve's passes, one per radius scale in order, cycled while a cycle lowers the cost, until
// max_tries words in all or the target cost. A word at the car's tightest radius steers by its
// full lock at each junction of its arcs; a wider one costs less steering and fits where the
// space allows, so the wide passes go first and the tight ones fit what is left.
std::size_t smooth(const collision::World& world, const analytic::Connector& connector,
                   const Settings& settings, const CostModel& model, std::vector<double>& path,
                   double& cost, collision::Counts& counts);

}  // namespace parkzero::core::shortcut
