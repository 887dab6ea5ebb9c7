"""Conflict-based search of a fleet (docs/model.md, "Fleets"): the joint optimum against a
brute-force search over both vehicles at once on small step lattices, where prioritized
planning costs more or finds nothing; the proof that no conflict-free plan exists; the
nearest instant of two flights against dense sampling; the stops (node budget, time limit,
cancel) keeping the prioritized plan with a bound; and the command line."""

from __future__ import annotations

import copy
import heapq
import itertools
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
from uavplan.errors import ParameterError
from uavplan.evaluation.fleet import closest_instant
from uavplan.model.scenario import load_scenario, scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import CancelToken
from uavplan.planners.fleet import plan_fleet
from uavplan.planners.fleet.conflicts import _splits
from uavplan.result import Path, Status
from uavplan.world.core import World

#: A vehicle that has reached its goal has left the airspace.
GONE = -1
CROSSING = FilePath(__file__).resolve().parents[1] / "examples" / "fleet" / "crossing.yaml"


def _small_dict(uavs: list[dict[str, Any]], separation: float) -> dict[str, Any]:
    """A 5 m × 5 m open map with a 5 × 5 lattice of 1 m cells (nodes at the cell centres),
    ``time_model: step`` (every move takes one second), and the fleet ``uavs``."""
    data = copy.deepcopy(base_dict())
    for name in ("start", "goal"):
        del data[name]
    return data | {"name": "small-fleet",
                   "map": {"xmin": 0.0, "xmax": 5.0, "ymin": 0.0, "ymax": 5.0},
                   "grid": {"resolution": 1.0, "frame": "map"}, "time_model": "step",
                   "static_threats": [], "mobile_threats": [],
                   "fleet": {"separation": separation, "uavs": uavs}}


def _small_world(uavs: list[dict[str, Any]], separation: float) -> World:
    return World.from_scenario(scenario_from_dict(_small_dict(uavs, separation)))


def _pair(first: tuple[float, float, float, float], second: tuple[float, float, float, float],
          radii: tuple[float, float] = (0.0, 0.0)) -> list[dict[str, Any]]:
    return [{"name": "a", "start": list(first[:2]), "goal": list(first[2:]),
             "radius": radii[0]},
            {"name": "b", "start": list(second[:2]), "goal": list(second[2:]),
             "radius": radii[1]}]


def _apart(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray,
           reach: float) -> bool:
    """Whether the centres of two vehicles flying p0 → p1 and q0 → q1 in the same second
    stay ``reach`` (the separation plus both radii) apart: their offset moves along a
    segment."""
    offset, change = p0 - q0, (p1 - p0) - (q1 - q0)
    squared = float(change @ change)
    u = 0.0 if squared == 0.0 else min(max(-float(offset @ change) / squared, 0.0), 1.0)
    return float(np.linalg.norm(offset + u * change)) >= reach - 1e-9


def _joint_optimum(world: World, separation: float) -> float:
    """The least total path length of two vehicles, by Dijkstra over the pairs of their
    nodes in lock step (each state a node or gone for each; no mobile threats, so the time
    does not matter and a vehicle cannot hover): the fleet's exact optimum, found without
    any constraint tree."""
    lattices = [world.vehicle_problem(i).lattice("map") for i in range(2)]
    positions, neighbors, lengths = (lattices[0].positions, lattices[0].neighbors,
                                     lattices[0].step_length)
    goals = [lattice.goal_node for lattice in lattices]
    reach = separation + sum(world.scenario.vehicle(i).uav.radius for i in range(2))

    def moves(node: int) -> list[tuple[int, float]]:
        if node == GONE:
            return [(GONE, 0.0)]
        return [(int(n), float(lengths[m])) for m, n in enumerate(neighbors[node]) if n >= 0]

    def where(node: int, fallback: int) -> np.ndarray:
        return positions[fallback if node == GONE else node]

    start = (lattices[0].start_node, lattices[1].start_node)
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        cost, (a, b) = heapq.heappop(heap)
        if (a, b) == (GONE, GONE):
            return cost
        if cost > best[(a, b)]:
            continue
        for (a1, la), (b1, lb) in itertools.product(moves(a), moves(b)):
            if a != GONE and b != GONE and not _apart(
                    positions[a], where(a1, a), positions[b], where(b1, b), reach):
                continue
            state = (GONE if a1 == goals[0] else a1, GONE if b1 == goals[1] else b1)
            if cost + la + lb < best.get(state, math.inf) - 1e-12:
                best[state] = cost + la + lb
                heapq.heappush(heap, (cost + la + lb, state))
    return math.inf


