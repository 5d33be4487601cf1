# The default `make train`: TrainConfig's defaults (distributed/settings.py): self-play on both
# layouts and all levels with the curriculum, evaluated on 72 test-split scenarios of both
# layouts and all levels (the benchmark reports the val split); bounded by its time_budget_s,
# then a final evaluation and a summary.
