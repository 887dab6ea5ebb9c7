"""Scenario files: formats, strict validation and one-line errors (docs/model.md §1)."""

from __future__ import annotations

import copy
import json

import jsonschema
import pytest

from conftest import base_dict
from uavplan import ScenarioError, bundled_scenario, bundled_scenarios, load_scenario
from uavplan.model.scenario import scenario_json_schema
from uavplan.planners import get_planner
from uavplan.world.core import Query, World


def test_all_bundled_scenarios_load_and_describe_their_origin() -> None:
    names = bundled_scenarios(dimensions=2)
    assert {f"paper-set{i}-{kind}" for i in (1, 2, 3) for kind in ("mixed", "mobile")} <= set(
        names)
    for name in names:
        scenario = load_scenario(bundled_scenario(name))
        assert scenario.name == name
        assert "unpublished" in scenario.description
        assert len(scenario.mobile_threats) >= 2


def test_paper_sets_have_the_described_threat_counts() -> None:
    counts = {name: len(load_scenario(bundled_scenario(name)).static_threats)
              for name in bundled_scenarios()}
    assert counts["paper-set1-mixed"] == 9
    assert counts["paper-set2-mixed"] == 11
    assert counts["paper-set1-mobile"] == counts["paper-set2-mobile"] == 0
    for i in (1, 2, 3):
        mixed = load_scenario(bundled_scenario(f"paper-set{i}-mixed"))
        mobile = load_scenario(bundled_scenario(f"paper-set{i}-mobile"))
        assert mixed.mobile_threats == mobile.mobile_threats


@pytest.mark.parametrize("suffix", [".yaml", ".json", ".toml"])
def test_the_same_scenario_reads_from_each_format(tmp_path, suffix) -> None:
    data = base_dict()
    path = tmp_path / f"s{suffix}"
    if suffix == ".json":
        path.write_text(json.dumps(data))
    elif suffix == ".yaml":
        import yaml

        path.write_text(yaml.safe_dump(data))
    else:
        path.write_text(
            'schema_version = 1\nname = "tiny"\nstart = [1.0, 1.0]\ngoal = [9.0, 8.0]\n'
            'time_model = "distance"\n'
            "[map]\nxmin = 0.0\nxmax = 10.0\nymin = 0.0\nymax = 10.0\n"
            "[uav]\nspeed = 1.0\nradius = 0.0\n[grid]\nresolution = 0.5\nframe = \"aligned\"\n"
            "[costs]\nfuel_weight = 1.0\n"
            "[[static_threats]]\ncenter = [5.0, 4.5]\nradius = 1.0\ninfluence = 1.0\n"
            "[[mobile_threats]]\ncenter = [6.0, 1.0]\nvelocity = [0.0, 0.5]\nradius = 2.0\n")
    scenario = load_scenario(path)
    assert scenario.static_threats[0].radius == 1.0
    assert scenario.mobile_threats[0].velocity == (0.0, 0.5)


def test_yaml_reads_numbers_with_an_exponent_as_json_does(write_scenario) -> None:
    """YAML 1.1 (PyYAML's) reads 2e1 and 1e-1 as strings; a scenario reads them as the
    numbers JSON and YAML 1.2 make of them. A quoted "1e5" stays a name, and an unquoted one
    is a number, as YAML 1.2 reads it, which a name refuses."""
    import yaml

    text = yaml.safe_dump(base_dict()).replace("speed: 1.0", "speed: 2e1").replace(
        "resolution: 0.5", "resolution: 5E-1")
    scenario = load_scenario(write_scenario(text.replace("name: tiny", "name: '1e5'")))
    assert scenario.uav.speed == 20.0 and scenario.grid.resolution == 0.5
    assert scenario.name == "1e5"
    assert "name: Input should be a valid string (got 100000.0)" in _error(
        write_scenario, text.replace("name: tiny", "name: 1e5"))


def _error(write_scenario, data, suffix=".yaml") -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario(write_scenario(data, suffix))
    text = str(info.value)
    assert "\n" not in text
    return text


def _mutated(path: list, value=None, delete: bool = False) -> dict:
    data = copy.deepcopy(base_dict())
    node = data
    for key in path[:-1]:
        node = node[key]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


