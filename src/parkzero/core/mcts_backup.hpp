// What a leaf's evaluation and a dead leaf do to the tree: the priors of its children (a trimmed
// child's share goes evenly to its living siblings), Alg. 1's backpropagation, and trimming.
#pragma once

#include <cstdint>

#include "mcts_tree.hpp"

namespace parkzero::core::mcts {

// The leaf's priors from the evaluator's (or the noised root's) `priors` [A]: dead actions' share
// split evenly among the living ones, then normalised. The leaf must have a living child.
void set_priors(Tree& tree, std::int32_t leaf, const double* priors);

// Alg. 1: store V(leaf) = value; walking up, a connected node lifts V to its own stored value,
// and each edge's Q becomes the running mean of the values through it.
void backpropagate(Tree& tree, std::int32_t leaf, double value);

// Marks `node` TRIMMED; its prior goes evenly to its living siblings; a parent left with no living
// child is trimmed in turn, up to the root.
void trim(Tree& tree, std::int32_t node);

}  // namespace parkzero::core::mcts
