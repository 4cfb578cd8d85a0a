# overrun: with time limit 2 s the refinement runs 10-12 s on a loaded machine (allowed 4 s): IPOPT's max_cpu_time is CPU time (3 s), not wall time
# fuzz: {"kind": "overrun", "seed": 1, "index": 41, "options": {"refine": true, "weight": null, "time_limit": 2.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-1-41
units: ft
vehicle: {v_min: 0.0, v_max: 'min(127.2, 84.8 + abs(x - y) / 50)', a_min: -3.2496, a_max: 2.96, yaw_rate_max: 35.0,
  climb_rate_max: 12.7, max_path_angle: 43.0, max_heading_change: 45}
start: {x: 0.0, y: 0.0, h: 686.875, v: 84.8}
goal: {x: -34.49, y: 3009.8, h: 824.25}
space: {length: 3010.01, width: 1602.0, height: 1099.0}
grid: {nx: 5, ny: 7, nh: 8, nt: 38, horizon: 55.0, depth: 1}
cost: {kd: 0.5, kt: 0.3}
search: {weight: 10}
obstacles:
- name: pyramid0
  type: pyramid
  base: [-406.49, 2198.81, 350.58]
  base_size: [701.23, 117.59 * (1 + 0.59 * sin(0.071 * t))]
  height: 200.17
  phi: 4.0 + -3.6 * t
  theta: 0.0
  psi: 0.0
- name: cuboid1
  type: cuboid
  center: [-64.37, 1143.14, 0.0]
  size: [875.91, 368.93, 299.5]
  phi: 0.0
  theta: 0.0
  psi: -32.0
- name: pyramid2
  type: pyramid
  base: [-372.33, 1314.2, 362.67]
  base_size: [688.09, 167.26 + 5.5752 * t]
  height: 842.5
  phi: 0.0
  theta: 0.0
  psi: 86.0
