# A synthetic airfield area (the zones and traffic are invented; the place is only real-looking):
# a survey drone crosses from a farm in the south-west to a field in the north-east, around the
# runway protection zone, a village and a solar farm (no-fly polygons in zones.geojson), a
# radio mast, and two aircraft whose reported tracks (CSV of t, lat, lon, alt) it must avoid.
schema_version: 1
name: airfield
description: survey drone crossing a synthetic airfield area with no-fly polygons and traffic
geo_origin: {lat: 52.4480, lon: 5.5050, alt: -4.0}   # alt: metres above mean sea level
map: {xmin: 0, xmax: 600, ymin: 0, ymax: 400}
start: {lat: 52.4485392, lon: 5.5055883}
goal: {lat: 52.4511001, lon: 5.5133106}
uav: {speed: 8.0, radius: 3.0}
grid: {resolution: 5.0, frame: map}
time_model: distance
costs: {fuel_weight: 1.0}
static_threats:
  - {center: {lat: 52.4512351, lon: 5.5094127}, radius: 15.0, influence: 20.0}   # radio mast
no_fly_zones:
  - {file: zones.geojson}
mobile_threats:
  - {track: traffic-approach.csv, radius: 60.0, core_radius: 25.0, weight: 2.0}
  - {track: traffic-helicopter.csv, radius: 45.0, core_radius: 20.0, weight: 2.0}
