# The longer recipe the shipped model comes from: `parkzero-train train=long`. The same run as
# the default (both layouts, all levels, the curriculum, 72 test-split scenarios) without the
# default's cap on learner steps: the wall clock ends it (time_budget_s), then the final
# evaluation, so the whole run takes about 41 minutes on 2 cores (the shipped model's run, with
# the forward demonstrator and 2 cores shared with a core build: 10,856 learner steps from 6,212
# episodes; its best evaluation came at step 6,002).
max_learner_steps: 1000000   # never reached: the budget ends the run
time_budget_s: 2400          # 40 min of training; references, the evaluations' ends and the export fit in the rest
checkpoint_every_steps: 500
eval:
  every_steps: 1000
