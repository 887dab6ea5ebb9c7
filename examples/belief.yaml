# What the UAV believes at take-off: the mobile threat drifts north, away from the route.
# Fly it through truth.yaml with:
#   uavplan simulate examples/belief.yaml --truth examples/truth.yaml --planner aco-apf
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
  - {center: [10.0, 16.0], velocity: [0.0, 0.5], radius: 2.0, core_radius: 1.0}
