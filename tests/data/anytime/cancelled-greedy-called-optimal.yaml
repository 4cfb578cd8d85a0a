# Cancelled on the first result (W = 100, cost 38.7), the W = 3 pass stops after expanding
# the start, its successors waiting for the moving test: lower bound inf, bound 1; the
# optimum keeping every arrival is 33.8625 (fuzz example 206 of run 20261224, made small)
format: 1
name: cancelled-greedy-called-optimal
units: ft
vehicle: {v_min: 42.79, v_max: 112.6, a_min: -1.8339, a_max: 2.5417, yaw_rate_max: 25.0, climb_rate_max: 19.6,
  max_path_angle: 60.0, max_heading_change: 90}
start: {x: 0.0, y: 0.0, h: 554.667, v: 61.0}
goal: {x: 2333.85, y: -109.11, h: 0.0}
space: {length: 3391.0, width: 1849.0, height: 832.0}
grid: {nx: 5, ny: 4, nh: 3, nt: 16, horizon: 77.4, depth: 2}
cost: {kd: 0.0, kt: 1.0}
search: {weight: 1}
obstacles:
- name: crossing
  type: cuboid
  center: [1166.925 + 2.231225523339261 * (t - 38.7), -54.555 + 47.725650147973 * (t - 38.7), 554.667]
  size: [847.75, 847.75, 416.0]
  active: [15.48, 54.18]
safety: {margin: 48.5}
