"""The exact planners (docs/model.md §9) against independent truth."""

from __future__ import annotations

import copy
import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings

from conftest import MOVINGAI, base_dict, make_scenario, random_scenarios
from dense_optimal import dense_optimum
from uavplan import Status, bundled_scenario, bundled_scenarios, load_scenario
from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import evaluate
from uavplan.experiments.generate import generate_scenario
from uavplan.model.occupancy import read_movingai_scen
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import lattice_path
from uavplan.planners.exact import search as exact
from uavplan.planners.exact.kernels import astar_lattice
from uavplan.planners.prepare import prepare_kernels
from uavplan.result import Result
from uavplan.world import core as world
from uavplan.world.core import Problem
from uavplan.world.lattice import build_lattice
from uavplan.world.lattice.grid import lattice_step_times

MAPS = ["arena", "den520d", "Boston_0_256", "8room_000", "maze512-1-0", "random512-20-0"]


def _map_scenario(name: str, start, goal):
    return scenario_from_dict({"name": name, "start": list(start), "goal": list(goal),
                               "occupancy": {"file": str(MOVINGAI / f"{name}.map"),
                                             "format": "movingai"}})


@pytest.mark.parametrize("name", MAPS)
def test_astar_matches_movingai_optimal_lengths(name) -> None:
    queries = read_movingai_scen(MOVINGAI / f"{name}.map.scen")
    rng = np.random.default_rng(2012)
    sample = [queries[i] for i in rng.choice(len(queries), size=6, replace=False)]
    start, goal = sample[0].points()
    lattice = build_lattice(_map_scenario(name, start, goal))
    for query in sample:
        (sx, sy), (gx, gy) = query.start, query.goal
        length, nodes, _ = astar_lattice(lattice.neighbors, lattice.step_length, lattice.ncols,
                                         lattice.spacing, lattice.size, 0.0,
                                         sy * lattice.ncols + sx, gy * lattice.ncols + gx)
        assert abs(length - query.optimal_length) <= query.tolerance, query
        # the path is a chain of allowed moves
        assert (lattice.move_directions(nodes) >= 0).all()


def test_astar_planner_on_a_movingai_query_is_feasible() -> None:
    query = read_movingai_scen(MOVINGAI / "den520d.map.scen")[-1]
    start, goal = query.points()
    result = get_planner("astar").plan(Problem.from_scenario(_map_scenario("den520d", start, goal)))
    assert result.ok and result.metrics.feasible
    assert abs(result.metrics.length - query.optimal_length) <= query.tolerance


def _brute_force(scenario, frame: str, horizon: int) -> float:
    """Minimum evaluator cost over every lattice walk S → D of at most ``horizon`` moves."""
    lattice = build_lattice(scenario, frame)
    step_dt = lattice_step_times(lattice, scenario)
    best = math.inf
    stack = [[lattice.start_node]]
    while stack:
        nodes = stack.pop()
        if nodes[-1] == lattice.goal_node:
            path = lattice_path(lattice, np.array(nodes), scenario, step_dt)
            metrics = evaluate(Problem.from_scenario(scenario), path.waypoints, path.times)
            if metrics.feasible:
                best = min(best, metrics.total_cost)
        if len(nodes) <= horizon:
            stack.extend([*nodes, int(j)] for j in lattice.neighbors[nodes[-1]] if j >= 0)
    return best


def _tiny_scenario(frame: str, time_model: str, fuel_weight: float = 1.0):
    return make_scenario(
        map={"xmin": 0.0, "xmax": 3.0, "ymin": 0.0, "ymax": 2.0}, start=[0.5, 0.5],
        goal=[2.5, 1.5], grid={"resolution": 1.0, "frame": frame}, time_model=time_model,
        costs={"fuel_weight": fuel_weight},
        static_threats=[{"center": [1.5, 0.2], "radius": 0.25}],
        mobile_threats=[{"center": [1.5, 1.9], "velocity": [0.0, -0.6], "radius": 1.2,
                         "core_radius": 0.2, "weight": 3.0}])


def _optimum_and_dense(scenario, **params) -> tuple[Result, float]:
    """``optimal``'s result and the dense oracle's optimum of the same problem."""
    planner = get_planner("optimal", **params)
    problem = Problem.from_scenario(scenario)
    return planner.plan(problem), dense_optimum(planner.space_time_problem(problem).spec)


@pytest.mark.parametrize(("frame", "time_model", "fuel_weight"),
                         [(*case, 1.0) for case in itertools.product(["aligned", "map"],
                                                                     ["step", "distance"])]
                         + [("aligned", "distance", 0.0)])