#: Pairs of vehicles on the 5 × 5 lattice (start x, y, goal x, y) and their separation: where
#: prioritized planning in the fleet's order costs more than the optimum, and where it finds
#: no plan in either order.
SMALL_CASES = {
    "prioritized-costs-2-more": (_pair((4.5, 4.5, 2.5, 1.5), (4.5, 2.5, 3.5, 4.5)), 1.5),
    "prioritized-costs-2-more-too": (_pair((3.5, 1.5, 1.5, 4.5), (4.5, 2.5, 0.5, 2.5)), 1.0),
    "prioritized-fails": (_pair((4.5, 1.5, 3.5, 0.5), (4.5, 0.5, 0.5, 0.5)), 1.0),
    "crossing": (_pair((0.5, 2.5, 4.5, 2.5), (2.5, 0.5, 2.5, 4.5)), 0.5),
    "head-on": (_pair((0.5, 2.5, 4.5, 2.5), (4.5, 2.5, 0.5, 2.5)), 0.8),
    "unequal-radii": (_pair((3.5, 1.5, 1.5, 4.5), (4.5, 2.5, 0.5, 2.5), (0.1, 0.3)), 0.6),
}


@pytest.mark.parametrize("case", sorted(SMALL_CASES))
def test_conflict_based_search_is_the_joint_optimum(case: str) -> None:
    """On a step lattice with an exact single-UAV planner the search's plan costs exactly the
    brute-force joint optimum, is conflict-free by the evaluator, and is proved optimal;
    where prioritized planning costs more or fails, the search does better."""
    uavs, separation = SMALL_CASES[case]
    world = _small_world(uavs, separation)
    optimum = _joint_optimum(world, separation)
    result = plan_fleet(world, get_planner("optimal"), method="cbs")
    prioritized = plan_fleet(world, get_planner("optimal"))
    assert result.ok and result.metrics.feasible
    assert result.metrics.total_cost == pytest.approx(optimum, abs=1e-9)
    assert result.extras["optimal"] and result.extras["exact"]
    assert result.extras["bound"] == pytest.approx(optimum, abs=1e-9)
    assert result.to_dict()["stats"]["method"] == "cbs"
    if case.startswith("prioritized-costs"):
        assert prioritized.metrics.total_cost > optimum + 1.0
    if case == "prioritized-fails":
        assert not prioritized.ok and result.extras["incumbent_cost"] is None


def test_starts_too_close_are_proved_to_have_no_plan() -> None:
    """Two vehicles leaving at once from starts 1 m apart with 1.5 m of separation conflict
    at the first instant whatever they do: the search proves that no conflict-free plan
    exists (``unreachable``), as the brute force finds none."""
    uavs, separation = _pair((1.5, 1.5, 4.5, 3.5), (0.5, 1.5, 4.5, 1.5)), 1.5
    world = _small_world(uavs, separation)
    assert _joint_optimum(world, separation) == math.inf
    result = plan_fleet(world, get_planner("optimal"), method="cbs")
    assert result.status is Status.UNREACHABLE
    assert "no conflict-free plan exists" in result.message
    assert result.extras["termination"] == "complete"


def test_the_crossing_example_beats_prioritized_planning() -> None:
    """The shipped four-vehicle crossing (distance time model): the search's plan is
    conflict-free, costs less than the prioritized plan and no less than the sum of each
    vehicle's own optimum, and is proved optimal to the time buckets (not exact); it starts
    from the cheapest prioritized order, no costlier than the fleet's own order."""
    world = World.from_scenario(load_scenario(CROSSING))
    planner = get_planner("optimal")
    result = plan_fleet(world, planner, method="cbs", seed=1)
    prioritized = plan_fleet(world, planner, seed=1)
    alone = math.fsum(planner.plan(world.vehicle_problem(i)).metrics.total_cost
                      for i in range(4))
    assert result.ok and result.metrics.closest.clearance >= 1.0 - 1e-9
    assert alone - 1e-9 <= result.metrics.total_cost < prioritized.metrics.total_cost - 1.0
    assert result.extras["optimal"] and not result.extras["exact"]
    assert result.extras["incumbent_cost"] <= prioritized.metrics.total_cost + 1e-9



