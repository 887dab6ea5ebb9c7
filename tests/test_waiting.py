"""Waiting in place (``uav.can_hover``): the evaluator accepts a wait only from a UAV that can
hover and charges its threat exposure and hover weight by hand-computed values; ``optimal``
waits where waiting beats every path that does not (its exact floor without waits, on the same
step lattice); a mission holds at the wait."""

from __future__ import annotations

import copy
import itertools

import numpy as np
import pytest

from conftest import base_dict
from uavplan import evaluate
from uavplan.errors import ScenarioError
from uavplan.model.scenario import scenario_from_dict
from uavplan.outputs import mission as m
from uavplan.planners import get_planner
from uavplan.result import Path
from uavplan.world.core import Problem


def _hovering(can_hover: bool = True, **changes) -> Problem:
    """The base scenario with one threat standing at (3, 1) (radius 3, no core)."""
    data = copy.deepcopy(base_dict()) | {"static_threats": [], **changes}
    data["uav"] = data["uav"] | {"can_hover": can_hover}
    data["mobile_threats"] = [{"center": [3.0, 1.0], "velocity": [0.0, 0.0], "radius": 3.0}]
    return Problem.from_scenario(scenario_from_dict(data))


def _wait_then_fly(problem: Problem, wait: float) -> tuple[np.ndarray, np.ndarray]:
    """Hover at the start (1, 1) for ``wait`` seconds, then fly straight to the goal at v."""
    s, g = problem.scenario.start, problem.scenario.goal
    points = np.array([s, s, g])
    flight = float(np.linalg.norm(np.subtract(g, s))) / problem.scenario.uav.speed
    return points, np.array([0.0, wait, wait + flight])


def test_only_a_uav_that_can_hover_may_wait() -> None:
    points, times = _wait_then_fly(_hovering(False), 4.0)
    with pytest.raises(ScenarioError, match="times disagree with the UAV's speed"):
        evaluate(_hovering(False), points, times)
    assert evaluate(_hovering(False), points[1:], times[1:] - 4.0).hover_time is None


def test_a_wait_is_charged_its_exposure_and_its_hover_weight() -> None:
    """Waiting 4 s at distance 2 from the threat (within its radius 3; d_min 0.3): each of the
    five samples costs T / d² = 1/4 per metre, charged for the 4 m the UAV would fly at 1 m/s:
    exactly 1 more than the same flight without the wait; a hover weight of 0.5 adds 2."""
    problem = _hovering()
    points, times = _wait_then_fly(problem, 4.0)
    waited, flown = evaluate(problem, points, times), evaluate(problem, points[1:], times[1:] - 4)
    assert waited.feasible and waited.hover_time == 4.0 and flown.hover_time == 0.0
    assert waited.length == flown.length and waited.duration == flown.duration + 4.0
    # the same straight flight 4 s later meets the same standing threat: only the wait differs
    assert waited.threat_cost == pytest.approx(flown.threat_cost + 1.0, rel=1e-12)
    weighted = _hovering(costs={"fuel_weight": 1.0, "hover_weight": 0.5})
    assert evaluate(weighted, points, times).total_cost == pytest.approx(
        waited.total_cost + 2.0, rel=1e-12)
    assert "hover_time" in waited.to_dict() and "hover_time" not in evaluate(
        _hovering(False), points[1:], times[1:] - 4.0).to_dict()


def _corridor(can_hover: bool, **changes) -> Problem:
    """A corridor 0.8 m wide between two no-fly zones (x 4–8), and a threat whose core (1.2 m)
    stands in it from before the start to t ≈ 11 s, drifting north at 0.2 m/s: the UAV must
    spend about 11 s before x = 6, hovering or flying a detour."""
    data = {"schema_version": 1, "name": "corridor",
            "map": {"xmin": 0.0, "xmax": 12.0, "ymin": 0.0, "ymax": 6.0},
            "start": [1.0, 3.0], "goal": [11.0, 3.0],
            "uav": {"speed": 1.0, "radius": 0.0, "can_hover": can_hover},
            "grid": {"resolution": 0.5, "frame": "map"}, "time_model": "step",
            "no_fly_zones": [{"polygon": [[4.0, 0.0], [8.0, 0.0], [8.0, 2.6], [4.0, 2.6]]},
                             {"polygon": [[4.0, 3.4], [8.0, 3.4], [8.0, 6.0], [4.0, 6.0]]}],
            "mobile_threats": [{"center": [6.0, 2.0], "velocity": [0.0, 0.2], "radius": 2.0,
                                "core_radius": 1.2}]} | changes
    return Problem.from_scenario(scenario_from_dict(data))


