"""Hostile and extreme input: bounded memory, one line, never a silent wrong.

Every case runs in one child process whose address space is limited to 4 GiB (RLIMIT_AS), so
a blow-up fails the test (MemoryError, a killed child) instead of taking the machine down.
Each case states its exit code and the text its one stderr line must hold.
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from conftest import base_dict
from uavplan import ScenarioError, bundled_scenario, load_scenario
from uavplan.evaluation.evaluate import PathError
from uavplan.planners import get_planner, planner_names
from uavplan.result import Path as TimedPath
from uavplan.world.core import Problem
from uavplan.world.lattice.grid import NODE_BYTES

ADDRESS_SPACE = 4 * 2**30

_CLI_WORKER = textwrap.dedent("""
    import contextlib, io, json, sys
    from uavplan.cli.main import main

    results = {}
    for name, args in json.loads(sys.stdin.read()).items():
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main(args)
                code = 0
            except SystemExit as exc:
                code = exc.code
        results[name] = [code, out.getvalue(), err.getvalue()]
    print(json.dumps(results))
""")


def _limit_address_space() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def run_limited(script: str, stdin: str = "", timeout: float = 300) -> str:
    """Run ``script`` in a child Python with a 4 GiB address space; its stdout."""
    done = subprocess.run([sys.executable, "-c", script], input=stdin, capture_output=True,
                          text=True, timeout=timeout, preexec_fn=_limit_address_space,
                          check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def _scenario_text(**changes: Any) -> str:
    return yaml.safe_dump(base_dict() | changes)


def _alias_bomb(levels: int = 9, fan: int = 9) -> str:
    """The "billion laughs": each level a list of ``fan`` aliases of the level below."""
    lines = ["a0: &a0 [" + ", ".join(['"lol"'] * fan) + "]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * fan) + "]"
              for i in range(1, levels + 1)]
    return "\n".join([*lines, f"name: *a{levels}"]) + "\n"


def _write_occupancy_files(folder: Path) -> None:
    grid = np.zeros((10, 10), dtype=np.uint8)
    grid[4, 4] = 1
    np.save(folder / "one.npy", grid)
    np.save(folder / "struct.npy", np.zeros((4, 4), dtype=[("a", "<i4"), ("b", "<f8")]))
    (folder / "zero.map").write_text("type octile\nheight 0\nwidth 0\nmap\n")
    for name, occupancy, radius in (("occ-r09", "one.npy", 0.9), ("occ-struct", "struct.npy", 0),
                                    ("occ-zero", "zero.map", 0)):
        fmt = "movingai" if occupancy.endswith(".map") else "npy"
        (folder / f"{name}.yaml").write_text(yaml.safe_dump({
            "name": name, "start": [0.5, 0.5], "goal": [8.5, 0.5], "uav": {"radius": radius},
            "occupancy": {"file": occupancy, "format": fmt}}))


def _write_files(folder: Path) -> None:
    """Every hostile input file of the suite, written into ``folder``."""
    texts = {
        "bomb.yaml": _alias_bomb(),
        "deep.yaml": "name: " + "[" * 100_000 + "]" * 100_000 + "\n",
        "deep.json": '{"name": ' + "[" * 100_000 + "]" * 100_000 + "}",
        "deep.toml": "name = " + "[" * 100_000 + "]" * 100_000 + "\n",
        # 40 MB: a 20-million-element list where a name belongs.
        "huge.json": '{"name": [' + ",".join(["1"] * 20_000_000) + "]}",
        # Under the size limit, but the wrong type with 200,000 elements.
        "long.json": json.dumps(base_dict() | {"name": [1] * 200_000}),
        "threats.json": json.dumps(base_dict() | {"static_threats": [
            {"center": [1.0 + (i % 100) * 0.08, 2.0 + (i // 100) * 0.06], "radius": 0.01}
            for i in range(100_001)]}),
        "threats10k.json": json.dumps(base_dict() | {"static_threats": [
            {"center": [1.0, 2.0], "radius": 0.01}] * 10_001}),
        "late.yaml": _scenario_text(start_time=1e300),
        "rocket.yaml": _scenario_text(mobile_threats=[{"center": [6.0, 1.0],
                                                       "velocity": [1e300, 0.0], "radius": 2.0}]),
        "snail.yaml": _scenario_text(uav={"speed": 1e-300}),
        "same.yaml": _scenario_text(goal=[1.0, 1.0]),
        "wide.yaml": _scenario_text(map={"xmin": 0.0, "xmax": 1e5, "ymin": 0.0, "ymax": 1e5},
                                    grid={"resolution": 1.0, "frame": "map"}),
        "16m.yaml": _scenario_text(map={"xmin": 0.0, "xmax": 4000.0, "ymin": 0.0,
                                        "ymax": 4000.0}, grid={"resolution": 1.0, "frame": "map"}),
        "many.json": json.dumps(base_dict() | {"mobile_threats": [], "static_threats": [
            {"center": [2.0 + (i % 100) * 0.06, 2.5 + (i // 100) * 0.01], "radius": 0.005}
            for i in range(10_000)]}),
        "spaces.csv": "x, y\n1, 1\n5, 8\n9, 8\n",
    }
    straight = math.hypot(8, 7)
    for name, times in (("fast.json", [0.0, straight / 62]),
                        ("shifted.json", [1000.0, 1000.0 + straight]),
                        ("negative.json", [-straight, 0.0])):
        texts[name] = json.dumps({"waypoints": [[1, 1], [9, 8]], "times": times})
    texts["huge-path.json"] = '{"waypoints": [' + ", ".join(["[1, 1]"] * 5_000_000) + "]}"
    texts["deep-path.json"] = '{"waypoints": ' + "[" * 100_000 + "]" * 100_000 + "}"
    texts["near.json"] = json.dumps({"waypoints": [[0.5, 0.5], [4.5, 3.95], [8.5, 0.5]]})
    texts["open.yaml"] = _scenario_text(static_threats=[], mobile_threats=[])
    for name, text in texts.items():
        (folder / name).write_text(text)
    _write_occupancy_files(folder)


def _cases(folder: Path) -> dict[str, tuple[list[str], int | None, str]]:
    """id -> (command line on the files of ``folder``, exit code (None: 0 or 1), text of the
    one stderr line)."""
    s = {name: str(folder / name) for name in (
        "bomb.yaml", "deep.yaml", "deep.json", "deep.toml", "huge.json", "long.json",
        "threats.json", "threats10k.json", "late.yaml", "rocket.yaml", "snail.yaml",
        "same.yaml", "wide.yaml", "16m.yaml", "many.json", "open.yaml", "spaces.csv",
        "fast.json", "shifted.json", "negative.json", "near.json", "deep-path.json",
        "huge-path.json")}
    s |= {name: str(folder / f"{name}.yaml") for name in ("occ-r09", "occ-struct", "occ-zero")}
    mixed = "paper-set1-mixed"
    return {
        "alias bomb": (["validate", s["bomb.yaml"]], 2, "expands to more than 250,000 values"),
        "deep yaml": (["validate", s["deep.yaml"]], 2, "deep.yaml:1:38: nesting deeper than 32"),
        "deep json": (["validate", s["deep.json"]], 2, "nesting deeper than 32 levels"),
        "deep toml": (["validate", s["deep.toml"]], 2, "nesting deeper than 32 levels"),
        "40 MB json": (["validate", s["huge.json"]], 2, "over the limit of 8 MiB"),
        "wrong-typed long list": (["validate", s["long.json"]], 2,
                                  "name: Input should be a valid string (got [1, 1, 1"),
        "1e5 static threats": (["validate", s["threats.json"]], 2,
                               "the document holds more than 250,000 values"),
        "10,001 static threats": (["validate", s["threats10k.json"]], 2,
                                  "static_threats: has more than the limit of 10,000 items"),
        "start_time 1e300": (["validate", s["late.yaml"]], 2,
                             "start_time: Input should be less than or equal to 1000000000"),
        "velocity 1e300": (["validate", s["rocket.yaml"]], 2, "mobile_threats[0].velocity[0]: "
                           "Input should be less than or equal to 1000000000000"),
        "speed 1e-300": (["validate", s["snail.yaml"]], 2,
                         "uav.speed: Input should be greater than or equal to 0.000001"),
        "start is goal": (["validate", s["same.yaml"]], 2, "goal: is the start"),
        "0 x 0 movingai map": (["validate", s["occ-zero"]], 2, "at least one row and one column"),
        "structured npy": (["validate", s["occ-struct"]], 2, "must hold booleans or numbers"),
        "1e10-node lattice": (["plan", s["wide.yaml"], "--planner", "aco"], 2,
                              "use a resolution of at least"),
        "16M-node lattice": (["plan", s["16m.yaml"], "--planner", "aco"], 2,
                             "16,000,000 nodes, needing about"),
        "1e4 static threats": (["plan", s["many.json"], "--planner", "astar"], None, ""),
        "ants x max_steps": (["plan", mixed, "--planner", "aco", "--set", "ants=10000", "--set",
                              "max_steps=100000"], 2, "ants of 100,000 steps on"),
        "iterations 1e9": (["plan", mixed, "--planner", "aco", "--set",
                            "iterations=1000000000"], 2, "iterations: Input should be less"),
        "max_steps 1e9": (["plan", mixed, "--planner", "aco", "--set", "max_steps=1000000000"],
                          2, "max_steps: Input should be less than or equal to 100000"),
        "optimal max_steps 1e9": (["plan", mixed, "--planner", "optimal", "--set",
                                   "max_steps=1000000000"], 2, "max_steps: Input should be less"),
        "pop_size 1e9": (["plan", mixed, "--planner", "pso", "--set", "pop_size=1000000000"], 2,
                         "pop_size: Input should be less than or equal to 10000"),
        "threads 64": (["plan", mixed, "--planner", "aco", "--ants", "5", "--iterations", "5",
                        "--set", "threads=64"], None, ""),
        "csv header with spaces": (["evaluate", s["open.yaml"], s["spaces.csv"]], 0, ""),
        "times 62x too fast": (["evaluate", s["open.yaml"], s["fast.json"]], 2,
                               "times[1]: subpath 0 lasts 0.171"),
        "times shifted 1000 s": (["evaluate", s["open.yaml"], s["shifted.json"]], 2,
                                 "times[0]: must be the scenario's start_time 0 s (got 1000.0)"),
        "negative times": (["evaluate", s["open.yaml"], s["negative.json"]], 2,
                           "times[0]: must be the scenario's start_time"),
        "deep path file": (["evaluate", s["open.yaml"], s["deep-path.json"]], 2,
                           "deep-path.json: nesting too deep for a path file"),
        "35 MB path file": (["evaluate", s["open.yaml"], s["huge-path.json"]], 2,
                            "path file is over the limit of 32 MiB"),
        "radius 0.9 off a blocked cell": (["evaluate", s["occ-r09"], s["near.json"]], 1, ""),
        "astar keeps the radius": (["plan", s["occ-r09"], "--planner", "astar"], 0, ""),
        "aco keeps the radius": (["plan", s["occ-r09"], "--planner", "aco", "--ants", "10",
                                  "--iterations", "20", "--seed", "1"], 0, ""),
    }


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory) -> dict[str, tuple[list[Any], tuple[list[str], int | None, str]]]:
    folder = tmp_path_factory.mktemp("hostile")
    _write_files(folder)
    cases = _cases(folder)
    stdout = run_limited(_CLI_WORKER, json.dumps({k: v[0] for k, v in cases.items()}))
    results = json.loads(stdout.strip().splitlines()[-1])
    return {name: (results[name], cases[name]) for name in cases}


CASE_IDS = list(_cases(Path()))


@pytest.mark.parametrize("case", CASE_IDS)
def test_hostile_input_gets_its_exit_code_and_one_line(outcomes, case) -> None:
    (code, out, err), (_, expected_code, expected_text) = outcomes[case]
    assert "Traceback" not in err and "Traceback" not in out
    if expected_code is None:
        assert code in (0, 1), err
    else:
        assert code == expected_code, (code, err)
    if expected_code == 2:
        assert out == "" and len(err.strip().splitlines()) == 1 and len(err) < 400, err
        assert expected_text in err, err
    else:
        assert err.strip() == "" or code == 1, err


def test_the_radius_case_names_the_blocked_cell(outcomes) -> None:
    (code, out, _), _ = outcomes["radius 0.9 off a blocked cell"]
    assert code == 1 and "comes within uav.radius 0.9 of a blocked cell" in out


def test_circle_clearance_of_1e5_circles_stays_small() -> None:
    # 10^5 circles against 10^5 points held a (points, circles, 2) array: 149 GiB.
    script = textwrap.dedent("""
        import resource
        import numpy as np
        from uavplan.world.validity.obstacles import StaticObstacles
        from uavplan.model.scenario import MapBounds
        rng = np.random.default_rng(1)
        centers = rng.uniform(0, 1000, (100_000, 2))
        obstacles = StaticObstacles(MapBounds(xmin=0, xmax=1000, ymin=0, ymax=1000), centers,
                                    np.full(100_000, 0.5))
        points = rng.uniform(0, 1000, (100_000, 2))
        clearance = obstacles.circle_clearance(points)
        brute = min(np.linalg.norm(points[:50, None] - centers[None], axis=-1).min(axis=1)
                    - 0.5 - clearance[:50])
        print(abs(brute), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    """)
    error, peak_kib = map(float, run_limited(script).split())
    assert error < 1e-9
    assert peak_kib < 1.5 * 2**20  # well under 1.5 GiB


def test_the_memory_model_matches_the_peak_rss_of_a_colony_run() -> None:
    # A 1000 x 1000 map-frame lattice (10^6 nodes), the colony at its defaults for one
    # iteration: the peak RSS beyond the warmed-up interpreter, per node, against NODE_BYTES.
    # The kernels' compilation can set a high-water mark of its own, so the peak (VmHWM) is
    # reset through /proc/self/clear_refs before the measured run.
    script = textwrap.dedent("""
        from uavplan.planners import get_planner
        from uavplan.model.scenario import scenario_from_dict
        from uavplan.world.core import Problem

        def scenario(side):
            return Problem.from_scenario(scenario_from_dict({
                "name": "m", "map": {"xmin": 0, "xmax": side, "ymin": 0, "ymax": side},
                "start": [1.0, 1.0], "goal": [side - 1.0, side - 1.5],
                "grid": {"resolution": 1.0, "frame": "map"},
                "static_threats": [{"center": [side / 2, side / 2], "radius": side / 10}]}))

        def status(field):
            with open("/proc/self/status") as lines:
                return next(int(line.split()[1]) * 1024 for line in lines
                            if line.startswith(field))

        planner = get_planner("aco", iterations=1)
        planner.plan(scenario(20), seed=1)
        with open("/proc/self/clear_refs", "w") as refs:
            refs.write("5")
        base = status("VmRSS:")
        planner.plan(scenario(1000), seed=1)
        print((status("VmHWM:") - base) / 1_000_000)
    """)
    measured = float(run_limited(script))
    assert NODE_BYTES / 1.5 <= measured <= 1.5 * NODE_BYTES, measured


@pytest.mark.parametrize("name", planner_names())
@pytest.mark.parametrize(("options", "field"), [
    ({"time_limit": 0.0}, "time_limit"), ({"time_limit": -1.0}, "time_limit"),
    ({"time_limit": math.nan}, "time_limit"), ({"time_limit": math.inf}, "time_limit"),
    ({"seed": -1}, "seed"), ({"seed": 1.5}, "seed"),
])
def test_every_planner_refuses_bad_run_arguments_before_any_work(name, options, field) -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    with pytest.raises(ScenarioError, match=f"planner: {field}: must be"):
        get_planner(name).plan(Problem.from_scenario(scenario), **options)


def test_a_path_needs_one_time_per_waypoint() -> None:
    with pytest.raises(PathError, match="times: need one time per waypoint"):
        TimedPath(np.zeros((3, 2)), np.zeros(2))
    with pytest.raises(PathError, match="waypoints: must be a list of"):
        TimedPath(np.zeros((3, 4)), np.zeros(3))


HOSTILE_NAME = "bad\x01\x0bname\x00\x1b]0;owned\x07\x1b[31m\x9b $\\frac{$ $\\undefined$"


#: Characters a name may hold that a terminal would act on: a right-to-left override and a
#: zero-width space (format characters, not controls).
FORMAT_NAME = "bad\u202ename\u200b"


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uavplan.cli.main", *args],
                          capture_output=True, text=True, check=False, timeout=120,
                          preexec_fn=_limit_address_space)


def test_hostile_names_reach_the_terminal_escaped(tmp_path) -> None:
    """A name with control characters is refused in one line that prints none of them; one
    with format characters is taken, and validate, the plan summary and the written-files
    lines print them escaped."""
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps(base_dict() | {"name": HOSTILE_NAME}))
    done = _cli("validate", str(scenario))
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not any(c in done.stderr for c in "\x00\x01\x0b\x1b\x07\x9b"), done.stderr
    assert "bad\\x01\\x0bname\\x00\\x1b]0;owned" in done.stderr
    scenario.write_text(json.dumps(base_dict() | {"name": FORMAT_NAME}))
    for args in (["validate", str(scenario)],
                 ["plan", str(scenario), "--planner", "astar", "--out", str(tmp_path / "r")]):
        done = _cli(*args)
        assert done.returncode == 0, done.stderr
        shown = done.stdout + done.stderr
        assert "\u202e" not in shown and "\u200b" not in shown, shown
        assert "bad\\u202ename\\u200b" in shown


def test_exports_with_hostile_strings_parse_in_their_tools(tmp_path) -> None:
    """KML in an XML parser, GeoJSON in json and the geojson package, .plan as QGC JSON."""
    import xml.etree.ElementTree as ET

    import geojson

    from uavplan.outputs.export import export_path

    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    scenario = scenario.model_copy(update={"name": HOSTILE_NAME})
    planned = get_planner("aco-apf", ants=20, iterations=60)
    path = planned.plan(Problem.from_scenario(scenario), seed=3).path
    planner = "aco\x00\x1b[2J"
    name = ET.fromstring(export_path(scenario, path, "kml", 30.0, planner)).find(
        ".//{http://www.opengis.net/kml/2.2}name")
    assert name is not None and "\\x01" in name.text and "\x1b" not in name.text
    text = export_path(scenario, path, "geojson", 30.0, planner)
    assert json.loads(text)["features"][0]["properties"]["scenario"] == HOSTILE_NAME
    assert geojson.loads(text).is_valid
    plan = json.loads(export_path(scenario, path, "plan", 30.0, planner))
    assert plan["fileType"] == "Plan" and plan["mission"]["items"]


# -- hostile input files: FIFOs, zones, tracks, result files, links, unbounded options --------

def _write_input_files(folder: Path) -> None:
    """The files of the input cases, written into ``folder``."""
    for name in ("fifo.yaml", "fifo.geojson", "fifo.csv", "fifo.map", "fifo.npy", "fifo.tif",
                 "fifo.plan", "fifo.jsonl", "fifo.json", "rows-fifo.jsonl"):
        os.mkfifo(folder / name)
    geo = base_dict() | {"geo_origin": {"lat": 52.0, "lon": 5.0, "alt": 0.0}}
    band = {"altitude": {"min": 0.0, "max": 20.0, "resolution": 1.0}}
    documents = {
        "zones-fifo.yaml": geo | {"no_fly_zones": [{"file": "fifo.geojson"}]},
        "track-fifo.yaml": geo | {"mobile_threats": [{"track": "fifo.csv", "radius": 1.0}]},
        "map-fifo.yaml": {"name": "m", "start": [0.5, 0.5], "goal": [3.5, 0.5],
                          "occupancy": {"file": "fifo.map", "format": "movingai"}},
        "npy-fifo.yaml": {"name": "m", "start": [0.5, 0.5], "goal": [3.5, 0.5],
                          "occupancy": {"file": "fifo.npy", "format": "npy"}},
        "terrain-npy-fifo.yaml": base_dict() | band | {"terrain": {"file": "fifo.npy"}},
        "terrain-tif-fifo.yaml": base_dict() | band | {"terrain": {"file": "fifo.tif"}},
        "inf-zone.yaml": geo | {"no_fly_zones": [{"file": "inf.geojson"}]},
        "1e400-zone.yaml": geo | {"no_fly_zones": [{"file": "1e400.geojson"}]},
        "deep-zone.yaml": geo | {"no_fly_zones": [{"file": "deep.geojson"}]},
        "deep-track.yaml": geo | {"mobile_threats": [{"track": "deep-track.geojson",
                                                      "radius": 1.0}]},
        "passwd-track.yaml": geo | {"mobile_threats": [{"track": "/etc/passwd",
                                                        "radius": 1.0}]},
        "passwd-csv-track.yaml": geo | {"mobile_threats": [{"track": "passwd.csv",
                                                            "radius": 1.0}]},
        "bench.yaml": {"scenarios": ["paper-set1-mixed"], "planners": [{"name": "astar"}],
                       "seeds": 1},
    }
    texts = {name: yaml.safe_dump(document) for name, document in documents.items()}
    ring = "[[5.0001, 52.0001], [5.0002, 52.0001], [5.0002, {}]]"
    texts |= {
        "inf.geojson": '{"type": "Polygon", "coordinates": [' + ring.format("Infinity") + "]}",
        "1e400.geojson": '{"type": "Polygon", "coordinates": [' + ring.format("1e400") + "]}",
        "deep.geojson": '{"type": ' + "[" * 200_000 + "]" * 200_000 + "}",
        "deep-track.geojson": '{"features": ' + "[" * 100_000 + "]" * 100_000 + "}",
        "deep-mission.plan": '{"mission": ' + "[" * 100_000 + "]" * 100_000 + "}",
        "passwd.csv": Path("/etc/passwd").read_text(),
    }
    result = {"planner": "astar", "scenario_file": "paper-set1-mixed",
              "path": {"waypoints": [[1.0, 1.0], [19.0, 19.0]]}}
    for name, change in (("r-int", {"scenario_file": 5}), ("r-list", {"scenario_file": [1]}),
                         ("r-true", {"scenario_file": True}),
                         ("r-nul", {"scenario_file": "paper-set1-mixed\0.yaml"})):
        texts[f"{name}.json"] = json.dumps(result | change)
    texts["r-deep-waypoints.json"] = json.dumps(result)[:-2] + ', "x": ' + "[" * 100_000 \
        + "]" * 100_000 + "}}"
    texts["r-deep.json"] = "[" * 100_000 + "]" * 100_000
    for name, text in texts.items():
        (folder / name).write_text(text)


class _InFolder(dict):
    """``folder / name`` as text for any ``name``."""

    def __init__(self, folder: Path) -> None:
        super().__init__()
        self.folder = folder

    def __missing__(self, name: str) -> str:
        return str(self.folder / name)


def _input_cases(folder: Path) -> dict[str, tuple[list[str], int | None, str]]:
    """id -> (command line, exit code, text of the one stderr line), as :func:`_cases`."""
    f = _InFolder(folder)
    fifo = "is not a regular file"
    out = str(folder / "out.kml")
    cases = {
        "fifo scenario": (["validate", f["fifo.yaml"]], 2, fifo),
        "fifo zones": (["validate", f["zones-fifo.yaml"]], 2, fifo),
        "fifo track": (["validate", f["track-fifo.yaml"]], 2, fifo),
        "fifo .map": (["validate", f["map-fifo.yaml"]], 2, fifo),
        "fifo .npy": (["validate", f["npy-fifo.yaml"]], 2, fifo),
        "fifo terrain .npy": (["validate", f["terrain-npy-fifo.yaml"]], 2, fifo),
        "fifo terrain .tif": (["validate", f["terrain-tif-fifo.yaml"]], 2, fifo),
        "fifo mission": (["upload", f["fifo.plan"], "--connect", "udpout:127.0.0.1:9"], 2, fifo),
        "fifo rows to summarize": (["bench", "summarize", f["fifo.jsonl"]], 2, fifo),
        "fifo rows to write": (["bench", f["bench.yaml"], "-o", f["rows-fifo.jsonl"]], 2, fifo),
        "fifo path": (["evaluate", "paper-set1-mixed", f["fifo.json"]], 2, fifo),
        "fifo result": (["export", f["fifo.json"], "-o", out], 2, fifo),
        "zone at Infinity": (["validate", f["inf-zone.yaml"]], 2, "Infinity is not a number"),
        "zone at 1e400": (["validate", f["1e400-zone.yaml"]], 2, "lon must be in [-180, 180]"),
        "zones nested 200,000 deep": (["validate", f["deep-zone.yaml"]], 2, "nested too deep"),
        "track nested 100,000 deep": (["validate", f["deep-track.yaml"]], 2, "nested too deep"),
        "track is /etc/passwd": (["validate", f["passwd-track.yaml"]], 2,
                                 "a track file's suffix tells its format"),
        "track is /etc/passwd named .csv": (["validate", f["passwd-csv-track.yaml"]], 2,
                                            "a CSV track needs columns t, lat, lon"),
        "mission nested 100,000 deep": (["upload", f["deep-mission.plan"], "--connect",
                                         "udpout:127.0.0.1:9"], 2, "nested too deep"),
        "scenario name with a newline": (["validate", f["missing\nline.yaml"]], 2,
                                         "missing\\nline.yaml: scenario file not found"),
        "scenario_file 5": (["export", f["r-int.json"], "-o", out], 2,
                            "scenario_file: must be a file name"),
        "scenario_file [1]": (["view", f["r-list.json"], "-o", out], 2,
                              "scenario_file: must be a file name"),
        "scenario_file true": (["animate", f["r-true.json"], "-o", out], 2,
                               "scenario_file: must be a file name"),
        "scenario_file with NUL": (["export", f["r-nul.json"], "-o", out], 2,
                                   "scenario_file: must be a file name"),
        "result waypoints 100,000 deep": (["export", f["r-deep-waypoints.json"], "-o", out], 2,
                                          "nested too deep"),
        "result 100,000 deep": (["view", f["r-deep.json"], "-o", out], 2, "nested too deep"),
        "connect runs a program": (["download", "--connect", "/usr/bin/id", "-o", out], 2,
                                   "--connect: expected udp:"),
        "connect port 99999": (["download", "--connect", "udpout:127.0.0.1:99999", "-o", out],
                               2, "the port must be in 1–65535"),
        "connect empty": (["download", "--connect", "", "-o", out], 2, "expected udp:"),
        "connect /dev/zero": (["download", "--connect", "/dev/zero", "-o", out], 2,
                              "expected udp:"),
        "connect /dev/urandom": (["download", "--connect", "/dev/urandom", "-o", out], 2,
                                 "expected udp:"),
        "connect a .tlog": (["download", "--connect", "flight.tlog", "-o", out], 2,
                            "expected udp:"),
        "connect a missing tty": (["download", "--connect", "/dev/ttyUSB97", "-o", out], 2,
                                  "no such serial device"),
        "upload --wait inf": (["upload", f["fifo.plan"], "--connect", "udpout:127.0.0.1:9",
                               "--wait", "inf"], 2, "inf is not in the range"),
        "generate --n-static 1e7": (["generate", "--count", "1", "--n-static", "10000000",
                                     "--out", str(folder / "gen")], 2, "--n-static"),
        "generate --size inf": (["generate", "--count", "1", "--size", "inf",
                                 "--out", str(folder / "gen")], 2, "--size"),
        "generate --size 0.001": (["generate", "--count", "1", "--size", "0.001",
                                   "--out", str(folder / "gen")], 2, "'--size': 0.001 is not in "
                                                                     "the range 0.01<=x"),
        "simulate --sensing-range nan": (["simulate", "paper-set1-mixed", "--truth",
                                          "paper-set1-mixed", "--planner", "astar",
                                          "--sensing-range", "nan"], 2,
                                         "sensing_range: must be a number"),
        "simulate --deviation nan": (["simulate", "paper-set1-mixed", "--truth",
                                      "paper-set1-mixed", "--planner", "astar",
                                      "--deviation", "nan"], 2, "deviation: must be a number"),
    }
    return cases


@pytest.fixture(scope="module")
def input_outcomes(tmp_path_factory) -> dict[str, Any]:
    folder = tmp_path_factory.mktemp("hostile-inputs")
    _write_input_files(folder)
    cases = _input_cases(folder)
    stdout = run_limited(_CLI_WORKER, json.dumps({k: v[0] for k, v in cases.items()}),
                         timeout=120)
    results = json.loads(stdout.strip().splitlines()[-1])
    return {name: (results[name], cases[name]) for name in cases}


@pytest.mark.parametrize("case", list(_input_cases(Path())))
def test_a_hostile_input_file_is_one_line(input_outcomes, case) -> None:
    (code, out, err), (_, expected_code, expected_text) = input_outcomes[case]
    assert "Traceback" not in err and "Traceback" not in out and "Warning" not in err
    assert code == expected_code, (code, err)
    assert len(err.strip().splitlines()) == 1 and len(err) < 400, err
    assert expected_text in err, err


def test_an_error_quotes_no_line_of_a_file_that_is_not_the_expected_kind(input_outcomes
                                                                         ) -> None:
    first = Path("/etc/passwd").read_text().splitlines()[0]
    for case in ("track is /etc/passwd", "track is /etc/passwd named .csv"):
        (_, _, err), _ = input_outcomes[case]
        assert first not in err


def _planned_astar(tmp_path: Path, name: str) -> Path:
    """``plan --out`` with astar on the small base scenario named ``name``: its result.json."""
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps(base_dict() | {"name": name}))
    done = subprocess.run([sys.executable, "-m", "uavplan.cli.main", "plan", str(scenario),
                           "--planner", "astar", "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, check=False, timeout=120,
                          preexec_fn=_limit_address_space)
    assert done.returncode == 0, done.stderr[-2000:]
    return tmp_path / "run" / "result.json"


def test_the_2d_viewer_expands_no_marker_found_in_a_name(tmp_path) -> None:
    """Markers of the viewer's template inside a name stay text, and the name is HTML text."""
    from uavplan.viz.animate import write_viewer
    from uavplan.viz.plot import solo_flight
    from uavplan.world.core import World

    name = "T__DATA__T__LAST__ <b>&</b> $x$"
    scenario = load_scenario(bundled_scenario("paper-set1-mixed")).model_copy(
        update={"name": name})
    path = get_planner("astar").plan(Problem.from_scenario(scenario)).path
    html = write_viewer(World.from_scenario(scenario), solo_flight(path, "a<i>"),
                        tmp_path / "v.html", "a<i>", frames=5).read_text()
    title = html.split("<title>", 1)[1].split("</title>", 1)[0]
    assert title == ("uavplan: T__DATA__T__LAST__ &lt;b&gt;&amp;&lt;/b&gt; &#36;x&#36; — "
                     "a&lt;i&gt;")
    assert html.count("__DATA__") == 2 and "<b>" not in html and '"map"' in html


def test_animate_into_a_path_under_a_file_is_one_line(tmp_path) -> None:
    result = _planned_astar(tmp_path, "s")
    (tmp_path / "afile").write_text("")
    done = subprocess.run([sys.executable, "-m", "uavplan.cli.main", "animate", str(result),
                           "-o", str(tmp_path / "afile" / "a.gif")],
                          capture_output=True, text=True, check=False, timeout=120)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "afile: cannot write folder" in done.stderr


def test_a_3_mb_name_is_drawn_in_normal_time_and_memory(tmp_path) -> None:
    """plan --out, animate and simulate --out draw a 3 MB name as its first 80 characters:
    each well within seconds and the 4 GiB address space (30 KB once took 111 s)."""
    name = "N$\\frac{$" * 300_000
    result = _planned_astar(tmp_path, name)
    scenario = tmp_path / "s.json"
    for args in (["animate", str(result), "-o", str(tmp_path / "a.gif"), "--frames", "5"],
                 ["simulate", str(scenario), "--truth", str(scenario), "--planner", "astar",
                  "--seed", "1", "--out", str(tmp_path / "sim")]):
        done = subprocess.run([sys.executable, "-m", "uavplan.cli.main", *args],
                              capture_output=True, text=True, check=False, timeout=120,
                              preexec_fn=_limit_address_space)
        assert done.returncode == 0, done.stderr[-2000:]
    for figure in ("run/plot.png", "run/threat.png", "a.gif", "sim/plot.png", "sim/flight.gif"):
        assert (tmp_path / figure).stat().st_size > 1000, figure


@pytest.mark.parametrize("args", [
    ["plan", "paper-set1-mixed", "--planner", "astar", "--json"],
    ["plan", "paper-set1-mixed", "--planner", "astar"],
    ["validate", "paper-set1-mixed"],
])
def test_a_closed_standard_output_is_one_line_and_exit_2(args) -> None:
    """``uavplan ... >&-``: what the command prints cannot be written, so it fails."""
    done = subprocess.run([sys.executable, "-m", "uavplan.cli.main", *args],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          check=False, timeout=120,
                          preexec_fn=lambda: os.close(1))
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == "standard output: is closed: nothing can be written to it"
