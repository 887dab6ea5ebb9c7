"""Reliability: bad input gets one line and exit 2, planning outcomes a status and exit 1, and no
planner ever calls an infeasible path a success, whatever the input."""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import base_dict, random_scenarios
from uavplan import ScenarioError, Status, evaluate
from uavplan.cli.main import main
from uavplan.model.parsing import MAX_DEPTH, MAX_VALUES
from uavplan.model.scenario import load_scenario, scenario_from_dict
from uavplan.planners import get_planner, planner_names
from uavplan.planners.base import Termination
from uavplan.result import RunStats
from uavplan.world.core import Problem


def _cli(args: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(args)
    out, err = capsys.readouterr()
    return info.value.code, out, err


def _set(data: dict, path: str, value) -> dict:
    data = copy.deepcopy(data)
    node = data
    keys = [int(k) if k.isdigit() else k for k in path.split(".")]
    for key in keys[:-1]:
        node = node[key]
    node[keys[-1]] = value
    return data


BAD_SCENARIOS = [
    # (id, document text or mutation, expected text in the one error line)
    ("yaml syntax", "name: [x\nstart: [1, 2]\n", ":2:6: YAML syntax"),
    ("json syntax", '{"name": "x" "start": [1, 2]}', ".json:1:14: JSON syntax"),
    ("toml syntax", 'name = "x\n', ".toml:1:10: TOML syntax"),
    ("wrong type speed", ("uav.speed", "fast"), "uav.speed: Input should be a valid number"),
    ("wrong type threats", ("static_threats", {"center": [1, 1]}), "static_threats:"),
    ("bool as number", ("costs.fuel_weight", True), "costs.fuel_weight"),
    ("negative radius", ("static_threats.0.radius", -1.0), "static_threats[0].radius"),
    ("negative weight", ("mobile_threats.0.weight", -2.0), "mobile_threats[0].weight"),
    ("negative uav radius", ("uav.radius", -0.5), "uav.radius"),
    ("nan", "name: x\nmap: {xmin: 0, xmax: .nan, ymin: 0, ymax: 1}\nstart: [0, 0]\n"
            "goal: [1, 1]\n", "map.xmax"),
    ("inf", "name: x\nmap: {xmin: 0, xmax: 1, ymin: 0, ymax: 1}\nstart: [0, 0]\n"
            "goal: [1, .inf]\n", "goal"),
    ("unknown key", ("grid.cellsize", 1.0), "grid.cellsize: unknown field"),
    ("unknown top-level key", ("threats", []), "threats: unknown field"),
    ("duplicate key", "name: a\nname: b\n", "duplicate key 'name'"),
    ("inverted x bounds", ("map", {"xmin": 5, "xmax": 1, "ymin": 0, "ymax": 5}), "map: xmin"),
    ("inverted y bounds", ("map", {"xmin": 0, "xmax": 5, "ymin": 5, "ymax": 5}), "map: ymin"),
    ("start outside", ("start", [11.0, 1.0]), "start: point lies outside the map"),
    ("goal outside", ("goal", [1.0, -1.0]), "goal: point lies outside the map"),
    ("start not a point", ("start", [1.0, 2.0, 3.0]), "start: must be [x, y]"),
    ("trajectory times", ("mobile_threats.0", {"trajectory": [[0, 1, 1], [0, 2, 2]],
                                               "radius": 1.0}), "mobile_threats[0].trajectory"),
    ("trajectory decreasing", ("mobile_threats.0", {"trajectory": [[2, 1, 1], [1, 2, 2]],
                                                    "radius": 1.0}),
     "trajectory times must increase"),
    ("velocity and trajectory", ("mobile_threats.0", {"center": [1, 1], "velocity": [1, 0],
                                                      "trajectory": [[0, 1, 1]], "radius": 1}),
     "mobile_threats[0]: give either center"),
    ("no motion", ("mobile_threats.0", {"radius": 1.0}), "mobile_threats[0]: give center"),
    ("resolution zero", ("grid.resolution", 0.0), "grid.resolution: Input should be greater"),
    ("resolution negative", ("grid.resolution", -1.0), "grid.resolution"),
    ("resolution too large", ("grid.resolution", 100.0), "grid.resolution: is larger"),
    ("bad frame", ("grid.frame", "polar"), "grid.frame"),
    ("bad time model", ("time_model", "warp"), "time_model"),
    ("bad schema version", ("schema_version", 2), "schema_version"),
    ("bad geo origin", ("geo_origin", {"lat": 100.0, "lon": 0.0}), "geo_origin.lat"),
    ("bad occupancy format", ("occupancy", {"file": "x.map", "format": "gif"}),
     "occupancy.format"),
    ("missing occupancy file", ("occupancy", {"file": "nope.map", "format": "movingai"}),
     "occupancy.file: file not found"),
    ("not a mapping", "- 1\n- 2\n", "mapping of scenario fields"),
    ("empty file", "\n\n", "scenario file is empty"),
    ("not utf-8", b"name: \xff\xfe\n", "not UTF-8"),
]


@pytest.mark.parametrize("case", BAD_SCENARIOS, ids=[c[0] for c in BAD_SCENARIOS])
def test_bad_scenarios_exit_2_with_one_line_naming_the_field(tmp_path, capsys, case) -> None:
    _, document, expected = case
    suffix = {"json syntax": ".json", "toml syntax": ".toml"}.get(case[0], ".yaml")
    path = tmp_path / f"scenario{suffix}"
    if isinstance(document, tuple):
        path.write_text(yaml.safe_dump(_set(base_dict(), *document)))
    elif isinstance(document, bytes):
        path.write_bytes(document)
    else:
        path.write_text(document)
    for command in (["validate", str(path)], ["plan", str(path), "--planner", "aco"]):
        code, out, err = _cli(command, capsys)
        assert code == 2 and out == ""
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert err.startswith(str(path)) and expected in err, err


BAD_PLANNER = [
    ("aco", ["--set", "rho=1.0"], "rho"), ("aco", ["--set", "rho=0"], "rho"),
    ("aco-apf", ["--ants", "0"], "ants"), ("aco", ["--iterations", "0"], "iterations"),
    ("aco", ["--set", "alpha=-1"], "alpha"), ("aco-apf", ["--set", "beta=-2"], "beta"),
    ("aco", ["--set", "colour=red"], "colour: unknown parameter"),
    ("teleport", [], "unknown planner"), ("optimal", ["--set", "max_states=0"], "max_states"),
    ("aco", ["--set", "noequals"], "expected KEY=VALUE"),
    ("aco", ["--set", "snapshots=[-1]"], "snapshots"),
]


@pytest.mark.parametrize(("planner", "extra", "expected"), BAD_PLANNER)
def test_bad_planner_parameters_exit_2(capsys, planner, extra, expected) -> None:
    code, out, err = _cli(["plan", "paper-set2-mobile", "--planner", planner, *extra], capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert expected in err and "Traceback" not in err


@pytest.mark.parametrize(("args", "expected"), [
    (["validate", "/nonexistent/s.yaml"], "scenario file not found"),
    (["validate", "/"], "is a directory"),
    (["evaluate", "paper-set1-mixed", "/nonexistent/p.json"], "path file not found"),
    (["plan", "paper-set1-mixed"], "Missing option '--planner'"),
])
def test_bad_files_and_usage_exit_2(capsys, args, expected) -> None:
    code, _, err = _cli(args, capsys)
    assert code == 2 and expected in err and len(err.strip().splitlines()) == 1


def _ring(cx: float, cy: float) -> list[dict]:
    return [{"center": [cx + 1.6 * math.cos(a), cy + 1.6 * math.sin(a)], "radius": 0.6}
            for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)]


@pytest.mark.parametrize("planner", ["aco", "aco-apf", "astar", "optimal"])
def test_planning_outcomes_exit_1_with_their_status(tmp_path, capsys, planner) -> None:
    cases = {
        "invalid_start": {"start": [5.0, 4.5]},
        "invalid_goal": {"goal": [5.0, 4.5]},
        "unreachable": {"static_threats": _ring(9.0, 8.0)},
    }
    if planner != "astar":  # astar ignores mobile threats by design
        cases["invalid_start"] = {"mobile_threats": [{"center": [1.2, 1.0], "radius": 2.0,
                                                      "core_radius": 0.5}]}
    for status, change in cases.items():
        path = tmp_path / f"{status}.yaml"
        path.write_text(yaml.safe_dump(base_dict() | change))
        code, out, _ = _cli(["plan", str(path), "--planner", planner, "--json"], capsys)
        result = json.loads(out)
        assert code == 1 and result["status"] == status, (planner, status)
        assert result["path"] is None


def test_an_enclosed_goal_ends_quickly_with_unreachable() -> None:
    scenario = scenario_from_dict(base_dict() | {"static_threats": _ring(9.0, 8.0)})
    result = get_planner("aco-apf", iterations=10**6).plan(Problem.from_scenario(scenario), seed=1)
    assert result.status is Status.UNREACHABLE and result.path is None
    refused = dataclasses.replace(result.stats, compile_time_s=None, plan_time_s=None)
    assert refused == RunStats()  # refused before any search (its kernels loaded, no more)
    assert 0.0 <= result.stats.plan_time_s < 1.0  # the refusal's own time, as every run's


#: Parameters that keep a planner quick on random scenarios. A planner without a row runs with
#: its defaults (an iterative one within QUICK_TERMINATION), so a newly registered planner is
#: covered by registering alone.
QUICK = {"aco": {"ants": 10, "iterations": 15}, "aco-apf": {"ants": 10, "iterations": 15},
         "optimal": {"max_steps": 60},
         **{name: {"pop_size": 8, "iterations": 5, "waypoints": 4}
            for name in ("pso", "ga", "de", "fa", "cmaes")}}
QUICK_TERMINATION = Termination(iterations=15)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_scenarios(), st.sampled_from(planner_names()), st.integers(0, 2**31))
def test_success_means_a_feasible_path_from_s_to_d(scenario, name, seed) -> None:
    planner = get_planner(name, **QUICK.get(name, {}))
    termination = QUICK_TERMINATION if planner.specs.iterative else None
    result = planner.plan(Problem.from_scenario(scenario), seed=seed, termination=termination)
    if result.status is Status.SUCCESS:
        metrics = evaluate(Problem.from_scenario(scenario), result.path.waypoints,
                           result.path.times)
        assert metrics.feasible and result.metrics.feasible
        assert tuple(result.path.waypoints[0]) == scenario.start
        assert tuple(result.path.waypoints[-1]) == scenario.goal
        assert (np.diff(result.path.times) > 0).all()
    elif result.path is not None:
        assert result.status in (Status.INFEASIBLE, Status.CANCELLED, Status.TIMEOUT)
    again = planner.plan(Problem.from_scenario(scenario), seed=seed, termination=termination)
    assert again.to_dict()["path"] == result.to_dict()["path"]
    assert again.status is result.status


