name: mcts
mode: planning
direction: from_goal   # plan from the parking spot out, as the paper deploys it
connector: reeds_shepp
c_puct: 1.25
value_weight: 1.0
cost_scale: 60.0
fpu: parent
time_limit_s: 10.0
max_expansions: 50000
num_paths: 1
target_cost: null
max_connect_words: 3
max_connect_length_m: 40.0
# Also test the connection of the 3 most probable children of each evaluated leaf: the same
# selections, paths found sooner (test split: ratio of medians 0.38 -> 0.28). 0 = the paper's rule.
connect_children: 3
dirichlet_alpha: 0.3
dirichlet_fraction: 0.25
seed: 0
