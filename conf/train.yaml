# parkzero-train                      (defaults: local Ray, MLflow in runs/mlflow.db, replay in run_dir)
# parkzero-train train=smoke          (< 3 min on 2 cores)
# parkzero-train resume=RUN_DIR       (continue the same MLflow run, learner step and replay store)
# parkzero-train cluster.address=auto tracking.uri=http://127.0.0.1:5000
# Every setting and its default: the dataclasses of each block (TrainOptions and SharedSettings
# in composition/, TrainConfig in distributed/settings.py, ...); --cfg job prints them.
defaults:
  - train_schema
  - planner@hybrid_astar: hybrid_astar   # the evaluation's baselines (train.eval.baselines)
  - planner@hybrid_astar_tuned: hybrid_astar_tuned
  - planner@mcts: mcts                   # MCTS in planning mode, for the evaluation
  # (the evaluation's planners plan with its one time limit, train.eval.time_limit_s)
  - planner@selfplay: mcts               # MCTS in training mode, for self-play
  - planner@demonstrator: hybrid_astar_tuned  # completes self-play searches that find no path
  - planner@forward_demonstrator: hybrid_astar_tuned  # where the best path backs down an aisle
  - _self_
  - net: default
  - train: default
  - cluster: local
  - tracking: local
  - _quiet
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled

# A demonstration is a teacher, not a timing: a budget long enough for hard car parks.
demonstrator: {time_limit_s: 5.0}
# Unweighted, the tuned Hybrid A* drives past the slot instead of backing down the aisle (lot
# approaches >= 35 m: a median 8 m reversed against 39 m), at ~20x the planning time: a shorter
# budget, since it is asked only where the best path so far backs down.
forward_demonstrator: {heuristic_weight: 1.0, time_limit_s: 2.0}

selfplay:
  mode: training        # root noise on, runs to the paper's termination, keeps the tree
  max_expansions: 400   # a node budget per episode, so an episode's cost is bounded
  num_paths: 8          # K: go on past the first path, so a tree holds good and bad nodes
  time_limit_s: 60.0    # only a guard: in lockstep every search's clock includes the others' work
  connect_children: 0   # self-play tests only the selected leaf, as the shipped model was trained
  cost_to_go_weight: 1.0  # eq. (5)'s route weight as the shipped model was trained (plans use 2)

