"""The command line: outputs, exit codes, one-line errors without tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import base_dict
from uavplan.cli import main

BUNDLED_PATH = (Path(__file__).resolve().parents[1] / "src" / "uavplan" / "data" / "paths"
                / "paper-set1-mixed-shortest.json")


def run(args: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(args)
    out, err = capsys.readouterr()
    return info.value.code, out, err


def test_validate_prints_ok(capsys) -> None:
    code, out, _ = run(["validate", "paper-set2-mixed"], capsys)
    assert code == 0 and out.strip() == "ok: paper-set2-mixed"


def test_schema_is_json(capsys) -> None:
    code, out, _ = run(["schema"], capsys)
    assert code == 0 and "mobile_threats" in json.loads(out)["properties"]


def test_evaluate_json_has_every_metric(capsys) -> None:
    code, out, _ = run(["evaluate", "paper-set1-mixed", str(BUNDLED_PATH), "--json"], capsys)
    metrics = json.loads(out)["metrics"]
    assert code == 0
    assert set(metrics) == {"threat_cost", "fuel_cost", "total_cost", "length", "duration",
                            "waypoints", "total_turn_deg", "max_turn_deg", "min_static_clearance",
                            "min_mobile_clearance", "feasible", "violation"}
    assert metrics["feasible"] is True


def test_evaluate_infeasible_path_exits_1(tmp_path, capsys) -> None:
    path = tmp_path / "p.csv"
    path.write_text("x,y\n2,2\n14,12\n")
    code, out, _ = run(["evaluate", "paper-set1-mixed", str(path)], capsys)
    assert code == 1 and "static threat" in out


@pytest.mark.parametrize(("field", "value"), [
    ("uav", {"speed": -1}), ("grid", {"resolution": 0}), ("start", [40, 1]),
    ("static_threats", [{"center": [1, 1]}]), ("bogus", 1),
])
def test_bad_scenarios_exit_2_with_one_line(tmp_path, capsys, field, value) -> None:
    data = base_dict() | {field: value}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    code, out, err = run(["validate", str(path)], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith(str(path))
    assert field in err


def test_bad_path_file_names_the_file(tmp_path, capsys) -> None:
    path = tmp_path / "p.json"
    path.write_text('{"waypoints": [[1, 1], [2, 2]], "times": [0, 0]}')
    code, _, err = run(["evaluate", "paper-set1-mixed", str(path)], capsys)
    assert code == 2 and err.startswith(f"{path}: times: must increase strictly")


def test_real_process_has_no_traceback(tmp_path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"name": "x", "start": [1, 2], ')
    proc = subprocess.run([sys.executable, "-m", "uavplan.cli", "validate", str(path)],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert "JSON syntax" in proc.stderr


def test_plan_json_and_out_folder(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    code, stdout, _ = run(["plan", "paper-set2-mobile", "--planner", "aco-apf", "--seed", "4",
                           "--ants", "10", "--iterations", "20", "--set", "beta=5",
                           "--out", str(out), "--json"], capsys)
    result = json.loads(stdout)
    assert code == 0 and result["status"] == "success"
    assert {"planner", "status", "message", "seed", "scenario", "params", "path", "metrics",
            "history", "stats"} <= set(result)
    assert result["params"]["beta"] == 5 and result["params"]["ants"] == 10
    assert {"iterations", "ants", "ant_steps", "plan_time_s"} <= set(result["stats"])
    assert {p.name for p in out.iterdir()} == {"result.json", "path.csv", "plot.png",
                                               "threat.png"}
    assert json.loads((out / "result.json").read_text())["path"] == result["path"]


def test_plan_exit_codes(tmp_path, capsys) -> None:
    data = base_dict() | {"start": [5.0, 4.5]}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    code, stdout, _ = run(["plan", str(path), "--planner", "aco", "--json"], capsys)
    assert code == 1 and json.loads(stdout)["status"] == "invalid_start"
    code, _, err = run(["plan", str(path), "--planner", "aco", "--set", "rho=1.5"], capsys)
    assert code == 2 and "rho" in err
    code, _, err = run(["plan", str(path), "--planner", "nope"], capsys)
    assert code == 2 and "unknown planner" in err
