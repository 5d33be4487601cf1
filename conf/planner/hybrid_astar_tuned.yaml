# Hybrid A* tuned for speed and success: what a user would set to park in real car parks, beside
# the paper's admissible 0.1 m / 0.01 rad baseline (hybrid_astar.yaml). The same planner, motions
# and C_path; every other setting is HybridAStarConfig's (planning/hybrid_astar.py). Chosen by trials
# on a few lot scenes (README, "The tuned baseline").
defaults:
  - hybrid_astar_tuned_schema
  - _self_
# 0.5 m / 5 deg cells: one state per cell floods far less of a car park than 0.1 m / 0.01 rad;
# states of cut motions (tight slots) stay apart on a 20x finer grid (2.5 cm / 0.25 deg).
discretisation: {xy_m: 0.5, yaw_rad: 0.0873, tight_factor: 20}
heuristic_weight: 2.0  # weighted A*: deep corridors and long aisles first