def _moved(scenario, angle: float, shift: tuple[float, float], centre: tuple[float, float]):
    """The whole scenario rotated by ``angle`` about ``centre`` and then shifted."""
    c, s = math.cos(angle), math.sin(angle)

    def point(p):
        x, y = p[0] - centre[0], p[1] - centre[1]
        return [centre[0] + c * x - s * y + shift[0], centre[1] + s * x + c * y + shift[1]]

    def vector(v):
        return [c * v[0] - s * v[1], s * v[0] + c * v[1]]

    data = scenario.model_dump(mode="json", exclude_none=True)
    b = data["map"]
    data["map"] = {"xmin": b["xmin"] + shift[0], "xmax": b["xmax"] + shift[0],
                   "ymin": b["ymin"] + shift[1], "ymax": b["ymax"] + shift[1]}
    data["start"], data["goal"] = point(data["start"]), point(data["goal"])
    for threat in data["static_threats"]:
        threat["center"] = point(threat["center"])
    for threat in data["mobile_threats"]:
        threat["center"] = point(threat["center"])
        threat["velocity"] = vector(threat["velocity"])
    return scenario_from_dict(data)


@settings(max_examples=12, deadline=None)
@given(st.floats(0, 2 * math.pi), st.floats(-5, 5), st.floats(-5, 5), st.integers(0, 1000))
def test_rotating_and_translating_the_scenario_leaves_the_costs_unchanged(angle, dx, dy, seed):
    # Threats, S and D within 4 m of the centre of a 60 m map, and ants that die before they
    # could reach its edge (20 m away at least): the edge, which does not turn, is never seen.
    scenario = scenario_from_dict({
        "name": "invariance", "map": {"xmin": 0.0, "xmax": 60.0, "ymin": 0.0, "ymax": 60.0},
        "start": [27.0, 28.0], "goal": [33.5, 31.0], "grid": {"resolution": 1.0},
        "static_threats": [{"center": [30.0, 29.6], "radius": 1.0}],
        "mobile_threats": [{"center": [31.0, 27.0], "velocity": [0.0, 0.4], "radius": 2.0,
                            "weight": 2.0}]})
    moved = _moved(scenario, angle, (dx, dy), (30.0, 30.0))
    for name, params in (("aco-apf", {"ants": 10, "iterations": 20, "max_steps": 14}),
                         ("optimal", {"max_steps": 30})):
        planner = get_planner(name, **params)
        before = planner.plan(Problem.from_scenario(scenario), seed=seed).metrics.total_cost
        after = planner.plan(Problem.from_scenario(moved), seed=seed).metrics.total_cost
        assert after == pytest.approx(before, rel=1e-9), name


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400), st.sampled_from([".yaml", ".json", ".toml"]))
def test_the_loader_raises_only_its_own_error_on_arbitrary_bytes(tmp_path_factory, data,
                                                                  suffix) -> None:
    path = tmp_path_factory.mktemp("fuzz") / f"s{suffix}"
    path.write_bytes(data)
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert "\n" not in str(exc)


