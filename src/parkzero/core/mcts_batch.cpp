#include "mcts_batch.hpp"

#include <algorithm>

namespace parkzero::core::mcts {

void node_batch(const std::vector<const Tree*>& trees, const std::int64_t* tree_index,
                const std::int64_t* nodes, std::size_t count, const NodeBatchArrays& out) {
    for (std::size_t b = 0; b < count; ++b) {
        const Tree& tree = *trees[tree_index[b]];
        const auto node = static_cast<std::int32_t>(nodes[b]);
        const std::int32_t parent = node == kRoot ? node : tree.parent[node];
        std::copy_n(tree.pose.begin() + 3 * node, 3, out.pose + 3 * b);
        std::copy_n(tree.pose.begin() + 3 * parent, 3, out.parent_pose + 3 * b);
        out.gear[b] = tree.gear[node];
        out.steer_rad[b] = tree.steer_rad[node];
        out.parent_gear[b] = tree.gear[parent];
        out.parent_steer_rad[b] = tree.steer_rad[parent];
    }
}

}  // namespace parkzero::core::mcts
