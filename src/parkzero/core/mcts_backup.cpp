#include "mcts_backup.hpp"

#include <algorithm>
#include <vector>

#include "expansion.hpp"

namespace parkzero::core::mcts {

// numpy's float64 sum: the priors round as the numpy reference's do.
using expansion::numpy_sum;

void set_priors(Tree& tree, std::int32_t leaf, const double* priors) {
    const int a_count = tree.num_actions;
    std::vector<double> p(priors, priors + a_count), dead;
    std::vector<int> living;
    for (int a = 0; a < a_count; ++a) {
        if (tree.child(leaf, a) >= 0) {
            living.push_back(a);
        } else {
            dead.push_back(p[a]);
        }
    }
    const double share = numpy_sum(dead.data(), dead.size()) / static_cast<double>(living.size());
    for (int a = 0; a < a_count; ++a) {
        if (tree.child(leaf, a) >= 0) {
            p[a] += share;
        } else {
            p[a] = 0.0;
        }
    }
    const double total = numpy_sum(p.data(), p.size());
    double* row = tree.prior.data() + tree.edge(leaf, 0);
    for (int a = 0; a < a_count; ++a) row[a] = p[a] / total;
}

void backpropagate(Tree& tree, std::int32_t leaf, double value) {
    tree.value[leaf] = value;
    double v = value;
    for (std::int32_t node = leaf; node != kRoot;) {
        if (tree.connected[node]) v = std::max(v, tree.value[node]);
        const std::int32_t parent = tree.parent[node];
        const std::size_t e = tree.edge(parent, tree.action[node]);
        const std::int32_t n_sa = tree.edge_visits[e];
        tree.q[e] = (n_sa * tree.q[e] + v) / (n_sa + 1);
        tree.edge_visits[e] = n_sa + 1;
        tree.visits[parent] += 1;
        node = parent;
    }
}

void trim(Tree& tree, std::int32_t node) {
    while (node != kNoParent) {
        tree.status[node] = kTrimmed;
        const std::int32_t parent = tree.parent[node];
        if (parent < 0) return;
        const std::size_t e = tree.edge(parent, tree.action[node]);
        const double share = tree.prior[e];
        tree.children[e] = kTrimmedChild;
        tree.prior[e] = 0.0;
        const std::vector<int> living = tree.living_actions(parent);
        if (!living.empty()) {
            const double each = share / static_cast<double>(living.size());
            for (int a : living) tree.prior[tree.edge(parent, a)] += each;
            return;
        }
        node = parent;
    }
}

}  // namespace parkzero::core::mcts
