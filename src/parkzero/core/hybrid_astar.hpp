// Hybrid A* (Dolgov et al. 2008) search loop: planning/hybrid_astar.py's facade builds the
// per-action constants and the grid heuristic, this runs the search and hands back the tree's
// lineage and the goal shot, which the facade assembles into the path.
//
// Decisions are those of the numpy loop it replaced (tests/planning/hybrid_astar_reference.py):
// a binary heap ordered by (f, insertion number) pops in heapq's order, one state per cell (and
// gear), the lazy Reeds–Shepp term for a batch of the best pending nodes, goal shots every
// analytic_every-th expansion and at every expansion within analytic_near_goal_m.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "analytic_expansion.hpp"
#include "cells.hpp"
#include "collision.hpp"
#include "expansion.hpp"
#include "grid_heuristic.hpp"

namespace parkzero::core::hybrid_astar {

// The closed-set cells (common.Discretisation).
// The 2-D grid heuristic (heuristics.GridHeuristic): distances [ny, nx] to the target's node.
using Grid = grid::DistanceGrid;

struct Settings {
    std::size_t a = 0, k = 0;          // actions, samples of a whole step
    std::vector<double> local;         // [A, K, 3] body-frame samples
    std::vector<double> curvature;     // [A]
    std::vector<double> distance;      // [A] signed, in search time
    std::vector<double> search_gear;   // [A]
    std::vector<double> base_cost;     // [A + 1, A]; row 0 the root
    std::vector<double> length_m;      // [A]
    std::vector<double> per_m;         // [A]
    expansion::CutRule cut;
    expansion::Safety safety;
    double slack_m = 1e-9;
    cells::Discretisation cells;
    Grid grid;
    analytic::Connector connector;
    bool forward = false;
    double h_scale = 1.0;
    std::size_t heuristic_batch = 32;
    std::int64_t analytic_every = 5;
    double analytic_near_goal_m = 5.0;
    bool stop_at_first_connection = true;
    std::int64_t max_expansions = 1000000;
    double time_limit_s = 10.0;  // from the call
};

struct Improvement {
    double time_s, cost;
    std::int64_t expansions;
};

// The phases of an expansion the search times (steady_clock, a few tens of ns a reading).
enum Phase : std::size_t {
    kHeuristic,   // the lazy Reeds–Shepp term, batched
    kGoalShots,   // analytic expansion
    kSamples,     // the arcs' body-frame samples moved to the node
    kMotions,     // collision checks and the cut of colliding motions
    kCosts,       // clearance bound and C_path increments
    kOpenList,    // grid heuristic, cell keys, admission, heap pushes
    kNumPhases
};
inline constexpr const char* kPhaseNames[kNumPhases] = {
    "heuristic: Reeds-Shepp term (lazy, batched)",
    "goal shots (analytic expansion)",
    "motion samples (body-frame arcs moved to the node)",
    "motions: collision + cut refinement",
    "cost: clearance bound + C_path increments",
    "open list: grid lookup, cell keys, admission, push",
};

struct Result {
    bool found = false;
    std::string stop_reason;
    std::int64_t expansions = 0;
    std::vector<double> visited;  // [E, 3] expanded poses, in order
    std::vector<double> lineage;  // [D + 1, 5]: pose, arriving action, driven; root..node
    analytic::Shot shot;
    std::vector<Improvement> improvements;
    collision::Counts counts;
    double seconds = 0.0;                    // the whole search
    double phase_seconds[kNumPhases] = {};  // of it, per phase
};

// Searches from root (g0, h0 given, its key root_key) to target.
Result search(const collision::World& world, const Settings& s, const Pose& root, double g0,
              double h0, std::int64_t root_key, const Pose& target);

}  // namespace parkzero::core::hybrid_astar
