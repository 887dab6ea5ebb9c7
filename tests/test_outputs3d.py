"""3-D paths and outputs: path files and results round-trip with z, exports carry the
altitude of every waypoint, the altitude profile and the 3-D viewer in headless Chromium."""

from __future__ import annotations

import json
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from uavplan import bundled_scenario, load_scenario
from uavplan.errors import OutputError
from uavplan.outputs.export import export_path
from uavplan.outputs.mission import waypoint_altitudes
from uavplan.planners import get_planner
from uavplan.result import Path, Result, Status, read_path, write_path
from uavplan.viz.flights import timeline
from uavplan.viz.plot import plot_altitude_profile, plot_result_3d, solo_flight
from uavplan.viz.view3d import write_viewer3d
from uavplan.world.core import Problem, World

VALLEY = load_scenario(bundled_scenario("terrain-valley-3d"))
SET1 = load_scenario(bundled_scenario("paper-set1-mixed-3d"))


def timed(scenario, waypoints) -> Path:
    w = np.asarray(waypoints, dtype=float)
    legs = np.linalg.norm(np.diff(w, axis=0), axis=1)
    return Path(w, scenario.start_time + np.concatenate([[0.0], np.cumsum(legs)])
                / scenario.uav.speed)


VALLEY_PATH = timed(VALLEY, [VALLEY.start, [1200, 900, 450], [2000, 700, 450],
                             [2600, 1000, 250], VALLEY.goal])


def test_path_files_round_trip_with_z(tmp_path) -> None:
    for name in ("p.json", "p.csv"):
        write_path(VALLEY_PATH, tmp_path / name)
        waypoints, times = read_path(tmp_path / name)
        np.testing.assert_array_equal(waypoints, VALLEY_PATH.waypoints)
        np.testing.assert_array_equal(times, VALLEY_PATH.times)
    assert (tmp_path / "p.csv").read_text().splitlines()[0] == "x,y,z,t"
    (tmp_path / "q.csv").write_text("x,y,z\n0,0,1\n1,1,2\n")
    waypoints, times = read_path(tmp_path / "q.csv")
    assert waypoints.shape == (2, 3) and times is None


def test_result_round_trips_with_z() -> None:
    result = Result("aco-apf", Status.INFEASIBLE, VALLEY.name, 1, {}, VALLEY_PATH, None)
    again = Result.from_dict(json.loads(json.dumps(result.to_dict())))
    assert again.path.is_3d
    np.testing.assert_array_equal(again.path.waypoints, VALLEY_PATH.waypoints)
    assert result.to_dict()["path"]["waypoints"][0] == list(VALLEY.start)


def test_geojson_kml_csv_carry_every_altitude() -> None:
    origin = VALLEY.geo_origin
    line = json.loads(export_path(VALLEY, VALLEY_PATH, "geojson"))["features"][0]
    heights = [p[2] for p in line["geometry"]["coordinates"]]
    np.testing.assert_allclose(heights, origin.alt + VALLEY_PATH.waypoints[:, 2])
    assert line["properties"]["z_m"] == VALLEY_PATH.waypoints[:, 2].tolist()
    features = json.loads(export_path(VALLEY, VALLEY_PATH, "geojson"))["features"]
    dome, cylinder = features[1]["properties"], features[2]["properties"]
    assert dome["shape"] == "dome" and cylinder["top_amsl_m"] == origin.alt + 400.0 + 5.0
    kml = ET.fromstring(export_path(VALLEY, VALLEY_PATH, "kml"))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    coords = kml.find(".//k:LineString/k:coordinates", ns).text.split()
    np.testing.assert_allclose([float(c.split(",")[2]) for c in coords],
                               origin.alt + VALLEY_PATH.waypoints[:, 2])
    assert kml.find(".//k:Polygon/k:extrude", ns).text == "1"
    rows = export_path(VALLEY, VALLEY_PATH, "csv").splitlines()
    assert rows[0] == "x,y,z,t,lat,lon,alt"
    assert float(rows[1].split(",")[6]) == origin.alt + VALLEY.start[2]


