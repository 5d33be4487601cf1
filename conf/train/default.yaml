# The default `make train`: bounded to about 30 minutes on 2 cores, then a summary.
max_learner_steps: 6000
time_budget_s: 1800
num_workers: 2
episodes_per_task: 4
inflight_per_worker: 1
kinds: [parallel, perpendicular, diagonal]
levels: [normal, complex]
train_ratio: 4.0
min_replay_rows: 256
window_rows: 20000
steps_per_update: 10
checkpoint_every_steps: 250
seed: 0
eval:
  every_steps: 500
  num_scenarios: 12
  levels: [normal]
  mcts_time_limit_s: 5.0
  hybrid_time_limit_s: 10.0
  plots: 3