@st.composite
def mutated_documents(draw):
    """Valid scenarios with one field replaced by an arbitrary JSON value."""
    data = base_dict()
    paths = ["name", "start", "goal", "map", "map.xmin", "uav", "uav.speed", "grid.resolution",
             "grid.frame", "time_model", "costs", "static_threats", "static_threats.0",
             "static_threats.0.center", "mobile_threats.0", "mobile_threats.0.velocity",
             "mobile_threats.0.radius", "schema_version"]
    value = draw(st.recursive(
        st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
        lambda children: st.lists(children, max_size=3)
        | st.dictionaries(st.text(max_size=4), children, max_size=3), max_leaves=6))
    return _set(data, draw(st.sampled_from(paths)), value)


@settings(max_examples=300, deadline=None)
@given(mutated_documents())
def test_the_loader_raises_only_its_own_error_on_mutated_documents(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("fuzz") / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert "\n" not in str(exc)


_SCALARS = st.sampled_from(["1", "-2.5", "x", '"lol"', "null", "true", "[]", "{}", ".nan"])


@st.composite
def aliased_documents(draw) -> tuple[str, int, int]:
    """A valid scenario's YAML with anchors and aliases spliced in. Optionally a chain of
    anchored lists, each holding ``fan`` aliases of the one before (an alias bomb when large;
    its keys are unknown fields), with some field an alias to one of them; or some field
    nested ``depth`` lists deep; or an anchor on one field reused by another (or, validly, a
    static threat's radius reused by a mobile threat).
    Returns (text, values the chain expands to, depth)."""
    fan, levels = draw(st.integers(1, 12)), draw(st.integers(0, 7))
    chain = draw(st.booleans())
    lines = []
    if chain:
        lines = [f"a0: &a0 [{', '.join(draw(st.lists(_SCALARS, min_size=fan, max_size=fan)))}]"]
        lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * fan)}]"
                  for i in range(1, levels + 1)]
    data = base_dict()
    field = draw(st.sampled_from(sorted(data)))
    depth = draw(st.integers(0, 60))
    body = yaml.safe_dump(data, default_flow_style=True, width=10**6).strip()[1:-1]
    items = dict(item.split(": ", 1) for item in _top_level_items(body))
    choice = draw(st.sampled_from(["alias", "nest", "anchor", "reuse"] if chain
                                  else ["nest", "anchor", "reuse"]))
    if choice == "reuse":  # a valid use: the mobile threat's radius aliases the static one's
        items["static_threats"] = items["static_threats"].replace("radius: 1.0", "radius: &r 1.0")
        items["mobile_threats"] = items["mobile_threats"].replace("radius: 2.0", "radius: *r")
    elif choice == "alias":
        items[field] = f"*a{draw(st.integers(0, levels))}"
    elif choice == "nest":
        items[field] = "[" * depth + draw(_SCALARS) + "]" * depth
    else:
        other = draw(st.sampled_from(sorted(data)))
        items[field] = f"&f {items[field]}"
        if other != field:
            items[other] = "*f"
    lines += [f"{key}: {value}" for key, value in items.items()]
    expanded = sum(fan ** (level + 1) for level in range(levels + 1)) if chain else 0
    return "\n".join(lines) + "\n", expanded, depth if choice == "nest" else 0


