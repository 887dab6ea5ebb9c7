"""Input files and scenario values: what is refused, in one line, and what is accepted (issues
"Found by trying it as a new user and as an attacker" and "Silent wrongs, leaks and unbounded
work", the input side)."""

from __future__ import annotations

import copy
import json
import math
import os
import warnings
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from conftest import base_dict
from uavplan import ScenarioError, bundled_scenario, bundled_scenarios, load_scenario
from uavplan.cli.main import main
from uavplan.errors import GLIMPSE_CHARS, ParameterError
from uavplan.evaluation.evaluate import evaluate
from uavplan.model.fields import MAX_MAGNITUDE, MIN_THREAT_RADIUS
from uavplan.model.files import CONFINE_ENV, read_text, regular_file
from uavplan.model.scenario import ClimbLimitWarning, scenario_from_dict, scenario_json_schema
from uavplan.world.core import Problem, World

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ORIGIN = {"lat": 52.0, "lon": 5.0, "alt": 10.0}


def _geo(**changes) -> dict:
    """A geographic scenario about ``ORIGIN`` (a 600 m × 400 m map)."""
    return {"name": "geo", "geo_origin": ORIGIN,
            "map": {"xmin": 0, "xmax": 600, "ymin": 0, "ymax": 400},
            "start": [10.0, 10.0], "goal": [590.0, 390.0],
            "grid": {"resolution": 10.0, "frame": "map"}} | changes


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(argv)
    out, err = capsys.readouterr()
    return int(info.value.code), out, err


# -- regular files ------------------------------------------------------------------------------

def test_a_fifo_is_refused_before_it_is_opened(tmp_path) -> None:
    fifo = tmp_path / "zones.geojson"
    os.mkfifo(fifo)
    with pytest.raises(ScenarioError, match="is not a regular file"):
        read_text(fifo, "zone file")
    with pytest.raises(ScenarioError, match=r"s\.yaml: terrain\.file: heightmap is not a "
                                            "regular file"):
        regular_file(fifo, "heightmap", "s.yaml", "terrain.file")
    assert regular_file(EXAMPLES / "belief.yaml") == EXAMPLES / "belief.yaml"


# -- GeoJSON zones and tracks -------------------------------------------------------------------

def _zones(tmp_path: Path, document: object | str) -> dict:
    (tmp_path / "zones.geojson").write_text(
        document if isinstance(document, str) else json.dumps(document))
    return _geo(no_fly_zones=[{"file": "zones.geojson"}])


@pytest.mark.parametrize(("document", "problem"), [
    ({"type": "Polygon", "coordinates": []}, "polygon 0: a polygon needs an exterior ring"),
    ({"type": "MultiPolygon", "coordinates": [[]]}, "polygon 0: a polygon needs an exterior"),
    ({"type": "FeatureCollection", "features": 5}, "FeatureCollection.features: must be a list"),
    ({"type": "GeometryCollection", "geometries": True},
     "GeometryCollection.geometries: must be a list"),
    ({"type": "Polygon", "coordinates": [[[5.0, 52.0], [5.001, 52.0]]]},
     "rings must be lists of at least 3"),
    ('{"type": "Polygon", "coordinates": [[[5.0, 52.0], [5.001, 52.0], [5.001, 1e400]]]}',
     "lon must be in [-180, 180] and lat in [-90, 90]"),
    ('{"type": "Polygon", "coordinates": [[[5.0, 52.0], [5.001, 52.0], [Infinity, 52.1]]]}',
     "Infinity is not a number"),
    ('{"type": ' + "[" * 200_000 + "]" * 200_000 + "}", "JSON nested too deep"),
    ({"type": "Polygon", "coordinates": [[[5.0, 52.001], [5.0, 52.002], [5.0, 52.003]]]},
     "no_fly_zones[0]: must be a simple polygon with positive area"),
    ({"type": "Polygon", "coordinates": [[[5.0, 52.0], [5.001, True], [5.001, 52.1]]]},
     "a position is a list of numbers, not of strings or booleans"),
    ({"type": "Polygon", "coordinates": [[[5.0, 52.0], ["5.001", 52.0], [5.001, 52.1]]]},
     "a position is a list of numbers, not of strings or booleans"),
    ('{"type": "Polygon", "coordinates": [[[1' + "0" * 400 + ', 52.0], [5.001, 52.0], '
     '[5.001, 52.1]]]}', "an integer of 401 digits is larger than any number"),
])
def test_a_bad_zone_file_is_one_line(tmp_path, document, problem) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning of pymap3d on the way
        with pytest.raises(ScenarioError) as info:
            scenario_from_dict(_zones(tmp_path, document), "s.yaml", tmp_path)
    assert problem in str(info.value) and "\n" not in str(info.value)


