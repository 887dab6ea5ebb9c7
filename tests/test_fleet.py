"""Fleets (docs/model.md, "Fleets"): a threat's ``active`` window, the exact closest approach
of two flights against hand-computed values and dense sampling, prioritized planning that is
conflict-free where independent plans collide, re-ordering, the errors when no order works,
and the commands (plan, evaluate, export) on a fleet."""

from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path as FilePath
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import base_dict
from test_cli import run
from uavplan import evaluate
from uavplan.errors import ParameterError, ScenarioError
from uavplan.evaluation.fleet import closest_approaches, evaluate_fleet
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.fleet import plan_fleet, vehicle_seed
from uavplan.result import Path, Status
from uavplan.world.core import Problem, World
from uavplan.world.threats import ThreatTable, flight_threat, segment_min_distance


def _fleet_dict(uavs: list[dict[str, Any]], separation: float = 1.0, **changes: Any
                ) -> dict[str, Any]:
    """A 20 m open map (one static threat at (5, 5)) with the fleet ``uavs`` on a map-frame
    lattice; ``changes`` replace top-level fields."""
    data = copy.deepcopy(base_dict())
    for field in ("start", "goal"):
        del data[field]
    data |= {"name": "fleet", "map": {"xmin": 0.0, "xmax": 20.0, "ymin": 0.0, "ymax": 20.0},
             "grid": {"resolution": 0.5, "frame": "map"}, "mobile_threats": [],
             "static_threats": [{"center": [5.0, 5.0], "radius": 1.5}],
             "fleet": {"separation": separation, "uavs": uavs}}
    return data | changes


#: Two vehicles head-on along the same line: flown alone, each goes straight through the other.
HEAD_ON = [{"name": "east", "start": [2.0, 10.0], "goal": [18.0, 10.0]},
           {"name": "west", "start": [18.0, 10.0], "goal": [2.0, 10.0]}]
#: Four vehicles whose straight routes cross in the middle of the map.
CROSSING = [{"name": "a", "start": [1.0, 10.0], "goal": [19.0, 10.0]},
            {"name": "b", "start": [10.0, 1.0], "goal": [10.0, 19.0]},
            {"name": "c", "start": [19.0, 11.0], "goal": [1.0, 11.0]},
            {"name": "d", "start": [11.0, 19.0], "goal": [11.0, 1.0], "start_time": 1.0}]


def _world(uavs: list[dict[str, Any]], **changes: Any) -> World:
    return World.from_scenario(scenario_from_dict(_fleet_dict(uavs, **changes)))


def _straight(start: tuple[float, ...], goal: tuple[float, ...], t0: float = 0.0,
              speed: float = 1.0) -> Path:
    points = np.array([start, goal], dtype=float)
    return Path(points, np.array([t0, t0 + math.dist(start, goal) / speed]))


# --- the active window -------------------------------------------------------------------


def _standing_threat(active: list[float] | None, core: float = 0.5) -> dict[str, Any]:
    threat: dict[str, Any] = {"center": [5.0, 1.0], "velocity": [0.0, 0.0], "radius": 2.0,
                              "core_radius": core}
    return threat if active is None else threat | {"active": active}


def test_a_threat_outside_its_window_neither_costs_nor_blocks() -> None:
    """The base scenario's straight line y = 1 runs through a threat standing at (5, 1): with
    the threat always there the path is infeasible (its core); active only after the UAV has
    passed, it costs exactly what a scenario without it costs."""
    data = copy.deepcopy(base_dict()) | {"static_threats": [], "goal": [9.0, 1.0]}
    line = np.array([[1.0, 1.0], [9.0, 1.0]])
    always = Problem.from_scenario(scenario_from_dict(data | {
        "mobile_threats": [_standing_threat(None)]}))
    later = Problem.from_scenario(scenario_from_dict(data | {
        "mobile_threats": [_standing_threat([20.0, 30.0])]}))
    none = Problem.from_scenario(scenario_from_dict(data | {"mobile_threats": []}))
    assert not evaluate(always, line).feasible
    assert evaluate(later, line).feasible
    assert evaluate(later, line).total_cost == evaluate(none, line).total_cost == 8.0
    # a window covering the pass costs what the threat that is always there costs
    soft = [_standing_threat(None, core=0.0)]
    windowed = [_standing_threat([3.0, 5.0], core=0.0)]
    cost = [evaluate(Problem.from_scenario(scenario_from_dict(data | {"mobile_threats": m})),
                     line).threat_cost for m in (soft, windowed)]
    assert cost[0] > 0 and cost[1] > 0 and cost[1] < cost[0]


