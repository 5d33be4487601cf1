// Selection by eq. (4) PUCT, Q(n,a) + C_p P(n,a) sqrt((N(n)+1) / (N(n,a)+1)), with first-play
// urgency and virtual loss; every step rounds as the numpy reference does (the tests' oracle).
#pragma once

#include <cstdint>

#include "mcts_tree.hpp"

namespace parkzero::core::mcts {

struct SelectionParams {
    double c_puct = 1.25;
    bool fpu_parent = true;  // Q of an unvisited edge = the parent's V(n) (else 0)
    double virtual_loss_value = -1.0;
};

// The edge of `node` that PUCT picks (the first of equal scores); -1 when none lives.
int select_action(const Tree& tree, std::int32_t node, const SelectionParams& params);

// From the root down through EXPLORED nodes to an UNEXPLORED one, or to a leaf still in flight.
std::int32_t select_leaf(const Tree& tree, const SelectionParams& params);

// Virtual loss: `count` more (or, negative, fewer) in-flight selections on every edge from the
// root to `leaf`; the leaf is marked in flight while its count is positive.
void add_virtual_loss(Tree& tree, std::int32_t leaf, int count);

}  // namespace parkzero::core::mcts
