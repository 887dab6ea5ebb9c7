"""Export, animation and the browser viewer: each format read back by an independent reader."""

from __future__ import annotations

import glob
import json
import math
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET

import geojson
import numpy as np
import pymap3d
import pytest
import yaml
from PIL import Image
from pymavlink import mavwp

from conftest import base_dict
from uavplan import ScenarioError, bundled_scenario, load_scenario
from uavplan.cli.main import main
from uavplan.evaluation.evaluate import path_times
from uavplan.model.scenario import scenario_from_dict
from uavplan.outputs.export import export_path
from uavplan.outputs.mission import merge_collinear
from uavplan.planners import get_planner
from uavplan.result import Path, read_path
from uavplan.viz.animate import animate, write_viewer
from uavplan.viz.flights import timeline
from uavplan.viz.plot import solo_flight
from uavplan.world.core import Problem, World

ALTITUDE = 42.0


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """A planned path on a bundled scenario with a geo_origin, and its result.json."""
    folder = tmp_path_factory.mktemp("run")
    with pytest.raises(SystemExit) as info:
        main(["plan", "paper-set1-mixed", "--planner", "aco-apf", "--seed", "3", "--ants", "20",
              "--iterations", "60", "--out", str(folder)])
    assert info.value.code == 0
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    result = get_planner("aco-apf", ants=20, iterations=60).plan(Problem.from_scenario(scenario),
                                                                 seed=3)
    return scenario, result.path, folder / "result.json"


def _export(result_file, fmt, output, capsys, *extra):
    with pytest.raises(SystemExit) as info:
        main(["export", str(result_file), "--format", fmt, "--altitude", str(ALTITUDE),
              "-o", str(output), *extra])
    capsys.readouterr()
    return info.value.code


def _enu(scenario, lat, lon):
    o = scenario.geo_origin
    e, n, _ = pymap3d.geodetic2enu(np.asarray(lat), np.asarray(lon), np.zeros(len(lat)), o.lat,
                                   o.lon, o.alt)
    return np.column_stack([e, n])


def test_wpl_reads_back_with_pymavlink(planned, tmp_path, capsys) -> None:
    scenario, path, result_file = planned
    assert _export(result_file, "wpl", tmp_path / "m.waypoints", capsys) == 0
    loader = mavwp.MAVWPLoader()
    items = [loader.wp(i) for i in range(loader.load(str(tmp_path / "m.waypoints")))]
    assert items[0].seq == 0 and items[0].current == 1  # home
    waypoints = [item for item in items[1:] if item.command == 16]
    assert all((item.frame, item.z) == (3, ALTITUDE) for item in waypoints)
    xy = _enu(scenario, [w.x for w in waypoints], [w.y for w in waypoints])
    np.testing.assert_allclose(xy, merge_collinear(path).waypoints, atol=0.01)


def test_plan_has_every_documented_field_and_reads_back(planned, tmp_path, capsys) -> None:
    scenario, path, result_file = planned
    assert _export(result_file, "plan", tmp_path / "m.plan", capsys) == 0
    plan = json.loads((tmp_path / "m.plan").read_text())
    assert set(plan) == {"fileType", "geoFence", "groundStation", "mission", "rallyPoints",
                         "version"}
    assert plan["fileType"] == "Plan" and plan["version"] == 1
    mission = plan["mission"]
    assert {"cruiseSpeed", "firmwareType", "globalPlanAltitudeMode", "hoverSpeed", "items",
            "plannedHomePosition", "vehicleType", "version"} <= set(mission)
    assert len(mission["plannedHomePosition"]) == 3
    common = {"autoContinue", "command", "doJumpId", "frame", "params", "type"}
    for item in mission["items"]:
        positioned = item["frame"] == 3
        assert set(item) == common | ({"AMSLAltAboveTerrain", "Altitude", "AltitudeMode"}
                                      if positioned else set())
        assert item["type"] == "SimpleItem" and len(item["params"]) == 7
        assert not positioned or item["params"][6] in (ALTITUDE, 0.0)  # cruise, or landing
    assert [i["doJumpId"] for i in mission["items"]] == list(range(1, len(mission["items"]) + 1))
    waypoints = [i for i in mission["items"] if i["command"] == 16]
    fence = plan["geoFence"]
    assert fence["version"] == 2 and len(fence["circles"]) == len(scenario.static_threats)
    for circle, threat in zip(fence["circles"], scenario.static_threats, strict=True):
        assert circle["inclusion"] is False and circle["version"] == 1
        assert circle["circle"]["radius"] == threat.radius
        centre = _enu(scenario, [circle["circle"]["center"][0]], [circle["circle"]["center"][1]])
        np.testing.assert_allclose(centre[0], threat.center, atol=0.01)
    assert plan["rallyPoints"] == {"points": [], "version": 2}
    xy = _enu(scenario, [i["params"][4] for i in waypoints], [i["params"][5] for i in waypoints])
    np.testing.assert_allclose(xy, merge_collinear(path).waypoints, atol=0.01)


