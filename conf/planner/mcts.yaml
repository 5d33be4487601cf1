# MCTS: every setting and its default is MCTSConfig's (planning/mcts/config.py);
# `parkzero-plan planner=mcts --cfg job` prints them. Here only what differs, and why.
defaults:
  - mcts_schema
  - _self_
direction: from_goal   # plan from the parking spot out, as the paper deploys it
# When planning, also test the connection of the 3 most probable children of each evaluated leaf:
# the search makes the same selections and finds a path in no more iterations (README, Results).
# 0 is the paper's rule.
connect_children: 3
# When planning, select 8 leaves under virtual loss before one batched network call: the same
# paths in about as many iterations, a quarter of the iteration's cost in network calls and
# feature rendering saved (README, Components). 1 is one leaf per call, the paper's loop.
leaf_batch: 8
