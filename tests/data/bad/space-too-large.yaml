# Bad input: a space so large that grid arithmetic is not exact in float64 (issue 10.9;
# it used to end in an OverflowError traceback in the grid's cell ids).
# expect-field: space.length
# expect-rule: must be at most 1e+09
# expect-rule: not exact
format: 1
name: space-too-large
vehicle: {v_min: 0, v_max: 100, a_min: -3.2174, a_max: 3.2174, yaw_rate_max: 40, climb_rate_max: 20, max_path_angle: 50, max_heading_change: 30}
start: {x: 0, y: 0, h: 250, v: 60}
goal: {x: 10000, y: 0, h: 250}
space: {length: 1e300, width: 1e300, height: 1e300}
grid: {nx: 30, ny: 30, nh: 30, nt: 200, horizon: 200, depth: 3}
cost: {kd: 0.5, kt: 0.5}
