# A valley with ridges across it, in three dimensions: the synthetic heightmap
# terrain-valley.npy (README.md says how the project's own generator made it) under a
# 3.2 km x 2 km map. The UAV flies east along the valley floor at 20 m/s, at least 30 m
# above the ground, between 50 and 600 m. Two ridges cross the valley, each with a pass;
# a radar dome of 250 m stands on the floor between them, a no-fly cylinder up to 400 m
# covers a village, and a patrol (a vertical column: no z) comes up the valley.
# Climbs and descents are limited to 30 degrees: the lattice (h 100 m, dz 50 m) climbs
# along axis and diagonal moves, never straight up.
schema_version: 1
name: terrain-valley-3d
description: >-
  Synthetic valley with two ridges and their passes (terrain-valley.npy), a radar dome on the
  floor, a no-fly cylinder and a patrol up the valley; altitude band 50-600 m, 30 degree
  climb and descent limits, 30 m terrain clearance.
map: {xmin: 0.0, xmax: 3200.0, ymin: 0.0, ymax: 2000.0}
start: [200.0, 775.0, 100.0]
goal: [3025.0, 975.0, 100.0]
uav: {speed: 20.0, radius: 5.0}
grid: {resolution: 100.0, frame: aligned}
time_model: distance
costs: {fuel_weight: 1.0}
altitude: {min: 50.0, max: 600.0, resolution: 50.0, max_climb_angle: 30.0,
           max_descent_angle: 30.0, climb_weight: 2.0}
terrain: {file: terrain-valley.npy, cell_size: 50.0, origin: [0.0, 0.0], clearance: 30.0}
geo_origin: {lat: 46.5, lon: 8.0, alt: 500.0}
static_threats:
  - {center: [2000.0, 1000.0], radius: 250.0, influence: 100.0, shape: dome, z_min: 55.0}
  - {center: [800.0, 900.0], radius: 150.0, influence: 50.0, z_min: 0.0, z_max: 400.0}
mobile_threats:
  - {center: [2800.0, 700.0], velocity: [-10.0, 2.0], radius: 300.0, core_radius: 60.0,
     weight: 1.0}
