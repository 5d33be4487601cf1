# Hybrid A*: every setting and its default is HybridAStarConfig's (planning/hybrid_astar.py);
# `parkzero-plan planner=hybrid_astar --cfg job` prints them. Here only what differs, and why.
defaults:
  - hybrid_astar_schema
  - _self_
direction: from_goal   # plan from the parking spot out, as the paper deploys it
