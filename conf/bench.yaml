# parkzero-bench planners=[hybrid_astar,mcts] split=val n=60 out=DIR
defaults:
  - common
  - planner@hybrid_astar: hybrid_astar
  - planner@mcts: mcts
  - _quiet
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_
planners: [hybrid_astar]
split: val
n: 60                 # scenarios per kind x level cell (split evenly when fewer)
kinds: [parallel, perpendicular, diagonal]
levels: [normal, complex]
start_index: 0
seed: 0
checkpoint: default
epsilon: 0.05         # MCTS meets Hybrid A*'s quality when its C_path <= (1 + epsilon) * HA*'s
discretisations: null # e.g. [[0.1,0.01],[0.3,0.05],[0.5,0.1]] for Fig. 5b; null = the common one
figures: 6            # plan figures drawn for the first few scenarios
workers: 1            # processes; 2 on a 2-core machine halves wall time, timings stay per-process
out: bench-out
