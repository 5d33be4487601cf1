#include "mcts_backup.hpp"

#include <algorithm>
#include <vector>

namespace parkzero::core::mcts {

double numpy_sum(const double* v, std::size_t n) {
    // numpy's pairwise_sum (loops_utils.h): sequential below 8 values, eight strided accumulators
    // up to a block of 128, halves above.
    if (n < 8) {
        double s = 0.0;
        for (std::size_t i = 0; i < n; ++i) s += v[i];
        return s;
    }
    if (n <= 128) {
        double r[8];
        std::copy(v, v + 8, r);
        std::size_t i = 8;
        for (; i < n - (n % 8); i += 8) {
            for (int j = 0; j < 8; ++j) r[j] += v[i + j];
        }
        double s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i) s += v[i];
        return s;
    }
    std::size_t half = n / 2;
    half -= half % 8;
    return numpy_sum(v, half) + numpy_sum(v + half, n - half);
}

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
