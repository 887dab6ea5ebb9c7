# Environment set 1 of Huang et al. (Complexity, 2018), "mobile and static threats":
# nine static and two mobile threats. The paper does not publish its maps; this one is built
# to the paper's description (20 m x 20 m; Table 1's path costs suggest that scale), with the
# two mobile threats crossing the start-destination corridor at about the time the UAV passes.
schema_version: 1
name: paper-set1-mixed
description: >-
  Set 1 (mixed): nine static threats and two mobile threats, built to the description of
  Huang et al. 2018; the paper's own maps are unpublished.
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [2.0, 2.0]
goal: [14.0, 12.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats:
  - {center: [5.0, 4.6], radius: 1.2, influence: 1.0}
  - {center: [8.2, 7.0], radius: 1.4, influence: 1.0}
  - {center: [11.2, 9.4], radius: 1.1, influence: 1.0}
  - {center: [4.2, 8.5], radius: 1.3, influence: 1.0}
  - {center: [9.0, 3.2], radius: 1.2, influence: 1.0}
  - {center: [13.0, 6.0], radius: 1.0, influence: 1.0}
  - {center: [7.0, 12.4], radius: 1.5, influence: 1.0}
  - {center: [15.8, 9.0], radius: 1.0, influence: 1.0}
  - {center: [11.5, 14.6], radius: 1.2, influence: 1.0}
mobile_threats:
  - {center: [12.0, 3.2], velocity: [-0.45, 0.30], radius: 3.0, weight: 1.0}
  - {center: [6.5, 15.5], velocity: [0.30, -0.40], radius: 2.5, weight: 1.0}
