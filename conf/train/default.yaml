# The default `make train`: TrainConfig's defaults (distributed/settings.py): self-play on both
# layouts and all levels with the curriculum, evaluated on 72 val scenarios of both layouts and
# all levels; bounded by its time_budget_s, then a final evaluation and a summary.
max_learner_steps: 6000      # more steps than fit the time budget on 2 cores: the budget ends it
checkpoint_every_steps: 250  # a crash loses at most this many steps; each checkpoint stalls training
eval:
  every_steps: 500
