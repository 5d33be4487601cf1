#include "mcts_tree.hpp"

#include <algorithm>
#include <stdexcept>

namespace parkzero::core::mcts {

Tree::Tree(int num_actions_, std::size_t capacity_) : num_actions(num_actions_) {
    if (num_actions < 1) throw std::invalid_argument("num_actions must be >= 1");
    reserve(std::max<std::size_t>(capacity_, 1));
}

void Tree::reserve(std::size_t needed) {
    if (needed <= capacity) return;
    std::size_t cap = capacity ? capacity : needed;
    while (cap < needed) cap *= 2;
    const std::size_t a = static_cast<std::size_t>(num_actions);
    pose.resize(3 * cap, 0.0);
    gear.resize(cap, 0);
    steer_rad.resize(cap, 0.0);
    cost.resize(cap, 0.0);
    parent.resize(cap, kNoParent);
    action.resize(cap, kNoAction);
    driven.resize(cap, 0.0);
    status.resize(cap, kUnexplored);
    visits.resize(cap, 0);
    value.resize(cap, 0.0);
    connected.resize(cap, 0);
    in_flight.resize(cap, 0);
    children.resize(cap * a, kNoChild);
    prior.resize(cap * a, 0.0);
    edge_visits.resize(cap * a, 0);
    q.resize(cap * a, 0.0);
    virtual_visits.resize(cap * a, 0);
    capacity = cap;
}

std::int32_t Tree::add_nodes(std::size_t n, const double* poses, const std::int8_t* gears,
                             const double* steers, const double* costs, std::int32_t parent_id,
                             const std::int16_t* actions, const double* driven_pieces) {
    reserve(size + n);
    const auto first = static_cast<std::int32_t>(size);
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t id = size + i;
        std::copy(poses + 3 * i, poses + 3 * i + 3, pose.begin() + 3 * id);
        gear[id] = gears[i];
        steer_rad[id] = steers[i];
        cost[id] = costs[i];
        parent[id] = parent_id;
        action[id] = actions[i];
        driven[id] = driven_pieces[i];
        status[id] = kUnexplored;
    }
    size += n;
    return first;
}

std::vector<std::int32_t> Tree::path_to(std::int32_t node) const {
    std::vector<std::int32_t> chain;
    for (; node >= 0; node = parent[node]) chain.push_back(node);
    std::reverse(chain.begin(), chain.end());
    return chain;
}

std::vector<int> Tree::living_actions(std::int32_t node) const {
    std::vector<int> out;
    living_actions(node, out);
    return out;
}

void Tree::living_actions(std::int32_t node, std::vector<int>& out) const {
    out.clear();
    for (int a = 0; a < num_actions; ++a) {
        if (child(node, a) >= 0) out.push_back(a);
    }
}

}  // namespace parkzero::core::mcts
