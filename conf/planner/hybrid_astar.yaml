# Hybrid A*, the paper's admissible baseline: every setting and its default is
# HybridAStarConfig's (planning/hybrid_astar.py); `parkzero-plan planner=hybrid_astar --cfg job`
# prints them.
defaults:
  - hybrid_astar_schema
  - _self_
