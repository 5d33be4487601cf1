# parkzero-plan scenario=FILE planner=hybrid_astar out=DIR
#   or scenario.kind=perpendicular scenario.level=normal scenario.index=3 split=val
defaults:
  - common
  - planner: hybrid_astar
  - _quiet
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_
scenario: {file: null, kind: perpendicular, level: normal, index: 0}
split: val
out: null
checkpoint: default   # mcts only: default = the shipped model, none = uniform evaluator, or a path
figure: true
