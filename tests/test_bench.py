"""Batch experiments on a real dask LocalCluster: rows, resume, and equality with serial runs."""

from __future__ import annotations

import fcntl
import json

import numpy as np
import pytest
import yaml

from uavplan import ScenarioError
from uavplan.experiments.bench import (
    BadRowsWarning,
    _locked_rows,
    _tasks,
    load_config,
    pending_tasks,
    read_rows,
    run_bench,
)
from uavplan.experiments.generate import generate_scenarios
from uavplan.experiments.runs import RunSpec, error_row, run_one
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
    with pytest.warns(BadRowsWarning, match=r"skipped 1 line that is not a complete row \(line 7"):
        assert len(pending_tasks(config, files, rows_file)[0]) == 6
    with pytest.warns(BadRowsWarning, match="removed a last line cut short"):
        written, skipped = run_bench(config, files, rows_file, "local")
    assert (written, skipped) == (6, 6)
    # the torn half-line is gone: every line is a row
    resumed = {(row := json.loads(line))["task"]: row
               for line in rows_file.read_text().splitlines()}
    assert len(resumed) == 12 and rows_file.read_text().count("\n") == 12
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


def test_bench_run_exits_1_when_a_row_is_no_success_as_compare_does(tmp_path, capsys) -> None:
    from uavplan.cli.main import main

    path = tmp_path / "bench.yaml"
    config = {"scenarios": ["paper-set2-mobile"], "planners": [{"name": "astar"}], "seeds": [0]}
    codes = []
    for planners in ([{"name": "astar"}], [{"name": "aco", "params": {"ants": 10_000,
                                                                      "max_steps": 100_000}}]):
        path.write_text(yaml.safe_dump(config | {"planners": planners}))
        with pytest.raises(SystemExit) as info:
            main(["bench", "run", str(path), "-o", str(tmp_path / "rows.jsonl")])
        codes.append(info.value.code)
    assert codes == [0, 1]  # the second run's file holds the astar row and an error row
    assert "could not run" in capsys.readouterr().err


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


def _written_config(tmp_path, **changes) -> tuple:
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump({"scenarios": ["paper-set2-mobile"],
                                    "planners": [{"name": "astar"}], "seeds": [0, 1]}
                                   | changes))
    return load_config(path)


def _done_rows(config, files) -> list[str]:
    """Every task of ``config`` as a finished (error) row line, in task order."""
    return [json.dumps(error_row(spec, "done") | {"task": key})
            for key, spec in _tasks(config, files)]


def test_resuming_onto_a_damaged_rows_file_keeps_every_good_row(tmp_path) -> None:
    config, files = _written_config(tmp_path)
    good = _done_rows(config, files)
    first = json.loads(good[0])
    bad = [json.dumps([1, 2]), json.dumps("row"), json.dumps(first | {"status": 5}),
           json.dumps({k: v for k, v in first.items() if k != "scenario"}),
           json.dumps({k: v for k, v in first.items() if k != "planner"}),
           json.dumps(first | {"status": "success", "metrics": None}),
           good[1][:30]]
    rows_file = tmp_path / "rows.jsonl"
    rows_file.write_bytes(("\n".join([good[0], *bad]) + "\n").encode() + b"\xff\xfe{\n"
                          + good[1].encode() + b"\n")
    with pytest.warns(BadRowsWarning, match=r"skipped 8 lines .*\(line 2, 3, 4, 5, 6, \.\.\.\)"):
        rows = list(read_rows(rows_file))
    assert sorted(r["task"] for r in rows) == sorted(json.loads(g)["task"] for g in good)
    with pytest.warns(BadRowsWarning):
        assert run_bench(config, files, rows_file, "local") == (0, 2)  # nothing to rerun


def test_a_torn_last_line_is_removed_and_a_complete_one_ended(tmp_path) -> None:
    config, files = _written_config(tmp_path)
    good = _done_rows(config, files)
    rows_file = tmp_path / "rows.jsonl"
    rows_file.write_text(good[0] + "\n" + good[1])  # complete, but not ended
    assert run_bench(config, files, rows_file, "local") == (0, 2)
    assert rows_file.read_text() == good[0] + "\n" + good[1] + "\n"
    rows_file.write_bytes((good[0] + "\n" + good[1][:50]).encode() + b"\xc3")  # torn
    with pytest.warns(BadRowsWarning, match="removed a last line cut short"), _locked_rows(
            rows_file):
        pass
    assert rows_file.read_text() == good[0] + "\n"


def test_a_scheduler_that_does_not_answer_leaves_no_rows_file(tmp_path) -> None:
    config, files = _written_config(tmp_path)
    rows_file = tmp_path / "rows.jsonl"
    with pytest.raises(ScenarioError, match="no dask scheduler answers there"):
        run_bench(config, files, rows_file, "tcp://127.0.0.1:1")
    assert not rows_file.exists()


def test_a_repeated_seed_is_refused(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="seeds: seed 1 is listed more than once"):
        _written_config(tmp_path, seeds=[1, 1, 1])