def test_active_must_be_an_increasing_pair() -> None:
    data = copy.deepcopy(base_dict())
    data["mobile_threats"][0]["active"] = [5.0, 5.0]
    with pytest.raises(ScenarioError, match=r"mobile_threats\[0\]\.active: .*until after from"):
        scenario_from_dict(data)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-5, 5), min_size=4, max_size=4),
       st.floats(0.0, 4.0), st.floats(0.1, 4.0), st.floats(0.0, 6.0), st.floats(0.1, 6.0))
def test_the_windowed_distance_is_the_least_over_the_window(xy: list[float], t0: float,
                                                           duration: float, start: float,
                                                           length: float) -> None:
    """Against dense sampling of both motions at the times both the move and the threat's
    window hold (the threat flies a bent track): never above the sampled least distance, and
    below it by no more than the two speeds can close in half a sample step."""
    threat = flight_threat(np.array([[0.0, 0.0], [2.0, 1.0], [0.0, 3.0]]),
                           np.array([start, start + length / 2, start + length]), 0.0)
    table = ThreatTable.from_threats([threat])
    t1 = t0 + duration
    exact = segment_min_distance(xy[0], xy[1], 0.0, t0, xy[2], xy[3], 0.0, t1, 0, *table.arrays())
    lo, hi = max(t0, start), min(t1, start + length)
    if lo > hi:
        assert exact == math.inf
        return
    times = np.linspace(lo, hi, 4001)
    w = (times - t0) / duration
    uav = np.column_stack([xy[0] + w * (xy[2] - xy[0]), xy[1] + w * (xy[3] - xy[1])])
    sampled = float(np.hypot(*(uav - table.positions(times)[:, 0]).T).min())
    speeds = math.dist(xy[:2], xy[2:]) / duration + 2 * math.hypot(2, 2) / length
    assert exact <= sampled + 1e-9
    assert sampled - exact <= speeds * (hi - lo) / 4000 / 2 + 1e-9


# --- the fleet's closest approach ---------------------------------------------------------


def test_head_on_flights_pass_at_their_offset_less_both_radii() -> None:
    """East along y = 0 and west along y = 1 from x = 10, both at 1 m/s from t = 0: they meet
    at x = 5, t = 5, 1 m apart; with radii 0.2 and 0.3 the clearance is 0.5."""
    east = _straight((0.0, 0.0), (10.0, 0.0))
    west = _straight((10.0, 1.0), (0.0, 1.0))
    [approach] = closest_approaches(["e", "w"], [east, west], [0.2, 0.3])
    assert approach.clearance == pytest.approx(0.5, abs=1e-12)
    assert approach.during == (0.0, 10.0)


def test_a_vehicle_not_yet_in_the_air_counts_for_nobody() -> None:
    """The same lines, the second vehicle leaving at t = 20: they are never in the air
    together, so no approach is finite; leaving at t = 4, they meet at x = 7, 1 m apart
    (the first at 7 at t = 7, the second at 10 − 3 = 7 too)."""
    east = _straight((0.0, 0.0), (10.0, 0.0))
    [apart] = closest_approaches(["e", "w"], [east, _straight((10.0, 1.0), (0.0, 1.0), 20.0)],
                                 [0.0, 0.0])
    assert apart.clearance == math.inf
    [late] = closest_approaches(["e", "w"], [east, _straight((14.0, 1.0), (0.0, 1.0), 0.0)],
                                [0.0, 0.0])
    assert late.clearance == pytest.approx(1.0, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0, 20), min_size=8, max_size=8), st.floats(0, 5), st.floats(0, 5))
