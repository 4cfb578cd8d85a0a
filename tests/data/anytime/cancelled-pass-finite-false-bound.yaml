# Cancelled at the second poll after the first result (W = 100, cost 2015.102), the W = 3
# pass stops mid-expansion: lower bound 2299.87 from the rest of its open list, bound 1;
# the waiting successors hold g + h 2012.33, the optimum keeping every arrival is 2012.934
# (fuzz example 269 of run 20261224, made small, shrunk to its one obstacle)
format: 1
name: cancelled-pass-finite-false-bound
units: ft
vehicle: {v_min: 33.63, v_max: 105.1, a_min: -5.5339, a_max: 2.6704, yaw_rate_max: 53.0, climb_rate_max: 19.9,
  max_path_angle: 42.0, max_heading_change: 30}
start: {x: 1541.1, y: 1511.2, h: 148.5, v: 84.4}
goal: {x: 3518.1, y: 1511.2, h: 0.0}
space: {length: 1977.01, width: 2034.0, height: 594.0}
grid: {nx: 4, ny: 5, nh: 4, nt: 16, horizon: 34.7, depth: 1}
cost: {kd: 1.0, kt: 0.5}
search: {weight: 10}
obstacles:
- name: cuboid0
  type: cuboid
  center: [2468.31 + 61.48 * sin(0.186 * t), 2288.19, 277.99 + 2.62 * t]
  size: [584.47 * (1 + 0.32 * sin(0.088 * t)), 284.13 + 9.4709 * t, 412.8]
  active: [26.21, 26.26]
