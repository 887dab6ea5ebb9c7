"""At most n interior waypoints: the piecewise cost adds up to the evaluator's total, the
dynamic programme finds what brute force over the same candidates finds (with corner terms
too), and the command line offers it and refuses what it cannot do."""

from __future__ import annotations

import copy
import functools
import itertools
import json
from dataclasses import replace
from pathlib import Path as FilePath

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import base_dict
from spso_mycost import my_cost
from test_cli import run
from uavplan import ParameterError, evaluate
from uavplan.evaluation.evaluate import path_times
from uavplan.evaluation.objective import PiecewiseCost
from uavplan.model.scenario import load_scenario, scenario_from_dict
from uavplan.planners import get_planner, node_budget
from uavplan.planners.node_budget import limit_nodes, path_of_at_most
from uavplan.result import Path
from uavplan.world.core import Problem

SPSO = FilePath(__file__).resolve().parents[1] / "examples" / "spso"
#: Every kind of term a piecewise cost splits: per subpath, per waypoint and per corner.
ALL_TERMS = [{"term": "length", "weight": 2.0}, {"term": "time", "weight": 0.5},
             {"term": "fuel"}, {"term": "climb", "weight": 3.0}, {"term": "threat"},
             {"term": "energy", "per_metre": 1.5, "per_metre_climbed": 4.0},
             {"term": "danger_band", "width": 2.0, "value": 4.0},
             {"term": "altitude_deviation", "reference": 4.0, "name": "node"},
             {"term": "altitude_deviation", "reference": 4.0, "per": "length", "name": "metre"},
             {"term": "turn", "threshold_deg": 20.0, "weight": 0.3},
             {"term": "climb_angle_change", "threshold_deg": 5.0, "weight": 0.2,
              "excess": True}]
#: A path from (1, 1, 2) to (9, 8, 2) around the static threat at (5, 4.5), many vertices.
AROUND = np.array([[1.0, 1.0, 2.0], [2.0, 2.5, 3.0], [3.0, 4.0, 4.0], [3.5, 5.5, 5.0],
                   [4.5, 6.5, 5.0], [6.0, 7.0, 4.0], [7.5, 7.5, 3.0], [9.0, 8.0, 2.0]])


@functools.cache
def _problem(terms: tuple[str, ...] | None = None, *, three_d: bool = True,
             climb_weight: float = 0.0) -> Problem:
    """The tiny scenario without mobile threats, in 3-D (a band 1–9 m) or in the plane, with
    the named terms of :data:`ALL_TERMS` (all of them for ``()``) or the paper's cost."""
    data = copy.deepcopy(base_dict()) | {"mobile_threats": []}
    if three_d:
        data["altitude"] = {"min": 1.0, "max": 9.0, "resolution": 1.0,
                            "climb_weight": climb_weight}
        data["start"], data["goal"] = [1.0, 1.0, 2.0], [9.0, 8.0, 2.0]
    if terms is not None:
        data["objective"] = {"terms": [t for t in ALL_TERMS if not terms or
                                       (t.get("name") or t["term"]) in terms]}
    return Problem.from_scenario(scenario_from_dict(data))


def _pieces(problem: Problem, points: np.ndarray) -> float:
    cost = PiecewiseCost(problem)
    total = cost.subpaths(points[:-1], points[1:]).sum() + cost.nodes(points[1:-1]).sum()
    return float(total + cost.corners(points[:-2], points[1:-1], points[2:]).sum())


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.5, 9.5), st.floats(0.5, 9.5), st.floats(1.0, 9.0)),
                min_size=1, max_size=6), st.sampled_from([(), None, ("length", "turn")]),
       st.sampled_from([0.0, 2.0]))
