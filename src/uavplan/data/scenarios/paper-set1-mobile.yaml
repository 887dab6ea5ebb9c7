# Environment set 1 of Huang et al. (Complexity, 2018), "mobile threats only": the two mobile
# threats of paper-set1-mixed.yaml without its static threats. The paper does not publish its
# maps; this one is built to the paper's description.
schema_version: 1
name: paper-set1-mobile
description: >-
  Set 1 (mobile only): the two mobile threats of set 1, no static threats; built to the
  description of Huang et al. 2018, whose own maps are unpublished.
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [2.0, 2.0]
goal: [14.0, 12.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats: []
mobile_threats:
  - {center: [12.0, 3.2], velocity: [-0.45, 0.30], radius: 3.0, weight: 1.0}
  - {center: [6.5, 15.5], velocity: [0.30, -0.40], radius: 2.5, weight: 1.0}
