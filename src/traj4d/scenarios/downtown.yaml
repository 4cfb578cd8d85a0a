# Built-in scenario: a small downtown of closed building meshes (scripts/make_meshes.py)
# plus a water tower (cylinder) and a tethered balloon (ellipsoid). Small grid, so a
# planner solves it in seconds. Start and goal are clear of every obstacle. The flight
# keeps 30 ft (about 10 m: a small UAS's navigation error plus a gust's drift) from each.
format: 1
name: downtown
units: ft
vehicle:
  v_min: 0
  v_max: 100
  a_min: -3.2174
  a_max: 3.2174
  yaw_rate_max: 40
  climb_rate_max: 20
  max_path_angle: 50
  max_heading_change: 30
start: {x: 0, y: 0, h: 200, v: 60}
goal: {x: 4000, y: 0, h: 200}
space: {length: 4000, width: 2000, height: 1000}
grid: {nx: 20, ny: 20, nh: 10, nt: 120, horizon: 120, depth: 3}
cost: {kd: 0.5, kt: 0.5}
search: {weight: 10}
safety: {margin: 30}
obstacles:
  - {name: tower, type: mesh, file: meshes/tower.stl, position: [1000, 0, 0]}
  - {name: octagon-tower, type: mesh, file: meshes/octagon_tower.stl, position: [1600, -350, 0]}
  - {name: l-block, type: mesh, file: meshes/l_block.stl, position: [2300, 350, 0], psi: 30}
  - {name: stepped, type: mesh, file: meshes/stepped.stl, position: [3000, -100, 0]}
  - {name: water-tower, type: cylinder, base: [2000, -700, 0], radius_bottom: 120,
     radius_top: 120, height: 450}
  - {name: balloon, type: ellipsoid, center: [3400, 500, 400], semi_axes: [150, 150, 200]}
