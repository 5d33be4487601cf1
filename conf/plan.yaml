# parkzero-plan scenario=FILE planner=hybrid_astar out=DIR
#   or scenario.kind=perpendicular scenario.level=normal scenario.index=3 split=val
# Every setting and its default: PlanOptions and SharedSettings (composition/), the planner's
# config (planner/); --cfg job prints them.
defaults:
  - plan_schema
  - planner: hybrid_astar
  - _quiet
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_
