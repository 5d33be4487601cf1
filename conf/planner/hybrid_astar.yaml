name: hybrid_astar
time_limit_s: 10.0
max_expansions: 1000000
direction: forward
connector: reeds_shepp
