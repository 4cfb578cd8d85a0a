# cost: the goal lies in the start's grid cell without a goal speed: the start alone is the path (cost 0), which the reference search did not count as a goal
# fuzz: {"kind": "cost", "seed": 3, "index": 74, "options": {"refine": false, "weight": null, "time_limit": 10.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-3-74
units: m
vehicle: {v_min: 0, v_max: 39.1, a_min: -1.6, a_max: 1.45, yaw_rate_max: 28.0, climb_rate_max: 5.46, max_path_angle: 28.0,
  max_heading_change: 60}
start: {x: 0.0, y: 0.0, h: 161.0, v: 7.44}
goal: {x: 26.8, y: 15.3, h: 161.0}
space: {length: 936.0, width: 357.0, height: 241.0}
grid: {nx: 1, ny: 1, nh: 1, nt: 1, horizon: 11.0, depth: 1}
cost: {kd: 0.5, kt: 0.5}
search: {weight: 1}
obstacles: []