def test_a_sliver_zone_is_refused_and_a_thin_one_kept() -> None:
    sliver = [[0.0, 0.0], [100.0, 1e-9], [200.0, 0.0]]
    with pytest.raises(ScenarioError, match=r"no_fly_zones\[0\]: is degenerate: its points "
                                            r"are \(nearly\) collinear"):
        scenario_from_dict(base_dict() | {"no_fly_zones": [{"polygon": sliver}]})
    thin = [[2.0, 2.0], [8.0, 2.0], [8.0, 2.001], [2.0, 2.001]]
    assert scenario_from_dict(base_dict() | {"no_fly_zones": [{"polygon": thin}]}).no_fly_zones


def _track(tmp_path: Path, text: str, name: str = "track.csv", **scenario) -> dict:
    (tmp_path / name).write_text(text)
    return _geo(mobile_threats=[{"track": name, "radius": 20.0}], **scenario)


@pytest.mark.parametrize(("text", "name", "problem"), [
    ("t,lat,lon\n0,200,5.0\n", "track.csv", "report 0: lat must be in [-90, 90]"),
    ("t,lat,lon\n0,52.0,999\n", "track.csv", "report 0: lat must be in [-90, 90] and lon"),
    ("t,lat,lat,lon\n0,52.0,53.0,5.0\n", "track.csv", "header: column 'lat' appears more"),
    ("t,lat,lon\n0," + "1" * 200_000 + ",5\n", "track.csv", "not CSV: field larger than"),
    ("t,lat,lon\n0,52.0,nan\n", "track.csv", "report 0.lon: must be a finite number"),
    ("t,lat,lon\n0,52.0,5.0\n1_000,52.0,5.0\n", "track.csv", "track.csv:3: t, lat, lon must be"),
    # the open quote in an ignored column swallowed the reports after it
    ('t,lat,lon,note\n0,52.0,5.0,"a\n1,52.1,5.0,b\n', "track.csv",
     "not CSV: unexpected end of data"),
    ('t,lat,lon\n0,"52.0"1,5.0\n', "track.csv", "not CSV: ',' expected after '\"'"),
    (json.dumps({"features": [{"properties": {"t": "0"}, "geometry": {
        "coordinates": [5.0, 52.0]}}]}), "track.geojson", "report 0.t: must be a finite number"),
    (json.dumps({"features": [{"properties": {"t": True}, "geometry": {
        "coordinates": [5.0, 52.0]}}]}), "track.geojson", "report 0.t: must be a finite number"),
    ('{"features": ' + "[" * 100_000 + "]" * 100_000 + "}", "track.geojson", "nested too deep"),
    (json.dumps({"features": 5}), "track.geojson", "features: a GeoJSON track is a"),
    ("t,lat,lon\n0,52.0,5.0\n1e300,52.0,5.0\n", "track.csv",
     "track.csv: report 1: t in the map must be within ±1e+12 s (got 1e+300)"),
    ("t,lat,lon\n0,52.0,5.0\n1e-300,52.001,5.0\n", "track.csv",
     "past the last report (at the last two reports' velocity): x in the map must be within"),
    ("t,lat,lon\n" + "".join(f"{i},52.0,5.0\n" for i in range(10_000)), "track.csv",
     "a track may have at most 10,000 reports, its prediction included (got 10000)"),
    ('{"features": [{"properties": {"t": 1' + "0" * 400 + '}, "geometry": {"coordinates": '
     '[5.0, 52.0]}}]}', "track.geojson", "an integer of 401 digits is larger than any number"),
])
def test_a_bad_track_is_one_line_naming_the_field(tmp_path, text, name, problem) -> None:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(_track(tmp_path, text, name), "s.yaml", tmp_path)
    assert problem in str(info.value) and "\n" not in str(info.value)