def test_waiting_beats_every_path_that_does_not_wait() -> None:
    """Without hovering ``optimal`` is the exact floor of the paths that never stop (a step
    lattice); with it, its path waits before the corridor and costs less than that floor. It
    waits no longer than it must: passing x = 6 after t = 11 s, 5 m of flight from the start,
    takes more than 6 s of waiting, and the same route with one step (0.5 s) less of it meets
    the threat's influence on the way, so costs more."""
    flying = get_planner("optimal").plan(_corridor(False))
    problem = _corridor(True)
    hovering = get_planner("optimal").plan(problem)
    assert flying.ok and hovering.ok and flying.stats.extras["exact"]
    assert hovering.metrics.total_cost < flying.metrics.total_cost - 5.0
    assert hovering.metrics.hover_time > 6.0 and flying.metrics.hover_time is None
    points, times = hovering.path.waypoints, hovering.path.times
    stays = np.flatnonzero(np.all(points[1:] == points[:-1], axis=1))
    assert np.array_equal(stays, np.arange(stays[0], stays[0] + len(stays)))  # one stay
    assert points[stays[0], 0] < 4.0  # before the corridor
    sooner = np.concatenate([times[:stays[0] + 1], times[stays[0] + 2:] - 0.5])
    shorter = evaluate(problem, np.delete(points, stays[0], axis=0), sooner)
    assert shorter.feasible and shorter.total_cost > hovering.metrics.total_cost


def test_a_uav_free_to_hover_does_not_hover_for_nothing() -> None:
    """Hovering at no cost (hover_weight 0) leaves many optimal paths, most of them waiting;
    on an open field, in either time model and frame (S and D nodes of the aligned lattice,
    off the map-frame lattice, whose connectors make the terminal labels' f the larger), and
    at any start time, ``optimal`` flies the one that does not."""
    for time_model, frame, start_time in itertools.product(("step", "distance"),
                                                           ("aligned", "map"), (0.0, 9e8)):
        data = copy.deepcopy(base_dict()) | {"static_threats": [], "mobile_threats": [],
                                             "time_model": time_model, "start_time": start_time}
        data["uav"] = data["uav"] | {"can_hover": True}
        data["grid"] = data["grid"] | {"frame": frame}
        data["start"], data["goal"] = [1.1, 1.3], [8.8, 7.7]
        result = get_planner("optimal").plan(Problem.from_scenario(scenario_from_dict(data)))
        assert result.ok and result.metrics.hover_time == 0.0, (time_model, frame, start_time)
        if time_model == "distance":  # a step's move lasts one step whatever its length
            assert result.metrics.duration == pytest.approx(result.metrics.length
                                                            / data["uav"]["speed"])


def test_a_path_that_waits_costs_what_the_search_found() -> None:
    """With the threat's field reaching the waiting UAV (radius 12), the exact search's cost
    of its path and the evaluator's are the same: each lattice wait is a subpath of its own,
    sampled as the search sampled it."""
    problem = _corridor(True, mobile_threats=[
        {"center": [6.0, 2.0], "velocity": [0.0, 0.2], "radius": 12.0, "core_radius": 1.2}])
    result = get_planner("optimal").plan(problem)
    assert result.ok and result.metrics.hover_time > 0 and result.metrics.threat_cost > 0
    assert result.metrics.total_cost == pytest.approx(result.stats.extras["search_cost"],
                                                      rel=1e-12)


def test_smoothing_leaves_a_path_that_waits_as_it_is() -> None:
    from uavplan.planners.smoothing import smooth_result

    problem = _corridor(True)
    result = get_planner("optimal").plan(problem)
    smoothed = smooth_result(problem, result)
    assert np.array_equal(smoothed.path.waypoints, result.path.waypoints)
    assert smoothed.metrics.total_cost == result.metrics.total_cost


