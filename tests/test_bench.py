"""Batch experiments on a real dask LocalCluster: rows, resume, and equality with serial runs."""

from __future__ import annotations

import fcntl
import json

import numpy as np
import pytest
import yaml

from uavplan import ScenarioError
from uavplan.experiments.bench import load_config, pending_tasks, read_rows, run_bench
from uavplan.experiments.generate import generate_scenarios
from uavplan.experiments.runs import RunSpec, run_one
from uavplan.model.scenario import load_scenario
from uavplan.world.core import Problem

CONFIG = {"generate": {"count": 2, "seed": 11, "n_static": 3, "n_mobile": 2},
          "scenarios": ["extra/*.yaml"],
          "planners": [{"name": "aco-apf", "params": {"iterations": 30, "ants": 12}},
                       {"name": "astar"}],
          "seeds": [3, 4]}


@pytest.fixture
def config_file(tmp_path):
    from uavplan import bundled_scenario

    (tmp_path / "extra").mkdir()
    (tmp_path / "extra" / "set2.yaml").write_text(
        bundled_scenario("paper-set2-mobile").read_text())
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump(CONFIG))
    return path


def test_generator_is_reproducible_and_its_scenarios_are_valid() -> None:
    first = generate_scenarios(4, seed=5)
    again = generate_scenarios(4, seed=5)
    assert [s.model_dump() for s in first] == [s.model_dump() for s in again]
    assert [s.model_dump() for s in generate_scenarios(4, seed=6)] != [
        s.model_dump() for s in first]
    from uavplan.planners import get_planner

    for scenario in first:
        statics = scenario.static_threats
        for i, a in enumerate(statics):
            for b in statics[i + 1:]:
                assert np.hypot(*np.subtract(a.center, b.center)) > a.radius + b.radius
        assert get_planner("astar").plan(
            Problem.from_scenario(scenario)).status.value in ("success", "infeasible")


def test_bench_on_a_local_cluster_resumes_and_matches_serial_runs(config_file, tmp_path):
    config, files = load_config(config_file)
    assert len(files) == 3
    rows_file = tmp_path / "rows.jsonl"
    written, skipped = run_bench(config, files, rows_file, "local")
    assert (written, skipped) == (12, 0)
    rows = [json.loads(line) for line in rows_file.read_text().splitlines()]
    assert len({r["task"] for r in rows}) == 12
    # an interruption: half the rows survive, the last one cut short
    lines = rows_file.read_text().splitlines()
    rows_file.write_text("\n".join(lines[:6]) + "\n" + lines[6][:40])
    assert len(pending_tasks(config, files, rows_file)[0]) == 6
    written, skipped = run_bench(config, files, rows_file, "local")
    assert (written, skipped) == (6, 6)
    resumed = {}
    for line in rows_file.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        resumed[row["task"]] = row
    assert len(resumed) == 12
    for row in resumed.values():
        params = next(p.get("params", {}) for p in CONFIG["planners"]
                      if p["name"] == row["planner"])
        serial = run_one(RunSpec(row["scenario_file"], row["planner"],
                                 tuple(sorted(params.items())), row["seed"]))
        assert serial["path"] == row["path"] and serial["metrics"] == row["metrics"]
    assert run_bench(config, files, rows_file, "local") == (0, 12)
    load_scenario(files[0])


def test_bad_configs_are_one_line_errors(tmp_path) -> None:
    path = tmp_path / "bad.yaml"
    for change, field in (({"planners": []}, "planners"), ({"seeds": "x"}, "seeds"),
                          ({"colour": 1}, "colour"), ({"scenarios": ["none/*.yaml"]},
                                                      "scenarios")):
        path.write_text(yaml.safe_dump(CONFIG | change))
        with pytest.raises(ScenarioError, match=field):
            load_config(path)
    path.write_text(yaml.safe_dump(CONFIG | {"planners": [{"name": "aco", "params":
                                                            {"rho": 3}}]}))
    with pytest.raises(ScenarioError, match="rho"):
        load_config(path)


def test_a_failing_task_writes_an_error_row_and_the_batch_goes_on(tmp_path) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump({"scenarios": ["paper-set2-mobile"],  # a bundled name
                                    "planners": [{"name": "astar"},  # ants x steps too many
                                                 {"name": "aco",
                                                  "params": {"ants": 10_000,
                                                             "max_steps": 100_000}}],
                                    "seeds": [0, 1]}))
    config, files = load_config(path)
    rows_file = tmp_path / "rows.jsonl"
    assert run_bench(config, files, rows_file, "local") == (4, 0)
    rows = list(read_rows(rows_file))
    by_planner = {p: sorted(r["status"] for r in rows if r["planner"] == p)
                  for p in ("astar", "aco")}
    assert by_planner == {"astar": ["success", "success"], "aco": ["error", "error"]}
    assert all("fewer ants" in r["message"] for r in rows if r["status"] == "error")
    assert run_bench(config, files, rows_file, "local") == (0, 4)  # error rows count as done


def test_a_second_bench_on_the_same_rows_file_is_refused(config_file, tmp_path) -> None:
    config, files = load_config(config_file)
    rows_file = tmp_path / "rows.jsonl"
    with rows_file.open("a") as holder:
        fcntl.flock(holder, fcntl.LOCK_EX)  # another bench holds the file
        with pytest.raises(ScenarioError, match="another bench is writing to this file"):
            run_bench(config, files, rows_file, "local")
    assert rows_file.read_text() == ""


@pytest.mark.parametrize("seeds", [-3, 0, [], [-1]])
def test_seed_counts_and_lists_must_be_usable(tmp_path, seeds) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(CONFIG | {"seeds": seeds}))
    with pytest.raises(ScenarioError, match="seeds"):
        load_config(path)


def test_an_interrupt_stops_bench_and_keeps_its_rows(tmp_path) -> None:
    from test_cli import interrupt_midway

    (tmp_path / "batch.yaml").write_text(yaml.safe_dump(
        {"scenarios": ["paper-set1-mixed", "paper-set2-mixed"],
         "planners": [{"name": "aco-apf", "params": {"iterations": 150}}], "seeds": 30}))
    rows_file = tmp_path / "rows.jsonl"
    code, took, alive, err = interrupt_midway(
        ["bench", "batch.yaml", "-o", "rows.jsonl"], tmp_path,
        lambda seen: rows_file.exists() and rows_file.read_text().count("\n") >= 1)
    assert code == 130 and took < 5 and alive == []
    assert "Traceback" not in err and "run the same command again" in err
    lines = rows_file.read_text().splitlines()
    assert 1 <= len(lines) < 60 and all(json.loads(line)["status"] == "success"
                                        for line in lines)


def test_a_switch_value_for_a_count_is_refused(tmp_path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(CONFIG | {"planners": [{"name": "aco",
                                                           "params": {"ants": True}}]}))
    with pytest.raises(ScenarioError, match="ants: expected a number, not true/false"):
        load_config(path)
