"""Geographic input: lat/lon points, no-fly polygons from GeoJSON and KML, traffic tracks."""

from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pymap3d
import pytest
import shapely
import yaml

from uavplan import ScenarioError, load_scenario
from uavplan.evaluation.evaluate import evaluate
from uavplan.model.geodesy import to_geodetic
from uavplan.model.scenario import GeoOrigin, scenario_from_dict
from uavplan.outputs.export import export_path
from uavplan.planners import get_planner
from uavplan.result import Path
from uavplan.world.core import Problem
from uavplan.world.lattice import build_lattice
from uavplan.world.threats import ThreatTable

ORIGIN = {"lat": 52.0312, "lon": 4.9876, "alt": 3.0}
#: Blocked cells of a 14 × 10 grid (row 0 first): an L, a U with a pocket, and a lone cell.
BLOCKED = np.zeros((10, 14), dtype=bool)
BLOCKED[2:8, 3] = True
BLOCKED[7, 3:7] = True
BLOCKED[2:6, 9] = BLOCKED[2:6, 12] = True
BLOCKED[5, 9:13] = True
BLOCKED[8, 11] = True


def _cells_union() -> shapely.MultiPolygon:
    rows, cols = np.nonzero(BLOCKED)
    return shapely.union_all([shapely.box(c, r, c + 1, r + 1)
                              for r, c in zip(rows, cols, strict=True)])


def _lonlat(ring: np.ndarray) -> list[list[float]]:
    lat, lon, _ = to_geodetic(np.asarray(ring), GeoOrigin(**ORIGIN))
    return np.column_stack([lon, lat]).tolist()


def _write_geojson(file, polygons) -> None:
    features = [{"type": "Feature", "properties": {},
                 "geometry": {"type": "Polygon", "coordinates": [
                     _lonlat(p.exterior.coords), *(_lonlat(h.coords) for h in p.interiors)]}}
                for p in polygons]
    file.write_text(json.dumps({"type": "FeatureCollection", "features": features}))


def _write_kml(file, polygons, namespace: str | None = "http://www.opengis.net/kml/2.2"
               ) -> None:
    kml = ET.Element("kml", **({} if namespace is None else {"xmlns": namespace}))
    document = ET.SubElement(kml, "Document")
    for polygon in polygons:
        shape = ET.SubElement(ET.SubElement(document, "Placemark"), "Polygon")
        boundary = ET.SubElement(ET.SubElement(shape, "outerBoundaryIs"), "LinearRing")
        ET.SubElement(boundary, "coordinates").text = " ".join(
            f"{float(lon)!r},{float(lat)!r},0" for lon, lat in _lonlat(polygon.exterior.coords))
    file.write_text(ET.tostring(kml, encoding="unicode"))


def _scenario(tmp_path, **fields):
    document = {"name": "geo", "start": [0.5, 0.5], "goal": [13.5, 9.5],
                "grid": {"resolution": 1.0, "frame": "map"}, "geo_origin": ORIGIN, **fields}
    file = tmp_path / "scenario.yaml"
    file.write_text(yaml.safe_dump(document))
    return load_scenario(file)


@pytest.mark.parametrize("suffix", [".geojson", ".kml"])
def test_zone_files_block_the_same_cells_as_the_occupancy_grid(tmp_path, suffix) -> None:
    np.save(tmp_path / "grid.npy", BLOCKED.astype(np.uint8))
    grid = build_lattice(_scenario(tmp_path, occupancy={"file": "grid.npy", "format": "npy"}))
    polygons = list(_cells_union().geoms)
    (_write_geojson if suffix == ".geojson" else _write_kml)(tmp_path / f"zones{suffix}",
                                                             polygons)
    scenario = _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                         no_fly_zones=[{"file": f"zones{suffix}"}])
    assert len(scenario.no_fly_zones) == len(polygons) == 3
    zones = build_lattice(scenario)
    np.testing.assert_array_equal(zones.xy, grid.xy)
    np.testing.assert_array_equal(zones.free, grid.free)
    np.testing.assert_array_equal(zones.neighbors, grid.neighbors)
    # and shapely agrees on which nodes are inside a zone
    union = _cells_union()
    inside = shapely.contains_xy(union, zones.xy[:, 0], zones.xy[:, 1])
    np.testing.assert_array_equal(~inside, zones.free)


