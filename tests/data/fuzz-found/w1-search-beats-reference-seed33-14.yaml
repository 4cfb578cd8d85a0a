# cost: cost 432.34134 below the reference optimum 439.833872
# fuzz: {"kind": "cost", "seed": 33, "index": 14, "options": {"refine": false, "weight": null, "time_limit": 5.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-33-14
units: ft
vehicle: {v_min: 0.0, v_max: 83.1984, a_min: -1.8017, a_max: 3.7, yaw_rate_max: 19.0, climb_rate_max: 13.5,
  max_path_angle: 37.0, max_heading_change: 60}
start: {x: 1478.0, y: -2194.2, h: 436.0, v: 52.0}
goal: {x: 696.19, y: -392.51, h: 436.0, v: 31.2}
space: {length: 1964.02, width: 1274.0, height: 1090.0}
grid: {nx: 6, ny: 1, nh: 1, nt: 30, horizon: 71.4, depth: 2}
cost: {kd: 0.2, kt: 1.0}
search: {weight: 1}
obstacles: []
safety: {margin: 1.21}
