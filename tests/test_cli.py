"""The command line: outputs, exit codes, one-line errors without tracebacks."""

from __future__ import annotations

import contextlib
import json
import os
import pty
import re
import select
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from conftest import base_dict
from uavplan.cli.main import main
from uavplan.experiments import interrupts

BUNDLED_PATH = (Path(__file__).resolve().parents[1] / "src" / "uavplan" / "data" / "paths"
                / "paper-set1-mixed-shortest.json")


def run(args: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(args)
    out, err = capsys.readouterr()
    return info.value.code, out, err


def test_scenarios_lists_every_bundled_scenario_as_loaded(capsys) -> None:
    """``uavplan scenarios`` names each bundled scenario once, with the dimension, map and
    threat counts of the file itself; each name is one the other commands take."""
    from uavplan import bundled_scenario, bundled_scenarios, load_scenario

    code, out, _ = run(["scenarios", "--json"], capsys)
    rows = json.loads(out)
    assert code == 0 and [row["name"] for row in rows] == bundled_scenarios()
    for row in rows:
        scenario = load_scenario(bundled_scenario(row["name"]))
        assert row["dimensions"] == (3 if scenario.altitude is not None else 2)
        assert row["map"] == [scenario.map.xmin, scenario.map.xmax, scenario.map.ymin,
                              scenario.map.ymax]
        assert (row["static_threats"], row["mobile_threats"]) == (
            len(scenario.static_threats), len(scenario.mobile_threats))
    code, out, _ = run(["scenarios"], capsys)
    lines = out.splitlines()
    assert code == 0 and [line.split()[0] for line in lines] == bundled_scenarios()
    assert "terrain-valley-3d      3-D  3200 × 2000 m  2 static, 1 mobile threat" in lines
    assert run(["validate", rows[0]["name"]], capsys)[:2] == (0, f"ok: {rows[0]['name']}\n")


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


def test_an_empty_scenario_argument_is_refused_by_name(capsys) -> None:
    """An empty argument named the current folder ('.: scenario file is a directory')."""
    code, out, err = run(["validate", ""], capsys)
    assert code == 2 and out == ""
    assert err == ("scenario: is empty: give a scenario file or the name of a bundled scenario "
                   "(uavplan scenarios lists them)\n")


def test_bad_path_file_names_the_file(tmp_path, capsys) -> None:
    path = tmp_path / "p.json"
    path.write_text('{"waypoints": [[1, 1], [2, 2]], "times": [0, 0]}')
    code, _, err = run(["evaluate", "paper-set1-mixed", str(path)], capsys)
    assert code == 2 and err.startswith(f"{path}: times: must increase strictly")


@pytest.mark.parametrize(("document", "error"), [
    ('{"waypoints": [[2, 2], [14, "12"]]}', "waypoints[1][1]: must be a number (got '12')"),
    ('{"waypoints": [[2, 2], [true, 12], [14, 12]]}', "waypoints[1][0]: must be a number "
                                                      "(got True)"),
    ('{"waypoints": [[2, 2], [14, 12]], "times": [0, "a"]}', "times[1]: must be a number "
                                                             "(got 'a')"),
    ('{"waypoints": [[2, 2], [14, 12]], "times": [false, 15.6]}', "times[0]: must be a number "
                                                                  "(got False)"),
    ('{"waypoints": [[2, 2], [14, 12]], "times": [[0], [15.6]]}', "times[0]: must be a number "
                                                                  "(got [0])"),
    ('{"waypoints": [[2, 2], [14]]}', "waypoints: must be a list of [x, y] points (or [x, y, "
                                      "z] in a 3-D scenario), all of one length (got [1, 2])"),
    ('{"waypoints": [[2, 2], [1' + "0" * 400 + ', 12]]}', "waypoints[1][0]: must be at most "
                                                       "1e+300 in size (got 1000000"),
])
def test_a_path_file_holds_numbers_only(tmp_path, capsys, document, error) -> None:
    """A path file is read as strictly as a scenario: a string or a boolean is no number."""
    path = tmp_path / "p.json"
    path.write_text(document)
    code, out, err = run(["evaluate", "paper-set1-mixed", str(path)], capsys)
    assert (code, out) == (2, "") and err.startswith(f"{path}: {error}")
    assert len(err.splitlines()) == 1


@pytest.mark.parametrize("cell", ["abc", "1_0", "١٢"])
def test_a_path_csv_names_the_line_of_a_bad_number(tmp_path, capsys, cell) -> None:
    """Python's float reads "1_0" as 10 and Arabic-Indic digits as numbers; CSV does not."""
    path = tmp_path / "p.csv"
    path.write_text(f"x,y\n2,2\n{cell},3\n")
    code, _, err = run(["evaluate", "paper-set1-mixed", str(path)], capsys)
    assert (code, err) == (2, f"{path}:3: row: not a number (got {cell!r})\n")


def test_a_path_csv_with_a_quote_left_open_is_refused(tmp_path, capsys) -> None:
    path = tmp_path / "p.csv"
    path.write_text('x,y\n2,2\n"9,3\n10,4\n')
    code, _, err = run(["evaluate", "paper-set1-mixed", str(path)], capsys)
    assert (code, err) == (2, f"{path}: not CSV: unexpected end of data\n")


def test_real_process_has_no_traceback(tmp_path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"name": "x", "start": [1, 2], ')
    proc = subprocess.run([sys.executable, "-m", "uavplan.cli.main", "validate", str(path)],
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


@pytest.fixture
def tiny_file(tmp_path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(base_dict()))
    return path


def test_compare_writes_every_row_when_the_optimum_trips_its_guard(tiny_file, tmp_path,
                                                                    capsys) -> None:
    out = tmp_path / "cmp"
    code, stdout, err = run(["compare", str(tiny_file), "--planners", "aco-apf,optimal",
                             "--set", "aco-apf.iterations=15", "--set", "optimal.max_states=99",
                             "--seeds", "2", "--workers", "2", "--out", str(out)], capsys)
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert code == 1 and "Traceback" not in err  # not every run succeeded
    assert sorted(r["status"] for r in rows) == ["memory_limit", "success", "success"]
    (optimum,) = [r for r in rows if r["planner"] == "optimal"]
    assert "max_states" in optimum["message"] and optimum["stats"]["stored_states"] <= 99
    assert "| aco-apf |" in stdout and "| optimal |" in stdout
    assert (out / "table.md").read_text() == stdout


def test_compare_writes_every_row_when_a_run_cannot_run(tiny_file, tmp_path, capsys) -> None:
    out = tmp_path / "cmp"
    code, _, err = run(["compare", str(tiny_file), "--planners", "aco,astar", "--set",
                        "aco.ants=10000", "--set", "aco.max_steps=100000", "--seeds", "2",
                        "--workers", "1", "--out", str(out)], capsys)
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert code == 1 and "Traceback" not in err
    assert err.startswith("uavplan: could not run aco on tiny: planner aco: ants:")
    assert sorted(r["status"] for r in rows) == ["error", "error", "success", "success"]


def test_compare_with_the_optimum_alone(tiny_file, capsys) -> None:
    code, stdout, _ = run(["compare", str(tiny_file), "--planners", "optimal", "--seeds", "1",
                           "--json"], capsys)
    (row,) = json.loads(stdout)
    assert code == 0 and row["planner"] == "optimal" and row["gap_to_optimal"] == 0.0


def test_a_scenario_named_twice_is_compared_once(tiny_file, capsys) -> None:
    """Its seeds are the samples behind the mean and the tests: the same file under two names
    does not count twice."""
    again = tiny_file.parent / "." / tiny_file.name
    code, stdout, _ = run(["compare", str(tiny_file), str(again), "--planners", "astar,astar",
                           "--seeds", "2", "--json"], capsys)
    assert code == 0 and len(json.loads(stdout)) == 2


def test_plan_without_a_seed_records_the_one_it_drew(tiny_file, capsys) -> None:
    args = ["plan", str(tiny_file), "--planner", "aco", "--iterations", "15", "--json"]
    first = json.loads(run(args, capsys)[1])
    assert isinstance(first["seed"], int) and first["seed"] >= 0
    again = json.loads(run([*args, "--seed", str(first["seed"])], capsys)[1])
    assert again["metrics"] == first["metrics"] and again["path"] == first["path"]


@pytest.mark.parametrize(("extra", "expected"), [
    (["--time-limit", "0"], "--time-limit"), (["--time-limit", "-1"], "--time-limit"),
    (["--time-limit", "nan"], "--time-limit"), (["--seed", "-1"], "--seed"),
    (["--set", "ants=true"], "ants: expected a number, not true/false"),
])
def test_edge_values_of_plan_are_refused(tiny_file, capsys, extra, expected) -> None:
    code, out, err = run(["plan", str(tiny_file), "--planner", "aco", *extra], capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and expected in err


@pytest.fixture(scope="module")
def result_file(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    with pytest.raises(SystemExit):
        main(["plan", "paper-set1-mixed", "--planner", "astar", "--out", str(folder)])
    return folder / "result.json"


def test_export_infers_the_format_and_writes_to_stdout(result_file, tmp_path, capsys) -> None:
    target = tmp_path / "new" / "folder" / "mission.waypoints"  # missing folders are made
    code, _, _ = run(["export", str(result_file), "-o", str(target)], capsys)
    assert code == 0 and target.read_text().startswith("QGC WPL 110")
    code, out, _ = run(["export", str(result_file), "--format", "csv", "-o", "-"], capsys)
    assert code == 0 and out.startswith("x,y,t,lat,lon,alt")
    assert not (tmp_path / "-").exists()


@pytest.mark.parametrize(("target", "expected"), [
    ("{tmp}", "is a folder"), ("/dev/full", "No space left on device"),
    ("{tmp}/a-file/x.plan", "cannot write folder"), ("{tmp}/x.docx", "cannot tell the format"),
])
def test_export_output_errors_are_one_line_naming_the_path(result_file, tmp_path, capsys,
                                                            target, expected) -> None:
    (tmp_path / "a-file").write_text("")
    output = target.format(tmp=tmp_path)
    fmt = [] if output.endswith((".plan", ".docx")) else ["--format", "plan"]
    code, _, err = run(["export", str(result_file), *fmt, "-o", output], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert expected in err and output.split("/x.")[0] in err


def _edited_result(result_file: Path, tmp_path: Path, change) -> Path:
    document = json.loads(result_file.read_text())
    change(document["path"])
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(document))
    return path


def test_export_refuses_decreasing_times_and_view_a_nan_waypoint(result_file, tmp_path,
                                                                  capsys) -> None:
    def backwards(path):
        path["times"][2] = path["times"][0]

    def nan(path):
        path["waypoints"][1][0] = float("nan")

    code, _, err = run(["export", str(_edited_result(result_file, tmp_path, backwards)),
                        "-o", str(tmp_path / "m.plan")], capsys)
    assert code == 2 and "path.times: must increase strictly" in err
    code, _, err = run(["view", str(_edited_result(result_file, tmp_path, nan)),
                        "-o", str(tmp_path / "v.html")], capsys)
    assert code == 2 and "path.waypoints: must be finite" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(("args", "expected"), [
    (["-o", "flight.avi"], "an animation is a .gif"), (["--frames", "100000"], "--frames"),
])
def test_animate_refuses_unknown_formats_and_endless_frames(result_file, tmp_path, capsys,
                                                            args, expected) -> None:
    args = [a.replace("flight.avi", str(tmp_path / "flight.avi")) for a in args]
    code, _, err = run(["animate", str(result_file), *args], capsys)
    assert code == 2 and expected in err and len(err.strip().splitlines()) == 1


def test_generate_says_when_it_cannot_place_the_threats(tmp_path, capsys) -> None:
    code, _, err = run(["generate", "--count", "1", "--n-static", "500", "--out",
                          str(tmp_path / "g")], capsys)
    written = yaml.safe_load(next((tmp_path / "g").iterdir()).read_text())
    placed = len(written["static_threats"])
    assert code == 0 and placed < 500
    assert f"placed {placed} of 500 static threats" in err
    code, _, _ = run(["generate", "--count", "1", "-o", str(tmp_path / "old")], capsys)
    assert code == 0 and len(list((tmp_path / "old").iterdir())) == 1  # the old spelling


def test_bench_summarize_is_a_subcommand_that_groups_by_parameters(tmp_path, capsys) -> None:
    from uavplan.experiments.runs import RunSpec, run_one

    file = str(tmp_path / "tiny.yaml")
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(base_dict()))
    rows = [run_one(RunSpec(file, "aco", (("elitist", e), ("iterations", 10)), seed))
            | {"task": f"{e}-{seed}"} for e in (0.0, 1.0) for seed in (0, 1)]
    rows_file = tmp_path / "rows.jsonl"
    rows_file.write_text("".join(json.dumps(r) + "\n" for r in rows + rows[:1]))
    code, out, _ = run(["bench", "summarize", str(rows_file)], capsys)
    lines = [line for line in out.splitlines()
             if line.startswith("| tiny | aco (") and "−" not in line]
    assert code == 0 and len(lines) == 2
    assert "| tiny | aco (elitist=0.0) − aco (elitist=1.0) | 2 |" in out
    assert "aco (elitist=0.0) | map | 2 |" in lines[0]  # the repeated task counted once
    assert "aco (elitist=1.0) | map | 2 |" in lines[1]
    code, out, _ = run(["bench", "--help"], capsys)
    assert code == 0 and "summarize" in out and "run" in out


def test_help_is_plain_words_and_lists_the_planners(capsys) -> None:
    from uavplan.planners import planner_names

    for command in ("plan", "simulate", "compare", "evaluate", "validate", "export"):
        code, out, _ = run([command, "--help"], capsys)
        assert code == 0 and "``" not in out and "model.md" not in out
    code, out, _ = run(["plan", "--help"], capsys)
    assert all(name in out for name in planner_names())


def test_a_bench_that_finishes_prints_no_teardown_traceback(tmp_path) -> None:
    """A bench on a local cluster that writes every row exits 0, and what dask logs while its
    comms close (a CommClosedError traceback) never reaches stderr: only progress lines."""
    config = tmp_path / "b.yaml"
    config.write_text(yaml.safe_dump({"scenarios": ["paper-set2-mobile", "paper-set1-mobile"],
                                      "planners": [{"name": "astar"}], "seeds": 2}))
    proc = subprocess.run([sys.executable, "-m", "uavplan.cli.main", "bench", str(config),
                           "-o", str(tmp_path / "rows.jsonl")], capture_output=True, text=True,
                          check=False, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "rows.jsonl").read_text().count("\n") == 4
    for banned in ("Traceback", "CommClosedError", "Error", "Exception", "distributed."):
        assert banned not in proc.stderr, proc.stderr


def test_a_dead_scheduler_address_fails_fast_with_one_line(tmp_path) -> None:
    import socket
    import time

    with socket.socket() as probe:  # a port nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    config = tmp_path / "b.yaml"
    config.write_text(yaml.safe_dump({"scenarios": ["paper-set2-mobile"],
                                      "planners": [{"name": "astar"}], "seeds": 1}))
    started = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "uavplan.cli.main", "bench", str(config),
                           "--scheduler", f"tcp://127.0.0.1:{port}", "-o",
                           str(tmp_path / "rows.jsonl")], capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    # the form of every option's error, as --connect's: --scheduler: problem (got ADDRESS)
    assert proc.stderr.startswith("--scheduler: no dask scheduler answers there: ")
    assert proc.stderr.rstrip().endswith(f"(got 'tcp://127.0.0.1:{port}')")
    assert time.monotonic() - started < 20  # the connection timeout, not dask's 30 s


def interrupt_midway(args: list[str], cwd: Path, started: Callable[[bytes], bool],
                     sig: int = signal.SIGINT, times: int = 1, stdout: Path | None = None
                     ) -> tuple[int, float, list, str]:
    """Run ``uavplan ARGS`` with stderr on a terminal (stdout into the file ``stdout``, if
    given); once ``started(stderr so far)``, send ``sig`` (``times`` times, 0.2 s apart).
    Returns the exit code, the seconds it took to exit, the command lines of the processes
    it had started that outlive it by 3 s, and its stderr."""
    import psutil

    master, slave = pty.openpty()
    with contextlib.ExitStack() as files:
        output = (subprocess.DEVNULL if stdout is None
                  else files.enter_context(stdout.open("wb")))
        proc = subprocess.Popen([sys.executable, "-m", "uavplan.cli.main", *args], cwd=cwd,
                                stdout=output, stderr=slave)
    os.close(slave)
    seen = _read_terminal(master, 120, started)
    seen += _read_terminal(master, 1.0)
    children = psutil.Process(proc.pid).children(recursive=True)
    sent = time.monotonic()
    for _ in range(times):
        proc.send_signal(sig)
        seen += _read_terminal(master, 0.2)
    seen += _read_terminal(master, 60, lambda _: proc.poll() is not None)
    code = proc.wait(timeout=1)
    took = time.monotonic() - sent
    seen += _read_terminal(master, 0.2)
    os.close(master)
    _, alive = psutil.wait_procs(children, timeout=3)  # the orphans, should there be any
    return code, took, [_command_line(c) for c in alive if _running(c)], seen.decode(
        errors="replace")


def _read_terminal(master: int, seconds: float,
                   until: Callable[[bytes], bool] | None = None) -> bytes:
    """What the terminal ``master`` receives for ``seconds``, or until ``until(what came so
    far)``: read all along, as a terminal does, so that a command writing a progress bar
    never blocks on a full terminal buffer."""
    seen = b""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not (until is not None and until(seen)):
        if select.select([master], [], [], 0.02)[0]:
            try:
                seen += os.read(master, 65536)
            except OSError:  # the other side closed
                break
    return seen


def _running(process) -> bool:
    import psutil

    try:
        return process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _command_line(process) -> str:
    import psutil

    try:
        return " ".join(process.cmdline())
    except psutil.Error:
        return str(process)


@pytest.mark.parametrize(("workers", "sig", "times", "expected"), [
    ("1", signal.SIGINT, 1, 130), ("2", signal.SIGINT, 2, 130), ("2", signal.SIGTERM, 1, 143)])
def test_an_interrupt_stops_compare_keeping_the_finished_rows(tmp_path, workers, sig, times,
                                                              expected) -> None:
    args = ["compare", "paper-set1-mixed", "paper-set2-mixed", "--planners", "aco,aco-apf",
            "--seeds", "30", "--workers", workers, "--out", "out"]
    code, took, alive, err = interrupt_midway(args, tmp_path, lambda seen: b"runs" in seen,
                                              sig, times)
    assert code == expected and took < 5 and alive == []
    assert "Traceback" not in err and "interrupted;" in err
    lines = (tmp_path / "out" / "rows.jsonl").read_text().splitlines()
    rows = [json.loads(line) for line in lines]  # every line complete
    assert len(rows) < 120 and all(r["status"] in ("success", "not_found") for r in rows)
    assert f"{len(rows)} finished row" in err  # "1 finished row", "2 finished rows"


def _rows_on_disk(file: Path, at_least: int) -> Callable[[bytes], bool]:
    """True once ``file`` holds ``at_least`` complete rows (written while the batch runs)."""
    return lambda _: file.exists() and file.read_text().count("\n") >= at_least


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_an_interrupted_compare_out_writes_the_rows_streamed_so_far_and_its_tables(
        tmp_path, sig) -> None:
    out = tmp_path / "out"
    args = ["compare", "paper-set1-mixed", "--planners", "aco,aco-apf", "--seeds", "400",
            "--workers", "2", "--out", "out"]
    code, took, alive, err = interrupt_midway(args, tmp_path,
                                              _rows_on_disk(out / "rows.jsonl", 2), sig)
    assert code == {signal.SIGTERM: 143, signal.SIGINT: 130}[sig]
    assert took < interrupts.SHUTDOWN_GRACE_S and alive == [] and "Traceback" not in err
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert 2 <= len(rows) < 800 and f"{len(rows)} finished rows written to out" in err
    cells = [line.split("|") for line in (out / "table.md").read_text().splitlines()]
    runs = sum(int(c[4]) for c in cells if len(c) > 4 and c[2].strip() in ("aco", "aco-apf"))
    assert runs == len(rows) and len((out / "table.csv").read_text().splitlines()) >= 2


@pytest.mark.parametrize("out", [False, True])
def test_an_interrupted_plan_prints_the_cancelled_run_with_the_best_path_so_far(tmp_path,
                                                                                out) -> None:
    """Ctrl-C on ``plan`` of an anytime planner prints its ``cancelled`` result, the best path
    the colony kept, and exits 130; ``--out`` (whose plots outlast the grace) is not written,
    and stderr says so."""
    args = ["plan", "paper-set1-mixed", "--planner", "aco-apf", "--iterations", "100000",
            "--seed", "1", "--smooth", *(["--out", "run"] if out else [])]
    printed = tmp_path / "stdout.txt"
    code, took, _, err = interrupt_midway(args, tmp_path, lambda seen: b"/100000" in seen,
                                          stdout=printed)
    assert code == 130 and took < interrupts.SHUTDOWN_GRACE_S and "Traceback" not in err
    summary = printed.read_text()
    assert summary.startswith("aco-apf on paper-set1-mixed: cancelled (cancelled after ")
    assert re.search(r"\n *feasible  True\n", summary) and "waypoints" in summary
    assert ("run was not written" in err) == out and not (tmp_path / "run").exists()


def test_an_interrupted_reproduce_writes_its_rows_and_tables(tmp_path) -> None:
    out = tmp_path / "rep"
    args = ["reproduce", "--quick", "--workers", "2", "--out", "rep"]
    code, took, alive, err = interrupt_midway(args, tmp_path,
                                              _rows_on_disk(out / "rows.jsonl", 2),
                                              signal.SIGTERM)
    assert code == 143 and took < interrupts.SHUTDOWN_GRACE_S and alive == []
    assert "Traceback" not in err and "interrupted;" in err
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert len(rows) >= 2
    for table in ("table1.md", "table1.csv", "table.md", "table.csv"):
        assert (out / table).read_text().strip()


def test_the_help_names_every_registered_planner() -> None:
    """The help lists the registry's planners, a planner registered later included."""
    from uavplan.cli.main import cli
    from uavplan.planners import planner_names

    assert all(name in cli.epilog for name in planner_names())


def test_optimal_shows_whether_it_is_exact_and_no_seed_it_does_not_use(tiny_file, capsys
                                                                         ) -> None:
    code, out, _ = run(["plan", str(tiny_file), "--planner", "optimal"], capsys)
    head, *lines = out.splitlines()
    assert code == 0 and head == "optimal on tiny: success"  # no drawn seed
    exact = next(line for line in lines if line.split()[0] == "exact")
    assert "no: arrival times merged into" in exact and "time_model: step" in exact
    document = json.loads(run(["plan", str(tiny_file), "--planner", "optimal", "--json"],
                              capsys)[1])
    assert document["seed"] is None and document["stats"]["exact"] is False
    step = tiny_file.with_name("step.yaml")
    step.write_text(yaml.safe_dump(base_dict() | {"time_model": "step"}))
    code, out, _ = run(["plan", str(step), "--planner", "optimal"], capsys)
    assert code == 0 and " exact " not in out
    code, out, _ = run(["plan", str(tiny_file), "--planner", "aco", "--iterations", "5"], capsys)
    assert ", seed " in out.splitlines()[0]  # a colony draws one and says so


def test_counts_are_worded_for_one(tmp_path, capsys) -> None:
    from types import SimpleNamespace

    from uavplan.outputs.report import flight_summary

    flight = SimpleNamespace(replans=1, replan_times=[2.0], status="arrived", message="",
                             metrics=None)
    assert flight_summary(flight, "aco", 3) == "aco: arrived after 1 replan at t = 2.0 s, seed 3\n"
    flight.replans, flight.replan_times = 2, [2.0, 4.0]
    assert "after 2 replans" in flight_summary(flight, "aco", 3)
    code, out, _ = run(["generate", "--count", "1", "--out", str(tmp_path / "g")], capsys)
    assert code == 0 and out.startswith("wrote 1 scenario to ")


def test_paired_tests_do_not_depend_on_the_order_of_the_rows(tmp_path) -> None:
    """compare's rows come in spec order and bench's as they finish: the same signs."""
    from uavplan.experiments.runs import RunSpec, run_one
    from uavplan.experiments.statistics import paired_tests

    file = str(tmp_path / "tiny.yaml")
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(base_dict()))
    rows = [run_one(RunSpec(file, planner, (("iterations", 10),), seed))
            for planner in ("aco-apf", "aco") for seed in (0, 1, 2)]
    forward, backward = paired_tests(rows), paired_tests(rows[::-1])
    assert [(t.first, t.second) for t in forward] == [("aco", "aco-apf")]
    assert forward == backward


def test_compare_takes_plans_time_limit_and_set_points_to_it(tiny_file, capsys) -> None:
    code, out, _ = run(["compare", str(tiny_file), "--planners", "aco,optimal", "--seeds", "1",
                        "--set", "aco.iterations=100000", "--time-limit", "0.2", "--workers",
                        "1", "--json"], capsys)
    rows = {row["planner"]: row for row in json.loads(out)}
    assert rows["aco"]["stats"]["termination"] == "time_limit", rows["aco"]["stats"]
    for args in (["compare", str(tiny_file), "--planners", "aco", "--set", "time_limit=5"],
                 ["plan", str(tiny_file), "--planner", "aco", "--set", "time_limit=5"]):
        code, out, err = run(args, capsys)
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err
        assert err.startswith("--set: time_limit: the time limit is no planner parameter: "
                              "give --time-limit SECONDS")


def test_planners_lists_the_registry_and_each_planners_parameters(capsys, monkeypatch
                                                                  ) -> None:
    from typing import Annotated, ClassVar

    from pydantic import Field

    from uavplan.planners import planner_class, planner_names, registry
    from uavplan.planners.base import Planner, PlannerParams

    class StepParams(PlannerParams):
        """Parameters of ``step``."""

        size: Annotated[float, Field(gt=0, le=5, description="how far a step goes")] = 1.5

    class Step(Planner):
        """A planner known only to this test.

        Its second paragraph is not shown."""

        name: ClassVar[str] = "step"
        params_type = StepParams

    monkeypatch.setitem(registry._REGISTERED, "step", Step)
    code, out, _ = run(["planners"], capsys)
    assert code == 0 and [line.split()[0] for line in out.splitlines()] == planner_names()
    assert "\nstep     A planner known only to this test.\n" in out
    assert "aco-apf  ACO guided by the artificial potential field" in out
    code, out, _ = run(["planners", "step"], capsys)
    assert code == 0 and out.splitlines()[0] == "step: A planner known only to this test."
    assert out.splitlines()[-1].split() == ["size", "float", "(0,", "5]", "1.5", "how", "far",
                                            "a", "step", "goes"]
    code, out, _ = run(["planners", "aco", "--json"], capsys)
    document = json.loads(out)
    rho = next(p for p in document["parameters"] if p["name"] == "rho")
    assert rho == {"name": "rho", "type": "float", "bounds": {"gt": 0, "lt": 1},
                   "range": "(0, 1)", "default": 0.05,
                   "description": "evaporation ρ ∈ (0, 1) (eq. 14)"}
    assert [p["name"] for p in document["parameters"]] == list(
        planner_class("aco").params_type.model_fields)
    code, out, err = run(["planners", "nope"], capsys)
    assert code == 2 and out == "" and "unknown planner; choose from aco" in err


def test_every_built_in_parameter_says_what_it_means() -> None:
    from uavplan.planners.catalog import parameter_entries
    from uavplan.planners.registry import BUILT_IN

    for name in BUILT_IN:
        assert all(p["description"] for p in parameter_entries(name)), name


@pytest.mark.parametrize("args", [["plan", "paper-set1-mixed", "--planner", "astar", "--out", ""],
                                  ["export", str(BUNDLED_PATH), "-o", ""],
                                  ["evaluate", "paper-set1-mixed", ""]])
def test_an_empty_file_name_is_refused(tmp_path, capsys, monkeypatch, args) -> None:
    """An empty name would be the current folder: nothing is written there unasked."""
    monkeypatch.chdir(tmp_path)
    code, _, err = run(args, capsys)
    assert code == 2 and "is empty: give a file or folder name" in err
    assert len(err.strip().splitlines()) == 1 and not list(tmp_path.iterdir())


def test_a_semaphore_freed_twice_while_exiting_after_an_interrupt_prints_nothing(
        tmp_path) -> None:
    """A pool's thread can drop its queues while the resource tracker frees their semaphores
    during the exit after an interrupt: the semaphore's own finalizer then finds it gone. That
    race is made certain here (the semaphore unlinked first, dropped while the children stop),
    and the exit stays quiet."""
    script = """
import multiprocessing, sys
from _multiprocessing import sem_unlink
from uavplan.experiments import interrupts
interrupts.quiet_resource_tracker()
held = [multiprocessing.get_context("spawn").Lock()]
sem_unlink(held[0]._semlock.name)
interrupts.stop_children = lambda: held.clear()
print("stopping", file=sys.stderr)
interrupts.exit_now(130)
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=tmp_path, check=False)
    assert done.returncode == 130 and done.stderr == "stopping\n"


@pytest.mark.parametrize("command", ["plan", "simulate"])
def test_an_out_folder_holding_an_input_under_an_output_name_is_refused(
        tmp_path, capsys, command) -> None:
    """A scenario saved as OUT/result.json (JSON is a scenario format) would be replaced by
    the run's result: refused before the run, the scenario intact; a scenario in the folder
    under its own name is no obstacle."""
    examples = Path(__file__).resolve().parents[1] / "examples"
    scenario = yaml.safe_load((examples / "belief.yaml").read_text())
    kept = tmp_path / "result.json"
    kept.write_text(json.dumps(scenario))
    (tmp_path / "own.json").write_text(json.dumps(scenario))
    tail = (["--truth", str(examples / "truth.yaml"), "--planner", "optimal"]
            if command == "simulate" else ["--planner", "astar"]) + ["--out", str(tmp_path)]
    code, _, err = run([command, str(kept), *tail], capsys)
    assert code == 2 and err.strip() == (f"{kept}: is an input of this command ({kept}): "
                                         "choose another output file")
    assert json.loads(kept.read_text()) == scenario
    code, _, _ = run([command, str(tmp_path / "own.json"), *tail], capsys)
    assert code == 0 and json.loads(kept.read_text())["status"] in ("success", "arrived")


def test_only_the_files_a_run_writes_are_checked_against_its_inputs(tmp_path) -> None:
    """An input named flown.csv (a track file, say) is in the way of simulate, which writes
    that name, and not of plan, which does not; path-NAME.csv only of a fleet's plan."""
    from uavplan.errors import OutputError
    from uavplan.outputs.report import refuse_run_outputs_over

    for name in ("flown.csv", "path-a.csv"):
        (tmp_path / name).write_text("x,y\n")
    inputs = [tmp_path / "flown.csv", tmp_path / "path-a.csv"]
    refuse_run_outputs_over(tmp_path, inputs, "plan", False)
    for command, fleet, name in (("simulate", False, "flown.csv"), ("plan", True, "path-a.csv")):
        with pytest.raises(OutputError, match=f"{name}: is an input of this command"):
            refuse_run_outputs_over(tmp_path, inputs, command, fleet)
