# paper-set2-mixed lifted to three dimensions: the same map, start, goal and threats, with an
# altitude band of 1-5 m. Each static threat is a cylinder from the ground (z 0) up to
# its top: most are towers taller than the band (columns for the UAV), threat 6
# is 2 m tall, low enough to fly over from the 2.5 m level up, and threat 0 is 3.5 m tall
# (cleared from 4 m). The mobile threats have no z: vertical columns, their 2-D meaning.
# Climbs and descents are limited to 50 degrees, so the lattice (h about 0.5 m, dz 0.5 m)
# climbs along axis and diagonal moves but not straight up; each metre climbed costs
# half a metre of extra fuel.
schema_version: 1
name: paper-set2-mixed-3d
description: >-
  3-D lift of set 2 (mixed): eleven static threats and two mobile threats, built to the
  description of Huang et al. 2018; the paper's own maps are unpublished.
map: {xmin: 0.0, xmax: 20.0, ymin: 0.0, ymax: 20.0}
start: [3.0, 3.0]
goal: [14.0, 9.0]
uav: {speed: 1.0, radius: 0.0}
grid: {resolution: 0.5, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
altitude: {min: 1.0, max: 5.0, resolution: 0.5, max_climb_angle: 50.0,
           max_descent_angle: 50.0, climb_weight: 0.5}
geo_origin: {lat: 31.2854, lon: 121.2110, alt: 0.0}
static_threats:
  - {center: [5.6, 4.2], radius: 1.0, influence: 1.0, z_min: 0.0, z_max: 3.5}
  - {center: [8.4, 6.2], radius: 1.2, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [11.4, 7.0], radius: 0.9, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [6.0, 7.8], radius: 1.0, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [9.6, 2.4], radius: 1.1, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [12.6, 4.0], radius: 0.9, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [10.2, 10.4], radius: 1.2, influence: 1.0, z_min: 0.0, z_max: 2.0}
  - {center: [3.0, 6.6], radius: 0.8, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [15.8, 6.2], radius: 0.9, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [13.6, 12.4], radius: 1.0, influence: 1.0, z_min: 0.0, z_max: 8.0}
  - {center: [6.8, 11.6], radius: 1.1, influence: 1.0, z_min: 0.0, z_max: 8.0}
mobile_threats:
  - {center: [9.4, 0.2], velocity: [-0.10, 0.50], radius: 2.5, weight: 1.0}
  - {center: [14.6, 13.8], velocity: [-0.25, -0.45], radius: 2.5, weight: 1.0}
