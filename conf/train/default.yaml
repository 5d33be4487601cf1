# The default `make train`: TrainConfig's defaults (distributed/settings.py), bounded by its
# 30-minute time_budget_s, then a summary.
max_learner_steps: 6000      # more steps than fit the time budget on 2 cores: the budget ends it
checkpoint_every_steps: 250  # a crash loses at most this many steps; each checkpoint stalls training
eval:
  every_steps: 500           # each evaluation takes the workers from self-play for a while
