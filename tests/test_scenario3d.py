"""The 3-D scenario schema: altitude, terrain, threat volumes and z; one-line errors naming
the field; 2-D scenarios unchanged."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from conftest import base_dict
from uavplan import ScenarioError, bundled_scenario, bundled_scenarios, load_scenario
from uavplan.model.scenario import scenario_from_dict

BAND = {"min": 10.0, "max": 100.0, "resolution": 10.0}


def load(**changes):
    data = copy.deepcopy(base_dict())
    data.update(changes)
    return scenario_from_dict(data)


@pytest.mark.parametrize(("changes", "message"), [
    ({"start": [1.0, 1.0, 5.0]},
     "start: must be [x, y]; a z needs the scenario's altitude block (got [1.0, 1.0, 5.0])"),
    ({"static_threats": [{"center": [5.0, 5.0], "radius": 1.0, "z_max": 3.0}]},
     "static_threats[0].z_max: a z needs the scenario's altitude block (got 3.0)"),
    ({"static_threats": [{"center": [5.0, 5.0], "radius": 1.0, "shape": "dome"}]},
     "static_threats[0]: a dome needs z_min"),
    ({"mobile_threats": [{"center": [5.0, 5.0, 1.0], "radius": 1.0}]},
     "mobile_threats[0].center: must be [x, y]; a z needs the scenario's altitude block"),
    ({"mobile_threats": [{"trajectory": [[0.0, 1.0, 1.0, 1.0]], "radius": 1.0}]},
     "mobile_threats[0].trajectory: must be [t, x, y] points"),
    ({"terrain": {"file": "x.npy"}}, "terrain: needs the scenario's altitude block"),
    ({"altitude": BAND, "start": [1.0, 1.0, 500.0]},
     "start: z lies outside the altitude band [10, 100]"),
    ({"altitude": BAND | {"min": 200.0}}, "altitude: min must be below max"),
    ({"altitude": BAND | {"resolution": 500.0}}, "altitude: resolution 500.0 is larger"),
    ({"altitude": BAND | {"resolution": 1e-300}}, "altitude: resolution 1e-300 is too fine"),
    ({"altitude": BAND | {"max_climb_angle": 95.0}}, "altitude.max_climb_angle:"),
    ({"altitude": BAND | {"climb_weight": -1.0}}, "altitude.climb_weight:"),
    ({"altitude": BAND, "static_threats": [
        {"center": [5.0, 5.0], "radius": 1.0, "z_min": 5.0, "z_max": 2.0}]},
     "static_threats[0]: z_min must be below z_max"),
    ({"altitude": BAND, "static_threats": [
        {"center": [5.0, 5.0], "radius": 1.0, "z_min": 5.0, "z_max": 9.0, "shape": "dome"}]},
     "static_threats[0]: a dome ends r above z_min"),
    ({"altitude": BAND, "mobile_threats": [
        {"center": [5.0, 5.0], "velocity": [0.0, 0.0, 1.0], "radius": 1.0}]},
     "mobile_threats[0]: velocity has a vz but center has no z"),
    ({"altitude": BAND, "mobile_threats": [
        {"trajectory": [[0.0, 1.0, 1.0, 1.0], [1.0, 2.0, 2.0]], "radius": 1.0}]},
     "trajectory points must all be [t, x, y] or all [t, x, y, z]"),
    ({"altitude": BAND, "start": [1.0, 1.0, 20.0], "goal": [1.0, 1.0, 20.0]},
     "goal: is the start"),
    ({"altitude": BAND, "terrain": {"file": "/no/such.npy"}},
     "terrain.file: heightmap not found"),
])
def test_schema_errors_are_one_line_naming_the_field(changes, message) -> None:
    with pytest.raises(ScenarioError) as info:
        load(**changes)
    text = str(info.value)
    assert message in text and "\n" not in text


def test_z_defaults_to_the_bottom_of_the_band_and_is_kept_when_given() -> None:
    scenario = load(altitude=BAND, goal=[9.0, 8.0, 55.0])
    assert scenario.is_3d
    assert scenario.start == (1.0, 1.0, 10.0) and scenario.goal == (9.0, 8.0, 55.0)
    assert scenario.start_xy == (1.0, 1.0)
    same_xy = load(altitude=BAND, start=[1.0, 1.0, 10.0], goal=[1.0, 1.0, 50.0])
    assert same_xy.goal == (1.0, 1.0, 50.0)  # straight up is a path to plan


def test_terrain_is_resolved_and_must_cover_the_map(tmp_path) -> None:
    np.save(tmp_path / "small.npy", np.zeros((4, 4)))
    data = copy.deepcopy(base_dict()) | {"altitude": BAND,
                                         "terrain": {"file": "small.npy", "cell_size": 1.0}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match="terrain: the heightmap does not cover the map"):
        load_scenario(tmp_path / "s.yaml")
    del data["terrain"]["cell_size"]  # a .npy without one has cells of 1 m, which it says
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=r"its cells at terrain.cell_size 1 m, the default "
                                            r"of a heightmap without one span x, y \(got "
                                            r"\[0.0, 4.0, 0.0, 4.0\]\)"):
        load_scenario(tmp_path / "s.yaml")
    data["terrain"]["cell_size"] = 3.0
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    scenario = load_scenario(tmp_path / "s.yaml")
    assert scenario.terrain.file == str(tmp_path / "small.npy")


@pytest.mark.parametrize("name", bundled_scenarios(dimensions=2))
def test_2d_scenarios_parse_to_what_they_did(name) -> None:
    scenario = load_scenario(bundled_scenario(name))
    raw = yaml.safe_load(bundled_scenario(name).read_text())
    dumped = scenario.model_dump(mode="json", exclude_none=True)
    assert not scenario.is_3d and len(scenario.start) == len(scenario.goal) == 2
    for key in ("altitude", "terrain"):
        assert key not in dumped
    for threat in dumped.get("static_threats", []):
        assert not {"z_min", "z_max", "shape"} & set(threat)
    assert [(tuple(t["center"]), t["radius"]) for t in dumped["static_threats"]] == [
        (tuple(t["center"]), t["radius"]) for t in raw.get("static_threats", [])]
    assert [list(t.get("center", [])) for t in dumped["mobile_threats"]] == [
        list(t.get("center", [])) for t in raw["mobile_threats"]]


@pytest.mark.parametrize("name", bundled_scenarios(dimensions=3))
def test_bundled_3d_scenarios_load(name) -> None:
    scenario = load_scenario(bundled_scenario(name))
    assert scenario.is_3d and scenario.name == name
    assert len(scenario.start) == 3 and scenario.geo_origin is not None
    volumes = [t for t in scenario.static_threats if t.is_volume]
    assert volumes
    if name.startswith("paper-set"):
        band_top = scenario.altitude.max
        assert any(t.z_max is not None and t.z_max < band_top for t in volumes)  # fly over
