# The truth of examples/fleet/crossing.yaml for `uavplan simulate`: the same field and fleet,
# but the mobile threat heads north-west, across the vehicles' routes, instead of drifting
# west along the bottom. Each vehicle senses it within 5 m and replans around it and around
# the others' plans (docs/model.md, "Fleets").
schema_version: 1
name: fleet-crossing-truth
map: {xmin: 0, xmax: 20, ymin: 0, ymax: 20}
grid: {resolution: 0.5, frame: map}
geo_origin: {lat: 47.397, lon: 8.545, alt: 488.0}
uav: {speed: 1.0, radius: 0.0}
fleet:
  separation: 1.0
  uavs:
    - {name: a, start: [1, 10], goal: [19, 10]}
    - {name: b, start: [10, 1], goal: [10, 19]}
    - {name: c, start: [19, 11], goal: [1, 11]}
    - {name: d, start: [11, 19], goal: [11, 1], start_time: 1.0}
static_threats:
  - {center: [5, 5], radius: 1.5}
mobile_threats:
  - {center: [15, 3], velocity: [-0.1, 0.45], radius: 2.0, core_radius: 0.5}