def test_a_3d_head_on_pair_is_solved_with_balls_in_space() -> None:
    """Two vehicles head-on at one height in a 3-D airspace: the search's plan is
    conflict-free, no costlier than the prioritized plan, and its constraints are balls in
    space (x, y, z)."""
    data = copy.deepcopy(base_dict())
    for name in ("start", "goal"):
        del data[name]
    data |= {"name": "head-on-3d", "map": {"xmin": 0.0, "xmax": 20.0, "ymin": 0.0,
                                           "ymax": 20.0},
             "grid": {"resolution": 0.5, "frame": "map"}, "mobile_threats": [],
             "static_threats": [{"center": [5.0, 5.0], "radius": 1.5}],
             "altitude": {"min": 2.0, "max": 6.0, "resolution": 1.0},
             "fleet": {"separation": 1.0, "uavs": [
                 {"name": "east", "start": [2.0, 10.0, 2.0], "goal": [18.0, 10.0, 2.0]},
                 {"name": "west", "start": [18.0, 10.0, 2.0], "goal": [2.0, 10.0, 2.0]}]}}
    world = World.from_scenario(scenario_from_dict(data))
    result = plan_fleet(world, get_planner("optimal"), method="cbs")
    prioritized = plan_fleet(world, get_planner("optimal"))
    assert result.ok and result.metrics.closest.clearance >= 1.0 - 1e-9
    assert result.metrics.total_cost <= prioritized.metrics.total_cost + 1e-9
    assert result.extras["optimal"] and result.extras["nodes"] >= 1
    alone = tuple(get_planner("optimal").plan(world.vehicle_problem(i)) for i in range(2))
    splits, sure = _splits(world, alone, (0.0, 0.0))
    assert splits and sure
    first, second = splits[0]
    assert (first.vehicle, second.vehicle) == (0, 1) and first.time == second.time
    assert len(first.centre) == 3 and first.centre == second.centre
    assert 0.5 - 1e-8 < first.radius < 0.5
    for solo in alone:  # both flown alone reach into the ball: each child forbids its path
        where = [np.interp(first.time, solo.path.times, solo.path.waypoints[:, k])
                 for k in range(3)]
        assert math.dist(where, first.centre) < first.radius


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0), min_size=12, max_size=12),
       st.floats(0.5, 3.0), st.floats(0.0, 1.0))
def test_the_nearest_instant_is_the_nearest_by_dense_sampling(coords: list[float],
                                                              duration: float,
                                                              lag: float) -> None:
    """Two flights of two straight moves each, the second leaving up to 1.9 moves later: the
    instant :func:`closest_instant` gives is no farther than any of 4,001 sampled instants of
    the window, and its centres are where the flights are then."""
    delay = 1.9 * lag * duration
    first = Path(np.array(coords[:6], dtype=float).reshape(3, 2),
                 np.array([0.0, duration, 2 * duration]))
    second = Path(np.array(coords[6:], dtype=float).reshape(3, 2),
                  np.array([delay, delay + duration, delay + 2.5 * duration]))
    window = (0.0, 2 * duration)
    instant, here, there = closest_instant(first, second, window)
    lo, hi = max(window[0], delay), min(window[1], delay + 2.5 * duration)
    assert lo - 1e-12 <= instant <= hi + 1e-12

    def at(path: Path, t: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(t, path.times, path.waypoints[:, k]) for k in (0, 1)], -1)

    samples = np.linspace(lo, hi, 4001)
    nearest = np.linalg.norm(at(first, samples) - at(second, samples), axis=1).min()
    assert np.linalg.norm(here - there) <= nearest + 1e-9
    assert np.allclose(here[:2], at(first, np.array([instant]))[0], atol=1e-9)
    assert np.allclose(there[:2], at(second, np.array([instant]))[0], atol=1e-9)


