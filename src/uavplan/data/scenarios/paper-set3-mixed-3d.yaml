# paper-set3-mixed lifted to three dimensions: the same map, start, goal and threats, with an
# altitude band of 1-5 m. Each static threat is a cylinder from the ground (z 0) up to
# its top: most are towers taller than the band (columns for the UAV), threat 6
# is 2 m tall, low enough to fly over from the 2.5 m level up, and threat 2 is 3.5 m tall
# (cleared from 4 m). The mobile threats have no z: vertical columns, their 2-D meaning.
# Climbs and descents are limited to 50 degrees, so the lattice (h about 0.5 m, dz 0.5 m)
# climbs along axis and diagonal moves but not straight up; each metre climbed costs
# half a metre of extra fuel.
schema_version: 1
name: paper-set3-mixed-3d
description: >-
  3-D lift of set 3 (mixed): the project's own design for the paper's third environment
  (unpublished): eight static threats, one straight-moving and one turning mobile threat.
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [2.0, 16.0]
goal: [15.0, 10.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
altitude: {min: 1.0, max: 5.0, resolution: 0.5, max_climb_angle: 50.0,
           max_descent_angle: 50.0, climb_weight: 0.5}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats:
  - {center: [4.8, 14.4], radius: 1.0, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [7.6, 13.6], radius: 1.3, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [10.4, 11.6], radius: 1.1, influence: 1.0, z_min: 0.0, z_max: 3.5}
  - {center: [6.0, 17.6], radius: 1.0, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [9.2, 16.4], radius: 1.2, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [12.8, 13.8], radius: 1.0, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [8.0, 9.6], radius: 1.2, influence: 1.0, z_min: 0.0, z_max: 2.0}
  - {center: [13.4, 8.2], radius: 0.9, influence: 1.0, z_min: 0.0, z_max: 8.0}
mobile_threats:
  - {center: [9.0, 7.2], velocity: [-0.10, 0.45], radius: 2.5, weight: 1.0}
  - {trajectory: [[0.0, 15.5, 15.5], [6.0, 13.5, 12.5], [14.0, 10.0, 13.0]], radius: 2.5, weight: 1.0}