def _top_level_items(flow: str) -> list[str]:
    """The comma-separated items of a flow mapping's body, split at nesting level 0."""
    items, level, current = [], 0, ""
    for char in flow:
        level += char in "[{"
        level -= char in "]}"
        if char == "," and level == 0:
            items.append(current.strip())
            current = ""
        else:
            current += char
    return [*items, current.strip()]


@settings(max_examples=200, deadline=None)
@given(aliased_documents())
def test_the_loader_bounds_anchors_aliases_and_nesting(tmp_path_factory, document) -> None:
    text, expanded, depth = document
    path = tmp_path_factory.mktemp("fuzz") / "s.yaml"
    path.write_text(text)
    # The document holds the chain's values once or (aliased by a field) at most twice more,
    # plus fewer than 200 of its own.
    try:
        load_scenario(path)
    except ScenarioError as exc:
        message = str(exc)
        assert "\n" not in message and len(message) < 400
        if expanded > MAX_VALUES:
            assert "expands to more than" in message
        elif 2 * expanded + 200 <= MAX_VALUES:
            assert "expands to more than" not in message
            assert ("nesting deeper than" in message) == (depth > MAX_DEPTH - 2)
    else:
        assert expanded == 0 and depth <= MAX_DEPTH - 2
        assert "&r" not in text or load_scenario(path).mobile_threats[0].radius == 1.0