def test_a_track_that_is_not_a_track_shows_only_a_glimpse_of_it(tmp_path) -> None:
    secret = "root:*:20228:0:99999:7:::"
    with pytest.raises(ScenarioError, match="a CSV track needs columns t, lat, lon") as info:
        scenario_from_dict(_track(tmp_path, secret + "\nmore\n"), "s.yaml", tmp_path)
    assert secret not in str(info.value) and secret[:GLIMPSE_CHARS] in str(info.value)


def test_a_csv_with_a_byte_order_mark_is_read(tmp_path, capsys) -> None:
    scenario = scenario_from_dict(_track(tmp_path, "\ufefft,lat,lon\n0,52.0,5.0\n"), "s.yaml",
                                  tmp_path)
    assert len(scenario.mobile_threats[0].trajectory) == 1
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(base_dict() | {
        "static_threats": [], "mobile_threats": []}))
    (tmp_path / "path.csv").write_text("\ufeffx,y\n1,1\n9,8\n", encoding="utf-8")
    code, out, err = _run(["evaluate", str(tmp_path / "s.yaml"), str(tmp_path / "path.csv")],
                          capsys)
    assert code == 0 and "total_cost" in out, err


def _band(**altitude) -> dict:
    return {"min": 0.0, "max": 300.0, "resolution": 10.0} | altitude


def test_a_track_altitude_makes_a_sphere_in_3d_and_is_not_used_in_2d(tmp_path) -> None:
    text = "t,lat,lon,alt\n0,52.001,5.002,110\n10,52.0012,5.0022,130\n"
    three = scenario_from_dict(_track(tmp_path, text, altitude=_band()), "s.yaml", tmp_path)
    trajectory = three.mobile_threats[0].trajectory
    # AMSL less geo_origin.alt; the prediction knot climbs on at the last leg's rate
    assert [p[3] for p in trajectory] == pytest.approx([100.0, 120.0, 1320.0])
    two = scenario_from_dict(_track(tmp_path, text), "s.yaml", tmp_path)
    assert {len(p) for p in two.mobile_threats[0].trajectory} == {3}


def test_prediction_s_must_be_a_number(tmp_path) -> None:
    data = _track(tmp_path, "t,lat,lon\n0,52.0,5.0\n")
    data["mobile_threats"][0]["prediction_s"] = True
    with pytest.raises(ScenarioError, match=r"mobile_threats\[0\]\.prediction_s: must be"):
        scenario_from_dict(data, "s.yaml", tmp_path)


# -- paths a scenario names ---------------------------------------------------------------------

def _outside(tmp_path: Path) -> Path:
    """A scenario in ``tmp_path/inner`` whose zone file lies one folder up."""
    inner = tmp_path / "inner"
    inner.mkdir()
    (tmp_path / "zones.geojson").write_text(json.dumps(
        {"type": "Polygon", "coordinates": [[[5.001, 52.001], [5.002, 52.001], [5.002, 52.002]]]}))
    file = inner / "s.yaml"
    file.write_text(yaml.safe_dump(_geo(no_fly_zones=[{"file": "../zones.geojson"}])))
    return file


def test_relative_paths_resolve_from_the_scenario_and_can_be_confined(tmp_path, capsys,
                                                                       monkeypatch) -> None:
    file = _outside(tmp_path)
    assert len(load_scenario(file).no_fly_zones) == 1
    with pytest.raises(ScenarioError, match=r"no_fly_zones\[0\]\.file: names a file outside "
                                            "the scenario's folder"):
        load_scenario(file, confine=True)
    (file.parent / "link.geojson").symlink_to(tmp_path / "zones.geojson")
    data = _geo(no_fly_zones=[{"file": "link.geojson"}])
    with pytest.raises(ScenarioError, match="outside the scenario's folder"):
        scenario_from_dict(data, "s.yaml", file.parent, confine=True)
    monkeypatch.delenv(CONFINE_ENV, raising=False)
    code, _, err = _run(["validate", "--confine-paths", str(file)], capsys)
    assert code == 2 and "outside the scenario's folder" in err and err.count("\n") == 1
    assert CONFINE_ENV not in os.environ  # the flag holds for its command only
    assert _run(["validate", str(file)], capsys)[0] == 0


