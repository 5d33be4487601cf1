# Settings both planners share, so their timings compare like with like.
actions: {num_steer: 7, step_m: 0.5, min_step_m: 0.1}   # 1 m cannot leave a parallel slot with ~1 m slack; colliding steps are cut back to >= 0.1 m
discretisation: {xy_m: 0.1, yaw_rad: 0.01}
cost:
  forward_per_m: 1.0
  reverse_per_m: 1.5
  gear_change: 4.0
  steer_change_per_rad: 1.0
  safety_per_m: 4.0
  safety_threshold_m: 0.3
collision: {grid_resolution_m: 0.1, num_circles: 5, safety_margin_m: 0.0}
generator: {size_per_cell: 1000, seed: 0}
