# Bad input: an obstacle's time window that closes before it opens.
# expect-field: obstacles[1].active
# expect-rule: t_on must be < t_off (got [90, 30])
format: 1
name: window-reversed
vehicle: {v_min: 0, v_max: 100, a_min: -3.2174, a_max: 3.2174, yaw_rate_max: 40, climb_rate_max: 20, max_path_angle: 50, max_heading_change: 30}
start: {x: 0, y: 0, h: 250, v: 60}
goal: {x: 10000, y: 0, h: 250}
space: {length: 10000, width: 2500, height: 2500}
grid: {nx: 30, ny: 30, nh: 30, nt: 200, horizon: 200, depth: 3}
cost: {kd: 0.5, kt: 0.5}
obstacles:
  - {name: E1, type: ellipsoid, center: [2000, 0, 0], semi_axes: [200, 1000, 200]}
  - {name: Closure, type: cuboid, center: [6000, 0, 500], size: [200, 2500, 2500], active: [90, 30]}