def _moved_dict(dx: float, frame: str) -> dict:
    """``base_dict()`` with every position moved by dx along x (exactly: the values are
    multiples of 0.5 and dx an integer, so that at 1e12 they are still exact doubles)."""
    data = base_dict()
    data["map"] = {"xmin": dx, "xmax": dx + 10.0, "ymin": 0.0, "ymax": 10.0}
    data["grid"] = {"resolution": 0.5, "frame": frame}
    data["start"], data["goal"] = [dx + 1.0, 1.0], [dx + 9.0, 8.0]
    data["static_threats"][0]["center"] = [dx + 5.0, 4.5]
    data["mobile_threats"] = [{"trajectory": [[0.0, dx + 6.0, 1.0], [8.0, dx + 6.0, 5.0]],
                               "radius": 2.0}]
    return data


@pytest.mark.parametrize("frame", ["aligned", "map"])
@pytest.mark.parametrize("name", planner_names())
def test_a_map_far_from_the_origin_is_planned_as_the_same_map_near_it(name: str,
                                                                     frame: str) -> None:
    """Planning is relative to the map (World.local): moved out to x = 1e12, where a double
    keeps a position to 1.2e-4 m, every planner takes the same decisions: the same times and
    the same path moved by the offset, scored by the evaluator within the rounding of its
    coordinates; a success stays a success."""
    params = {"ants": 10, "iterations": 15} if name.startswith("aco") else {}
    runs = []
    for dx in (0.0, 1e6, 1e12 - 10.0):
        problem = Problem.from_scenario(scenario_from_dict(_moved_dict(dx, frame)))
        runs.append((dx, get_planner(name, **params).plan(problem, seed=3)))
    near = runs[0][1]
    assert near.ok, near.message
    for dx, far in runs[1:]:
        assert far.ok, far.message
        np.testing.assert_array_equal(far.path.times, near.path.times)
        np.testing.assert_array_equal(far.path.waypoints, near.path.waypoints + np.array([dx, 0.0]))
        assert far.metrics.length == pytest.approx(near.metrics.length, rel=1e-9, abs=1e-3)
        # the cost follows the waypoints' rounding (eps · dx, 1.2e-4 m at 1e12) times its
        # sensitivity, up to 1/d³ next to a mobile core that astar flies through
        assert far.metrics.total_cost == pytest.approx(near.metrics.total_cost,
                                                       rel=max(1e-15 * dx, 1e-9))
        assert far.metrics.waypoints == near.metrics.waypoints


