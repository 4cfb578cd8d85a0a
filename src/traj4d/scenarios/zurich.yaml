# Built-in scenario: a 4 km flight east across Zurich (metres, a real origin and clock).
# Its obstacles come from two files beside this one:
#   zurich-zones.geojson  GeoJSON zones: "hospital", a U-shaped no-fly zone (x 800..1400,
#                         y -450..450, its notch x 800..1150, y -200..200 open toward the
#                         start) up to 300 m; "crane-lift", a strip across the whole space
#                         (x 2000..2200) closed until 09:02:30 (t = 150 s), so the vehicle
#                         must reach it after that (it slows down on the way).
#   zurich-intent.json    another operator's ASTM F3548 operational intent: a corridor
#                         from the north (x 2900..3100, y 0..1200) 09:02:00-09:03:40, then a
#                         200 m circle around (3000, 0) 09:03:20-09:05:20, both from 20 m
#                         below the origin to 300 m above it.
# Every obstacle keeps safety.margin (20 m). Plans (search and refinement) in seconds.
format: 1
name: zurich
units: m
origin: {lat: 47.3977, lon: 8.5456, alt: 488.0}
start_time: "2026-12-15T09:00:00Z"
vehicle:
  v_min: 0
  v_max: 20
  a_min: -2
  a_max: 2
  yaw_rate_max: 30
  climb_rate_max: 4
  max_path_angle: 20
  max_heading_change: 45
start: {x: 0, y: 0, h: 60, v: 15}
goal: {x: 4000, y: 0, h: 60}
space: {length: 4000, width: 2000, height: 150}
grid: {nx: 20, ny: 10, nh: 3, nt: 150, horizon: 600, depth: 2}
cost: {kd: 1, kt: 1}
safety: {margin: 20}
obstacles:
  - {type: zones, file: zurich-zones.geojson}
  - {type: operational_intent, file: zurich-intent.json}
