# internal: the goal lies in the start's grid cell and has a goal speed: no_path "internal error: the search's path failed verification (sample 0: speed 48.1 != goal speed 57.5)"
# fuzz: {"kind": "internal", "seed": 20261215, "index": 1, "options": {"refine": false, "weight": null, "time_limit": 5.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-20261215-1
units: ft
vehicle: {v_min: 0.0, v_max: 65.3, a_min: -2.3165, a_max: 5.2444, yaw_rate_max: 15.0, climb_rate_max: 18.7,
  max_path_angle: 22.0, max_heading_change: 60}
start: {x: 0.0, y: 0.0, h: 465.948, v: 48.1}
goal: {x: 60.75, y: 28.33, h: 465.95, v: 57.5}
space: {length: 1596.0, width: 1716.0, height: 774.0}
grid: {nx: 1, ny: 1, nh: 1, nt: 18, horizon: 14.2, depth: 1}
cost: {kd: 0.2, kt: 1.0}
search: {weight: 1}
obstacles: []
