# The 3-D benchmark of Phung & Ha, "Safety-enhanced UAV path planning with spherical
# vector-based particle swarm optimization" (Applied Soft Computing 107, 2021), as its code
# states it (github.com/duongpm/SPSO at 30bcef2: CreateModel.m and MyCost.m; README.md here).
# Units are the terrain's pixels horizontally (x = column, y = row, 1-based, as MATLAB indexes
# ChrismasTerrain.tif) and metres vertically; the band and the start and goal are heights
# above the ground, as SPSO's are.
schema_version: 1
name: spso-benchmark
description: >-
  SPSO's scenario: six cylinders, the Christmas terrain, and its cost
  F = 5 J1 + J2 + 10 J3 + J4 as an objective block.
map: {xmin: 1.0, xmax: 1045.0, ymin: 1.0, ymax: 879.0}
start: {x: 200.0, y: 100.0, above_ground: 150.0}   # z = 150 + H(100, 200)
goal: {x: 800.0, y: 800.0, above_ground: 150.0}    # z = 150 + H(800, 800)
uav: {speed: 1.0, radius: 1.0}             # drone_size = 1
grid: {resolution: 10.0, frame: map}
# zmin, zmax: SPSO bounds the nodes' heights (its decision variables), not the moves between
altitude: {min: 100.0, max: 200.0, above: ground, resolution: 10.0, hold: waypoints}
terrain: {file: chrismas-terrain.npy, cell_size: 1.0, origin: [0.5, 0.5]}
static_threats:                            # model.threats, in CreateModel.m's order
  - {center: [400.0, 500.0], radius: 80.0}
  - {center: [600.0, 200.0], radius: 70.0}
  - {center: [500.0, 350.0], radius: 80.0}
  - {center: [350.0, 200.0], radius: 70.0}
  - {center: [700.0, 550.0], radius: 70.0}
  - {center: [650.0, 750.0], radius: 80.0}
objective:
  terms:
    - {term: length, weight: 5.0}                                    # J1
    - {term: danger_band, weight: 1.0, width: 10.0, value: 10.0}     # J2 (danger_dist 10)
    - {term: altitude_deviation, weight: 10.0, reference: 150.0,     # J3: (zmax + zmin) / 2
       above: ground, per: node}
    - {term: turn, weight: 1.0, threshold_deg: 45.0}                 # J4, turning
    - {term: climb_angle_change, weight: 1.0, threshold_deg: 45.0}   # J4, climbing
