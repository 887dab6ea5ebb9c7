"""Population planners on the waypoint encoding, and feasibility-keeping smoothing."""

from __future__ import annotations

import functools
import itertools
import math
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymoo.core.problem import Problem as PymooProblem
from pymoo.optimize import minimize

from conftest import random_scenarios
from uavplan import Status, bundled_scenario, bundled_scenarios, evaluate, load_scenario
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.population.algorithms import Firefly, WaypointProblem
from uavplan.planners.smoothing import smooth_path, smooth_result
from uavplan.world.core import Problem

FAST = {"pop_size": 16, "iterations": 25, "waypoints": 8}
SPSO = str(Path(__file__).resolve().parents[1] / "examples" / "spso" / "spso-benchmark.yaml")


class Sphere(PymooProblem):
    def __init__(self) -> None:
        super().__init__(n_var=4, n_obj=1, xl=-5.0, xu=5.0)

    def _evaluate(self, X, out, *args, **kwargs) -> None:
        out["F"] = ((X - 1.5) ** 2).sum(axis=1, keepdims=True)


def test_firefly_minimises_a_sphere() -> None:
    result = minimize(Sphere(), Firefly(pop_size=20), ("n_gen", 80), seed=3, verbose=False)
    np.testing.assert_allclose(result.X, 1.5, atol=0.1)
    again = minimize(Sphere(), Firefly(pop_size=20), ("n_gen", 80), seed=3, verbose=False)
    np.testing.assert_array_equal(result.X, again.X)


def test_every_feasible_candidate_beats_every_infeasible_one() -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    problem = WaypointProblem(Problem.from_scenario(scenario), 8)
    rng = np.random.default_rng(0)
    low, high = problem.bounds()
    found = get_planner("pso", **FAST).plan(Problem.from_scenario(scenario), seed=1)
    best = problem.frame.to_aligned(found.path.waypoints[1:-1])[:, 1]
    scores = [problem.score(rng.uniform(low, high)) for _ in range(200)]
    scores += [problem.score(best + rng.normal(0, 0.05, size=8)) for _ in range(100)]
    feasible = [f for f, m in scores if m.feasible]
    infeasible = [f for f, m in scores if not m.feasible]
    assert feasible and infeasible
    assert max(feasible) < problem.feasible_bound < min(infeasible)
    straight = problem.score(np.zeros(8))
    assert not straight[1].feasible  # the straight line crosses static threats
    # waypoints stay inside the map for any value inside the bounds
    for y in (low, high):
        points = problem.decode(y)
        b = scenario.bounds
        assert (points[:, 0] >= b.xmin - 1e-9).all() and (points[:, 0] <= b.xmax + 1e-9).all()
        assert (points[:, 1] >= b.ymin - 1e-9).all() and (points[:, 1] <= b.ymax + 1e-9).all()


@pytest.mark.parametrize("name", ["pso", "ga", "de", "fa", "cmaes"])
def test_population_planners_on_the_bundled_scenarios(name) -> None:
    for scenario_name in bundled_scenarios(dimensions=2):
        scenario = load_scenario(bundled_scenario(scenario_name))
        result = get_planner(name, **FAST).plan(Problem.from_scenario(scenario), seed=4)
        assert result.path is not None
        if result.status is Status.SUCCESS:
            assert evaluate(Problem.from_scenario(scenario), result.path.waypoints,
                            result.path.times).feasible
        else:
            assert result.status is Status.INFEASIBLE and "evaluator:" in result.message
        assert len(result.history["best_cost"]) == FAST["iterations"]
    again = get_planner(name, **FAST).plan(Problem.from_scenario(scenario), seed=4)
    assert again.to_dict()["path"] == result.to_dict()["path"]


def test_smoothing_the_bundled_colony_paths_lowers_turn_and_cost() -> None:
    for name in bundled_scenarios(dimensions=2):
        scenario = load_scenario(bundled_scenario(name))
        raw = get_planner("aco-apf", iterations=100).plan(Problem.from_scenario(scenario), seed=2)
        smoothed = smooth_result(Problem.from_scenario(scenario), raw)
        assert smoothed.ok and smoothed.metrics.feasible
        assert smoothed.metrics.total_cost <= raw.metrics.total_cost + 1e-12
        if raw.metrics.total_turn_deg > 0:
            assert smoothed.metrics.total_turn_deg < raw.metrics.total_turn_deg
        assert smoothed.stats.extras["unsmoothed_total_cost"] == raw.metrics.total_cost


def test_smoothing_stops_at_its_deadline_with_what_it_has(monkeypatch) -> None:
    """``plan --smooth --time-limit`` gives smoothing what is left of the limit: past its
    deadline it shortcuts no more and tries no spline (it took minutes on a 4,788-waypoint
    path whatever the limit), and says so in the stats."""
    import uavplan.planners.smoothing as smoothing

    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    raw = get_planner("astar").plan(problem)
    scored = []
    monkeypatch.setattr(smoothing, "evaluate",
                        lambda *args, **kw: scored.append(1) or evaluate(*args, **kw))
    free = smooth_result(problem, raw, deadline=None)
    assert len(scored) > 3 and free.metrics.total_cost < raw.metrics.total_cost
    assert "smoothing_cut_short" not in free.stats.extras
    scored.clear()
    late = smooth_result(problem, raw, deadline=time.perf_counter() - 1.0)
    assert late.stats.extras["smoothing_cut_short"] is True
    assert len(scored) == 2  # the path as given, and the same path mapped back: no candidate
    assert late.metrics.total_cost == raw.metrics.total_cost


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_scenarios())
def test_smoothing_never_raises_cost_or_breaks_feasibility(scenario) -> None:
    result = get_planner("aco-apf", ants=10, iterations=20).plan(Problem.from_scenario(scenario),
                                                                 seed=1)
    if not result.ok:
        return
    path, metrics = smooth_path(Problem.from_scenario(scenario), result.path)
    assert metrics.feasible
    assert metrics.total_cost <= result.metrics.total_cost + 1e-12
    assert metrics.total_turn_deg <= result.metrics.total_turn_deg + 1e-9
    assert tuple(path.waypoints[0]) == scenario.start
    assert tuple(path.waypoints[-1]) == scenario.goal