def _moved_3d(dx: float, folder) -> dict:
    """A 3-D map 20 m square from x = dx with terrain, a zone with a hole and a mobile sphere,
    every position moved exactly (multiples of 0.5 from an integer dx)."""
    np.save(folder / "ground.npy", np.add.outer(np.arange(5.0), np.arange(5.0)) * 0.25)
    return {"name": "far-3d", "map": {"xmin": dx, "xmax": dx + 20.0, "ymin": -20.0,
                                      "ymax": 0.0},
            "start": [dx + 2.0, -18.0, 3.0], "goal": [dx + 18.0, -2.0, 3.0],
            "grid": {"resolution": 1.0, "frame": "map"},
            "altitude": {"min": 2.5, "max": 6.5, "resolution": 1.0},
            "terrain": {"file": "ground.npy", "cell_size": 4.0, "origin": [dx, -20.0],
                        "clearance": 0.5},
            "static_threats": [{"center": [dx + 10.0, -10.0], "radius": 2.5, "z_max": 4.0}],
            "no_fly_zones": [{"polygon": [[dx + 4.0, -8.0], [dx + 8.0, -8.0], [dx + 8.0, -4.0],
                                          [dx + 4.0, -4.0]],
                              "holes": [[[dx + 5.0, -7.0], [dx + 7.0, -7.0],
                                         [dx + 6.0, -5.0]]]}],
            "mobile_threats": [{"trajectory": [[0.0, dx + 14.0, -16.0, 4.0],
                                               [20.0, dx + 14.0, -4.0, 4.0]], "radius": 2.0,
                                "core_radius": 0.5}]}


@pytest.mark.parametrize("name", ["optimal", "aco-apf", "pso"])
def test_a_3d_map_with_terrain_and_zones_far_from_the_origin_plans_the_same(name: str,
                                                                          tmp_path) -> None:
    """The same with the altitude band, a heightmap, a capped cylinder, a zone with a hole
    and a mobile sphere, moved to a negative corner and out to 1e12; and a colony warm-started
    there from its own earlier run starts from the same pheromone."""
    params = {"ants": 8, "iterations": 10} if name.startswith("aco") else (
        {"iterations": 20} if name == "pso" else {})
    runs = []
    for dx in (0.0, -7e5, 1e12 - 20.0):
        problem = Problem.from_scenario(scenario_from_dict(_moved_3d(dx, tmp_path),
                                                           base_dir=tmp_path))
        first = get_planner(name, **params).plan(problem, seed=4)
        warm = (get_planner(name, **params).plan(problem, seed=5, warm_start=first.warm_state)
                if first.warm_state is not None else None)
        runs.append((dx, first, warm))
    _, near, near_warm = runs[0]
    assert near.ok, near.message
    for dx, far, far_warm in runs[1:]:
        assert far.ok, far.message
        np.testing.assert_array_equal(far.path.times, near.path.times)
        np.testing.assert_array_equal(far.path.waypoints[1:-1],
                                      near.path.waypoints[1:-1] + np.array([dx, 0.0, 0.0]))
        assert far.metrics.total_cost == pytest.approx(near.metrics.total_cost,
                                                       rel=max(1e-15 * abs(dx), 1e-9))
        if near_warm is not None:
            np.testing.assert_array_equal(far_warm.path.times, near_warm.path.times)