def test_a_node_budget_keeps_the_prioritized_plan_with_a_bound() -> None:
    """Stopped by its node budget before any conflict-free node, the search returns the
    prioritized plan (feasible, ``success``), not proved optimal, with the least cost left
    open as a lower bound below the plan's cost."""
    uavs, separation = SMALL_CASES["prioritized-costs-2-more"]
    world = _small_world(uavs, separation)
    result = plan_fleet(world, get_planner("optimal"), method="cbs", max_nodes=1)
    prioritized = plan_fleet(world, get_planner("optimal"))
    assert result.ok and result.extras["termination"] == "node_limit"
    assert not result.extras["optimal"] and result.extras["nodes"] == 1
    assert result.metrics.total_cost == pytest.approx(prioritized.metrics.total_cost)
    assert result.extras["bound"] < result.metrics.total_cost - 1.0


def test_a_cancelled_search_stops_and_keeps_what_it_has() -> None:
    """A cancel token set while the search runs (here by its progress callback, after two
    nodes; from another thread alike) stops it at once with ``termination: cancelled``, no
    claim of optimality, and the cheapest conflict-free plan it knows."""
    world = World.from_scenario(load_scenario(CROSSING))
    token = CancelToken()

    def cancel_after_two(expanded: int, _: int) -> None:
        if expanded == 2:
            token.cancel()

    result = plan_fleet(world, get_planner("optimal"), method="cbs", cancel=token,
                        progress=cancel_after_two)
    assert result.extras["termination"] == "cancelled" and not result.extras["optimal"]
    assert result.extras["nodes"] == 2 and result.ok and result.metrics.feasible
    assert result.extras["bound"] <= result.metrics.total_cost


def test_a_time_limit_stops_the_search_with_an_honest_bound() -> None:
    """A budget too short for the search (a tenth of what the whole search takes on this
    machine, so that a fast one does not finish within it): ``termination: time_limit``, not
    optimal, and a bound that is a lower bound (at most the plan's cost), or none before the
    search began."""
    world = World.from_scenario(load_scenario(CROSSING))
    started = time.perf_counter()
    whole = plan_fleet(world, get_planner("optimal"), method="cbs")
    needed = time.perf_counter() - started
    assert whole.extras["termination"] == "complete" and whole.extras["optimal"]
    result = plan_fleet(world, get_planner("optimal"), method="cbs", time_limit=needed / 10)
    assert result.extras["termination"] == "time_limit" and not result.extras["optimal"]
    bound = result.extras["bound"]
    assert bound is None or result.metrics.total_cost is None or (
        bound <= result.metrics.total_cost + 1e-9)
    with pytest.raises(ParameterError, match="time_limit"):
        plan_fleet(world, get_planner("optimal"), method="cbs", time_limit=0.0)


def test_a_colony_repairs_conflicts_without_claiming_the_optimum() -> None:
    """With the colony as the single-UAV planner the search still ends conflict-free and no
    cheaper than the brute-force optimum, but a stochastic planner proves nothing."""
    uavs, separation = SMALL_CASES["prioritized-costs-2-more"]
    world = _small_world(uavs, separation)
    result = plan_fleet(world, get_planner("aco", ants=10, iterations=10), method="cbs",
                        seed=2)
    assert result.ok and result.metrics.feasible and not result.extras["optimal"]
    assert result.metrics.total_cost >= _joint_optimum(world, separation) - 1e-9


def test_arguments_of_the_other_method_are_refused() -> None:
    world = _small_world(*SMALL_CASES["crossing"])
    planner = get_planner("optimal")
    with pytest.raises(ParameterError, match="max_nodes"):
        plan_fleet(world, planner, max_nodes=5)
    with pytest.raises(ParameterError, match="order"):
        plan_fleet(world, planner, method="cbs", order=["b", "a"])
    with pytest.raises(ParameterError, match="method"):
        plan_fleet(world, planner, method="joint")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="max_nodes"):
        plan_fleet(world, planner, method="cbs", max_nodes=0)


