# Environment set 3 of Huang et al. (Complexity, 2018), "mobile threats only": the two mobile
# threats of paper-set3-mixed.yaml (the project's own design; the paper describes only sets 1
# and 2) without its static threats.
schema_version: 1
name: paper-set3-mobile
description: >-
  Set 3 (mobile only): the two mobile threats of set 3, no static threats; the project's own
  design for the paper's unpublished third environment.
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [2.0, 16.0]
goal: [15.0, 10.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats: []
mobile_threats:
  - {center: [9.0, 7.2], velocity: [-0.10, 0.45], radius: 2.5, weight: 1.0}
  - {trajectory: [[0.0, 15.5, 15.5], [6.0, 13.5, 12.5], [14.0, 10.0, 13.0]], radius: 2.5, weight: 1.0}