def test_smoothing_far_from_the_origin_keeps_the_path_feasible_and_no_worse() -> None:
    """Smoothing works relative to the map too: at x = 1e12 it shortens the colony's path
    exactly as near the origin (the same cost to the coordinates' rounding), and the result
    begins and ends exactly at S and D."""
    from uavplan.planners.smoothing import smooth_result

    costs = []
    for dx in (0.0, 1e12 - 10.0):
        problem = Problem.from_scenario(scenario_from_dict(_moved_dict(dx, "aligned")))
        result = get_planner("aco-apf", ants=10, iterations=15).plan(problem, seed=3)
        smoothed = smooth_result(problem, result)
        assert smoothed.ok and smoothed.metrics.total_cost <= result.metrics.total_cost
        assert tuple(smoothed.path.waypoints[0]) == problem.scenario.start
        assert tuple(smoothed.path.waypoints[-1]) == problem.scenario.goal
        costs.append(smoothed.metrics.total_cost)
    assert costs[1] == pytest.approx(costs[0], rel=1e-3)


def test_the_evaluator_allows_the_rounding_of_far_coordinates_and_no_more() -> None:
    """At x = 1e12 a waypoint is rounded to 1.2e-4 m, so lengths and times disagree by that
    much: accepted. A time off by two millimetres of flight is still refused."""
    far = 1e12 - 10.0
    problem = Problem.from_scenario(scenario_from_dict(_moved_dict(far, "map")))
    waypoints = np.array([[far + 1.0, 1.0], [far + 1.0 + 0.1 / 3.0, 2.0], [far + 9.0, 8.0]])
    exact = np.array([[1.0, 1.0], [1.0 + 0.1 / 3.0, 2.0], [9.0, 8.0]])
    times = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(exact, axis=0), axis=1))])
    assert evaluate(problem, waypoints, times).length == pytest.approx(times[-1], abs=1e-3)
    late = times + np.array([0.0, 0.0, 2e-3])
    with pytest.raises(ScenarioError, match="disagree with the UAV's speed"):
        evaluate(problem, waypoints, late)


def test_a_path_the_evaluator_cannot_score_is_a_status_not_an_exception(tmp_path) -> None:
    """A planner's path whose times disagree with the speed ends ``infeasible`` with the
    evaluator's reason and keeps its path, instead of raising out of the planner, and
    ``plan --out`` writes the result and the path without figures."""
    from uavplan.outputs.report import write_run_outputs
    from uavplan.planners.base import PlannerParams, finish
    from uavplan.result import Path

    problem = Problem.from_scenario(scenario_from_dict(base_dict()))
    path = Path(np.array([problem.scenario.start, problem.scenario.goal]), np.array([0.0, 1.0]))
    result = finish("mine", problem, 1, PlannerParams(), path, Status.SUCCESS)
    assert result.status is Status.INFEASIBLE and "disagree with the UAV's speed" in result.message
    assert result.path is path and result.metrics is None
    write_run_outputs(result, problem, result.to_dict(), tmp_path)
    assert {p.name for p in tmp_path.iterdir()} == {"result.json", "path.csv"}