def test_closest_approach_matches_dense_sampling(xy: list[float], ta: float, tb: float) -> None:
    """Two bent flights at 1 m/s from their start times: the exact least distance is never
    above the sampled one and below it by at most what they close in half a step."""
    paths = []
    for (x0, y0, x1, y1), t0 in ((xy[:4], ta), (xy[4:], tb)):
        points = np.array([[x0, y0], [x1, y0], [x1, y1]])
        legs = np.hypot(*np.diff(points, axis=0).T)
        if (legs == 0).any():
            return
        paths.append(Path(points, t0 + np.concatenate([[0.0], np.cumsum(legs)])))
    [approach] = closest_approaches(["a", "b"], paths, [0.0, 0.0])
    lo = max(paths[0].times[0], paths[1].times[0])
    hi = min(paths[0].times[-1], paths[1].times[-1])
    if lo > hi:
        assert approach.clearance == math.inf
        return
    times = np.linspace(lo, hi, 20001)
    where = [np.column_stack([np.interp(times, p.times, p.waypoints[:, k]) for k in (0, 1)])
             for p in paths]
    sampled = float(np.hypot(*(where[0] - where[1]).T).min())
    assert approach.clearance <= sampled + 1e-9
    assert sampled - approach.clearance <= 2 * (hi - lo) / 20000 / 2 + 1e-9


# --- prioritized planning -------------------------------------------------------------------


def test_planned_alone_head_on_vehicles_collide_and_the_fleet_plan_does_not() -> None:
    world = _world(HEAD_ON)
    optimal = get_planner("optimal")
    alone = [optimal.plan(world.vehicle_problem(i)) for i in range(2)]
    approach = closest_approaches(["east", "west"], [r.path for r in alone], [0.0, 0.0])[0]
    assert approach.clearance < 1.0
    result = plan_fleet(world, optimal)
    assert result.ok and result.metrics.feasible and not result.metrics.conflicts
    assert result.metrics.closest is not None and result.metrics.closest.clearance > 1.0
    own, metrics = evaluate_fleet(world, [run.result.path for run in result.vehicles])
    assert metrics.feasible and all(m.feasible for m in own)
    # the first vehicle flies its own optimum; the second pays for giving way, and the total
    # is at least the sum of the optima
    solo = [r.metrics.total_cost for r in alone]
    costs = [run.metrics.total_cost for run in result.vehicles]
    assert costs[0] == pytest.approx(solo[0], abs=1e-9)
    assert costs[1] > solo[1]
    assert metrics.total_cost == pytest.approx(sum(costs)) and metrics.total_cost >= sum(solo)


@pytest.mark.parametrize("planner", ["optimal", "aco-apf"])
def test_a_crossing_fleet_is_conflict_free_and_reproducible(planner: str) -> None:
    world = _world(CROSSING, mobile_threats=[{"center": [15.0, 3.0], "velocity": [-0.3, 0.2],
                                              "radius": 2.0, "core_radius": 0.5}])
    first = plan_fleet(world, get_planner(planner), seed=3)
    again = plan_fleet(world, get_planner(planner), seed=3)
    assert first.ok, first.message
    assert first.metrics.closest.clearance > 1.0
    assert first.vehicles[3].result.path.times[0] == 1.0  # d leaves at its start time
    for one, two in zip(first.vehicles, again.vehicles, strict=True):
        np.testing.assert_array_equal(one.result.path.waypoints, two.result.path.waypoints)


def test_a_vehicle_blocked_at_its_start_goes_first() -> None:
    """``b`` leaves at t = 5 from 0.3 m beside where ``a`` is then: planned second, its start
    is inside a's core; planned first, a gives way and both fly."""
    uavs = [{"name": "a", "start": [1.0, 10.0], "goal": [19.0, 10.0]},
            {"name": "b", "start": [6.0, 10.3], "goal": [6.0, 19.0], "start_time": 5.0}]
    result = plan_fleet(_world(uavs), get_planner("optimal"))
    assert result.ok, result.message
    assert result.order == ("b", "a") and result.orderings == 2


def test_no_conflict_free_order_is_a_clear_failure(capsys, tmp_path: FilePath) -> None:
    """Two vehicles leaving one point at one time: every order puts a start inside the other's
    core, which the message names as that vehicle (it is a mobile threat to the planner)."""
    uavs = [{"name": "a", "start": [2.0, 10.0], "goal": [18.0, 10.0]},
            {"name": "b", "start": [2.0, 10.0], "goal": [18.0, 12.0]}]
    result = plan_fleet(_world(uavs), get_planner("optimal"))
    assert result.status is Status.NOT_FOUND and result.orderings == 2
    assert result.message == ("vehicle a found no path around b after 2 priority orders: the "
                              "start is inside vehicle b's separation at t=0")
    file = tmp_path / "stuck.yaml"
    file.write_text(yaml.safe_dump(_fleet_dict(uavs)))
    code, out, _ = run(["plan", str(file), "--planner", "optimal", "--json"], capsys)
    document = json.loads(out)
    assert code == 1 and document["status"] == "not_found"
    assert [v["status"] for v in document["fleet"]] == ["invalid_start", "success"]