@pytest.mark.parametrize("namespace", [None, "http://earth.google.com/kml/2.1"])
def test_kml_in_another_namespace_or_none_reads_the_same_zones(tmp_path, namespace) -> None:
    """Hand-written KML often has no namespace and older files Google's: the zones are the
    same as from OGC KML 2.2; a file whose root is not <kml> is refused in one line."""
    polygons = list(_cells_union().geoms)
    _write_kml(tmp_path / "ogc.kml", polygons)
    _write_kml(tmp_path / "other.kml", polygons, namespace)
    bounds = {"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10}
    ogc = _scenario(tmp_path, map=bounds, no_fly_zones=[{"file": "ogc.kml"}])
    other = _scenario(tmp_path, map=bounds, no_fly_zones=[{"file": "other.kml"}])
    assert other.no_fly_zones == ogc.no_fly_zones and len(ogc.no_fly_zones) == 3
    (tmp_path / "gml.kml").write_text("<gml><Polygon/></gml>")
    with pytest.raises(ScenarioError, match=r"gml\.kml: not KML: its root element is not "
                                            r"<kml> \(got 'gml'\)"):
        _scenario(tmp_path, map=bounds, no_fly_zones=[{"file": "gml.kml"}])


def test_the_pocket_of_a_u_is_reached_only_through_its_mouth(tmp_path) -> None:
    polygons = list(_cells_union().geoms)
    _write_geojson(tmp_path / "zones.geojson", polygons)
    scenario = _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                         no_fly_zones=[{"file": "zones.geojson"}], goal=[10.5, 3.5])
    result = get_planner("astar").plan(Problem.from_scenario(scenario))
    assert result.status.value == "success"
    assert result.path.waypoints[:, 1].min() < 2.0  # enters the pocket from below
    assert evaluate(Problem.from_scenario(scenario), result.path.waypoints).feasible


def test_a_segment_across_a_zone_is_infeasible_and_clearance_is_shapelys(tmp_path) -> None:
    zone = [[4.0, 3.0], [8.0, 3.0], [8.0, 6.0], [4.0, 6.0]]
    scenario = _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                         no_fly_zones=[{"polygon": zone}], uav={"speed": 1.0, "radius": 0.2})
    across = evaluate(Problem.from_scenario(scenario), [scenario.start, [6.0, 4.5], scenario.goal])
    assert not across.feasible and "no-fly zone" in across.violation
    waypoints = np.array([scenario.start, [9.0, 2.0], scenario.goal])
    beside = evaluate(Problem.from_scenario(scenario), waypoints)
    truth = min(shapely.distance(shapely.LineString(waypoints[i:i + 2]), shapely.Polygon(zone))
                for i in range(2))
    assert beside.feasible
    assert beside.min_static_clearance == pytest.approx(truth - 0.2, abs=1e-9)


def test_latitude_longitude_points_become_map_metres(tmp_path) -> None:
    origin = GeoOrigin(**ORIGIN)
    lat, lon, _ = to_geodetic(np.array([[3.0, 4.0], [11.0, 7.5]]), origin)
    scenario = _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                         start={"lat": float(lat[0]), "lon": float(lon[0])},
                         goal={"lat": float(lat[1]), "lon": float(lon[1])},
                         static_threats=[{"center": {"lat": float(lat[1]), "lon": float(lon[0])},
                                          "radius": 1.0}])
    assert scenario.start == pytest.approx((3.0, 4.0), abs=1e-5)
    assert scenario.goal == pytest.approx((11.0, 7.5), abs=1e-5)
    e, n, _ = pymap3d.geodetic2enu(lat[1], lon[0], ORIGIN["alt"], ORIGIN["lat"], ORIGIN["lon"],
                                   ORIGIN["alt"])
    assert scenario.static_threats[0].center == pytest.approx((e, n), abs=1e-5)


@pytest.mark.parametrize(("point", "problem"), [
    ({"lat": 1.0, "lon": 2.0, "alt": 5.0}, "(unknown key 'alt')"),
    ({"lat": 1.0}, "(no lon)"),
])
def test_a_latitude_longitude_point_of_other_keys_is_named(tmp_path, point, problem) -> None:
    with pytest.raises(ScenarioError, match=re.escape(f"start: a lat/lon point is {{lat, lon}} "
                                                      f"{problem}")):
        _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10}, start=point)