def test_geojson_is_valid_and_reads_back(planned, tmp_path, capsys) -> None:
    scenario, path, result_file = planned
    assert _export(result_file, "geojson", tmp_path / "m.geojson", capsys) == 0
    text = (tmp_path / "m.geojson").read_text()
    assert geojson.loads(text).is_valid, geojson.loads(text).errors()
    line, *zones = json.loads(text)["features"]  # geojson.loads rounds to 6 decimals
    assert line["geometry"]["type"] == "LineString" and len(zones) == 9
    coords = np.array(line["geometry"]["coordinates"])
    np.testing.assert_allclose(_enu(scenario, coords[:, 1], coords[:, 0]), path.waypoints,
                               atol=0.01)
    np.testing.assert_allclose(coords[:, 2], ALTITUDE + scenario.geo_origin.alt, atol=1e-6)
    np.testing.assert_allclose(line["properties"]["times_s"], path.times)
    ring = np.array(zones[0]["geometry"]["coordinates"][0])
    assert (ring[0] == ring[-1]).all()
    xy = _enu(scenario, ring[:, 1], ring[:, 0])
    # RFC 7946: exterior rings counter-clockwise (positive signed area)
    area = 0.5 * np.sum(xy[:-1, 0] * xy[1:, 1] - xy[1:, 0] * xy[:-1, 1])
    assert area > 0
    assert np.linalg.norm(xy - scenario.static_threats[0].center, axis=1) == pytest.approx(
        scenario.static_threats[0].radius, abs=0.01)


