# parkzero-train                      (defaults: local Ray, MLflow in runs/mlflow.db, replay in run_dir)
# parkzero-train train=smoke          (< 3 min on 2 cores)
# parkzero-train resume=RUN_DIR       (continue the same MLflow run, learner step and replay store)
# parkzero-train cluster.address=auto tracking.uri=http://127.0.0.1:5000
defaults:
  - common
  - planner@hybrid_astar: hybrid_astar   # the reference planner of the evaluation
  - planner@mcts: mcts                   # MCTS in planning mode, for the evaluation
  - planner@selfplay: mcts               # MCTS in training mode, for self-play
  - _self_
  - net: small      # 38k parameters, ~1 ms per node on one CPU core: planning time is the metric
  - train: default
  - cluster: local
  - tracking: local
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled

run_dir: null          # default: runs/<date-time>
resume: null           # a run directory to continue
display: true

selfplay:
  mode: training
  direction: from_goal
  max_expansions: 400
  num_paths: 8
  time_limit_s: 60.0
  connect_children: 0  # self-play tests only the selected leaf, as the shipped model was trained

features: {grid_size: 32, resolution_m: 1.0}
samples: {temperature: 1.0, max_per_class: 64, heading_scale_m: 2.0, mask_trimmed: true}
learner: {lr: 0.001, weight_decay: 0.0001, batch_size: 64, value_loss_weight: 1.0, grad_clip_norm: 5.0,
          keep_checkpoints: 3}

hydra:
  run: {dir: .}
  output_subdir: null
