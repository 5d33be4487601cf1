# parkzero-bench planners=[hybrid_astar,mcts] split=val n=60 out=DIR
# Every setting and its default: BenchOptions and SharedSettings (composition/), each planner's
# config (planner/); --cfg job prints them.
defaults:
  - bench_schema
  - planner@hybrid_astar: hybrid_astar
  - planner@hybrid_astar_tuned: hybrid_astar_tuned
  - planner@mcts: mcts
  - _quiet
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_