def test_a_vehicle_that_fails_alone_ends_the_plan() -> None:
    uavs = [{"name": "a", "start": [2.0, 10.0], "goal": [5.0, 5.0]},
            {"name": "b", "start": [2.0, 2.0], "goal": [18.0, 2.0]}]
    result = plan_fleet(_world(uavs), get_planner("optimal"))
    assert result.status is Status.INVALID_GOAL and result.orderings == 1
    assert result.message.startswith("vehicle a found no path alone")
    assert result.vehicles[1].result is None


def test_vehicles_keep_their_own_speed_radius_and_seed() -> None:
    uavs = [{"name": "fast", "start": [2.0, 10.0], "goal": [18.0, 10.0], "speed": 2.0,
             "radius": 0.4},
            {"name": "slow", "start": [18.0, 10.0], "goal": [2.0, 10.0]}]
    world = _world(uavs)
    problem = world.vehicle_problem(0)
    assert problem.scenario.uav.speed == 2.0 and problem.scenario.uav.radius == 0.4
    assert world.vehicle_problem(1).world.obstacles is world.obstacles  # the shared tables
    result = plan_fleet(world, get_planner("optimal"))
    assert result.ok
    fast = result.vehicles[0].result.path
    assert fast.times[-1] == pytest.approx(result.vehicles[0].metrics.length / 2.0)
    assert result.metrics.closest.clearance > 1.0  # centre distance less 0.4
    assert vehicle_seed(7, 0) != vehicle_seed(7, 1) and vehicle_seed(None, 0) is None


def test_the_fleet_budget_is_shared() -> None:
    world = _world(CROSSING)
    result = plan_fleet(world, get_planner("aco-apf", iterations=10_000), time_limit=0.5)
    assert result.status is Status.TIMEOUT
    assert result.plan_time_s < 5.0


def test_a_3d_fleet_separates_in_3d() -> None:
    data = _fleet_dict([{"name": "low", "start": [2.0, 10.0, 2.0], "goal": [18.0, 10.0, 2.0]},
                        {"name": "high", "start": [18.0, 10.0, 2.0],
                         "goal": [2.0, 10.0, 2.0]}],
                       altitude={"min": 2.0, "max": 6.0, "resolution": 1.0})
    world = World.from_scenario(scenario_from_dict(data))
    result = plan_fleet(world, get_planner("optimal"))
    assert result.ok, result.message
    assert result.vehicles[0].result.path.waypoints.shape[1] == 3
    assert result.metrics.closest.clearance > 1.0


# --- the scenario's fleet block ---------------------------------------------------------------


def test_the_top_level_endpoints_are_the_first_vehicles() -> None:
    scenario = scenario_from_dict(_fleet_dict(HEAD_ON))
    assert scenario.start == (2.0, 10.0) and scenario.goal == (18.0, 10.0)
    with pytest.raises(ScenarioError, match="start: must be the first vehicle's"):
        scenario_from_dict(_fleet_dict(HEAD_ON, start=[1.0, 1.0]))


@pytest.mark.parametrize(("change", "message"), [
    ({"name": "east"}, r"fleet\.uavs: .*two vehicles are named 'east'"),
    ({"start": [25.0, 10.0]}, r"fleet\.uavs\[1\]\.start: point lies outside the map"),
    ({"speed": 1e-9}, r"fleet\.uavs\[1\]\.speed"),
    ({"start_time": 1e10}, r"fleet\.uavs\[1\]\.start_time"),
    ({"start": [2.0, 10.0, 3.0]}, r"fleet\.uavs\[1\]\.start: must be \[x, y\]"),
    ({"goal": [18.0, 10.0]}, r"fleet\.uavs\[1\]\.goal: is the vehicle's start"),
    ({"name": "a b"}, r"fleet\.uavs\[1\]\.name"),
])
def test_bad_vehicles_are_named(change: dict[str, Any], message: str) -> None:
    uavs = copy.deepcopy(HEAD_ON)
    uavs[1] |= change
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict(_fleet_dict(uavs))


