# Environment set 3 of Huang et al. (Complexity, 2018), "mobile and static threats". The paper
# describes only sets 1 and 2; set 3 is this project's own design: eight static threats, one
# constant-velocity mobile threat and one that turns (a piecewise-linear trajectory), both
# crossing the start-destination corridor at about the time the UAV passes.
schema_version: 1
name: paper-set3-mixed
description: >-
  Set 3 (mixed): the project's own design for the paper's third environment (unpublished):
  eight static threats, one straight-moving and one turning mobile threat.
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [2.0, 16.0]
goal: [15.0, 10.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats:
  - {center: [4.8, 14.4], radius: 1.0, influence: 1.0}
  - {center: [7.6, 13.6], radius: 1.3, influence: 1.0}
  - {center: [10.4, 11.6], radius: 1.1, influence: 1.0}
  - {center: [6.0, 17.6], radius: 1.0, influence: 1.0}
  - {center: [9.2, 16.4], radius: 1.2, influence: 1.0}
  - {center: [12.8, 13.8], radius: 1.0, influence: 1.0}
  - {center: [8.0, 9.6], radius: 1.2, influence: 1.0}
  - {center: [13.4, 8.2], radius: 0.9, influence: 1.0}
mobile_threats:
  - {center: [9.0, 7.2], velocity: [-0.10, 0.45], radius: 2.5, weight: 1.0}
  - {trajectory: [[0.0, 15.5, 15.5], [6.0, 13.5, 12.5], [14.0, 10.0, 13.0]], radius: 2.5, weight: 1.0}
