# cost: cost 74.9547539 below the reference optimum 75.4315789
# fuzz: {"kind": "cost", "seed": 41, "index": 155, "options": {"refine": false, "weight": null, "time_limit": 10.0, "max_expansions": null, "cli": false, "cli_args": []}}
format: 1
name: fuzz-41-155
units: m
vehicle: {v_min: 0.0, v_max: 20.7, a_min: -1.5102, a_max: 1.775, yaw_rate_max: 18.0, climb_rate_max: 3.29,
  max_path_angle: 53.0, max_heading_change: 30}
start: {x: 0.0, y: 0.0, h: 131.369, v: 9.3}
goal: {x: 1198.47, y: 0.0, h: 131.37}
space: {length: 1198.48, width: 364.85, height: 394.11}
grid: {nx: 7, ny: 5, nh: 1, nt: 38, horizon: 358.3, depth: 3}
cost: {kd: 0.0, kt: 1.0}
search: {weight: 2}
obstacles:
- name: mesh1
  type: mesh
  file: ../../../src/traj4d/scenarios/meshes/stepped.stl
  scale: 0.407
  phi: 0.0
  theta: 14.0
  psi: 0.0
  track:
  - [0.0, 953.98, 74.43, 119.41]
  - [29.0, 748.16, -84.49, 142.26]
  - [119.0, 753.76, 123.17, 123.09]
  margin: 8.64
- name: cuboid2
  type: cuboid
  center: [568.08, 66.4, 93.4]
  size: [155.88, 358.38, 69.03]
  phi: 0.0
  theta: 0.0
  psi: 0.0
safety: {margin: 18.45}
