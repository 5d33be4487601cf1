// The MCTS search tree as preallocated arrays indexed by node id (after mctx's tree.py), grown by
// doubling. Node arrays [N]; edge arrays [N, A] row-major, A = num_actions. The Python facade
// (parkzero.planning.mcts.tree) reads and writes them as numpy views.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace parkzero::core::mcts {

constexpr std::int32_t kRoot = 0;
constexpr std::int32_t kNoParent = -1;      // the root's parent
constexpr std::int32_t kNoChild = -1;       // the action's child is not created (parent UNEXPLORED)
constexpr std::int32_t kTrimmedChild = -2;  // the action's child was trimmed or died
constexpr std::int16_t kNoAction = -1;      // the root's arriving action

enum Status : std::int8_t { kUnexplored = 0, kExplored = 1, kTrimmed = 2 };

struct Tree {
    explicit Tree(int num_actions, std::size_t capacity = 64);

    int num_actions;
    std::size_t size = 0;
    std::size_t capacity = 0;

    // Node arrays: pose [N, 3]; gear (+1/-1, 0 at the root); steer_rad; cost (C_path from the
    // root); parent; action (from the parent); driven (sample pieces of the arriving motion);
    // status; visits N(n); value V(n) (Alg. 1); connected (a goal shot closes a path here);
    // in_flight (selected, awaiting a batched evaluation).
    std::vector<double> pose;
    std::vector<std::int8_t> gear;
    std::vector<double> steer_rad, cost;
    std::vector<std::int32_t> parent;
    std::vector<std::int16_t> action;
    std::vector<double> driven;
    std::vector<std::int8_t> status;
    std::vector<std::int32_t> visits;
    std::vector<double> value;
    std::vector<std::uint8_t> connected, in_flight;
    // Edge arrays: children, prior P(n, a), edge_visits N(n, a), q Q(n, a) (the running mean of
    // the values backed up through the edge), virtual_visits (selections of the edge whose leaf
    // awaits its evaluation).
    std::vector<std::int32_t> children;
    std::vector<double> prior;
    std::vector<std::int32_t> edge_visits;
    std::vector<double> q;
    std::vector<std::int32_t> virtual_visits;

    // Room for `needed` nodes: the capacity doubles until it fits; data already held is kept.
    void reserve(std::size_t needed);

    // Appends n UNEXPLORED children of `parent_id`; every per-node input is n long. Returns the
    // first new id (the others follow).
    std::int32_t add_nodes(std::size_t n, const double* poses, const std::int8_t* gears,
                           const double* steers, const double* costs, std::int32_t parent_id,
                           const std::int16_t* actions, const double* driven_pieces);

    // Node ids from the root down to `node`.
    std::vector<std::int32_t> path_to(std::int32_t node) const;
    // Actions of `node` whose child lives (not yet trimmed), ascending; the second form into a
    // caller's buffer (cleared first), which a hot loop keeps from call to call.
    std::vector<int> living_actions(std::int32_t node) const;
    void living_actions(std::int32_t node, std::vector<int>& out) const;

    std::int32_t child(std::int32_t node, int a) const {
        return children[static_cast<std::size_t>(node) * num_actions + a];
    }
    std::size_t edge(std::int32_t node, int a) const {
        return static_cast<std::size_t>(node) * num_actions + a;
    }
};

}  // namespace parkzero::core::mcts
