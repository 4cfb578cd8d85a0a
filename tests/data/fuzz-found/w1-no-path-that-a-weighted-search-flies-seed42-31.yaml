# cost: ok at cost 2067.25 but the reference search finds no path
# fuzz: {"kind": "cost", "seed": 42, "index": 31, "options": {"refine": false, "weight": null, "time_limit": 5.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-42-31
units: ft
vehicle: {v_min: 0.0, v_max: 93.3, a_min: -1.8983, a_max: 4.6652, yaw_rate_max: 21.0, climb_rate_max: 12.8,
  max_path_angle: 32.0, max_heading_change: 45}
start: {x: 1426.6, y: -1121.9, h: 525.6, v: 54.8}
goal: {x: -456.68, y: -4482.13, h: 525.6}
space: {length: 3852.01, width: 1361.0, height: 657.0}
grid: {nx: 3, ny: 1, nh: 1, nt: 31, horizon: 144.8, depth: 1}
cost: {kd: 0.5, kt: 0.3}
search:
  dynamic_weight: {far: 100, near: 1, radius: 1540.8}
obstacles:
- name: cylinder0
  type: cylinder
  base: [128.41, -3207.14, 364.64]
  radius_bottom: 309.96
  radius_top: 216.97
  height: 264.76
  theta: 0.0