def test_a_3d_path_refuses_a_cruise_altitude_and_a_2d_path() -> None:
    with pytest.raises(OutputError, match="a 3-D path carries its own altitudes"):
        export_path(VALLEY, VALLEY_PATH, "geojson", altitude=30.0)
    flat = Path(VALLEY_PATH.waypoints[:, :2], VALLEY_PATH.times)
    with pytest.raises(OutputError, match="the path is 2-D but the scenario is 3-D"):
        export_path(VALLEY, flat, "geojson")


def test_mission_altitudes_relative_and_terrain() -> None:
    ground = VALLEY_PATH.waypoints[:, 2]
    relative, frame, home = waypoint_altitudes(VALLEY, VALLEY_PATH.waypoints, "relative")
    from uavplan.model.terrain import terrain_from_scenario

    heights = terrain_from_scenario(VALLEY)
    start_ground = float(heights.height_at(*VALLEY.start_xy))
    np.testing.assert_allclose(relative, ground - start_ground)
    assert frame == 3 and home == VALLEY.geo_origin.alt + start_ground
    above, frame, _ = waypoint_altitudes(VALLEY, VALLEY_PATH.waypoints, "terrain")
    np.testing.assert_allclose(above, ground - heights.height_at(VALLEY_PATH.waypoints[:, 0],
                                                                   VALLEY_PATH.waypoints[:, 1]))
    assert frame == 10
    set1 = timed(SET1, [SET1.start, SET1.goal])
    with pytest.raises(OutputError, match="the terrain frame needs a scenario with terrain"):
        waypoint_altitudes(SET1, set1.waypoints, "terrain")


def test_missions_fly_each_waypoint_at_its_altitude() -> None:
    valley_path = get_planner("optimal").plan(Problem.from_scenario(VALLEY)).path
    assert np.ptp(valley_path.waypoints[:, 2]) > 0  # over the ridges
    wpl = export_path(VALLEY, valley_path, "wpl").splitlines()
    waypoints = [row.split("\t") for row in wpl[1:] if row.split("\t")[3] == "16"][1:]
    relative = waypoint_altitudes(VALLEY, valley_path.waypoints, "relative")[0]
    flown = {round(float(r[10]), 3) for r in waypoints}
    assert len(flown) > 1 and flown <= {round(float(z), 3) for z in relative}
    plan = json.loads(export_path(VALLEY, valley_path, "plan", autopilot="ardupilot",
                                  altitude_frame="terrain"))
    assert plan["mission"]["globalPlanAltitudeMode"] == 4
    assert {i["frame"] for i in plan["mission"]["items"] if i["command"] == 16} == {10}
    # PX4 parses global frames with altitudes above home or AMSL only (mavlink_mission.cpp)
    with pytest.raises(OutputError, match="PX4 missions take altitudes above home"):
        export_path(VALLEY, valley_path, "plan", altitude_frame="terrain")


def test_altitude_profile_and_result_figure(tmp_path) -> None:
    ax = plot_altitude_profile(VALLEY, VALLEY_PATH.waypoints, label="aco-apf")
    labels = {t for t in ax.get_legend_handles_labels()[1]}
    assert {"ground", "aco-apf", "altitude band", "static threat (section)"} <= labels
    figure = plot_result_3d(World.from_scenario(SET1), timed(SET1, [SET1.start, [11.2, 9.4, 3.0],
                                                                    SET1.goal])
                            .waypoints, "aco-apf")
    figure.savefig(tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 10_000


FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]
#: What the browser itself logs about software WebGL and canvas readbacks: not the page's.
BENIGN = ("GL Driver Message", "willReadFrequently", "software WebGL")