def test_the_pieces_add_up_to_the_evaluators_total(inner, terms, climb_weight) -> None:
    """Whatever the path (feasible or not), Σ subpaths + Σ waypoints + Σ corners is the
    evaluator's total cost: for every kind of term, and for the paper's cost with a climb
    weight."""
    problem = _problem(terms, climb_weight=climb_weight)
    points = np.array([problem.scenario.start, *inner, problem.scenario.goal])
    steps = np.abs(np.diff(points[:, :2], axis=0)).sum(axis=1)
    if (steps < 1e-6).any():  # a corner needs horizontal moves on both sides
        return
    expected = evaluate(problem, points).total_cost
    assert _pieces(problem, points) == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_a_problem_with_mobile_threats_has_no_piecewise_cost() -> None:
    problem = Problem.from_scenario(scenario_from_dict(base_dict()))
    with pytest.raises(ValueError, match="mobile threats"):
        PiecewiseCost(problem)
    found = get_planner("astar").plan(problem, seed=0)
    with pytest.raises(ParameterError, match="mobile threats"):
        limit_nodes(problem, found, 3)


def _brute_force(problem: Problem, path: np.ndarray, interior: int, count: int) -> float:
    """The cheapest feasible chain through :func:`node_budget._candidates`, by trying them all."""
    points = node_budget._candidates(problem.local, problem.world.to_local(path), count)
    best = np.inf
    for size in range(interior + 1):
        for chosen in itertools.combinations(range(1, len(points) - 1), size):
            waypoints = problem.path_to_map(points[[0, *chosen, len(points) - 1]])
            waypoints[0], waypoints[-1] = path[0], path[-1]
            metrics = evaluate(problem, waypoints)
            if metrics.feasible:
                best = min(best, metrics.total_cost)
    return best


@pytest.mark.parametrize(("terms", "interior"), [(("length", "danger_band", "node"), 2),
                                                 ((), 3), (("length", "turn"), 1)])
def test_the_chosen_path_is_the_cheapest_of_its_candidates(terms, interior,
                                                           monkeypatch) -> None:
    """Against every subsequence of the candidates (the path's 8 vertices, all turning, and
    10 points spread along it): with subpath and waypoint terms only, and with corner terms,
    where the cheapest chain without them turns by a charged angle and the search with the
    last move in its state runs."""
    problem = _problem(terms)
    calls = []
    with_corners = node_budget._cheapest_with_corners
    monkeypatch.setattr(node_budget, "_cheapest_with_corners",
                        lambda *args: calls.append(1) or with_corners(*args))
    path = Path(AROUND, path_times(AROUND, problem.scenario.uav.speed))
    found = path_of_at_most(problem, path, interior, candidates=10)
    assert found is not None
    chosen, metrics = found
    assert metrics.feasible and len(chosen.waypoints) - 2 <= interior
    assert metrics.total_cost == pytest.approx(_brute_force(problem, AROUND, interior, 10),
                                               rel=1e-9)
    assert bool(calls) == ("turn" in terms or terms == ())


def test_no_path_of_so_few_waypoints_is_none_and_refused() -> None:
    """Around the threat a straight start–goal move is blocked: with no interior waypoint
    nothing is feasible."""
    problem = _problem(("length",))
    path = Path(AROUND, path_times(AROUND, 1.0))
    assert path_of_at_most(problem, path, 0) is None
    result = get_planner("astar").plan(problem, seed=0)
    assert result.ok and result.metrics.feasible
    with pytest.raises(ParameterError, match="no feasible path of at most 0"):
        limit_nodes(problem, result, 0)


