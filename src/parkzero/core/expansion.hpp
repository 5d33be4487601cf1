// Node expansion, shared by Hybrid A* and MCTS: every action's arc from a pose, a colliding one
// cut back to its longest collision-free prefix, and the C_path increment of each living motion.
//
// The arithmetic is planning/motions.py's and planning/costs.py's (tests/planning/
// motions_reference.py is the numpy oracle) operation for operation, libm's sin/cos/hypot, numpy's
// pairwise summation where numpy sums, and no contraction (setup.py): the motions, their
// poses and their costs are bit-identical, so the searches make the decisions they made in numpy.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "collision.hpp"

namespace parkzero::core::expansion {

// total += c, outcome by outcome.
void accumulate(collision::Counts& total, const collision::Counts& c);

// numpy's float64 sum of n contiguous values (np.add.reduce's pairwise summation: 8
// accumulators up to 128 values, halves above), so sums round exactly as numpy's.
double numpy_sum(const double* a, std::size_t n);

// parkzero.vehicle.advance for one pose: signed distance d along an arc of curvature kappa.
void advance(const double* pose, double kappa, double d, double* out);

// The part of advance that depends on the arc (kappa, d) alone, not on the pose: a search that
// drives the same arcs from many poses works it out once per arc (the chord costs a sine).
struct Arc {
    double dyaw, half, chord;
};
Arc arc(double kappa, double d);
// advance along an arc from arc(kappa, d): the same operations, so the same bits.
void advance(const double* pose, const Arc& step, double* out);

// Body-frame samples local [n, 3] placed at pose (x, y, yaw), as planning/hybrid_astar's _move.
void move_samples(const double* local, std::size_t n, const double* pose, double* out);

// How a colliding motion is cut back (common.ActionSet): shortens = min_step_m < step_m.
struct CutRule {
    bool shortens = true;
    int levels = 0;  // ActionSet.cut_levels(K)
    double step_m = 2.0;
    double min_step_m = 0.1;
};

// The living motions from one node, as motions.Motions: M <= A motions.
struct Motions {
    std::size_t k = 0;                 // samples of a whole step
    std::vector<std::int64_t> actions;  // [M]
    std::vector<double> driven;         // [M] sample pieces driven (k for a whole step)
    std::vector<double> poses;          // [M, k, 3], the end pose repeated after the last one
    std::vector<double> cos, sin;       // [M, k] std::cos and std::sin of the poses' yaws
    // [M, k] the field lookups the collision checks made at the poses (collision::Lookups),
    // which the clearance bound reuses.
    std::vector<double> one, circles;
    std::vector<std::int64_t> num_poses;  // [M]
    std::size_t size() const { return actions.size(); }
    const double* end(std::size_t i) const { return &poses[(i * k + num_poses[i] - 1) * 3]; }
};

// motions.expand: the whole steps' samples [A, K, 3] from `start` (end included, start
// excluded), each action's curvature and signed distance [A]. Counts accumulate the queries'.
void expand(const collision::World& world, const double* start, const double* samples,
            std::size_t a, std::size_t k, const double* curvature, const double* distance,
            const CutRule& rule, Motions& out, collision::Counts& counts);
// The same with the samples advanced from start along arcs [A, K] (each action's arc to its j-th
// sample) into samples [A, K, 3] as the checks reach them: when a colliding motion is cut back
// (rule.shortens), the checks walk each motion only to its first hit, and the samples after it
// are never computed (most motions from a node collide early).
void expand(const collision::World& world, const double* start, const Arc* arcs, double* samples,
            std::size_t a, std::size_t k, const double* curvature, const double* distance,
            const CutRule& rule, Motions& out, collision::Counts& counts);

// The safety terms of C_path (costs.CostWeights).
struct Safety {
    double per_m = 4.0;
    double threshold_m = 0.3;
};

// costs.safety_rate of one clearance.
double safety_rate(double clearance_m, const Safety& w);

// costs.driven_mean of one motion's per-pose values [k] over its `driven` sample pieces.
double driven_mean(const double* values, std::size_t k, double driven);

// g of every living motion's end from a node of cost g: hybrid_astar's child cost, the base
// increment base_row[action] (infinite clearance) less the undriven part of the step, plus the
// mean safety rate over the driven poses (their clearance bound, less slack_m) times the length.
// per_m and length_m are [A]: the driving gear's cost per metre and the step length. With
// `wanted` [M], only the motions it marks are costed (the others get inf): a search skips the
// clearance of children it drops whatever their cost. motions as expand fills them: the
// clearance bound reads their poses' trig (cos, sin) instead of recomputing it.
void child_costs(const collision::World& world, const Motions& motions, double g,
                 const double* base_row, const double* per_m, const double* length_m,
                 const Safety& safety, double slack_m, double* out,
                 const char* wanted = nullptr);

}  // namespace parkzero::core::expansion
