# The longer recipe the shipped model comes from: `parkzero-train train=long`. The same run as
# the default (both layouts, all levels, the curriculum, 72 test-split scenarios) for longer:
# the wall clock ends it (time_budget_s), then the final evaluation (a few minutes on 2 cores),
# so the whole run finishes within 2 hours on 2 cores.
max_learner_steps: 1000000   # never reached: the budget ends the run
time_budget_s: 6000          # 100 min of training; references, the evaluations' ends and the export fit in the rest
checkpoint_every_steps: 500
eval:
  every_steps: 1000
