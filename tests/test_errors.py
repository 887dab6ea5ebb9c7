"""Scenario, parameter and output errors: one format, one base, each raised where it belongs,
and each one line with exit code 2 at the command line."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from conftest import base_dict
from uavplan import OutputError, ParameterError, ScenarioError, UavplanError, load_scenario
from uavplan.cli.main import main
from uavplan.model.files import write_text
from uavplan.outputs.mission import build_mission
from uavplan.planners import get_planner
from uavplan.planners.base import check_run_arguments
from uavplan.result import Path as TimedPath


def test_every_kind_is_still_caught_as_a_scenario_error() -> None:
    assert issubclass(ParameterError, ScenarioError) and issubclass(OutputError, ScenarioError)
    assert issubclass(ScenarioError, UavplanError) and issubclass(UavplanError, ValueError)
    error = ParameterError("planner aco", "ants", "must be positive", [1] * 500)
    assert str(error).startswith("planner aco: ants: must be positive (got [1, 1,")
    assert "\n" not in str(error)


def test_a_bad_scenario_file_is_a_scenario_error(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(base_dict() | {"start": [50.0, 1.0]}))
    with pytest.raises(ScenarioError) as info:
        load_scenario(bad)
    assert type(info.value) is ScenarioError


@pytest.mark.parametrize("make", [
    lambda: get_planner("aco", ants=0),
    lambda: get_planner("no-such-planner"),
    lambda: check_run_arguments(-1, None),
    lambda: check_run_arguments(None, float("inf")),
])
def test_planner_parameters_and_run_arguments_are_parameter_errors(make) -> None:
    with pytest.raises(ParameterError):
        make()


def test_outputs_that_cannot_be_made_are_output_errors(tmp_path) -> None:
    with pytest.raises(OutputError, match="is a folder"):
        write_text(tmp_path, "text")
    scenario = load_scenario(_tiny(tmp_path))
    path = TimedPath([scenario.start, scenario.goal], [0.0, 10.0])
    with pytest.raises(OutputError, match="geo_origin"):
        build_mission(scenario, path)


def _tiny(folder: Path) -> Path:
    file = folder / "tiny.yaml"
    file.write_text(yaml.safe_dump(base_dict()))
    return file


@pytest.mark.parametrize(("args", "expected"), [
    (["--set", "ants"], "--set: ants: expected KEY=VALUE"),
    (["--set", "ants=0"], "planner aco: ants:"),
    (["--seed", "1", "--set", "no_such=1"], "no_such: unknown parameter"),
])
def test_the_command_line_prints_one_line_and_exits_2(tmp_path, capsys, args, expected) -> None:
    with pytest.raises(SystemExit) as info:
        main(["plan", str(_tiny(tmp_path)), "--planner", "aco", *args])
    out, err = capsys.readouterr()
    assert info.value.code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and expected in err


def test_an_output_error_at_the_command_line_is_one_line_and_exit_2(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["plan", str(_tiny(tmp_path)), "--planner", "astar", "--out", str(_tiny(tmp_path))])
    _, err = capsys.readouterr()
    assert info.value.code == 2 and len(err.strip().splitlines()) == 1
    assert f"cannot write folder: {_tiny(tmp_path)} is a file, not a folder" in err
