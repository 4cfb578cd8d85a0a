# Bad input: a start heading outside [0, 360) degrees (clockwise from north); -90 is
# refused, not read as 270, so that a heading in another convention is caught.
# expect-field: start.heading
# expect-rule: must be >= 0 (got -90)
format: 1
name: start-heading-out-of-range
vehicle: {v_min: 0, v_max: 100, a_min: -3.2174, a_max: 3.2174, yaw_rate_max: 40, climb_rate_max: 20, max_path_angle: 50, max_heading_change: 30}
start: {x: 0, y: 0, h: 250, v: 60, heading: -90, t: 10}
goal: {x: 10000, y: 0, h: 250}
space: {length: 10000, width: 2500, height: 2500}
grid: {nx: 30, ny: 30, nh: 30, nt: 200, horizon: 200, depth: 3}
cost: {kd: 0.5, kt: 0.5}