def test_single_uav_entry_points_refuse_a_fleet() -> None:
    world = _world(HEAD_ON)
    with pytest.raises(ParameterError, match=r"fleet: Planner\.plan plans one UAV"):
        get_planner("optimal").plan(world.problem())


# --- the commands ---------------------------------------------------------------------------


def test_plan_evaluate_and_export_a_fleet(capsys, tmp_path: FilePath) -> None:
    data = _fleet_dict(CROSSING, geo_origin={"lat": 47.397, "lon": 8.545, "alt": 488.0})
    file = tmp_path / "fleet.yaml"
    file.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    code, text, _ = run(["plan", str(file), "--planner", "optimal", "--json", "--out",
                         str(out)], capsys)
    document = json.loads(text)
    assert code == 0 and document["status"] == "success"
    assert [v["name"] for v in document["fleet"]] == ["a", "b", "c", "d"]
    assert set(document["fleet"][0]) >= {"name", "status", "path", "metrics"}
    assert document["fleet_metrics"]["conflicts"] == []
    assert sorted(p.name for p in out.iterdir()) == [
        "path-a.csv", "path-b.csv", "path-c.csv", "path-d.csv", "plot.png", "result.json"]
    code, text, _ = run(["evaluate", str(file), str(out / "result.json"), "--json"], capsys)
    scored = json.loads(text)
    assert code == 0 and scored["fleet_metrics"]["feasible"]
    assert [v["metrics"]["total_cost"] for v in scored["fleet"]] == [
        v["metrics"]["total_cost"] for v in document["fleet"]]
    code, _, err = run(["evaluate", str(file), str(out / "path-a.csv")], capsys)
    assert code == 2 and "a fleet scenario's paths come as its fleet result" in err
    code, _, _ = run(["export", str(out / "result.json"), "-o", str(tmp_path / "m.plan")],
                     capsys)
    assert code == 0
    for name in "abcd":
        mission = json.loads((tmp_path / f"m-{name}.plan").read_text())
        assert mission["fileType"] == "Plan"
    _check_fleet_figures(out / "result.json", capsys, tmp_path)


def _check_fleet_figures(result: FilePath, capsys: Any, tmp_path: FilePath) -> None:
    """animate and view draw every vehicle of a fleet's result, each where its own timed path
    puts it (at its start until it leaves, at its goal once it has arrived), or the one
    vehicle --uav names."""
    from PIL import Image

    code, _, _ = run(["animate", str(result), "--frames", "6", "-o", str(tmp_path / "f.gif")],
                     capsys)
    assert code == 0
    with Image.open(tmp_path / "f.gif") as image:
        assert image.n_frames == 6
    code, _, _ = run(["view", str(result), "-o", str(tmp_path / "f.html")], capsys)
    assert code == 0
    data = _viewer_data(tmp_path / "f.html")
    document = json.loads(result.read_text())
    assert [f["name"] for f in data["flights"]] == ["a", "b", "c", "d"]
    stamps = [np.array(vehicle["path"]["times"]) for vehicle in document["fleet"]]
    t = np.linspace(min(s[0] for s in stamps), max(s[-1] for s in stamps), len(data["t"]))
    np.testing.assert_allclose(data["t"], t, atol=1e-4)
    for flight, vehicle, uav in zip(data["flights"], document["fleet"], CROSSING, strict=True):
        waypoints = np.array(vehicle["path"]["waypoints"])
        times = np.array(vehicle["path"]["times"])
        expected = np.column_stack([np.interp(t, times, waypoints[:, i]) for i in range(2)])
        np.testing.assert_allclose(flight["uav"], expected, atol=1e-6)
        np.testing.assert_allclose(flight["uav"][0], uav["start"], atol=1e-6)
        np.testing.assert_allclose(flight["uav"][-1], uav["goal"], atol=1e-6)
        assert flight["airborne"] == ((times[0] <= t) & (t <= times[-1])).tolist()
        assert flight["ring"] == pytest.approx(0.5)  # radius 0 plus half the separation 1
    assert data["t"][0] == 0.0 and not data["flights"][3]["airborne"][0]  # d leaves at 1 s
    code, _, _ = run(["view", str(result), "--uav", "b", "-o", str(tmp_path / "b.html")],
                     capsys)
    [only] = _viewer_data(tmp_path / "b.html")["flights"]
    assert code == 0 and only["name"] == "b" and only["color"] == data["flights"][1]["color"]
    assert only["uav"][0] == CROSSING[1]["start"] and only["uav"][-1] == CROSSING[1]["goal"]
    code, _, err = run(["view", str(result), "--uav", "z", "-o", str(tmp_path / "z.html")],
                       capsys)
    assert code == 2 and "has no vehicle 'z'; it has a, b, c, d" in err