MALFORMED = [
    (["uav", "speed"], -1.0, "uav.speed"),
    (["uav", "speed"], "fast", "uav.speed"),
    (["uav", "speed"], 0.0, "uav.speed"),
    (["uav", "radius"], -0.1, "uav.radius"),
    (["uav", "wingspan"], 2.0, "uav.wingspan"),
    (["grid", "resolution"], 0.0, "grid.resolution"),
    (["grid", "resolution"], 50.0, "grid.resolution"),
    (["grid", "resolution"], 1e-200, "grid.resolution: is too fine"),
    (["grid", "frame"], "polar", "grid.frame"),
    (["map", "xmax"], -5.0, "map"),
    (["map", "ymin"], 11.0, "map"),
    (["start"], [1.0], "start"),
    (["start"], [-1.0, 1.0], "start"),
    (["goal"], [9.0, 30.0], "goal"),
    (["goal"], "north", "goal"),
    (["time_model"], "warp", "time_model"),
    (["costs", "fuel_weight"], -1.0, "costs.fuel_weight"),
    (["schema_version"], 7, "schema_version"),
    (["name"], "", "name"),
    (["name"], "two\nlines", "name: must be one line of text, without control characters"),
    (["name"], "two\u2028lines", "name: must be one line of text"),
    (["fleet"], {"uavs": []}, "fleet.uavs: needs at least 1 vehicle"),
    (["fleet"], {"uavs": None}, "fleet.uavs: needs at least 1 vehicle"),
    (["colour"], "red", "colour"),
    (["static_threats", 0, "radius"], -1.0, "static_threats[0].radius"),
    (["static_threats", 0, "center"], [1.0, 2.0, 3.0], "static_threats[0].center"),
    (["static_threats", 0, "influence"], -2.0, "static_threats[0].influence"),
    (["static_threats", 0, "height"], 2.0, "static_threats[0].height"),
    (["mobile_threats", 0, "radius"], 0.0, "mobile_threats[0].radius"),
    (["mobile_threats", 0, "core_radius"], -1.0, "mobile_threats[0].core_radius"),
    (["mobile_threats", 0, "weight"], -1.0, "mobile_threats[0].weight"),
    (["mobile_threats", 0, "trajectory"], [[0, 1, 1], [2, 2, 2]], "mobile_threats[0]"),
    (["mobile_threats", 0], {"radius": 1.0}, "mobile_threats[0]"),
    (["mobile_threats", 0], {"trajectory": [[0, 1, 1], [0, 2, 2]], "radius": 1.0},
     "mobile_threats[0].trajectory"),
    (["mobile_threats", 0], {"trajectory": [[3, 1, 1], [1, 2, 2]], "radius": 1.0},
     "mobile_threats[0].trajectory"),
    (["geo_origin"], {"lat": 91.0, "lon": 0.0}, "geo_origin.lat"),
    (["geo_origin"], {"lat": 0.0, "lon": -181.0}, "geo_origin.lon"),
    (["occupancy"], {"file": "missing.map", "format": "movingai"}, "occupancy.file"),
    (["occupancy"], {"file": "x.map", "format": "bmp"}, "occupancy.format"),
]


@pytest.mark.parametrize(("path", "value", "field"), MALFORMED,
                         ids=[m[2] + "=" + repr(m[1])[:20] for m in MALFORMED])
def test_each_malformed_field_is_named_in_one_line(write_scenario, path, value, field) -> None:
    text = _error(write_scenario, _mutated(path, value))
    assert text.startswith(str(write_scenario({}).parent))
    assert f": {field}" in text


def test_missing_required_field_is_named(write_scenario) -> None:
    assert ": start: Field required" in _error(write_scenario, _mutated(["start"], delete=True))


def test_nan_and_infinity_are_refused(write_scenario) -> None:
    text = _error(write_scenario, "schema_version: 1\nname: x\nmap: {xmin: 0, xmax: .nan, "
                                  "ymin: 0, ymax: 1}\nstart: [0.5, 0.5]\ngoal: [0.6, 0.6]\n")
    assert "map.xmax" in text
    text = _error(write_scenario, '{"name": "x", "map": {"xmin": 0, "xmax": Infinity, '
                                  '"ymin": 0, "ymax": 1}, "start": [0.5, 0.5], '
                                  '"goal": [0.6, 0.6]}', ".json")
    assert "Infinity" in text