def test_latitude_longitude_without_geo_origin_is_one_line() -> None:
    with pytest.raises(ScenarioError, match=r"start: latitude/longitude input needs geo_origin"):
        scenario_from_dict({"name": "x", "map": {"xmin": 0, "xmax": 5, "ymin": 0, "ymax": 5},
                            "start": {"lat": 1.0, "lon": 2.0}, "goal": [4, 4]}, "x.yaml")


def test_a_track_becomes_a_trajectory_through_its_reports(tmp_path) -> None:
    origin = GeoOrigin(**ORIGIN)
    reports = np.array([[0.0, 1.0, 9.0], [4.0, 5.0, 8.0], [10.0, 12.0, 4.0]])  # t, x, y
    lat, lon, _ = to_geodetic(reports[:, 1:], origin)
    rows = "\n".join(f"{t},{float(a)!r},{float(o)!r},120"
                     for t, a, o in zip(reports[:, 0], lat, lon, strict=True))
    (tmp_path / "traffic.csv").write_text("t,lat,lon,alt\n" + rows + "\n")
    scenario = _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                         mobile_threats=[{"track": "traffic.csv", "radius": 2.0,
                                          "prediction_s": 100}])
    table = ThreatTable.from_scenario(scenario)
    for t, x, y in reports:
        assert table.positions(t)[0] == pytest.approx((x, y), abs=1e-5)
    velocity = (reports[2, 1:] - reports[1, 1:]) / 6.0
    assert table.positions(60.0)[0] == pytest.approx(reports[2, 1:] + 50 * velocity, abs=1e-4)
    assert table.positions(500.0)[0] == pytest.approx(reports[2, 1:] + 100 * velocity, abs=1e-4)


def test_a_bad_track_file_is_one_line(tmp_path) -> None:
    (tmp_path / "traffic.csv").write_text("time,lat,lon\n0,1,2\n")
    with pytest.raises(ScenarioError, match=r"traffic\.csv: header: a CSV track needs columns"):
        _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                  mobile_threats=[{"track": "traffic.csv", "radius": 2.0}])


@pytest.mark.parametrize(("fields", "message"), [
    ({"mobile_threats": [{"track": "traffic.csv", "radius": 2.0,
                          "trajectory": [[0, 1, 1], [5, 2, 2]]}]},
     r"mobile_threats\[0\]: give either track or trajectory, not both"),
    ({"no_fly_zones": [{"file": "zones.geojson", "buffer_m": 50}]},
     r"no_fly_zones\[0\]\.buffer_m: unknown field beside file"),
    ({"no_fly_zones": [{"file": "zones.geojson", "polygon": [[0, 0], [1, 0], [1, 1]]}]},
     r"no_fly_zones\[0\]\.polygon: unknown field beside file"),
])
def test_what_a_geographic_file_would_replace_is_refused(tmp_path, fields, message) -> None:
    """A track replaces a trajectory and a zone file its entry: anything given beside them
    would be silently dropped, so it is refused, naming the field."""
    (tmp_path / "traffic.csv").write_text("t,lat,lon\n0,1,2\n")
    _write_geojson(tmp_path / "zones.geojson", [shapely.box(1, 1, 2, 2)])
    with pytest.raises(ScenarioError, match=message):
        _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10}, **fields)


@pytest.mark.parametrize(("fields", "message"), [
    ({"mobile_threats": [{"track": "nope.csv", "radius": 2.0}]},
     r"scenario\.yaml: mobile_threats\[0\]\.track: track file not found \(got '/"),
    ({"no_fly_zones": [{"file": "nope.geojson"}]},
     r"scenario\.yaml: no_fly_zones\[0\]\.file: zone file not found \(got '/"),
])
def test_a_missing_geographic_file_names_the_scenario_and_field(tmp_path, fields,
                                                                message) -> None:
    with pytest.raises(ScenarioError, match=message):
        _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10}, **fields)


