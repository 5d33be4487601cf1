# parkzero-generate split=val kind=perpendicular level=normal n=10 seed=0 out=DIR
defaults:
  - common
  - _quiet
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_
split: val
kind: perpendicular   # parallel | perpendicular | diagonal | all
level: normal         # normal | complex | extreme | all
n: 10
start_index: 0
seed: 0
out: scenarios
overview: true