# -- scenario values ----------------------------------------------------------------------------

def test_a_climb_limit_that_leaves_no_climb_warns_with_a_resolution_that_works(capsys) -> None:
    from uavplan.world.lattice import build_lattice

    data = _geo(altitude=_band(max_climb_angle=20.0))
    del data["geo_origin"]
    with pytest.warns(ClimbLimitWarning, match=r"altitude\.max_climb_angle: 20° leaves no "
                                               r"climbing move: the shallowest is 35\.3°.* at "
                                               r"most 5\.147 m") as caught:
        scenario = scenario_from_dict(data, "s.yaml")
    assert len(caught) == 1 and not any(build_lattice(scenario).offsets[:, 2] > 0)
    data["altitude"]["resolution"] = 5.147
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scenario = scenario_from_dict(data, "s.yaml")
    assert any(build_lattice(scenario).offsets[:, 2] > 0)
    for name in bundled_scenarios():  # the shipped limits all leave moves
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            load_scenario(bundled_scenario(name))


def test_the_command_line_shows_the_climb_warning_as_one_line(tmp_path, capsys) -> None:
    file = tmp_path / "s.yaml"
    data = _geo(altitude=_band(max_climb_angle=20.0))
    del data["geo_origin"]
    file.write_text(yaml.safe_dump(data))
    code, out, err = _run(["validate", str(file)], capsys)
    assert code == 0 and out == "ok: geo\n"
    assert err.count("\n") == 1 and err.startswith("uavplan: warning: ") and "5.147 m" in err


def test_the_climb_check_uses_the_lattice_spacing() -> None:
    from uavplan.world.lattice.grid import aligned_spacing

    for name in bundled_scenarios():
        scenario = load_scenario(bundled_scenario(name))
        aligned = scenario.model_copy(update={"grid": scenario.grid.model_copy(
            update={"frame": "aligned"})})
        assert aligned.horizontal_spacing == pytest.approx(aligned_spacing(aligned), rel=1e-12)


def test_a_complex_geotiff_is_refused(tmp_path) -> None:
    rasterio = pytest.importorskip("rasterio")
    from affine import Affine

    from uavplan.model.terrain import load_heightmap

    file = tmp_path / "dem.tif"
    with rasterio.open(file, "w", driver="GTiff", height=3, width=4, count=1,
                       dtype="complex64", crs="EPSG:32632",
                       transform=Affine(10.0, 0.0, 500000.0, 0.0, -10.0, 5000030.0)) as out:
        out.write(np.full((3, 4), 1 + 2j, dtype=np.complex64), 1)
    with pytest.raises(ScenarioError, match="a heightmap must hold real numbers"):
        load_heightmap(file)


def test_the_scenario_is_immutable_all_the_way_down() -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    for sequence in (scenario.static_threats, scenario.mobile_threats, scenario.no_fly_zones):
        assert isinstance(sequence, tuple)
    with pytest.raises(AttributeError):
        scenario.static_threats.append(scenario.static_threats[0])  # type: ignore[attr-defined]
    zone = scenario_from_dict(base_dict() | {"no_fly_zones": [
        {"polygon": [[2, 2], [3, 2], [3, 3]], "holes": []}]}).no_fly_zones[0]
    assert isinstance(zone.polygon, tuple) and isinstance(zone.holes, tuple)
    moving = scenario_from_dict(base_dict() | {"mobile_threats": [
        {"trajectory": [[0, 1, 1], [5, 2, 2]], "radius": 1.0}]}).mobile_threats[0]
    assert isinstance(moving.trajectory, tuple)
    again = scenario_from_dict(scenario.model_dump(mode="json"))
    assert again == scenario