def test_kml_and_csv_read_back(planned, tmp_path, capsys) -> None:
    scenario, path, result_file = planned
    assert _export(result_file, "kml", tmp_path / "m.kml", capsys) == 0
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(tmp_path / "m.kml").getroot()
    text = root.find(".//k:LineString/k:coordinates", ns).text.split()
    lon, lat, alt = np.array([[float(v) for v in c.split(",")] for c in text]).T
    np.testing.assert_allclose(_enu(scenario, lat, lon), path.waypoints, atol=0.01)
    assert root.find(".//k:LineString/k:altitudeMode", ns).text == "absolute"
    assert (alt == ALTITUDE + scenario.geo_origin.alt).all()  # AMSL, as in GeoJSON and CSV
    assert _export(result_file, "csv", tmp_path / "m.csv", capsys) == 0
    rows = np.loadtxt(tmp_path / "m.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(rows[:, :2], path.waypoints, atol=1e-9)
    np.testing.assert_allclose(_enu(scenario, rows[:, 3], rows[:, 4]), path.waypoints,
                               atol=0.01)
    waypoints, times = read_path(tmp_path / "m.csv")  # what evaluate reads: x, y, t
    np.testing.assert_array_equal(waypoints, rows[:, :2])
    np.testing.assert_array_equal(times, rows[:, 2])


def test_export_without_geo_origin_is_a_one_line_error(tmp_path, capsys) -> None:
    scenario_file = tmp_path / "s.yaml"
    scenario_file.write_text(yaml.safe_dump(base_dict()))
    with pytest.raises(SystemExit):
        main(["plan", str(scenario_file), "--planner", "astar", "--out", str(tmp_path)])
    capsys.readouterr()
    for fmt in ("plan", "wpl", "geojson", "kml"):
        with pytest.raises(SystemExit) as info:
            main(["export", str(tmp_path / "result.json"), "--format", fmt, "-o",
                  str(tmp_path / "x")])
        err = capsys.readouterr().err
        assert info.value.code == 2 and len(err.strip().splitlines()) == 1
        assert "geo_origin" in err and "Traceback" not in err
    assert _export(tmp_path / "result.json", "csv", tmp_path / "m.csv", capsys) == 0
    assert (tmp_path / "m.csv").read_text().startswith("x,y,t\n")


def test_non_finite_coordinates_are_never_written(planned) -> None:
    scenario, path, _ = planned
    bad = type(path)(path.waypoints.copy(), path.times)
    bad.waypoints[3, 0] = math.nan
    for fmt in ("plan", "wpl", "geojson", "kml", "csv"):
        with pytest.raises(ScenarioError, match=r"non-finite|must be finite"):
            export_path(scenario, bad, fmt)


def test_animation_gif_moves(planned, tmp_path) -> None:
    scenario, path, _ = planned
    gif = animate(World.from_scenario(scenario), solo_flight(path, "aco-apf"), tmp_path / "a.gif",
                  "aco-apf", frames=12, fps=5)
    with Image.open(gif) as image:
        assert image.n_frames == 12
        image.seek(1)
        first = np.asarray(image.convert("RGB"), dtype=int)
        image.seek(11)
        last = np.asarray(image.convert("RGB"), dtype=int)
    assert np.abs(first - last).sum() > 0


FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def test_viewer_in_headless_chromium(planned, tmp_path, chromium) -> None:
    scenario, path, _ = planned
    flights = solo_flight(path, "aco-apf")
    html = write_viewer(World.from_scenario(scenario), flights, tmp_path / "view.html", "aco-apf",
                        frames=50)
    samples = timeline(World.from_scenario(scenario), flights, 50)
    positions = []
    for frame in (0, 30):
        proc = subprocess.run(
            [chromium, *FLAGS, f"--user-data-dir={tmp_path / f'profile{frame}'}",
             "--enable-logging=stderr", "--v=0", "--dump-dom",
             f"file://{html}?frame={frame}"], capture_output=True, text=True, timeout=120,
            check=False)
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert "Uncaught" not in proc.stderr and "CONSOLE" not in proc.stderr.upper().replace(
            "CONSOLE_", ""), proc.stderr[-2000:]
        marker = proc.stdout.split('data-uav="', 1)[1].split('"', 1)[0]
        positions.append([float(v) for v in marker.split(",")])
        np.testing.assert_allclose(positions[-1], samples["uavs"][frame, 0], atol=1e-5)
    assert positions[0] != positions[1]  # the slider moves the UAV
    shot = tmp_path / "shot.png"
    subprocess.run([chromium, *FLAGS, f"--user-data-dir={tmp_path / 'profile-shot'}",
                    f"--screenshot={shot}", "--window-size=700,780", f"file://{html}?frame=20"],
                   capture_output=True, timeout=120, check=True)
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.std() > 5  # not blank


def test_geojson_is_cut_at_the_antimeridian() -> None:
    """RFC 7946 §3.1.9: a path and a zone that cross ±180° are split there."""
    data = base_dict()
    data.update(geo_origin={"lat": -16.5, "lon": 179.99995, "alt": 10.0}, mobile_threats=[],
                static_threats=[{"center": [5.3, 3.0], "radius": 1.0}],
                start=[1.0, 1.0], goal=[9.0, 1.0])
    scenario = scenario_from_dict(data)
    waypoints = np.array([scenario.start, [5.0, 1.0], scenario.goal])
    text = export_path(scenario, Path(waypoints, path_times(waypoints, 1.0)), "geojson")
    assert geojson.loads(text).is_valid
    line, zone = json.loads(text)["features"]
    assert line["geometry"]["type"] == "MultiLineString"
    west, east = line["geometry"]["coordinates"]
    assert west[-1][0] == 180.0 and east[0][0] == -180.0 and west[-1][1:] == east[0][1:]
    # the times follow the parts, one per position, the cut's on both sides between its ends
    times = line["properties"]["times_s"]
    assert [len(part) for part in times] == [len(west), len(east)] == [3, 2]
    assert times[0][:2] == [0.0, 4.0] and times[1][-1] == 8.0
    assert 4.0 < times[0][-1] == times[1][0] < 8.0
    assert all(0 < p[0] <= 180 for p in west) and all(-180 <= p[0] < 0 for p in east)
    east_of_origin = _enu(scenario, [west[-1][1]], [west[-1][0]])[0]
    assert east_of_origin[1] == pytest.approx(1.0, abs=0.01)  # the cut lies on the path
    assert zone["geometry"]["type"] == "MultiPolygon"
    for piece in zone["geometry"]["coordinates"]:
        ring = np.array(piece[0])
        assert (ring[0] == ring[-1]).all()
        assert (ring[:, 0] >= 0).all() or (ring[:, 0] <= 0).all()


def _export_lines(args: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(["export", *args])
    out, err = capsys.readouterr()
    return info.value.code, out, err


def test_export_never_overwrites_an_input(planned, tmp_path, capsys) -> None:
    scenario_file = tmp_path / "s.yaml"
    shutil.copy(bundled_scenario("paper-set1-mixed"), scenario_file)
    zones = tmp_path / "zones.geojson"
    corner = [[121.21119, 31.28541], [121.21120, 31.28541], [121.21120, 31.28542]]
    zones.write_text(json.dumps({"type": "Polygon", "coordinates": [[*corner, corner[0]]]}))
    document = scenario_file.read_text() + "\nno_fly_zones:\n  - file: zones.geojson\n"
    scenario_file.write_text(document)
    result = json.loads(planned[2].read_text()) | {"scenario_file": "s.yaml"}
    result_file = tmp_path / "result.json"
    result_file.write_text(json.dumps(result))
    before = {f: f.read_bytes() for f in (scenario_file, zones, result_file)}
    for target, fmt in ((scenario_file, "kml"), (zones, "geojson"), (result_file, "csv"),
                        (tmp_path / "sub" / ".." / "s.yaml", "kml")):
        code, _, err = _export_lines([str(result_file), "--format", fmt, "-o", str(target)],
                                       capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert "is an input of this command" in err
    for command, target in (("view", scenario_file), ("view", result_file),
                            ("animate", zones)):
        with pytest.raises(SystemExit) as info:
            main([command, str(result_file), "-o", str(target)])
        err = capsys.readouterr().err
        assert info.value.code == 2 and "is an input of this command" in err, err
    assert {f: f.read_bytes() for f in before} == before


def test_the_viewer_is_written_only_as_html(planned, tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["view", str(planned[2]), "-o", str(tmp_path / "view.png")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and len(err.strip().splitlines()) == 1
    assert "the viewer is an HTML page" in err and not list(tmp_path.iterdir())


@pytest.mark.parametrize("device", ["/dev/null", "/dev/stdout"])
def test_a_mission_to_a_device_writes_no_side_file(planned, device, capfd) -> None:
    with pytest.raises(SystemExit) as info:
        main(["export", str(planned[2]), "--format", "plan", "--altitude", "42", "-o", device])
    out, err = capfd.readouterr()
    assert info.value.code == 0 and err == ""
    assert not glob.glob("/dev/*.schedule.json") and not os.path.exists(device + ".schedule.json")
    assert "wrote" not in out  # a device is not a file written: nothing mixed into the output


def test_terrain_altitude_frame_for_a_2d_path_is_refused(planned, tmp_path, capsys) -> None:
    for fmt in ("plan", "geojson"):
        code, _, err = _export_lines([str(planned[2]), "--format", fmt, "--altitude-frame",
                                      "terrain", "-o", str(tmp_path / f"m.{fmt}")], capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1
        assert "altitude_frame: terrain is for a 3-D path" in err
    assert not list(tmp_path.iterdir())


def test_every_format_is_one_registered_writer() -> None:
    from uavplan.outputs.export import WRITERS, format_of

    assert list(WRITERS) == ["plan", "wpl", "geojson", "kml", "csv"]
    for writer in WRITERS.values():
        assert all(format_of(f"a{suffix}") == writer.name for suffix in writer.suffixes)


HOLED = {"schema_version": 1, "name": "hole",
         "geo_origin": {"lat": 10.0, "lon": 10.0, "alt": 5.0},
         "map": {"xmin": 0, "xmax": 200, "ymin": 0, "ymax": 200},
         "start": [60.0, 100.0], "goal": [140.0, 100.0],
         "uav": {"speed": 5.0, "radius": 1.0}, "grid": {"resolution": 5.0, "frame": "map"},
         "no_fly_zones": [{"polygon": [[10, 10], [190, 10], [190, 190], [10, 190]],
                           "holes": [[[40, 40], [160, 40], [160, 160], [40, 160]],
                                     [[170, 20], [180, 20], [175, 30]]]}]}


def test_the_viewer_draws_a_no_fly_zone_with_its_holes(tmp_path, chromium) -> None:
    """The page fills each zone even-odd over its outline and holes: the flight inside the
    hole is drawn on open ground, and the page runs without an error."""
    scenario = scenario_from_dict(HOLED)
    path = get_planner("astar").plan(Problem.from_scenario(scenario)).path
    html = write_viewer(World.from_scenario(scenario), solo_flight(path, "astar"),
                        tmp_path / "view.html", "astar", frames=10)
    data = json.loads(html.read_text().split('<script id="data" type="application/json">', 1)[1]
                      .split("</script>", 1)[0])
    assert [len(rings) for rings in data["zones"]] == [3]
    proc = subprocess.run([chromium, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                           "--enable-logging=stderr", "--v=0", "--dump-dom",
                           f"file://{html}?frame=5"], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0 and "Uncaught" not in proc.stderr, proc.stderr[-2000:]
    assert 'data-uav="' in proc.stdout


def test_a_geofence_keeps_the_hole_of_a_no_fly_zone_open() -> None:
    """A .plan geofence has no holes: a zone around a hole that holds the whole flight is
    fenced as hole-free pieces whose union is the zone (read back in metres), none holding
    home or a waypoint; before, the outer ring alone fenced the vehicle in."""
    import shapely

    data = HOLED
    scenario = scenario_from_dict(data)
    path = get_planner("astar").plan(Problem.from_scenario(scenario)).path
    fence = json.loads(export_path(scenario, path, "plan"))["geoFence"]["polygons"]
    parts = [shapely.Polygon(_enu(scenario, *np.array(p["polygon"]).T)) for p in fence]
    zone = shapely.Polygon(data["no_fly_zones"][0]["polygon"], data["no_fly_zones"][0]["holes"])
    assert len(parts) > 1 and all(p.is_valid and not p.interiors for p in parts)
    assert not any(f["inclusion"] for f in fence)
    assert shapely.union_all(parts).symmetric_difference(zone).area < 1e-5 * zone.area
    assert not any(p.intersects(shapely.Point(w)) for p in parts for w in path.waypoints)


@pytest.mark.parametrize("option", [["--departure-utc", "14:05:00"], ["--vehicle", "vtol"],
                                    ["--autopilot", "ardupilot"], ["--acceptance-radius", "1"]])
@pytest.mark.parametrize("fmt", ["geojson", "kml", "csv"])
def test_a_mission_option_for_a_gis_format_is_refused(planned, tmp_path, capsys, option,
                                                      fmt) -> None:
    """A GIS file has no takeoff, speed or acceptance radius: an option only a mission reads is
    refused rather than ignored."""
    code, _, err = _export_lines([str(planned[2]), "-o", str(tmp_path / f"p.{fmt}"), *option],
                                 capsys)
    name = option[0][2:].replace("-", "_")
    value = float(option[1]) if name == "acceptance_radius" else option[1]
    assert code == 2 and err.strip() == (f"export: {name}: is an option of the flyable "
                                         f"missions (plan, wpl), which {fmt} is not (got "
                                         f"{value!r})"), err
    assert not list(tmp_path.iterdir())


def test_a_zone_with_many_holes_is_fenced_in_hole_free_pieces_without_recursion() -> None:
    """150 holes in a row: every piece hole-free, their union the zone, and no call stack that
    grows with the holes (a zone file may carry thousands)."""
    import inspect
    import sys

    import shapely

    from uavplan.outputs.export import _hole_free_parts

    holes = [[[x, 10.0], [x + 0.5, 10.0], [x + 0.5, 11.0]] for x in range(1, 151)]
    zone = shapely.Polygon([[0, 0], [160, 0], [160, 20], [0, 20]], holes)
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(len(inspect.stack()) + 100)
    try:
        parts = _hole_free_parts(zone)
    finally:
        sys.setrecursionlimit(limit)
    assert all(p.is_valid and not p.interiors for p in parts)
    assert shapely.union_all(parts).symmetric_difference(zone).area < 1e-9