def test_on_spso_s_benchmark_fewer_waypoints_score_less_by_mycost() -> None:
    """A 10-node path of the population planners on SPSO's problem (F 4,689, rounded here to
    centimetres): the cheapest path of at most 10 along it has fewer nodes and scores less,
    and the evaluator's F is MyCost.m's on its nodes (heights above the ground as the
    evaluator takes them)."""
    problem = Problem.from_scenario(load_scenario(SPSO / "spso-benchmark.yaml"))
    ground = problem.validity.band_ground
    xy = np.array([[241.64, 174.70], [284.49, 248.36], [339.35, 311.72], [396.84, 372.84],
                   [458.55, 430.34], [521.42, 486.84], [585.76, 542.08], [640.76, 605.32],
                   [700.24, 664.73], [750.05, 732.43]])
    inner = np.column_stack([xy, 150.0 + ground.height_at(xy[:, 0], xy[:, 1])])
    waypoints = np.vstack([problem.scenario.start, inner, problem.scenario.goal])
    before = evaluate(problem, waypoints)
    assert before.feasible and 4680 < before.total_cost < 4700
    found = path_of_at_most(problem, Path(waypoints, path_times(waypoints, 1.0)), 10)
    assert found is not None
    chosen, metrics = found
    assert metrics.feasible and len(chosen.waypoints) - 2 < 10
    assert metrics.total_cost < before.total_cost - 20
    nodes = chosen.waypoints[1:-1]
    above = nodes[:, 2] - ground.height_at(nodes[:, 0], nodes[:, 1])
    heights = np.load(SPSO / "chrismas-terrain.npy")
    mycost = my_cost(list(nodes[:, 0]), list(nodes[:, 1]), list(above), heights)
    assert metrics.total_cost == pytest.approx(mycost, rel=1e-4)


def test_plan_max_nodes_on_the_command_line(write_scenario, capsys) -> None:
    """astar's lattice path (the paper's cost: its length, without mobile threats) made of
    at most two interior waypoints is shorter."""
    file = write_scenario(copy.deepcopy(base_dict()) | {"mobile_threats": []})
    code, out, _ = run(["plan", str(file), "--planner", "astar", "--max-nodes", "2",
                        "--json"], capsys)
    result = json.loads(out)
    assert code == 0 and result["metrics"]["feasible"]
    assert len(result["path"]["waypoints"]) <= 4
    assert result["stats"]["max_nodes"] == 2
    assert result["stats"]["unlimited_interior_waypoints"] > 2
    assert result["metrics"]["total_cost"] < result["stats"]["unlimited_total_cost"]


@pytest.mark.parametrize(("scenario", "why"), [
    ("paper-set1-mobile", "mobile threats"), ("fleet", "not for a fleet")])
def test_plan_max_nodes_refuses_in_one_line(scenario, why, write_scenario, capsys) -> None:
    if scenario == "fleet":
        uavs = [{"name": "a", "start": [1.0, 1.0], "goal": [9.0, 8.0]},
                {"name": "b", "start": [1.0, 8.0], "goal": [9.0, 1.0]}]
        data = copy.deepcopy(base_dict()) | {"mobile_threats": [],
                                             "fleet": {"separation": 1.0, "uavs": uavs}}
        del data["start"], data["goal"]
        scenario = str(write_scenario(data))
    code, out, err = run(["plan", scenario, "--planner", "astar", "--max-nodes", "3"], capsys)
    assert code != 0 and not out
    assert "--max-nodes" in err and why in err and len(err.strip().splitlines()) == 1


def test_a_path_kept_because_it_has_so_few_waypoints_still_records_the_budget() -> None:
    """The straight start–goal path of an open field has no interior waypoint: it is kept,
    and its stats still say what was asked and what the plan was."""
    problem = Problem.from_scenario(scenario_from_dict(
        copy.deepcopy(base_dict()) | {"mobile_threats": [], "static_threats": []}))
    waypoints = np.array([problem.scenario.start, problem.scenario.goal])
    planned = get_planner("astar").plan(problem, seed=0)
    straight = evaluate(problem, waypoints)
    result = limit_nodes(problem, replace(planned, path=Path(waypoints, path_times(
        waypoints, problem.scenario.uav.speed)), metrics=straight), 3)
    assert result.path.waypoints.tolist() == waypoints.tolist()
    assert result.stats.extras["max_nodes"] == 3
    assert result.stats.extras["unlimited_total_cost"] == straight.total_cost
    assert result.stats.extras["unlimited_interior_waypoints"] == 0