@pytest.mark.parametrize(("option", "value"), [("sensing_range", math.nan),
                                               ("deviation", math.nan),
                                               ("replan_every", math.nan)])
def test_simulate_refuses_nan_options(option, value) -> None:
    from uavplan.experiments.simulate import simulate
    from uavplan.planners import get_planner

    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    with pytest.raises(ParameterError, match=f"{option}: must be a number"):
        world = World.from_scenario(scenario)
        simulate(world, world, get_planner("astar"), **{option: value})


def test_simulate_bounds_the_flight_of_a_very_slow_uav() -> None:
    from uavplan.experiments.simulate import MAX_STEPS, simulate
    from uavplan.planners import get_planner

    slow = scenario_from_dict(copy.deepcopy(base_dict()) | {"uav": {"speed": 1e-6}})
    with pytest.raises(ParameterError, match=f"max_time: .* over {MAX_STEPS:,} steps"):
        simulate(World.from_scenario(slow), World.from_scenario(slow), get_planner("astar"))


# -- the schema ---------------------------------------------------------------------------------

def _shipped_scenarios() -> list[Path]:
    files = [bundled_scenario(name) for name in bundled_scenarios()]
    files += [f for f in sorted(EXAMPLES.rglob("*.yaml")) if "planners" not in yaml.safe_load(
        f.read_text())]  # a bench config names planners; a scenario does not
    return files


@pytest.mark.parametrize("file", _shipped_scenarios(), ids=lambda f: f.name)
def test_every_shipped_scenario_validates_against_the_schema(file) -> None:
    jsonschema.Draft202012Validator(scenario_json_schema()).validate(
        yaml.safe_load(file.read_text()))
    load_scenario(file)


def test_the_schema_holds_the_geographic_forms_and_only_them() -> None:
    validator = jsonschema.Draft202012Validator(scenario_json_schema())
    document = _geo(start={"lat": 52.0, "lon": 5.0},
                    static_threats=[{"center": {"lat": 52.001, "lon": 5.001}, "radius": 5.0}],
                    mobile_threats=[{"track": "t.csv", "radius": 5.0, "prediction_s": 60}],
                    no_fly_zones=[{"file": "zones.geojson"}])
    validator.validate(document)
    for bad in ({"start": {"lat": 52.0, "lon": 5.0, "x": 1}}, {"start": {"lat": 91, "lon": 5}},
                {"no_fly_zones": [{"file": "z.geojson", "extra": 1}]}):
        assert not validator.is_valid(document | bad)


@pytest.mark.parametrize(("change", "message"), [
    ({"map": None}, "map: give map bounds or an occupancy grid"),
    ({"mobile_threats": [{"trajectory": [], "radius": 1.0}]},
     "a trajectory needs at least one [t, x, y] point"),
    ({"mobile_threats": [{"center": [1, 1], "trajectory": [[0, 1, 1]], "radius": 1.0}]},
     "give either center (with velocity) or trajectory, not both"),
    ({"mobile_threats": [{"radius": 1.0}]}, "give center (with velocity) or trajectory"),
    ({"name": "two\nlines"}, "name: must be one line of text"),
    ({"name": "x\u2028y"}, "name: must be one line of text"),
    ({"name": "ends in a newline\n"}, "name: must be one line of text"),
])
def test_the_schema_refuses_what_the_loader_refuses(change, message) -> None:
    """Choices between fields and the one-line name are in the schema too: a document the
    schema passed was refused on loading (and a scenario without map or occupancy named no
    field)."""
    document = {k: v for k, v in (base_dict() | change).items() if v is not None}
    assert not jsonschema.Draft202012Validator(scenario_json_schema()).is_valid(document)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(document, "s.yaml")
    assert str(info.value).startswith("s.yaml: ") and message in str(info.value)


