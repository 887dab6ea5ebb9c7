# Environment set 2 of Huang et al. (Complexity, 2018), "mobile threats only": the two mobile
# threats of paper-set2-mixed.yaml without its static threats. The paper does not publish its
# maps; this one is built to the paper's description.
schema_version: 1
name: paper-set2-mobile
description: >-
  Set 2 (mobile only): the two mobile threats of set 2, no static threats; built to the
  description of Huang et al. 2018, whose own maps are unpublished.
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [3.0, 3.0]
goal: [14.0, 9.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats: []
mobile_threats:
  - {center: [9.4, 0.2], velocity: [-0.10, 0.50], radius: 2.5, weight: 1.0}
  - {center: [14.6, 13.8], velocity: [-0.25, -0.45], radius: 2.5, weight: 1.0}
