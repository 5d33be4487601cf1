// One MCTS search's iteration loop (Section IV-A), in two halves per batching round so that one
// network call can serve the leaves of many searches (parkzero.planning.mcts.search._round), or
// whole in run() when the search's evaluator is in the core too (leaf_evaluator):
//   collect: 1) selection under virtual loss, 2.1) the leaf's goal shot, 2) its expansion and
//            trimming, until leaf_batch leaves await evaluation (one in training mode) or a stop
//            rule holds;
//   finish:  the leaves' priors, 3) eq. (5) values, 4) Alg. 1 backup, then 2.1) the shots of
//            each leaf's connect_children likeliest children.
// The pieces are the small functions over the tree's arrays (mcts_selection, mcts_backup,
// mcts_expansion, analytic_expansion); this object owns what ties them together: the tree, the
// tested / connected bookkeeping, the candidates (a found path's poses and C_path) and the stop
// rules. tests/planning/mcts/mcts_reference.py's LoopSearch is the Python loop it replaced and
// equals decision for decision. Time runs on a steady clock from the search's creation.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "analytic_expansion.hpp"
#include "collision.hpp"
#include "grid_heuristic.hpp"
#include "leaf_evaluator.hpp"
#include "mcts_expansion.hpp"
#include "mcts_selection.hpp"
#include "mcts_tree.hpp"
#include "path_cost.hpp"
#include "path_shortcut.hpp"

namespace parkzero::core::mcts {

// MCTSConfig's loop settings.
struct SearchSettings {
    SelectionParams selection;
    bool planning = true;  // SearchMode.PLANNING (else TRAINING: one leaf per round)
    int leaf_batch = 1;
    int connect_children = 0;
    std::int64_t num_paths = 1;
    double target_cost = std::numeric_limits<double>::quiet_NaN();  // NaN: none
    std::int64_t max_expansions = 0;
    double time_limit_s = std::numeric_limits<double>::infinity();
    double value_weight = 1.0;  // alpha0 of eq. (5)
    double cost_scale = 1.0;
    // An unconnected node's value counts C_path so far plus this times its route distance to
    // the target (route, which it needs when > 0): V = alpha0 v - (C_path + w h) / cost_scale.
    double cost_to_go_weight = 0.0;
    // The obstacle-aware 2-D distances to the target (the features' route grid), copied in.
    grid::DistanceGrid route;
    bool forward = true;  // Direction.FORWARD (else FROM_GOAL: the tree grows from the goal)
    double wheelbase_m = 2.8;
    analytic::Weights weights;  // of C_path
    double steer_change_eps_rad = 1e-3;
    // Planning mode: a found path that is the tree's cheapest so far (by its own cost) and does
    // not meet target_cost is smoothed (path_shortcut's smooth, a pass per radius scale) before
    // it counts, with up to max_tries words, and all paths' words together at most max_tries
    // plus the iterations made; the tree keeps its own cost (eq. (5)).
    shortcut::Settings shortcut;
    // Planning mode: once a path is found, a selected leaf that cannot lead to a cheaper one is
    // valued without the evaluator and trimmed instead of expanded (branch and bound): its
    // C_path so far plus the least the rest can cost, the shortest Reeds-Shepp length to the
    // target at the tightest action's radius (no shorter than the straight line) at the cheaper
    // gear's per-metre weight, is at least the cheapest path's own cost.
    bool prune_dominated = false;
};

// A complete path found through a connected node, in driving order [K, 4] (in planning mode
// shortcut, and its cost the shortcut path's).
struct Candidate {
    std::int32_t node;
    double cost;
    double time_s;
    std::vector<double> path;
};

struct Improvement {
    double time_s;
    double cost;
    std::int64_t expansions;
};

class Search {
public:
    // The tree starts with the root at root_pose; the shots aim at target.
    Search(SearchSettings settings, Expander expander, analytic::Connector connector,
           const double* root_pose, const double* target);

    // The leaves (node ids) awaiting evaluation this round, possibly none. Counts accumulate the
    // collision queries'.
    std::vector<std::int32_t> collect(const collision::World& world, collision::Counts& counts);
    // The evaluation of the collected leaves: priors [n, A] (a training root's already noised)
    // and values [n].
    void finish(const collision::World& world, const std::int32_t* leaves, std::size_t n,
                const double* priors, const double* values, collision::Counts& counts);
    // A stop rule holds (stop_reason says which; once set it stays).
    bool done();
    // Rounds of collect, evaluation and finish, until a stop rule holds (true) or max_rounds
    // rounds are made (false): the Python round's loop (parkzero.planning.mcts.search._round
    // over one search) with the evaluation in the core too. Planning mode only: a training
    // root's priors get noise in Python first.
    bool run(const collision::World& world, LeafEvaluator& evaluator, std::int64_t max_rounds,
             collision::Counts& counts);

    // Poses [K, 3] along the tree's motions from the root to node (the expansion's own samples).
    std::vector<double> tree_poses_to(std::int32_t node) const;
    double elapsed_s() const;
    // Starts the clock seconds earlier: the set-up its caller did before the search was made
    // (the route grid, the connector) counts in every time and in the time limit, as Hybrid
    // A*'s set-up counts in its.
    void backdate(double seconds);
    // The cheapest found path's own cost, before its shortcut (infinite while none): what
    // prune_dominated bounds by.
    double best_tree_cost() const { return best_tree_cost_; }

    Tree tree;
    std::vector<Candidate> candidates;  // in the order found
    std::int64_t best = -1;             // index of the cheapest candidate (the first of equals)
    std::vector<Improvement> improvements;
    std::int64_t expansions = 0, simulations = 0;
    std::int64_t pruned = 0;  // leaves trimmed as dominated (prune_dominated), not counted
                              // in expansions
    std::string stop_reason;
    const SearchSettings& settings() const { return s_; }

private:
    bool prepare(const collision::World& world, std::int32_t leaf, collision::Counts& counts);
    // The goal shot of one node, unless already tested (a shot depends only on the node's pose
    // and arriving action).
    void test_connection(const collision::World& world, std::int32_t node,
                         collision::Counts& counts);
    void test_likely_children(const collision::World& world, const std::int32_t* leaves,
                              std::size_t n, collision::Counts& counts);
    void add_candidate(const collision::World& world, std::int32_t node,
                       const analytic::Shot& shot, collision::Counts& counts);
    double value(std::int32_t node, double v) const;
    // prune_dominated's test of one node against the cheapest path so far.
    bool dominated(std::int32_t node) const;
    const char* path_stop_reason() const;
    bool planning_done() const { return s_.planning && *path_stop_reason() != '\0'; }

    SearchSettings s_;
    Expander expander_;
    analytic::Connector connector_;
    analytic::Connector shortcut_connector_;  // connector_ searching forwards: path order
    Pose target_;
    // Per node id, grown with the tree: was its shot tested; the C_path of the path it closes
    // (read only for connected nodes).
    std::vector<std::uint8_t> tested_;
    std::vector<double> connected_cost_;
    double best_tree_cost_ = std::numeric_limits<double>::infinity();  // the cheapest of those
    std::int64_t shortcut_words_ = 0;  // words the shortcuts have looked for, all paths
    // test_likely_children's buffer, kept from call to call: a leaf's living actions.
    std::vector<int> living_;
    // run's buffers for a round's priors and values, kept from round to round.
    std::vector<double> priors_, values_;
    double min_radius_m_ = 0.0;  // the tightest action's turning radius (0: none turns)
    std::chrono::steady_clock::time_point t0_;
};

}  // namespace parkzero::core::mcts
