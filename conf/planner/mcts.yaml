# MCTS as shipped: every setting and its default is MCTSConfig's (planning/mcts/config.py);
# `parkzero-plan planner=mcts --cfg job` prints them. The paper's loop: planner=mcts_paper.
defaults:
  - mcts_schema
  - _self_