def test_smoothing_a_path_that_loops_back_to_a_point() -> None:
    """A UAV that cannot hover may loop to let a threat clear the goal: here the colony's
    path comes back to its start twice. A shortcut from a point to itself would have no length
    (the evaluator refuses such times); the shortcuts that are joins still smooth it."""
    scenario = scenario_from_dict({
        "schema_version": 1, "name": "loop", "map": {"xmin": 0, "xmax": 10, "ymin": 0,
                                                     "ymax": 10},
        "start": [2.0, 2.0], "goal": [3.0, 1.0], "uav": {"speed": 1.0, "radius": 0.0},
        "grid": {"resolution": 0.7, "frame": "aligned"}, "time_model": "distance",
        "static_threats": [{"center": [1.0, 1.0], "radius": 1.0}],
        "mobile_threats": [{"center": [3.0, 1.0], "velocity": [0.0, 0.5], "radius": 1.0}]})
    problem = Problem.from_scenario(scenario)
    result = get_planner("aco-apf", ants=10, iterations=20).plan(problem, seed=1)
    points = [tuple(p) for p in result.path.waypoints]
    assert result.ok and points.count(scenario.start) > 1
    path, metrics = smooth_path(problem, result.path)
    assert metrics.feasible and metrics.total_cost <= result.metrics.total_cost + 1e-12
    assert len(path.waypoints) < len(points)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(["paper-set1-mixed", "paper-set2-mixed-3d",
                                                   SPSO]))
def test_encoding_a_decoded_candidate_gives_it_back(seed, name) -> None:
    """``encode`` reads any polyline onto the waypoints; on one ``decode`` made, it is exact
    (SPSO's band is above the ground: there the altitudes are heights above it)."""
    problem = WaypointProblem(_problem(name), 7)
    low, high = problem.bounds()
    y = np.random.default_rng(seed).uniform(low, high)
    np.testing.assert_allclose(problem.encode(problem.decode(y)), y, rtol=0, atol=1e-9)


@functools.cache
def _problem(name: str) -> Problem:
    return Problem.from_scenario(load_scenario(name if name == SPSO else bundled_scenario(name)))


@pytest.mark.parametrize("name", ["pso", "ga", "de", "fa", "cmaes"])
def test_a_lattice_start_holds_the_shortest_lattice_path(name) -> None:
    """With ``initial: lattice`` the first population holds astar's path read onto the
    waypoints: the best after one generation costs no more than that candidate, which is the
    candidate encoded from astar's own path; the run is still reproducible."""
    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    params = {**FAST, "iterations": 1, "pop_size": 8, "initial": "lattice"}
    result = get_planner(name, **params).plan(problem, seed=2)
    encoding = WaypointProblem(problem, FAST["waypoints"])
    shortest = get_planner("astar").plan(problem).path.waypoints
    expected = encoding.score(encoding.encode(shortest))[0]
    assert result.stats.extras["initial_cost"] == expected
    random_start = get_planner(name, **{**params, "initial": "random"}).plan(problem, seed=2)
    assert result.history["best_cost"][0] <= expected
    again = get_planner(name, **params).plan(problem, seed=2)
    assert again.to_dict()["path"] == result.to_dict()["path"]
    assert "initial_cost" not in random_start.stats.extras


@pytest.mark.parametrize("name", ["pso", "ga", "de", "fa", "cmaes"])
def test_a_time_limit_stops_the_scoring_within_a_generation(name, monkeypatch) -> None:
    """The time limit is read between candidates: a run whose limit has passed scores the
    first candidate of its first generation and no other (before, all 200; 10,000 of them
    took about 15 s), ending after that generation with the candidate it scored."""
    problem = _problem("paper-set1-mixed")
    get_planner(name, pop_size=4, iterations=1).plan(problem, seed=1)  # loads the kernels
    scored = []
    score = WaypointProblem.score
    monkeypatch.setattr(WaypointProblem, "score", lambda self, y: scored.append(1) or
                        score(self, y))
    result = get_planner(name, pop_size=200, iterations=3).plan(problem, seed=1,
                                                                time_limit=1e-9)
    assert len(scored) == 1
    assert result.stats.termination == "time_limit" and result.stats.iterations == 1
    assert result.path is not None and result.metrics is not None


@pytest.mark.parametrize("name", ["pso", "ga", "de", "fa", "cmaes"])
def test_the_best_candidate_found_is_kept_to_the_end(name) -> None:
    """Every population planner is anytime: its best cost never rises from one generation to
    the next, and the path it returns is the best it scored, with a lattice start no worse
    than that start (the firefly moved every firefly, the best too, and lost it: a success
    at 20.5 after 20.2, an infeasible end after a feasible start)."""
    problem = _problem("paper-set1-mixed")
    result = get_planner(name, **{**FAST, "iterations": 30, "pop_size": 3,
                                  "initial": "lattice"}).plan(problem, seed=2)
    costs = [math.inf if c is None else c for c in result.history["best_cost"]]
    assert all(b <= a for a, b in itertools.pairwise(costs)), costs
    assert result.ok and result.metrics.total_cost <= result.stats.extras["initial_cost"]
    assert math.isclose(result.metrics.total_cost, costs[-1], rel_tol=1e-9)
