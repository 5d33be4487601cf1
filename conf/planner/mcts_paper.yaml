# MCTS as the paper runs it: where the shipped defaults (MCTSConfig, planning/mcts/config.py)
# go further, the paper's rule. `parkzero-plan planner=mcts_paper`, or in a benchmark
# `planner@mcts=mcts_paper` (its rows stay `mcts`).
defaults:
  - mcts_schema
  - _self_
connect_children: 0   # test the connection of the selected leaf only
cost_to_go_weight: 0  # eq. (5) as written: an unconnected node's cost is its cost so far
cost_scale: 60.0      # the scale eq. (5) had here before the cost-to-go term
shortcut_tries: 0     # a found path counts as the tree found it
prune_dominated: false  # a search held to a quality expands every leaf it selects