@pytest.mark.parametrize("threat", [
    {"trajectory": [[0, 5, 5]], "velocity": None, "radius": 1.0},
    {"trajectory": [[0, 5, 5]], "center": None, "radius": 1.0},
    {"center": [5, 5], "trajectory": None, "radius": 1.0},
])
def test_the_schema_reads_a_null_field_as_not_given_as_the_loader_does(threat) -> None:
    document = base_dict() | {"mobile_threats": [threat], "occupancy": None}
    assert jsonschema.Draft202012Validator(scenario_json_schema()).is_valid(document)
    scenario_from_dict(document)


@pytest.mark.parametrize(("change", "message"), [
    ({"static_threats": [{"center": [1.0, 2.0], "radius": 0.01}] * 10_001},
     "static_threats: has more than the limit of 10,000 items"),
    ({"no_fly_zones": [{"polygon": [[1, 1], [2, 2]]}]},
     r"no_fly_zones[0].polygon: needs at least 3 items"),
    ({"no_fly_zones": [{"polygon": [[1, 1], [2, 2], [3]]}]},
     "no_fly_zones[0].polygon[2]: must be [x, y]"),
    ({"start": [1, 2, 3, 4]}, "start: must be [x, y]"),
])
def test_a_sequence_of_the_frozen_scenario_is_told_from_a_point(change, message) -> None:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(base_dict() | change)
    assert message in str(info.value)


def test_a_threat_radius_too_small_for_a_finite_cost_is_refused() -> None:
    """Eq. 9 charges a sample at a threat's centre T_k / (0.1 R_k)²: a radius of 1e-160 m made
    that infinite, and a path through it a 'success' of infinite cost whose JSON could not be
    written. Below MIN_THREAT_RADIUS the radius is refused by name; at it, with the largest
    weight, a path through the centre still costs a finite amount (T / (0.1 R)² · L / 5)."""
    threat = {"center": [2.0, 1.0], "velocity": [0.0, 0.0], "weight": MAX_MAGNITUDE}
    data = base_dict() | {"static_threats": []}
    with pytest.raises(ScenarioError, match=r"mobile_threats\[0\]\.radius: .*greater than"):
        scenario_from_dict(data | {"mobile_threats": [threat | {"radius": 1e-160}]})
    smallest = scenario_from_dict(data | {"mobile_threats": [threat | {
        "radius": MIN_THREAT_RADIUS}]})
    metrics = evaluate(Problem.from_scenario(smallest), np.array([[1.0, 1.0], [3.0, 1.0]]))
    expected = MAX_MAGNITUDE / (0.1 * MIN_THREAT_RADIUS) ** 2 * 2.0 / 5.0
    assert math.isfinite(metrics.threat_cost)
    assert metrics.threat_cost == pytest.approx(expected, rel=1e-12)


def test_an_error_found_after_loading_names_the_scenario_file(tmp_path, capsys) -> None:
    """The lattice guard and the aligned-layout check raise once the scenario is loaded,
    naming it by its ``name``; the command reports the file it was given, as it does for the
    errors found while loading."""
    file = tmp_path / "fine.yaml"
    file.write_text(yaml.safe_dump(base_dict() | {"grid": {"resolution": 1e-4,
                                                           "frame": "aligned"}}))
    code, out, err = _run(["plan", str(file), "--planner", "astar"], capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"{file}: grid.resolution: the lattice would have ")
    assert err.count("\n") == 1
    close = tmp_path / "close.yaml"
    close.write_text(yaml.safe_dump(base_dict() | {"goal": [1.00001, 1.0]}))
    code, out, err = _run(["plan", str(close), "--planner", "astar"], capsys)
    assert code == 2 and err.startswith(f"{close}: grid.resolution: start and goal are ")
    examples = Path(__file__).resolve().parents[1] / "examples"
    fleet = yaml.safe_load((examples / "fleet" / "crossing.yaml").read_text())
    fine_fleet = tmp_path / "fleet.yaml"
    fine_fleet.write_text(yaml.safe_dump(fleet | {"grid": {"resolution": 1e-4, "frame": "map"}}))
    code, out, err = _run(["plan", str(fine_fleet), "--planner", "astar"], capsys)
    assert code == 2 and err.startswith(f"{fine_fleet} (vehicle a): grid.resolution: ")