def test_optimal_equals_brute_force_on_tiny_grids(frame, time_model, fuel_weight) -> None:
    scenario = _tiny_scenario(frame, time_model, fuel_weight)
    horizon = 6
    result, dense = _optimum_and_dense(scenario, frame=frame, max_steps=horizon,
                                       time_resolution=1e-3)
    truth = _brute_force(scenario, frame, horizon)
    assert result.ok and math.isfinite(truth)
    assert result.metrics.total_cost == pytest.approx(truth, rel=1e-9)
    assert dense == pytest.approx(truth, rel=1e-9)
    assert result.stats.extras["search_cost"] == pytest.approx(result.metrics.total_cost, rel=1e-9)
    assert result.stats.extras["bound"] == result.stats.extras["search_cost"]


@pytest.mark.parametrize("frame", ["aligned", "map"])
@pytest.mark.parametrize("name", bundled_scenarios(dimensions=2))
def test_optimal_equals_the_dense_search_on_the_bundled_scenarios(name, frame) -> None:
    scenario = load_scenario(bundled_scenario(name))
    result, dense = _optimum_and_dense(scenario, frame=frame)
    assert result.ok
    assert result.metrics.total_cost == pytest.approx(dense, rel=1e-9)
    # it stores under 1 % of the time-expanded lattice the dense search allocates
    problem = get_planner("optimal",
                          frame=frame).space_time_problem(Problem.from_scenario(scenario))
    assert 100 * result.stats.extras["stored_states"] < problem.lattice.size * problem.spec.buckets


@settings(max_examples=20, deadline=None, derandomize=True)
@given(random_scenarios())
def test_optimal_equals_the_dense_search_on_random_scenarios(scenario) -> None:
    planner = get_planner("optimal")
    problem = planner.space_time_problem(Problem.from_scenario(scenario))
    assume(not isinstance(problem, Result))
    result = planner.plan(Problem.from_scenario(scenario))
    dense = dense_optimum(problem.spec)
    if math.isfinite(dense):
        assert result.ok and result.metrics.total_cost == pytest.approx(dense, rel=1e-9)
    else:
        assert result.status is Status.UNREACHABLE


