# A valid scenario that writes its values in every form the loader accepts:
# numeric strings (YAML reads an unquoted 1e3 as text), integral floats for counts,
# expressions for speeds and obstacle parameters, a track, nulls for optional keys,
# every primitive kind but mesh, a prism with its closing vertex repeated. tests/test_schema.py holds the schema to it.
format: "1"
name: 42
units: m
vehicle:
  v_min: 0
  v_max: "30 + 10 * abs(2 * y / 800)"
  a_min: "-1"
  a_max: 1.0
  yaw_rate_max: 40
  climb_rate_max: " 6 "
  max_path_angle: 45
  max_heading_change: 180
start: {x: 0, y: 0, h: 60, v: 20}
goal: {x: 3e3, y: 0, h: 60, v: null}
space: {length: 3.0e+3, width: 8_00, height: 600}
grid: {nx: 30.0, ny: "21", nh: 10, nt: 150, horizon: 150, depth: 2}
cost: {kd: 1, kt: 0}
search: null
obstacles:
  - type: ellipsoid
    center: [800, "-200 + 2*t", 0]
    semi_axes: [60, 60, "60 + 0.1 * t"]
    psi: "pi / 4"
  - {type: cuboid, name: block, center: [1500, 250, 0], size: [100, 100, 300], psi: 30}
  - {type: cylinder, base: [2000, -250, 0], radius_bottom: 80, radius_top: 0, height: 200,
     phi: 0, theta: 10}
  - {type: pyramid, name: null, base: [2500, 250, 0], base_size: [120, 80], height: 150}
  - type: ellipsoid
    name: drone
    semi_axes: [20, 20, 20]
    track: [[0, 2800, -300, 100], [60, 2200, 300, 100], ["1.2e2", 1600, -300, 100]]
  - type: prism
    name: L-block
    polygon: [[1000, 200], ["1.3e3", 200], [1300, 300], [1100, 300], [1100, 380], [1000, 380],
              [1000, 200]]
    floor: -10
    ceiling: "250"
    margin: 5