def test_an_export_refusal_names_the_scenario_file(tmp_path, capsys) -> None:
    """``export`` loads its scenario through the result file; a refusal about the scenario
    (no geo_origin for a KML file) names that scenario file, as ``plan`` names its own."""
    file = tmp_path / "s.yaml"
    file.write_text(yaml.safe_dump(base_dict()))
    run = tmp_path / "run"
    assert _run(["plan", str(file), "--planner", "astar", "--out", str(run)], capsys)[0] == 0
    code, out, err = _run(["export", str(run / "result.json"), "-o", str(tmp_path / "x.kml")],
                          capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(f"{run / '..' / 's.yaml'}: geo_origin: a kml export needs"), err
    code, out, err = _run(["export", str(run / "result.json"), "--scenario", str(file), "-o",
                           str(tmp_path / "x.kml")], capsys)
    assert code == 2 and out == "" and err.startswith(f"{file}: geo_origin: "), err


# -- occupancy files ----------------------------------------------------------------------------

def _occupancy_error(tmp_path: Path, name: str, fmt: str, capsys) -> str:
    """The one line ``uavplan validate`` prints for a scenario over the occupancy file
    ``name`` (exit code 2 asserted)."""
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "name": "g", "start": [0.5, 0.5], "goal": [2.5, 2.5],
        "occupancy": {"file": name, "format": fmt}}))
    with pytest.raises(SystemExit) as info:
        main(["validate", str(tmp_path / "s.yaml")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and len(err.strip().splitlines()) == 1
    return err


def test_an_empty_npy_occupancy_grid_is_bad_input_not_an_interrupt(tmp_path, capsys) -> None:
    """numpy raises EOFError on an empty .npy, which click reported as an abort: exit 130
    and nothing printed."""
    (tmp_path / "g.npy").write_bytes(b"")
    assert "g.npy: cannot read .npy: the file is empty" in _occupancy_error(
        tmp_path, "g.npy", "npy", capsys)


def test_an_occupancy_grid_with_nan_is_refused(tmp_path, capsys) -> None:
    np.save(tmp_path / "g.npy", np.array([[0.0, np.nan, 0.0]] * 3))
    assert "must hold finite numbers" in _occupancy_error(tmp_path, "g.npy", "npy", capsys)


def test_a_16_bit_occupancy_image_is_thresholded_at_half_its_range(tmp_path) -> None:
    """A 30 % grey wall in a 16-bit image is dark, so blocked, as in an 8-bit one (Pillow's
    8-bit conversion clipped it to white)."""
    from PIL import Image

    from uavplan.model.occupancy import load_occupancy

    for name, dtype, grey, white in (("w16.png", np.uint16, 20000, 65535),
                                     ("w8.png", np.uint8, 78, 255)):
        pixels = np.full((3, 3), white, dtype=dtype)
        pixels[:, 1] = grey
        Image.fromarray(pixels).save(tmp_path / name)
        np.testing.assert_array_equal(load_occupancy(tmp_path / name, "png"),
                                      [[False, True, False]] * 3)


def test_a_float_occupancy_image_is_refused_naming_its_mode(tmp_path, capsys) -> None:
    from PIL import Image

    Image.fromarray(np.zeros((3, 3), dtype=np.float32)).save(tmp_path / "g.tiff")
    assert "an occupancy image must be black and white, 8-bit or 16-bit grey" in (
        _occupancy_error(tmp_path, "g.tiff", "png", capsys))


def test_an_eof_error_of_any_reader_is_bad_input(tmp_path, capsys, monkeypatch) -> None:
    """click turns an EOFError into an abort, which the command line read as Ctrl-C."""
    import uavplan.model.occupancy as occupancy

    def cut_short(path: Path) -> np.ndarray:
        raise EOFError("no data left in file")

    monkeypatch.setattr(occupancy, "_read_npy", cut_short)
    occupancy._load_cached.cache_clear()
    np.save(tmp_path / "g.npy", np.zeros((3, 3)))
    assert _occupancy_error(tmp_path, "g.npy", "npy", capsys) == (
        "uavplan: an input ended unexpectedly: no data left in file\n")