def test_a_dear_hover_is_not_taken() -> None:
    """At 100 per second of hover, waiting costs more than the detour: the optimum is the
    flying one."""
    flying = get_planner("optimal").plan(_corridor(False))
    dear = get_planner("optimal").plan(_corridor(
        True, costs={"fuel_weight": 1.0, "hover_weight": 100.0}))
    assert dear.ok and dear.metrics.hover_time == 0.0
    assert dear.metrics.total_cost == pytest.approx(flying.metrics.total_cost, rel=1e-12)


def test_the_hover_term_states_the_hover_weight() -> None:
    by_costs = get_planner("optimal").plan(_corridor(
        True, costs={"fuel_weight": 1.0, "hover_weight": 0.3}))
    by_objective = get_planner("optimal").plan(_corridor(True, objective={"terms": [
        {"term": "threat"}, {"term": "fuel"}, {"term": "hover", "weight": 0.3}]}))
    assert by_costs.ok and by_objective.ok
    assert np.array_equal(by_costs.path.waypoints, by_objective.path.waypoints)
    assert by_objective.metrics.terms["hover"] == by_costs.metrics.hover_time > 0
    assert by_objective.metrics.total_cost == pytest.approx(by_costs.metrics.total_cost,
                                                            rel=1e-12)


def test_a_mission_holds_at_the_wait() -> None:
    problem = _corridor(True, geo_origin={"lat": 47.0, "lon": 8.0, "alt": 400.0})
    result = get_planner("optimal").plan(problem)
    assert result.ok
    mission = m.build_mission(problem.scenario, result.path)
    holds = [item.params[0] for item in mission.items if item.command == m.MAV_CMD_NAV_WAYPOINT]
    assert sorted(holds)[-1] == pytest.approx(result.metrics.hover_time) and holds.count(0.0) \
        == len(holds) - 1
    held = [w for w in mission.schedule()["waypoints"] if "hold_s" in w]
    assert len(held) == 1 and held[0]["hold_s"] == pytest.approx(result.metrics.hover_time)
    with pytest.raises(ScenarioError, match="a fixed wing cannot"):
        m.build_mission(problem.scenario, result.path, vehicle="fixed-wing")
    with pytest.raises(ScenarioError, match="ArduPilot holds a whole number of seconds"):
        m.build_mission(problem.scenario, result.path, autopilot="ardupilot")


def test_a_wait_that_a_core_passes_over_is_infeasible() -> None:
    """A core of 0.5 m moving east at 1 m/s from (−3, 1) reaches the start (1, 1) at t = 4: a
    wait there of 5 s is entered by it, a wait of 2 s is not."""
    data = copy.deepcopy(base_dict()) | {"static_threats": []}
    data["uav"] = data["uav"] | {"can_hover": True}
    data["map"] = data["map"] | {"xmin": -5.0}
    data["mobile_threats"] = [{"center": [-3.0, 1.0], "velocity": [1.0, 0.0], "radius": 1.0,
                               "core_radius": 0.5}]
    problem = Problem.from_scenario(scenario_from_dict(data))
    long_wait = evaluate(problem, *_wait_then_fly(problem, 5.0))
    short_wait = evaluate(problem, *_wait_then_fly(problem, 2.0))
    assert not long_wait.feasible and "core" in long_wait.violation
    assert short_wait.min_mobile_clearance > 0


@pytest.mark.parametrize("name", ["aco", "aco-apf"])
def test_the_colony_waits_when_it_reoptimises_its_path_in_a_corridor(name: str) -> None:
    """The colony's ants never stop; re-optimised by the exact search within 2 steps of its
    best path (``corridor``), the run waits before the corridor and costs less than the same
    seed's walk for a UAV that cannot hover, and no more than the route re-timed on its own
    nodes; the same for the same seed."""
    walked = get_planner(name, corridor=0).plan(_corridor(False), seed=1)
    retimed = get_planner(name, corridor=0).plan(_corridor(True), seed=1)
    polished = get_planner(name, corridor=2).plan(_corridor(True), seed=1)
    again = get_planner(name, corridor=2).plan(_corridor(True), seed=1)
    assert walked.ok and polished.ok and walked.metrics.hover_time is None
    assert polished.metrics.hover_time > 6.0
    assert polished.metrics.total_cost < walked.metrics.total_cost
    assert polished.metrics.total_cost <= retimed.metrics.total_cost
    assert polished.stats.extras["corridor_rounds"] >= 1 and "corridor_rounds" not in \
        walked.stats.extras
    assert np.array_equal(polished.path.waypoints, again.path.waypoints)


