# No Hydra output directories or log files: every tool writes only where it is told (out=,
# run_dir=).
hydra:
  run: {dir: .}
  output_subdir: null
