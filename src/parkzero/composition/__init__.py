"""The setup layer under the CLIs: a plain config mapping in, typed and validated objects out.

No Hydra here (cli/ composes conf/ and converts it with `OmegaConf.to_container`); bench/,
distributed/, cli/ and scripts/ all compose through this package:

- `build`: a mapping against a config dataclass, errors naming the setting's path;
- `planners`: the shared settings, each planner's config, a ready planner;
- `evaluator`: the MCTS evaluator of a `checkpoint` setting;
- `scenarios`: one scenario to plan, and the round-robin scenario sets;
- `protocol`: the one evaluation protocol (Hybrid A*, then MCTS to its quality) and its rows;
- `jobs`: each tool's own settings and the job built from its whole config.
"""
