actions:
  num_steer: 7
  step_m: 2.0
  min_step_m: 0.1
  cut_resolution_m: 0.05
discretisation:
  xy_m: 0.1
  yaw_rad: 0.01
  tight_factor: 4
cost:
  forward_per_m: 1.0
  reverse_per_m: 1.5
  gear_change: 4.0
  steer_change_per_rad: 1.0
  safety_per_m: 4.0
  safety_threshold_m: 0.3
collision:
  grid_resolution_m: 0.1
  num_circles: 5
  safety_margin_m: 0.0
generator:
  size_per_cell: 1000
  seed: 0
run_dir: runs/fwd-long
resume: null
display: true
hybrid_astar:
  name: hybrid_astar
  time_limit_s: 10.0
  max_expansions: 1000000
  direction: from_goal
  connector: reeds_shepp
  heuristic_grid_m: 0.2
  heuristic_inflation_m: null
  heuristic_weight: 1.0
  analytic_every: 5
  analytic_near_goal_m: 5.0
  max_analytic_words: 6
  stop_at_first_connection: true
  key_by_gear: true
  sample_spacing_m: 0.1
  heuristic_batch: 32
hybrid_astar_tuned:
  name: hybrid_astar_tuned
  discretisation:
    xy_m: 0.5
    yaw_rad: 0.0873
    tight_factor: 20
  time_limit_s: 10.0
  max_expansions: 1000000
  direction: from_goal
  connector: reeds_shepp
  heuristic_grid_m: 0.2
  heuristic_inflation_m: null
  heuristic_weight: 2.0
  analytic_every: 5
  analytic_near_goal_m: 5.0
  max_analytic_words: 6
  stop_at_first_connection: true
  key_by_gear: true
  sample_spacing_m: 0.1
  heuristic_batch: 32
mcts:
  name: mcts
  mode: planning
  direction: from_goal
  connector: reeds_shepp
  c_puct: 1.25
  value_weight: 1.0
  cost_scale: 60.0
  fpu: parent
  time_limit_s: 10.0
  max_expansions: 50000
  num_paths: 1
  target_cost: null
  max_connect_words: 3
  max_connect_length_m: 40.0
  connect_children: 3
  leaf_batch: 8
  virtual_loss_value: -1.0
  dirichlet_alpha: 0.3
  dirichlet_fraction: 0.25
  seed: 0
selfplay:
  name: mcts
  mode: training
  direction: from_goal
  connector: reeds_shepp
  c_puct: 1.25
  value_weight: 1.0
  cost_scale: 60.0
  fpu: parent
  time_limit_s: 60.0
  max_expansions: 400
  num_paths: 8
  target_cost: null
  max_connect_words: 3
  max_connect_length_m: 40.0
  connect_children: 0
  leaf_batch: 8
  virtual_loss_value: -1.0
  dirichlet_alpha: 0.3
  dirichlet_fraction: 0.25
  seed: 0
demonstrator:
  name: hybrid_astar_tuned
  discretisation:
    xy_m: 0.5
    yaw_rad: 0.0873
    tight_factor: 20
  time_limit_s: 5.0
  max_expansions: 1000000
  direction: from_goal
  connector: reeds_shepp
  heuristic_grid_m: 0.2
  heuristic_inflation_m: null
  heuristic_weight: 2.0
  analytic_every: 5
  analytic_near_goal_m: 5.0
  max_analytic_words: 6
  stop_at_first_connection: true
  key_by_gear: true
  sample_spacing_m: 0.1
  heuristic_batch: 32
forward_demonstrator:
  name: hybrid_astar_tuned
  discretisation:
    xy_m: 0.5
    yaw_rad: 0.0873
    tight_factor: 20
  time_limit_s: 2.0
  max_expansions: 1000000
  direction: from_goal
  connector: reeds_shepp
  heuristic_grid_m: 0.2
  heuristic_inflation_m: null
  heuristic_weight: 1.0
  analytic_every: 5
  analytic_near_goal_m: 5.0
  max_analytic_words: 6
  stop_at_first_connection: true
  key_by_gear: true
  sample_spacing_m: 0.1
  heuristic_batch: 32
net:
  channels: 16
  stem_stride: 4
  blocks: 2
  downsample: 1
  pool_size: 4
  hidden: 64
train:
  max_learner_steps: 1000000
  time_budget_s: 2400.0
  num_workers: 2
  episodes_per_task: 4
  inflight_per_worker: 1
  layouts:
  - aisle
  - lot
  kinds:
  - parallel
  - perpendicular
  - diagonal
  levels:
  - normal
  - complex
  - extreme
  curriculum:
    enabled: true
    inputs:
    - eval
    - selfplay
    eval_failure: quality
    floor: 0.05
    power: 1.0
    every_steps: 100
    window_episodes: 64
  selfplay_max_expansions:
    aisle: null
    lot: null
  train_ratio: 4.0
  min_replay_rows: 256
  window_rows: 20000
  steps_per_update: 10
  checkpoint_every_steps: 500
  seed: 0
  worker_torch_threads: 1
  learner_torch_threads: 1
  learner_device: auto
  eval:
    every_steps: 1000
    num_scenarios: 72
    layouts:
    - aisle
    - lot
    kinds:
    - parallel
    - perpendicular
    - diagonal
    levels:
    - normal
    - complex
    - extreme
    split: test
    start_index: 0
    baselines:
    - hybrid_astar_tuned
    epsilon: 0.05
    time_limit_s: 5.0
    worker_share: 0.5
    best_group: hard
    plots: 3
cluster:
  address: null
  num_cpus: null
  temp_dir: null
tracking:
  uri: null
  experiment: parkzero
features:
  grid_size: 32
  resolution_m: 1.0
  static_resolution_m: 0.25
  dilate_cells: 1
  supersample: 1
  target_scale_m: 20.0
  cache_size: 512
  route: true
  route_resolution_m: 1.0
  route_scale_m: 16.0
  route_cache_size: 2048
samples:
  temperature: 1.0
  max_per_class: 64
  heading_scale_m: 2.0
  mask_trimmed: true
  demonstrations: true
  demonstrate_cheaper_by: 0.05
  forward_demonstration_above: 0.5
learner:
  lr: 0.001
  weight_decay: 0.0001
  batch_size: 64
  steps_per_round: 100
  value_loss_weight: 1.0
  policy_temperature: null
  grad_clip_norm: 5.0
  keep_checkpoints: 3