def test_plan_command_runs_conflict_based_search(capsys, tmp_path: FilePath) -> None:
    """``plan --fleet-method cbs`` prints the search's stats in JSON and its bound and proof
    in the summary; it is refused for a scenario without a fleet."""
    uavs, separation = SMALL_CASES["prioritized-costs-2-more"]
    file = tmp_path / "pair.yaml"
    file.write_text(yaml.safe_dump(_small_dict(uavs, separation)))
    code, out, _ = run(["plan", str(file), "--planner", "optimal", "--fleet-method", "cbs",
                        "--json"], capsys)
    document = json.loads(out)
    assert code == 0 and document["status"] == "success"
    assert document["stats"]["method"] == "cbs" and document["stats"]["optimal"] is True
    assert document["fleet_metrics"]["conflicts"] == []
    code, out, _ = run(["plan", str(file), "--planner", "optimal", "--fleet-method", "cbs"],
                       capsys)
    assert code == 0 and "proved optimal on its lattice, " in out and "buckets" not in out
    code, _, err = run(["plan", "paper-set1-mixed", "--planner", "astar",
                        "--fleet-method", "cbs"], capsys)
    assert code == 2 and "--fleet-method" in err and "Traceback" not in err


@pytest.mark.parametrize("walled", [False, True])
def test_a_vehicle_that_cannot_fly_alone_ends_the_search_with_its_own_status(walled) -> None:
    """Vehicle b's goal is inside a static threat, or walled in by a no-fly zone: no priority
    order can help, and the search says so with b's own status (invalid_goal, unreachable),
    as prioritized planning does (docs/model.md, "Fleets")."""
    data = _small_dict([{"name": "a", "start": [1.5, 5.5], "goal": [8.5, 5.5]},
                        {"name": "b", "start": [5.5, 1.5],
                         "goal": [9.5, 9.5] if walled else [5.5, 8.5]}], 1.0)
    data["map"] = {"xmin": 0.0, "xmax": 10.0, "ymin": 0.0, "ymax": 10.0}
    if walled:
        data["no_fly_zones"] = [{"polygon": [[7, 7], [10, 7], [10, 7.9], [7.9, 7.9],
                                             [7.9, 10], [7, 10]]}]
    else:
        data["static_threats"] = [{"center": [5.5, 8.5], "radius": 1.0}]
    world = World.from_scenario(scenario_from_dict(data))
    prioritized = plan_fleet(world, get_planner("optimal"))
    searched = plan_fleet(world, get_planner("optimal"), method="cbs")
    assert prioritized.status is (Status.UNREACHABLE if walled else Status.INVALID_GOAL)
    assert "vehicle b found no path alone" in prioritized.message
    assert (searched.status, searched.message) == (prioritized.status, prioritized.message)


class _Scripted:
    """``optimal``, but the plans numbered in ``outcomes`` come back with that status and no
    path (``timeout``: cut short by the time limit)."""

    def __init__(self, outcomes: dict[int, Status]) -> None:
        self._inner, self._calls, self._outcomes = get_planner("optimal"), 0, outcomes

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)

    def plan(self, problem, **arguments):
        from dataclasses import replace

        self._calls += 1
        result = self._inner.plan(problem, **arguments)
        if self._calls in self._outcomes:
            return replace(result, status=self._outcomes[self._calls], path=None,
                           metrics=None, message="scripted")
        return result


def _east_west() -> World:
    return World.from_scenario(scenario_from_dict(_small_dict(
        [{"name": "east", "start": [0.5, 2.5], "goal": [4.5, 2.5]},
         {"name": "west", "start": [4.5, 2.5], "goal": [0.5, 2.5]}], 1.0)))


def test_a_later_order_cut_short_keeps_the_plan_an_earlier_order_found() -> None:
    """The first priority order plans both vehicles; the second's first plan is cut short by
    the time limit. The search ends with the first order's conflict-free plan (the timed-out
    order replaced it)."""
    searched = plan_fleet(_east_west(), _Scripted({3: Status.TIMEOUT}), method="cbs")
    assert searched.ok and searched.extras["termination"] == "time_limit", searched.message


def test_a_later_order_cut_short_after_a_failed_one_is_a_timeout() -> None:
    """The first order's second vehicle finds no path; the second order is cut short by the
    time limit: the search says it ran out of time, as prioritized planning does, not that
    no path was found."""
    scripted = {2: Status.UNREACHABLE, 3: Status.TIMEOUT}
    assert plan_fleet(_east_west(), _Scripted(scripted)).status is Status.TIMEOUT
    assert plan_fleet(_east_west(), _Scripted(scripted), method="cbs").status is Status.TIMEOUT
