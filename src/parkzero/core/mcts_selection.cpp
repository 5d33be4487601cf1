#include "mcts_selection.hpp"

#include <cmath>
#include <limits>

namespace parkzero::core::mcts {

int select_action(const Tree& tree, std::int32_t node, const SelectionParams& params) {
    const int a_count = tree.num_actions;
    const std::size_t row = tree.edge(node, 0);
    // A selection on its way to a waiting leaf counts as one visit of value virtual_loss_value,
    // so the next selection of the batch looks elsewhere. Only a node with virtual visits gets
    // the blended Q: (N q + 0) / N would round q differently from q itself.
    long virtual_sum = 0;
    for (int a = 0; a < a_count; ++a) virtual_sum += tree.virtual_visits[row + a];
    const double visits = static_cast<double>(tree.visits[node] + virtual_sum);
    int best = -1;
    double best_score = -std::numeric_limits<double>::infinity();
    for (int a = 0; a < a_count; ++a) {
        if (tree.children[row + a] < 0) continue;
        const std::int32_t n_sa = tree.edge_visits[row + a];
        double q = tree.q[row + a];
        if (params.fpu_parent && n_sa <= 0) q = tree.value[node];
        double n = static_cast<double>(n_sa);
        if (virtual_sum != 0) {
            const std::int32_t vl = tree.virtual_visits[row + a];
            const double total = static_cast<double>(n_sa + vl);
            q = (n * q + vl * params.virtual_loss_value) / (total > 1.0 ? total : 1.0);
            n = total;
        }
        const double score = q + params.c_puct * tree.prior[row + a] * std::sqrt((visits + 1.0) /
                                                                                 (n + 1.0));
        // numpy's argmax: the first maximum; a NaN score wins as numpy's does.
        if (best < 0 || score > best_score || (std::isnan(score) && !std::isnan(best_score))) {
            best = a;
            best_score = score;
        }
    }
    return best;
}

std::int32_t select_leaf(const Tree& tree, const SelectionParams& params) {
    std::int32_t node = kRoot;
    while (tree.status[node] == kExplored && !tree.in_flight[node]) {
        const int a = select_action(tree, node, params);
        if (a < 0) return node;  // cannot happen: a node whose children all died is TRIMMED
        node = tree.child(node, a);
    }
    return node;
}

void add_virtual_loss(Tree& tree, std::int32_t leaf, int count) {
    tree.in_flight[leaf] = count > 0;
    for (std::int32_t node = leaf; node != kRoot;) {
        const std::int32_t parent = tree.parent[node];
        tree.virtual_visits[tree.edge(parent, tree.action[node])] += count;
        node = parent;
    }
}

}  // namespace parkzero::core::mcts