def _generated_scenario(seed: int):
    """A generated 10 m scenario (threats crossing the start–goal line when the UAV passes),
    with cores, cycling through frames, time models and fuel weights."""
    scenario = generate_scenario(np.random.default_rng(seed), f"generated-{seed}", size=10.0,
                                 n_static=4, n_mobile=3, resolution=0.7)
    return scenario.model_copy(update={
        "grid": scenario.grid.model_copy(update={"frame": ("aligned", "map")[seed % 2]}),
        "time_model": ("distance", "step")[seed // 2 % 2],
        "costs": scenario.costs.model_copy(update={"fuel_weight": (1.0, 0.3)[seed // 4 % 2]}),
        "mobile_threats": [t.model_copy(update={"core_radius": 0.3})
                           for t in scenario.mobile_threats]})


@pytest.mark.parametrize("seed", range(20))
def test_optimal_equals_the_dense_search_on_generated_scenarios(seed) -> None:
    result, dense = _optimum_and_dense(_generated_scenario(seed))
    assert result.ok and result.metrics.total_cost == pytest.approx(dense, rel=1e-9)


def test_optimal_equals_the_dense_search_with_trajectories_and_growing_threats() -> None:
    scenario = make_scenario(mobile_threats=[
        {"trajectory": [[0.0, 8.0, 2.0], [4.0, 4.0, 3.0], [9.0, 5.0, 8.0]], "radius": 1.5,
         "core_radius": 0.4, "weight": 2.0},
        {"center": [2.0, 7.0], "velocity": [0.4, -0.3], "radius": 0.5, "radius_rate": 0.2}])
    result, dense = _optimum_and_dense(scenario)
    assert result.ok and result.metrics.total_cost == pytest.approx(dense, rel=1e-9)


def test_growing_storage_keeps_the_optimum(monkeypatch) -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    expected = get_planner("optimal").plan(Problem.from_scenario(scenario))
    monkeypatch.setattr(exact, "_INITIAL_STATES", 16)
    grown = get_planner("optimal").plan(Problem.from_scenario(scenario))
    assert grown.metrics.total_cost == expected.metrics.total_cost
    assert grown.stats.extras["stored_states"] == expected.stats.extras["stored_states"] > 16


def test_optimal_is_a_floor_for_the_colony_planners() -> None:
    for name in bundled_scenarios(dimensions=2):
        scenario = load_scenario(bundled_scenario(name))
        for planner, frame in (("aco", "map"), ("aco-apf", "aligned")):
            floor = get_planner("optimal",
                                frame=frame).plan(Problem.from_scenario(scenario)).metrics.total_cost
            for seed in range(3):
                colony = get_planner(planner, iterations=100).plan(Problem.from_scenario(scenario),
                                                                   seed=seed)
                assert colony.metrics.total_cost >= floor - 1e-9, (name, planner, seed)


def test_astar_reports_infeasible_when_it_crosses_a_mobile_core() -> None:
    scenario = make_scenario(static_threats=[], start=[1.0, 5.0], goal=[9.0, 5.0],
                             mobile_threats=[{"center": [5.0, 5.0], "velocity": [0.0, 0.0],
                                              "radius": 2.0, "core_radius": 1.0}])
    result = get_planner("astar").plan(Problem.from_scenario(scenario))
    assert result.status is Status.INFEASIBLE and "core" in result.message
    assert get_planner("optimal").plan(Problem.from_scenario(scenario)).ok


def test_statuses_of_the_exact_planners() -> None:
    for name in ("astar", "optimal"):
        planner = get_planner(name)
        at_start = Problem.from_scenario(make_scenario(start=[5.0, 4.5]))
        at_goal = Problem.from_scenario(make_scenario(goal=[5.0, 4.5]))
        assert planner.plan(at_start).status is Status.INVALID_START
        assert planner.plan(at_goal).status is Status.INVALID_GOAL
    ring = [{"center": [9.0 + 1.6 * math.cos(a), 8.0 + 1.6 * math.sin(a)], "radius": 0.6}
            for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)]
    for name in ("astar", "optimal"):
        assert get_planner(name).plan(
            Problem.from_scenario(make_scenario(static_threats=ring))).status is (
            Status.UNREACHABLE)


def _lower_bound_checks(result: Result, optimum: float, shortest: float) -> None:
    """A stopped search's bound lies between w_F × the shortest path (w_F = 1 here) and the
    optimum, and the message states it."""
    bound = result.stats.extras["bound"]
    assert shortest - 1e-9 <= bound <= optimum + 1e-9
    assert f"{bound:.6g}" in result.message


def test_guard_trip_time_limit_and_cancel_stop_with_their_status_and_a_bound() -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    full = get_planner("optimal").plan(Problem.from_scenario(scenario))
    shortest = get_planner("astar").plan(Problem.from_scenario(scenario)).metrics.length
    extras = full.stats.extras
    assert extras["stored_states"] > 1000 and extras["expanded"] > exact._FIRST_CHUNK

    capped = get_planner("optimal", max_states=1000).plan(Problem.from_scenario(scenario))
    assert capped.status is Status.MEMORY_LIMIT and "max_states" in capped.message
    assert capped.stats.extras["stored_states"] <= 1000
    _lower_bound_checks(capped, full.metrics.total_cost, shortest)

    timed = get_planner("optimal").plan(Problem.from_scenario(scenario),
                                        time_limit=1e-9)  # spent on setup
    assert timed.status is Status.TIMEOUT and timed.path is None
    # stopped before the first expansion: the bound is the heuristic at the start
    assert timed.stats.extras["bound"] == pytest.approx(shortest, rel=1e-6)

    def interrupt(info) -> None:
        raise KeyboardInterrupt

    cancelled = get_planner("optimal").plan(Problem.from_scenario(scenario), callback=interrupt)
    assert cancelled.status is Status.CANCELLED and cancelled.stats.extras["chunks"] == 1
    _lower_bound_checks(cancelled, full.metrics.total_cost, shortest)
    assert cancelled.stats.extras["bound"] > timed.stats.extras["bound"]


def test_ctrl_c_while_building_the_lattice_is_a_cancelled_result(monkeypatch) -> None:
    def interrupted(lattice):
        raise KeyboardInterrupt

    monkeypatch.setattr(world, "goal_distance_field", interrupted)
    result = get_planner("optimal").plan(
        Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed"))))
    assert result.status is Status.CANCELLED and result.path is None


@pytest.mark.parametrize("name", ["optimal", "astar", "aco-apf"])
def test_ctrl_c_after_the_search_is_a_cancelled_result(monkeypatch, name) -> None:
    """A Ctrl-C that lands after the planner's own loops (here while its path is read off the
    lattice) still ends the run as ``cancelled``, with termination ``cancelled``, rather than
    escaping ``plan``."""
    from uavplan.planners.colony import engine
    from uavplan.planners.exact import search

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    for module in (search, engine):
        if hasattr(module, "lattice_path"):
            monkeypatch.setattr(module, "lattice_path", interrupted)
    planner = get_planner(name, iterations=5) if name == "aco-apf" else get_planner(name)
    result = planner.plan(
        Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed"))), seed=1)
    assert result.status is Status.CANCELLED and result.stats.termination == "cancelled"


def test_step_time_model_is_exact_and_cost_falls_as_resolution_refines() -> None:
    scenario = load_scenario(bundled_scenario("paper-set2-mixed"))
    step = scenario.model_copy(update={"time_model": "step"})
    assert get_planner("optimal").plan(Problem.from_scenario(step)).stats.extras["exact"] is True
    coarse = get_planner("optimal", time_resolution=0.25).plan(Problem.from_scenario(scenario))
    fine = get_planner("optimal", time_resolution=0.0625).plan(Problem.from_scenario(scenario))
    assert fine.metrics.total_cost <= coarse.metrics.total_cost + 1e-3


def test_the_corridor_is_every_node_within_its_radius_by_brute_force() -> None:
    """``corridor_mask`` against a scan of every node: within r steps of a path node along
    columns, rows and levels."""
    from uavplan.planners.exact.search import corridor_mask

    data = copy.deepcopy(base_dict()) | {"altitude": {"min": 1.0, "max": 4.0,
                                                      "resolution": 1.0}}
    data["start"], data["goal"] = [1.0, 1.0, 1.0], [9.0, 8.0, 3.0]
    lattice = Problem.from_scenario(scenario_from_dict(data)).lattice("map")
    nodes = np.array([lattice.start_node, lattice.goal_node, lattice.size // 2])
    where = np.stack(np.unravel_index(np.arange(lattice.size),
                                      (lattice.nlevels, lattice.nrows, lattice.ncols)), axis=1)
    for radius in (1, 2):
        expected = (np.abs(where[:, None, :] - where[nodes][None, :, :]).max(axis=2)
                    <= radius).any(axis=1)
        assert np.array_equal(corridor_mask(lattice, nodes, radius), expected)


@pytest.mark.parametrize("name", ["paper-set1-mixed", "paper-set2-mixed", "paper-set3-mobile"])
def test_a_colony_path_reoptimised_in_its_corridor_is_never_worse(name: str) -> None:
    """The exact search around the colony's best path (the default corridor of 3 steps, and
    2) keeps it unless it finds a cheaper one, and never goes below ``optimal`` on the same
    lattice."""
    problem = Problem.from_scenario(load_scenario(bundled_scenario(name)))
    walked = get_planner("aco-apf", iterations=40, corridor=0).plan(problem, seed=2)
    floor = get_planner("optimal", frame="aligned").plan(problem)
    for radius in (2, 3):
        polished = get_planner("aco-apf", iterations=40, corridor=radius).plan(problem, seed=2)
        assert walked.ok and polished.ok and floor.ok
        assert floor.metrics.total_cost - 1e-9 <= polished.metrics.total_cost \
            <= walked.metrics.total_cost
    assert get_planner("aco-apf").params.corridor == 3


def test_a_space_time_too_large_for_its_state_keys_is_refused_not_misanswered() -> None:
    """Keys (node × buckets + bucket) × corner states + corner state are int64: at 1e-15 s
    buckets a reachable goal read as unreachable once the keys wrapped around. Such a search
    is now refused, naming the field to change (down to buckets too many to count in a
    float), and one a thousandfold inside the range still plans; the run that loads the
    kernels keeps its own buckets."""
    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mobile")))
    for resolution in (1e-15, 1e-310):
        with pytest.raises(ParameterError, match=r"time_resolution: .*64-bit keys .*≥ 2\^63"):
            get_planner("optimal", time_resolution=resolution).plan(problem)
    fine = get_planner("optimal", time_resolution=1e-12)
    expanded = fine.space_time_problem(problem)
    spec = expanded.spec
    assert expanded.lattice.size * spec.buckets * spec.corner_states <= exact.MAX_STATE_KEY
    assert fine.plan(problem).status is Status.SUCCESS
    coarse = get_planner("optimal", time_resolution=1.0)  # capped at the shortest move's time
    with pytest.raises(ParameterError, match=r"max_steps: .*64-bit keys.*give a smaller max_steps"):
        coarse._check_state_keys(expanded.lattice, 1.0 / 3, exact.MAX_STATE_KEY
                                 // expanded.lattice.size + 1, 1)
    prepare_kernels(get_planner("optimal", time_resolution=1e-15), problem)


def test_memory_running_out_before_max_states_is_memory_limit_with_a_bound(monkeypatch) -> None:
    """An address-space limit (or the machine) can refuse the states' growth before
    max_states: the search stops there as at its cap, status memory_limit with its bound,
    instead of a MemoryError out of ``plan``."""
    def refused(state, spec):
        raise MemoryError("Allocation failed (probably too large).")

    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    full = get_planner("optimal").plan(Problem.from_scenario(scenario))
    monkeypatch.setattr(exact, "_INITIAL_STATES", 1024)
    assert full.stats.extras["stored_states"] > 1024  # so the state has to grow
    monkeypatch.setattr(exact, "grow_space_time_state", refused)
    stopped = get_planner("optimal").plan(Problem.from_scenario(scenario))
    assert stopped.status is Status.MEMORY_LIMIT and stopped.stats.termination == "memory_limit"
    assert "stopped at the memory this process may use" in stopped.message
    assert stopped.stats.extras["bound"] <= full.metrics.total_cost
