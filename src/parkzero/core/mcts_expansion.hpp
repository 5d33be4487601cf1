// An MCTS leaf's expansion: every action's motion from the leaf (core/expansion's, shared with
// Hybrid A*), a motion ending in a cell the tree already holds trimmed, and each living child's
// C_path (costs.motion_cost: efficiency, gear and steering changes after the leaf's own motion,
// and the safety term over the motion's driven poses), added to the tree as UNEXPLORED children.
// The arithmetic is the numpy reference's operation for operation (tests/planning/mcts/
// mcts_reference.py's ReferenceSearch._expand), so the trees are bit-identical.
#pragma once

#include <cstdint>
#include <vector>

#include "cells.hpp"
#include "collision.hpp"
#include "expansion.hpp"
#include "mcts_tree.hpp"

namespace parkzero::core::mcts {

struct ExpansionSettings {
    // Per action [A]: curvature (1/m) and signed distance (m) of the whole step, front-wheel
    // angle, and the gear the search drives it in (+1 / -1).
    std::vector<double> curvature_per_m, distance_m, steer_rad;
    std::vector<std::int8_t> gear;
    // +1 searching forwards; -1 from the spot out, where the car drives each motion in the other
    // gear, so costs use the flipped gear.
    double drive_sign = 1.0;
    double spacing_m = 0.1;  // vehicle.arc_samples' spacing
    expansion::CutRule cut;
    cells::Discretisation cells;  // key_by_gear false: MCTS keys a cell by pose alone
    // costs.CostWeights
    double forward_per_m = 1.0, reverse_per_m = 1.5, gear_change = 4.0,
           steer_change_per_rad = 1.0;
    expansion::Safety safety;
    double steer_change_eps_rad = 1e-3;
    double clearance_slack_m = 0.0;  // what the world's clearance lower bound takes off
};

class Expander {
public:
    // The root's cell is the tree's first.
    Expander(ExpansionSettings settings, const double* root_pose);

    // Creates the leaf's living children; false when every child is trimmed (the leaf's children
    // row is then all TRIMMED_CHILD). Counts accumulate the collision queries'.
    bool expand(Tree& tree, const collision::World& world, std::int32_t leaf,
                collision::Counts& counts);

    const ExpansionSettings& settings() const { return s_; }
    std::size_t samples_per_step() const { return k_; }  // K of a whole step's motion

private:
    ExpansionSettings s_;
    std::size_t k_ = 1;                    // samples of a whole step
    std::vector<expansion::Arc> arcs_;     // [A, K]: each action's arc to its j-th sample
    cells::CellMap held_;  // the cells the tree holds, each by the node that reached it first
    // Scratch, reused from leaf to leaf.
    std::vector<double> samples_, clearance_;
    expansion::Motions motions_;
    std::vector<std::size_t> living_;
    std::vector<double> poses_, steers_, costs_, driven_;
    std::vector<std::int8_t> gears_;
    std::vector<std::int16_t> actions_;
};

}  // namespace parkzero::core::mcts
