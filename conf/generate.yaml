# parkzero-generate split=val kind=perpendicular level=normal n=10 seed=0 out=DIR
# Every setting and its default: GenerateOptions and SharedSettings (composition/); --cfg job
# prints them.
defaults:
  - generate_schema
  - _quiet
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_
