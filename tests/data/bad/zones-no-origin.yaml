# Bad input: zones without an origin: their latitudes and longitudes have no place.
# expect-field: origin
# expect-rule: is required by obstacles[1] (type zones)
format: 1
name: zones-no-origin
vehicle: {v_min: 0, v_max: 100, a_min: -3.2174, a_max: 3.2174, yaw_rate_max: 40, climb_rate_max: 20, max_path_angle: 50, max_heading_change: 30}
start: {x: 0, y: 0, h: 250, v: 60}
goal: {x: 10000, y: 0, h: 250}
space: {length: 10000, width: 2500, height: 2500}
grid: {nx: 30, ny: 30, nh: 30, nt: 200, horizon: 200, depth: 3}
cost: {kd: 0.5, kt: 0.5}
obstacles:
  - {name: E1, type: ellipsoid, center: [2000, 0, 0], semi_axes: [200, 1000, 200]}
  - {type: zones, file: zone.geojson}
