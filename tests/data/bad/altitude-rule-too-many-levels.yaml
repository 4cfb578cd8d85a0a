# Bad input: nh is small, but the altitude rule (dH' = h0 / R(h0 / dH), PAPER-NOTES 2) lays
# 60,001 levels for a start 0.05 ft up: the memory guard counts those (issue 10.12).
# expect-field: grid
# expect-rule: altitude rule
# expect-rule: 60,001 levels
# expect-rule: above the limit 20,000,000
format: 1
name: altitude-rule-too-many-levels
vehicle: {v_min: 0, v_max: 100, a_min: -3.2174, a_max: 3.2174, yaw_rate_max: 40, climb_rate_max: 20, max_path_angle: 50, max_heading_change: 30}
start: {x: 0, y: 0, h: 0.05, v: 60}
goal: {x: 10000, y: 0, h: 0.05}
space: {length: 10000, width: 2500, height: 3000}
grid: {nx: 30, ny: 30, nh: 10, nt: 200, horizon: 200, depth: 3}
cost: {kd: 0.5, kt: 0.5}