def test_the_deterministic_optimum_runs_once_and_summarize_gives_its_gap(tmp_path) -> None:
    config, files = _written_config(tmp_path, planners=[{"name": "optimal"}, {"name": "aco"}],
                                    seeds=[0, 1, 2])
    tasks = _tasks(config, files)
    optima = [spec for _, spec in tasks if spec.planner == "optimal"]
    # once on its own frame (the scenario's, aligned) and once on aco's map lattice
    assert [(spec.seed, dict(spec.params).get("frame")) for spec in optima] == [
        (None, None), (None, "map")]

    def row(task, planner, cost):
        return {"task": task, "scenario": "s", "scenario_file": "s.yaml", "planner": planner,
                "status": "success", "params": {}, "stats": {"frame": "aligned"},
                "metrics": {"threat_cost": 0.0, "fuel_cost": cost, "total_cost": cost,
                            "total_turn_deg": 0.0}}

    rows_file = tmp_path / "rows.jsonl"
    rows_file.write_text("".join(json.dumps(r) + "\n" for r in (
        row("o", "optimal", 100.0), row("a", "aco", 110.0), row("b", "aco", 120.0))))
    gaps = {r["task"]: r["gap_to_optimal"] for r in read_rows(rows_file)}
    assert gaps == pytest.approx({"o": 0.0, "a": 0.1, "b": 0.2})


def test_every_lattice_row_gets_its_gap_to_the_optimum_on_its_own_frame(tmp_path) -> None:
    """aco on the map lattice and aco-apf on the aligned one: optimal runs on both, and every
    colony row has its gap (the map rows had none)."""
    config, files = _written_config(tmp_path, planners=[
        {"name": "aco", "params": {"iterations": 5, "ants": 4, "frame": "map"}},
        {"name": "aco-apf", "params": {"iterations": 5, "ants": 4}}, {"name": "optimal"},
        {"name": "pso", "params": {"iterations": 2, "pop_size": 4}}])
    rows_file = tmp_path / "rows.jsonl"
    run_bench(config, files, rows_file, "local")
    rows = list(read_rows(rows_file))
    frames = sorted(r["stats"]["frame"] for r in rows if r["planner"] == "optimal")
    assert frames == ["aligned", "map"]
    colony = [r for r in rows if r["planner"] in ("aco", "aco-apf")]
    assert len(colony) == 4 and all(r["gap_to_optimal"] is not None for r in colony)


def test_an_optimum_also_named_on_a_frame_is_one_task(tmp_path) -> None:
    """optimal, optimal on the map lattice and aco (map): the map optimum is one task."""
    config, files = _written_config(tmp_path, planners=[
        {"name": "optimal"}, {"name": "optimal", "params": {"frame": "map"}}, {"name": "aco"}])
    keys = [key for key, spec in _tasks(config, files) if spec.planner == "optimal"]
    assert len(keys) == len(set(keys)) == 2


def test_a_scenario_that_does_not_load_still_gets_its_tasks(tmp_path) -> None:
    """A broken scenario file beside a good one, with optimal in the batch: the task list is
    built (each of the bad file's tasks then writes its error row), not refused as a whole."""
    from uavplan import bundled_scenario

    (tmp_path / "good.yaml").write_text(bundled_scenario("paper-set2-mobile").read_text())
    (tmp_path / "bad.yaml").write_text(bundled_scenario("paper-set2-mobile").read_text()
                                       .replace("goal: [", "goal: [900, "))
    config, files = _written_config(tmp_path, scenarios=["good.yaml", "bad.yaml"], planners=[
        {"name": "optimal"}, {"name": "aco"}])
    tasks = _tasks(config, files)
    assert sorted({spec.scenario_file for _, spec in tasks}) == sorted(files)
    assert len(tasks) == 2 * (2 + 2)  # per file: aco on two seeds, optimal on two frames


@pytest.mark.parametrize(("generate", "field"), [
    ({"count": 100_000_000}, "generate.count"), ({"count": 1, "n_static": 10_000_000},
                                                 "generate.n_static"),
    ({"count": 1, "n_mobile": 10_000_000}, "generate.n_mobile"),
    ({"count": 1, "size": 1e300}, "generate.size"),
])
def test_the_generate_block_is_capped_like_the_command(tmp_path, generate, field) -> None:
    with pytest.raises(ScenarioError, match=field):
        _written_config(tmp_path, generate=generate)


def test_compare_caps_its_workers_at_what_the_machine_allows(tmp_path, capsys) -> None:
    from uavplan.cli.main import main
    from uavplan.experiments.runs import worker_limit

    with pytest.raises(SystemExit) as info:
        main(["compare", "paper-set1-mixed", "--planners", "astar", "--seeds", "1",
              "--workers", "4096"])
    err = capsys.readouterr().err
    assert info.value.code == 0
    assert f"--workers 4096 capped at {worker_limit()}" in err and err.count("\n") == 1


def test_a_row_with_an_integer_beyond_any_float_is_skipped_as_no_row(tmp_path) -> None:
    """10**400 as a metric parsed as a Python integer, and the summary's mean raised."""
    good = {"task": "a", "scenario": "s", "scenario_file": "s.yaml", "planner": "astar",
            "status": "success", "seed": 0, "params": {}, "stats": {},
            "metrics": {"threat_cost": 1.0, "fuel_cost": 2.0, "total_cost": 3.0,
                        "length": 2.0, "duration": 2.0, "waypoints": 4,
                        "total_turn_deg": 0.0, "max_turn_deg": 0.0,
                        "min_static_clearance": None, "min_mobile_clearance": None,
                        "feasible": True, "violation": None}}
    huge = json.dumps(good | {"task": "b"}).replace('"threat_cost": 1.0',
                                                    '"threat_cost": 1' + "0" * 400)
    rows_file = tmp_path / "rows.jsonl"
    rows_file.write_text(json.dumps(good) + "\n" + huge + "\n")
    with pytest.warns(BadRowsWarning, match=r"skipped 1 line that is not a complete row \(line 2"):
        assert [row["task"] for row in read_rows(rows_file)] == ["a"]
