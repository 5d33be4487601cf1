# @package _global_
# First contact and tests: finishes within 3 minutes on 2 cores.
train:
  max_learner_steps: 40
  time_budget_s: 120
  num_workers: 2
  episodes_per_task: 2
  levels: [normal]
  min_replay_rows: 64
  window_rows: 5000
  steps_per_update: 10
  checkpoint_every_steps: 10
  eval:
    every_steps: 20
    num_scenarios: 3
    levels: [normal]
    mcts_time_limit_s: 2.0
    hybrid_time_limit_s: 4.0
    plots: 1
selfplay:
  max_expansions: 120
  num_paths: 4
net: {channels: 16, blocks: 2, hidden: 64}
features: {grid_size: 32, resolution_m: 1.0}
learner: {batch_size: 32}