@pytest.mark.parametrize(("text", "where"), [
    ('{"name": "Infinity",\n "start": [NaN, 1]}', ":2:12: JSON: NaN is not a number"),
    ('{"name": "x", "start": [1, -Infinity]}', ":1:28: JSON: -Infinity is not a number"),
])
def test_a_json_nan_or_infinity_is_refused_at_its_line_and_column(write_scenario, text,
                                                                  where) -> None:
    """json reports no position for a constant its hook refuses; the error finds the token
    outside the document's strings."""
    assert where in _error(write_scenario, text, ".json")


def test_duplicate_keys_are_refused_in_yaml_and_json(write_scenario) -> None:
    text = _error(write_scenario, "name: a\nname: b\n")
    assert "duplicate key 'name'" in text and ":2:1:" in text
    assert "duplicate key 'name'" in _error(write_scenario, '{"name": "a", "name": "b"}', ".json")


def test_a_list_as_a_key_and_a_huge_integer_are_one_line_each(write_scenario) -> None:
    text = _error(write_scenario, "name: x\n? [1, 2]\n: 2\n")
    assert ":2:3: YAML syntax: a key must be a name or a number, not list" in text
    huge = '{"name": "x", "start": [' + "1" * 5000 + ", 1]}"
    assert _error(write_scenario, huge, ".json").endswith(
        "JSON: a number has more digits than the 4,300 an integer may have")


@pytest.mark.parametrize(("text", "suffix", "where"), [
    ("name: x\nstart: [1" + "0" * 400 + ", 1]\n", ".yaml", ":2:9: "),
    ('{"name": "x", "start": [1' + "0" * 400 + ", 1]}", ".json", ":1:25: JSON: "),
    ('name = "x"\nstart = [1' + "0" * 400 + ", 1]\n", ".toml", ": start[0]: "),
])
def test_an_integer_beyond_any_float_is_one_line_where_it_is_written(write_scenario, text,
                                                                      suffix, where) -> None:
    """Below CPython's 4,300 digits an integer parses, but no float holds 10**400: it is
    refused where it is written, not by a conversion deep in the loader (a traceback)."""
    error = _error(write_scenario, text, suffix)
    assert error.endswith("an integer of 401 digits is larger than any number (about 1.8e308)")
    assert where in error and "\n" not in error


@pytest.mark.parametrize(("text", "suffix", "where"), [
    ("name: [unclosed\n", ".yaml", ":2:1:"),
    ('{"name": "x",\n  "start": [1, 2,]}', ".json", ":2:"),
    ('name = "x"\nstart = [1, 2\n', ".toml", ":3:"),
])
def test_syntax_errors_carry_line_and_column(write_scenario, text, suffix, where) -> None:
    message = _error(write_scenario, text, suffix)
    assert where in message and "syntax" in message


def test_missing_empty_and_unknown_files(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "nope.yaml")
    (tmp_path / "empty.yaml").write_text("  \n")
    with pytest.raises(ScenarioError, match="empty"):
        load_scenario(tmp_path / "empty.yaml")
    (tmp_path / "s.txt").write_text("name: x")
    with pytest.raises(ScenarioError, match="unknown scenario format"):
        load_scenario(tmp_path / "s.txt")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="mapping"):
        load_scenario(tmp_path / "list.yaml")


def test_json_schema_accepts_bundled_files_and_rejects_unknown_keys() -> None:
    import yaml

    schema = scenario_json_schema()
    validator = jsonschema.Draft202012Validator(schema)
    for name in bundled_scenarios():
        validator.validate(yaml.safe_load(bundled_scenario(name).read_text()))
    bad = base_dict() | {"colour": "red"}
    assert not validator.is_valid(bad)


