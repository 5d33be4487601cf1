# @package _global_
# First contact and tests: the whole pipeline within 3 minutes on 2 cores, every part exercised
# (self-play on both layouts with the curriculum, replay, learner steps, checkpoints, evaluations
# on both layouts beside training) at a fraction of the size.
train:
  max_learner_steps: 40
  time_budget_s: 120
  episodes_per_task: 2
  levels: [normal]
  min_replay_rows: 64
  window_rows: 5000
  checkpoint_every_steps: 10
  curriculum: {every_steps: 10, window_episodes: 16}
  eval:
    every_steps: 20
    num_scenarios: 6   # 3 aisle, 3 lot: one of each kind, at the normal level
    levels: [normal]
    time_limit_s: 2.0
    plots: 1
selfplay:
  max_expansions: 120
  num_paths: 4
learner: {batch_size: 32}