@pytest.mark.parametrize(("fields", "file", "message"), [
    ({"no_fly_zones": [{"file": "zones.gpx"}]}, "zones.gpx",
     r"scenario\.yaml: no_fly_zones\[0\]\.file: a zone file's suffix tells its format, one of "
     r"\.geojson, \.json, \.kml \(got 'zones\.gpx'\)"),
    ({"mobile_threats": [{"track": "traffic.gpx", "radius": 2.0}]}, "traffic.gpx",
     r"scenario\.yaml: mobile_threats\[0\]\.track: a track file's suffix tells its format, "
     r"one of \.csv, \.geojson, \.json \(got 'traffic\.gpx'\)"),
])
def test_a_geographic_file_of_another_format_is_refused_by_its_suffix(tmp_path, fields, file,
                                                                      message) -> None:
    """Neither reader takes a GPX file: it is refused in one line naming the scenario's field,
    rather than parsed as GeoJSON or CSV (which printed a JSON or CSV syntax error)."""
    (tmp_path / file).write_text('<?xml version="1.0"?><gpx version="1.1"><trk/></gpx>')
    with pytest.raises(ScenarioError, match=message):
        _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10}, **fields)


def test_a_self_crossing_zone_is_refused(tmp_path) -> None:
    with pytest.raises(ScenarioError, match=r"no_fly_zones\[0\]: must be a simple polygon"):
        _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                  no_fly_zones=[{"polygon": [[1, 1], [5, 5], [5, 1], [1, 5]]}])


def test_zones_are_exported_and_read_back(tmp_path) -> None:
    zone = [[4.0, 3.0], [8.0, 3.0], [8.0, 6.0], [4.0, 6.0]]
    hole = [[5.0, 4.0], [6.0, 4.0], [6.0, 5.0]]
    scenario = _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                         no_fly_zones=[{"polygon": zone, "holes": [hole]}])
    path = get_planner("astar").plan(Problem.from_scenario(scenario)).path
    features = json.loads(export_path(scenario, path, "geojson"))["features"]
    polygon = next(f for f in features if f["properties"]["kind"] == "no_fly_zone")
    geometry = polygon["geometry"]
    assert geometry["type"] == "Polygon" and len(geometry["coordinates"]) == 2
    (tmp_path / "out.kml").write_text(export_path(scenario, path, "kml"))
    back = _scenario(tmp_path, map={"xmin": 0, "xmax": 14, "ymin": 0, "ymax": 10},
                     no_fly_zones=[{"file": "out.kml"}])
    again = shapely.Polygon(back.no_fly_zones[0].polygon, back.no_fly_zones[0].holes)
    assert again.hausdorff_distance(shapely.Polygon(zone, [hole])) < 1e-3  # 9 decimals of a degree
    plan = json.loads(export_path(scenario, Path(path.waypoints, path.times), "plan"))
    fence = plan["geoFence"]["polygons"]  # a fence has no holes: the zone in two pieces
    assert len(fence) == 2 and not any(piece["inclusion"] for piece in fence)
    assert all(math.isclose(piece["polygon"][0][0], ORIGIN["lat"], abs_tol=1e-3)
               for piece in fence)


def test_the_airfield_example_is_planned_exported_and_viewed(tmp_path, capsys) -> None:
    from pathlib import Path as FilePath

    from uavplan.cli.main import main

    example = FilePath(__file__).resolve().parents[1] / "examples" / "airfield" / "airfield.yaml"
    scenario = load_scenario(example)
    assert len(scenario.no_fly_zones) == 3 and len(scenario.mobile_threats) == 2
    for argv in (["plan", str(example), "--planner", "aco-apf", "--seed", "1", "--ants", "20",
                  "--iterations", "40", "--out", str(tmp_path)],
                 ["export", str(tmp_path / "result.json"), "--format", "plan",
                  "-o", str(tmp_path / "mission.plan")],
                 ["view", str(tmp_path / "result.json"), "-o", str(tmp_path / "view.html")]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 0, capsys.readouterr().err
    document = json.loads((tmp_path / "result.json").read_text())
    assert document["metrics"]["feasible"]
    assert not FilePath(document["scenario_file"]).is_absolute()
    fence = json.loads((tmp_path / "mission.plan").read_text())["geoFence"]
    assert len(fence["polygons"]) == 3 and len(fence["circles"]) == 1
    assert '"zones": [[[' in (tmp_path / "view.html").read_text()
