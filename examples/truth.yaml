# The same world as it really moves (belief.yaml is what the UAV knows at take-off): the
# mobile threat turns south at t = 2 s and crosses the route at x = 10 at t = 8 s, when a UAV
# flying straight at 1 m/s is there. Everything but the mobile threats' motion must equal the
# belief's.
schema_version: 1
name: turning-threat
description: a threat believed to drift north that really turns south across the route
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [2.0, 10.0]
goal: [18.0, 10.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats:
  - {center: [6.0, 6.0], radius: 1.5, influence: 1.0}
  - {center: [14.0, 14.5], radius: 1.5, influence: 1.0}
mobile_threats:
  - trajectory: [[0.0, 10.0, 16.0], [2.0, 10.0, 17.0], [8.0, 10.0, 10.0], [14.0, 10.0, 3.0]]
    radius: 2.0
    core_radius: 1.0
