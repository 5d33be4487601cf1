# No Hydra output directories or log files for the one-shot tools: they write only to out=.
hydra:
  run: {dir: .}
  output_subdir: null
