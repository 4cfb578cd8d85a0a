# cost: W = 2 finds a path (cost 1486.06) cheaper than the W = 1 search and the exhaustive reference (1488.84): one arrival per (grid point, time index) is not an exact state, so the 'optimum' is not optimal
# fuzz: {"kind": "cost", "seed": 1, "index": 120, "options": {"refine": false, "weight": null, "time_limit": 5.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-1-120
units: ft
vehicle: {v_min: 0.0, v_max: 103.6, a_min: -4.2791, a_max: 2.7026, yaw_rate_max: 48.0, climb_rate_max: 11.2,
  max_path_angle: 41.0, max_heading_change: 60}
start: {x: 0.0, y: 0.0, h: 518.5, v: 32.8}
goal: {x: -284.91, y: -1036.4, h: 1037.0}
space: {length: 1516.0, width: 1552.0, height: 1037.0}
grid: {nx: 4, ny: 5, nh: 6, nt: 20, horizon: 111.1, depth: 1}
cost: {kd: 1.0, kt: 0.5}
search: {weight: 2}
obstacles: []