@pytest.mark.parametrize("name", ["aco", "aco-apf"])
def test_the_colony_retimes_its_route_with_the_waits_that_pay(name: str) -> None:
    """For a UAV that can hover the colony's route is re-timed by the exact search on its own
    nodes (a corridor of 0 steps) even with the corridor search off: it waits, and costs less
    than the same seed's walk for a UAV that cannot hover."""
    flying = get_planner(name, corridor=0).plan(_corridor(False), seed=1)
    waiting = get_planner(name, corridor=0).plan(_corridor(True), seed=1)
    assert flying.ok and waiting.ok and "corridor_rounds" not in flying.stats.extras
    assert waiting.metrics.hover_time > 0
    assert waiting.metrics.total_cost < flying.metrics.total_cost


def test_an_ardupilot_hold_of_whole_seconds_survives_the_clocks_rounding() -> None:
    """Held from 8.407106781186548 s to 17.40710678118655 s, the UAV waits
    9.000000000000002 s by subtraction: ArduPilot holds it as 9 whole seconds; a wait of
    9.5 s is still refused."""
    start = 8.407106781186548
    problem = _hovering(start_time=start, geo_origin={"lat": 47.0, "lon": 8.0, "alt": 400.0})
    points, times = _wait_then_fly(problem, 9.0)
    times = np.array([start, 17.40710678118655, 17.40710678118655 + times[2] - 9.0])
    assert times[1] - times[0] != 9.0 and evaluate(problem, points, times).feasible
    mission = m.build_mission(problem.scenario, Path(points, times), autopilot="ardupilot")
    holds = [item.params[0] for item in mission.items if item.command == m.MAV_CMD_NAV_WAYPOINT]
    assert holds == [9.0, 0.0]
    longer = np.array([start, start + 9.5, start + 9.5 + times[2] - times[1]])
    with pytest.raises(ScenarioError, match=r"waits 9\.5 s"):
        m.build_mission(problem.scenario, Path(points, longer), autopilot="ardupilot")


def test_a_wait_at_the_start_of_a_map_far_from_the_origin_stays_a_wait() -> None:
    """A map whose corner is not (0, 0) is planned relative to it and the path moved back: a
    wait at the start (the first point repeated) must come back as the start, exactly, twice,
    not as a 1e-16 m flight the evaluator cannot time (the threat stands in the passage for 6 s,
    so the cheapest plan waits there)."""
    data = {"name": "far-wait", "map": {"xmin": -20.0, "xmax": 0.0, "ymin": 0.0, "ymax": 10.0},
            "start": [-3.3, 5.0], "goal": [-17.1, 5.0],
            "uav": {"speed": 1.0, "can_hover": True}, "grid": {"resolution": 1.0},
            "static_threats": [{"center": [-5.3, 7.5], "radius": 2.0},
                               {"center": [-5.3, 2.5], "radius": 2.0}],
            "mobile_threats": [{"trajectory": [[0.0, -5.3, 5.0], [6.0, -5.3, 5.0],
                                               [9.0, -5.3, 30.0]],
                                "radius": 1.2, "core_radius": 1.0}]}
    problem = Problem.from_scenario(scenario_from_dict(data))
    assert problem.world.origin != (0.0, 0.0)
    for planner in (get_planner("optimal"), get_planner("aco-apf", iterations=20)):
        result = planner.plan(problem, seed=1)
        points = result.path.waypoints
        assert result.status == "success", result.message
        assert result.metrics.hover_time > 0
        assert np.array_equal(points[0], points[1]) and list(points[0]) == [-3.3, 5.0]