def test_occupancy_scenario_takes_the_grid_extent(tmp_path) -> None:
    import numpy as np

    from uavplan.model.scenario import scenario_from_dict

    grid = np.zeros((4, 6), dtype=np.uint8)
    grid[1, 2] = 1
    np.save(tmp_path / "g.npy", grid)
    scenario = scenario_from_dict({"name": "occ", "start": [0.5, 0.5], "goal": [5.5, 3.5],
                                   "occupancy": {"file": "g.npy", "format": "npy",
                                                 "cell_size": 1.0}},
                                  "inline", base_dir=tmp_path)
    assert scenario.map is not None
    assert (scenario.map.xmax, scenario.map.ymax) == (6.0, 4.0)
    # a map within the grid is a part of it; one beyond it has cells nobody said are free
    inner = {"xmin": 1.0, "xmax": 6.0, "ymin": 0.0, "ymax": 4.0}
    part = scenario_from_dict({"name": "occ", "start": [1.5, 0.5], "goal": [5.5, 3.5],
                               "map": inner, "occupancy": {"file": "g.npy", "format": "npy"}},
                              "inline", base_dir=tmp_path)
    assert part.map.xmin == 1.0
    whole = scenario_from_dict({"name": "occ", "start": [0.15, 0.15], "goal": [1.65, 1.05],
                                "map": {"xmin": 0.0, "xmax": 1.8, "ymin": 0.0, "ymax": 1.2},
                                "occupancy": {"file": "g.npy", "format": "npy",
                                              "cell_size": 0.3}},
                               "inline", base_dir=tmp_path)  # 6 × 0.3 is 1.7999999999999998
    assert whole.map.xmax == 1.8
    with pytest.raises(ScenarioError, match="occupancy: the grid does not cover the map: its "
                                            "6 × 4 cells of 1 m span x, y"):
        scenario_from_dict({"name": "occ", "start": [0.5, 0.5], "goal": [5.5, 3.5],
                            "map": inner | {"xmax": 9.0},
                            "occupancy": {"file": "g.npy", "format": "npy"}},
                           "inline", base_dir=tmp_path)


def test_error_previews_are_short_and_cost_nothing_for_huge_values() -> None:
    from uavplan.errors import short_repr

    numbers = list(range(10**6))
    assert short_repr(numbers) == "[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16..."
    assert short_repr([numbers] * 1000).startswith("[[0, 1, 2, 3")
    assert short_repr({"a": "x" * 10**6}) == "{'a': '" + "x" * 50 + "..."
    assert short_repr([[1, 2], (3,), {"k": None}]) == "[[1, 2], (3,), {'k': None}]"
    assert short_repr(object()) == "<object>"


def test_start_and_goal_must_differ(write_scenario) -> None:
    with pytest.raises(ScenarioError, match="goal: is the start: there is no path to plan"):
        load_scenario(write_scenario(base_dict() | {"goal": [1.0, 1.0 + 1e-7]}))
    assert load_scenario(write_scenario(base_dict() | {"goal": [1.0, 1.001]})).goal == (1.0, 1.001)


def test_an_aligned_lattice_too_coarse_for_its_endpoints_is_one_line() -> None:
    """The aligned frame lays its lattice along SD with both as nodes (eq. 1): for a goal
    within h/2 of the start in plan (straight above it, in 3-D) an aligned planner refuses in
    one line naming grid.resolution, and a map-frame lattice plans it."""
    scenario = load_scenario(bundled_scenario("paper-set1-mixed-3d"))
    above = World.from_scenario(scenario).problem(Query((14.0, 12.0, 1.0), (14.0, 12.0, 3.0)))
    with pytest.raises(ScenarioError, match=r"grid.resolution: start and goal are 0 apart in "
                                            r"plan, under half the resolution"):
        get_planner("aco-apf").plan(above)
    result = get_planner("optimal", frame="map").plan(above)
    assert result.ok and result.path.waypoints[-1].tolist() == [14.0, 12.0, 3.0]


def test_a_file_that_is_no_npy_array_is_said_to_be_none(tmp_path) -> None:
    """A PNG named as an occupancy .npy: numpy takes its bytes for pickled objects; the error
    says the file is no array, never to load it unsafely."""
    from PIL import Image

    from uavplan.model.scenario import scenario_from_dict

    Image.new("L", (6, 4)).save(tmp_path / "grid.png")
    occupancy = {"name": "occ", "start": [0.5, 0.5], "goal": [5.5, 3.5],
                 "occupancy": {"file": "grid.png", "format": "npy", "cell_size": 1.0}}
    with pytest.raises(ScenarioError) as caught:
        scenario_from_dict(occupancy, "inline", base_dir=tmp_path)
    assert str(caught.value) == (f"{tmp_path / 'grid.png'}: not a .npy array (numpy.save of an "
                                 "array of numbers); pickled data is never loaded")