def test_a_single_uavs_result_with_a_fleet_scenario_is_one_line(capsys,
                                                                 tmp_path: FilePath) -> None:
    file = tmp_path / "fleet.yaml"
    file.write_text(yaml.safe_dump(_fleet_dict(HEAD_ON)))
    alone = get_planner("astar").plan(_world(HEAD_ON).vehicle_problem(0))
    (tmp_path / "one.json").write_text(json.dumps(alone.to_dict()))
    for command in ("view", "animate"):
        code, _, err = run([command, str(tmp_path / "one.json"), "--scenario", str(file),
                            "-o", str(tmp_path / ("o.html" if command == "view" else "o.gif"))],
                           capsys)
        assert code == 2 and "is one UAV's result, but its scenario has a fleet" in err
        assert len(err.strip().splitlines()) == 1


def test_the_3d_view_of_a_fleet_marks_who_is_in_the_air() -> None:
    """Each vehicle's marker is hollow before it leaves and after it arrives and filled
    while it flies, in every frame (plotly merges a frame's marker into the trace, so each
    frame states its symbol)."""
    from uavplan.viz.plot import fleet_flights
    from uavplan.viz.view3d import figure3d

    data = _fleet_dict([{"name": "low", "start": [2.0, 10.0, 2.0], "goal": [18.0, 10.0, 2.0]},
                        {"name": "high", "start": [18.0, 10.0, 2.0],
                         "goal": [2.0, 10.0, 2.0], "start_time": 3.0}],
                       altitude={"min": 2.0, "max": 6.0, "resolution": 1.0})
    world = World.from_scenario(scenario_from_dict(data))
    result = plan_fleet(world, get_planner("optimal"))
    flights = fleet_flights(world.scenario, [(r.name, r.result.path) for r in result.vehicles])
    figure = figure3d(world, flights, "optimal", frames=12)
    t = np.linspace(0.0, max(float(f.path.times[-1]) for f in flights), 12)
    for frame, at in zip(figure.frames, t, strict=True):
        markers = {trace.name: trace.marker.symbol for trace in frame.data
                   if trace.mode == "markers"}
        for flight in flights:
            flying = flight.path.times[0] <= at <= flight.path.times[-1]
            assert markers[flight.name] == ("circle" if flying else "circle-open")
    seen = {t.marker.symbol for f in figure.frames for t in f.data if t.mode == "markers"}
    assert seen == {"circle", "circle-open"}


def _viewer_data(html: FilePath) -> dict[str, Any]:
    text = html.read_text()
    return json.loads(text.split('<script id="data" type="application/json">', 1)[1]
                      .split("</script>", 1)[0])


