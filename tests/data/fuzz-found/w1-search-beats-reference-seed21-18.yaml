# cost: cost 49.858124 below the reference optimum 50.783258
# fuzz: {"kind": "cost", "seed": 21, "index": 18, "options": {"refine": false, "weight": null, "time_limit": 2.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-21-18
units: ft
vehicle: {v_min: 0.0, v_max: 118.2, a_min: -2.8635, a_max: 3.8609, yaw_rate_max: 37.0, climb_rate_max: 18.2,
  max_path_angle: 53.0, max_heading_change: 30}
start: {x: 0.0, y: 0.0, h: 794.167, v: 48.2}
goal: {x: -902.82, y: -1896.03, h: 794.17, v: 0.0}
space: {length: 2100.02, width: 832.0, height: 953.0}
grid: {nx: 4, ny: 1, nh: 1, nt: 38, horizon: 88.9, depth: 2}
cost: {kd: 0.0, kt: 1.0}
search: {weight: 1}
obstacles: []