def test_3d_viewer_in_headless_chromium(tmp_path, chromium) -> None:
    flights = solo_flight(VALLEY_PATH, "aco-apf")
    html = write_viewer3d(World.from_scenario(VALLEY), flights, tmp_path / "view.html",
                          "aco-apf", frames=30)
    text = html.read_text()
    assert "https://cdn" not in text.split("<body>")[0]  # plotly.js is inlined
    samples = timeline(World.from_scenario(VALLEY), flights, 30)
    positions = []
    for frame in (0, 20):
        proc = subprocess.run(
            [chromium, *FLAGS, f"--user-data-dir={tmp_path / f'profile{frame}'}",
             "--enable-logging=stderr", "--v=0", "--dump-dom",
             f"file://{html}?frame={frame}"], capture_output=True, text=True, timeout=180,
            check=False)
        assert proc.returncode == 0, proc.stderr[-2000:]
        console = [line for line in proc.stderr.splitlines()
                   if "CONSOLE" in line.upper().replace("CONSOLE_", "")
                   and not any(b in line for b in BENIGN)]
        assert "Uncaught" not in proc.stderr and not console, console[:3]
        marker = proc.stdout.split('data-uav="', 1)[1].split('"', 1)[0]
        positions.append([float(v) for v in marker.split(",")])
        np.testing.assert_allclose(positions[-1], samples["uavs"][frame, 0], atol=1e-5)
    assert positions[0] != positions[1]
    shot = tmp_path / "shot.png"
    subprocess.run([chromium, *FLAGS, f"--user-data-dir={tmp_path / 'profile-shot'}",
                    f"--screenshot={shot}", "--window-size=800,700", f"file://{html}?frame=10"],
                   capture_output=True, timeout=180, check=True)
    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.std() > 5


def test_3d_viewer_draws_spheres_as_spheres_and_the_no_fly_zones() -> None:
    """A mobile threat with a z is a sphere (a mesh around its centre, moving with it), one
    without a column; the no-fly polygons stand as walls over the whole band."""
    from uavplan.model.scenario import scenario_from_dict
    from uavplan.viz.view3d import figure3d

    data = SET1.model_dump(mode="json") | {
        "mobile_threats": [{"center": [12.0, 3.2, 3.0], "velocity": [-0.45, 0.3, 0.0],
                            "radius": 2.0},
                           {"center": [6.5, 15.5], "velocity": [0.3, -0.4], "radius": 2.5}],
        "no_fly_zones": [{"polygon": [[16.0, 1.0], [19.0, 1.0], [19.0, 4.0]]}]}
    scenario = scenario_from_dict(data)
    path = timed(scenario, [scenario.start, [11.2, 9.4, 3.0], scenario.goal])
    figure = figure3d(World.from_scenario(scenario.model_copy(update={"name": "<b>$x$"})),
                      solo_flight(path, "aco-apf"), "aco-apf", frames=3)
    assert figure.layout.title.text == "&lt;b&gt;&#36;x&#36;: aco-apf"  # plain text in plotly
    by_name = {trace.name: trace for trace in figure.data}
    sphere = by_name["mobile threats (spheres)"]
    points = np.column_stack([sphere.x, sphere.y, sphere.z])
    np.testing.assert_allclose(np.linalg.norm(points - [12.0, 3.2, 3.0], axis=1), 2.0)
    assert len(sphere.i) == len(sphere.j) == len(sphere.k) > 0
    column = by_name["mobile threats (columns)"]
    assert [v for v in column.x if v is not None] == [6.5, 6.5]  # the sphere is no column
    later = figure.frames[-1].data[3]
    assert later.name == "mobile threats (spheres)" and min(later.x) < min(sphere.x)
    wall = by_name["no-fly zone"]
    assert {(x, y) for x, y in zip(wall.x, wall.y, strict=True)} == {
        (16.0, 1.0), (19.0, 1.0), (19.0, 4.0)}
    assert min(wall.z) <= 1.0 and max(wall.z) >= 5.0 and len(wall.i) == 6


@pytest.mark.parametrize(("ci", "code", "says"), [
    ("true", 1, "and CI=true: the browser viewer test must run"), ("", 0, "SKIPPED [1]")])
def test_the_browser_test_fails_in_ci_when_no_browser_can_run_it(ci, code, says) -> None:
    """Without chromium on the PATH the viewer test skips, but with CI=true it fails."""
    import os
    import sys

    env = {k: v for k, v in os.environ.items() if k != "CI"} | {
        "CI": ci, "PATH": os.path.dirname(sys.executable)}
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs",
         f"{__file__}::test_3d_viewer_in_headless_chromium"], capture_output=True, text=True,
        env=env, cwd=os.path.dirname(__file__), timeout=300, check=False)
    assert done.returncode == code and says in done.stdout, done.stdout[-2000:]