def test_the_fleet_viewer_moves_every_vehicle_in_headless_chromium(capsys, tmp_path: FilePath,
                                                                   chromium: str) -> None:
    """The page puts each vehicle where the sampled timeline does at the frame asked for."""
    import subprocess

    file = tmp_path / "fleet.yaml"
    file.write_text(yaml.safe_dump(_fleet_dict(CROSSING)))
    code, text, _ = run(["plan", str(file), "--planner", "optimal", "--json"], capsys)
    assert code == 0
    (tmp_path / "result.json").write_text(text)
    code, _, _ = run(["view", str(tmp_path / "result.json"), "-o", str(tmp_path / "v.html")],
                     capsys)
    assert code == 0
    data = _viewer_data(tmp_path / "v.html")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    frame = 120
    proc = subprocess.run([chromium, *flags, f"--user-data-dir={tmp_path / 'profile'}",
                           "--enable-logging=stderr", "--v=0", "--dump-dom",
                           f"file://{tmp_path / 'v.html'}?frame={frame}"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0 and "Uncaught" not in proc.stderr, proc.stderr[-2000:]
    marker = proc.stdout.split('data-uavs="', 1)[1].split('"', 1)[0]
    shown = [[float(v) for v in at.split(",")] for at in marker.split(";")]
    np.testing.assert_allclose(shown, [f["uav"][frame] for f in data["flights"]], atol=1e-5)


def test_evaluate_finds_a_conflict_the_paths_were_not_planned_around(capsys,
                                                                      tmp_path: FilePath) -> None:
    """Each vehicle's own optimum, written as a fleet result: each path is feasible alone, the
    fleet is not."""
    data = _fleet_dict(HEAD_ON)
    file = tmp_path / "fleet.yaml"
    file.write_text(yaml.safe_dump(data))
    world = _world(HEAD_ON)
    alone = [get_planner("optimal").plan(world.vehicle_problem(i)) for i in range(2)]
    document = {"fleet": [{"name": u["name"], "path": r.path.to_dict()}
                          for u, r in zip(HEAD_ON, alone, strict=True)]}
    (tmp_path / "alone.json").write_text(json.dumps(document))
    code, text, _ = run(["evaluate", str(file), str(tmp_path / "alone.json"), "--json"], capsys)
    scored = json.loads(text)
    assert code == 1
    assert all(v["metrics"]["feasible"] for v in scored["fleet"])
    [conflict] = scored["fleet_metrics"]["conflicts"]
    assert (conflict["first"], conflict["second"]) == ("east", "west")
    assert conflict["clearance"] < 1.0
    # and no missions are written for it, not even one vehicle's
    (tmp_path / "alone.json").write_text(json.dumps(document | {"scenario_file": str(file)}))
    code, _, err = run(["export", str(tmp_path / "alone.json"), "-o",
                        str(tmp_path / "m.plan"), "--uav", "east"], capsys)
    assert code == 2 and "come closer than the separation 1 (closest: east-west" in err
    assert not list(tmp_path.glob("m*.plan"))


@pytest.mark.parametrize("method", ["prioritized", "cbs"])
@pytest.mark.parametrize(("argument", "value"), [("seed", -1), ("seed", 1.5), ("seed", True),
                                                 ("time_limit", 0), ("time_limit", -1.0),
                                                 ("time_limit", "5"),
                                                 ("time_limit", math.inf)])
def test_a_fleet_refuses_the_seed_and_time_limit_a_plan_refuses(method, argument,
                                                                value) -> None:
    with pytest.raises(ParameterError, match=f"planner: {argument}: must be"):
        plan_fleet(_world(CROSSING), get_planner("sipp"), method=method, **{argument: value})


def test_numpy_seeds_and_limits_run_as_their_python_numbers() -> None:
    """A numpy integer seed is recorded as an int (the result stays JSON), and numpy numbers
    serve as a time limit and an iteration budget."""
    from uavplan.planners.base import Termination

    problem = Problem.from_scenario(_world(CROSSING).scenario.model_copy(update={"fleet": None}))
    result = get_planner("aco", ants=5).plan(problem, seed=np.int64(3), time_limit=np.float32(60),
                                             termination=Termination(iterations=np.int64(2)))
    assert type(result.seed) is int and result.seed == 3 and result.stats.iterations == 2
    assert json.loads(json.dumps(result.to_dict()))["seed"] == 3
    fleet = plan_fleet(_world(CROSSING), get_planner("sipp"), seed=np.uint32(7),
                       time_limit=np.float32(60))
    assert type(fleet.seed) is int and json.dumps(fleet.to_dict()) and fleet.ok


@pytest.mark.parametrize("method", ["prioritized", "cbs"])
def test_loading_kernels_is_not_charged_to_the_fleets_budget(monkeypatch, method) -> None:
    """Each vehicle's plan loads its kernels first (0.4 s more here, as on a cold cache): a
    fleet budget of 0.6 s still plans both vehicles, and the plan time leaves the loading out
    (conflict-based search plans at least four times, every order's prioritized plan, and
    may use the whole budget)."""
    import uavplan.planners.base as base

    real = base.prepare_kernels

    def slow_loading(planner, problem) -> float:
        loading = real(planner, problem)
        time.sleep(0.4)
        return loading + 0.4

    monkeypatch.setattr(base, "prepare_kernels", slow_loading)
    world = _world(HEAD_ON)
    result = plan_fleet(world, get_planner("optimal"), method=method, time_limit=0.6)
    assert result.ok, result.message
    assert result.plan_time_s < 1.0


def test_a_vehicle_the_budget_left_no_time_for_is_named_as_not_planned(monkeypatch) -> None:
    """When the budget runs out before a vehicle, the message says it was not planned, not
    that it found no path."""
    import uavplan.planners.base as base

    real = base.prepare_kernels

    def slow_run(planner, problem) -> float:
        loading = real(planner, problem)
        time.sleep(0.3)  # charged: the plan's own work
        return loading

    monkeypatch.setattr(base, "prepare_kernels", slow_run)
    result = plan_fleet(_world(HEAD_ON), get_planner("optimal"), time_limit=0.2)
    assert result.status is Status.TIMEOUT
    assert result.message == "the fleet's time limit ran out before vehicle west was planned"


@pytest.mark.parametrize(("entries", "message"), [
    ([{"name": ["a"], "path": None}], "fleet[0].name: must be a vehicle's name (a string)"),
    ([{"name": "a", "path": None}, "b"], "fleet[1]: must be an object {name, path}"),
    ([{"name": "a", "path": None}, {"name": "a", "path": None}],
     "fleet[1].name: names a vehicle given before"),
])
@pytest.mark.parametrize("command", ["evaluate", "export", "view"])
def test_a_fleet_result_with_bad_entries_is_refused_in_one_line(
        capsys, tmp_path: FilePath, entries, message, command) -> None:
    """Each entry of a fleet result file is an object naming one vehicle once: anything else
    is one line naming the entry (a name that is a list was a traceback)."""
    scenario = tmp_path / "fleet.yaml"
    scenario.write_text(yaml.safe_dump(_fleet_dict(HEAD_ON)))
    result = tmp_path / "result.json"
    result.write_text(json.dumps({"scenario_file": str(scenario), "fleet": entries}))
    args = {"evaluate": ["evaluate", str(scenario), str(result)],
            "export": ["export", str(result), "-o", str(tmp_path / "m.plan")],
            "view": ["view", str(result), "-o", str(tmp_path / "v.html")]}[command]
    code, _, err = run(args, capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith(f"{result}: {message} (got ")


def test_a_failed_vehicle_keeps_its_partial_path_with_the_evaluators_metrics() -> None:
    """A vehicle whose run failed but kept a path (a population planner's best, infeasible)
    is written with that path: its metrics and the fleet's makespan are the evaluator's, as
    ``evaluate`` scores the written result, not null beside a path."""
    from uavplan.planners.fleet.result import scored_fleet
    from uavplan.result import Result

    world = _world(HEAD_ON)
    planner = get_planner("astar")
    through = np.array([[2.0, 10.0], [5.0, 5.0], [18.0, 10.0]])
    times = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(through, axis=0).T))])
    expected = evaluate(world.vehicle_problem(0), through, times)
    assert not expected.feasible and "static threat" in expected.violation
    failed = Result(planner="astar", status=Status.INFEASIBLE, scenario="fleet", seed=None,
                    params={}, path=Path(through, times), metrics=expected)
    flown = planner.plan(world.vehicle_problem(1))

    def scored(run: Result) -> Any:
        return scored_fleet(world, planner, None, {0: run, 1: flown}, Status.INFEASIBLE,
                            "east: infeasible", order=("east", "west"), orderings=1,
                            plan_time_s=0.0)

    fleet = scored(failed)
    assert fleet.vehicles[0].metrics == expected
    entry = fleet.to_dict()["fleet"][0]
    assert entry["path"] is not None and entry["metrics"] == expected.to_dict()
    assert fleet.metrics.makespan == max(times[-1], float(flown.path.times[-1]))
    assert fleet.metrics.total_cost == expected.total_cost + flown.metrics.total_cost
    # a kept path the evaluator refused (its times too fast: no metrics) stays unscored
    hurried = Result(planner="astar", status=Status.INFEASIBLE, scenario="fleet", seed=None,
                     params={}, path=Path(through, times / 10), metrics=None)
    assert scored(hurried).vehicles[0].metrics is None
