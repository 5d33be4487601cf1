// The network's input for a batch of leaves, possibly of many trees (lockstep self-play): each
// leaf's pose, gear and steering and its parent's (a root stands for its own parent), the arrays
// of parkzero.planning.mcts.evaluators.NodeBatch.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mcts_tree.hpp"

namespace parkzero::core::mcts {

struct NodeBatchArrays {
    double* pose;         // [B, 3]
    double* parent_pose;  // [B, 3]
    double* gear;         // [B]
    double* steer_rad;    // [B]
    double* parent_gear;  // [B]
    double* parent_steer_rad;  // [B]
};

// Item b is node nodes[b] of trees[tree_index[b]]; both already checked.
void node_batch(const std::vector<const Tree*>& trees, const std::int64_t* tree_index,
                const std::int64_t* nodes, std::size_t count, const NodeBatchArrays& out);

}  // namespace parkzero::core::mcts
