"""Path planning: analytic curves, search and MCTS planners."""
