name: hybrid_astar
time_limit_s: 10.0
max_expansions: 1000000
direction: from_goal   # plan from the parking spot out, as the paper deploys it
connector: reeds_shepp
