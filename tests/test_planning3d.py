"""Planning in three dimensions: the lattice planners on the 3-D lattice, eq. 9 and the fuel
term in 3-D by hand, climb limits and terrain clearance kept by every planner, the optimum
as the floor, and 2-D runs unchanged by the 3-D code."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import base_dict
from uavplan import Status, bundled_scenario, bundled_scenarios, load_scenario
from uavplan.evaluation.evaluate import evaluate, subpath_threat_cost
from uavplan.experiments.simulate import simulate
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner, planner_names
from uavplan.world.core import Problem, World
from uavplan.world.threats import ThreatTable
from uavplan.world.validity.volumes import StaticVolumes, climb_allowed

LATTICE_PLANNERS = ("astar", "optimal", "aco", "aco-apf")
SMALL = {"aco": {"ants": 10, "iterations": 25}, "aco-apf": {"ants": 10, "iterations": 25},
         **{name: {"iterations": 15} for name in ("pso", "ga", "de", "fa", "cmaes")}}


def scenario3d(climb: float = 45.0, **changes: object):
    """A 10 m × 10 m map, a 0–3 m band at 0.5 m, a low tower, a dome and a mobile sphere."""
    data = copy.deepcopy(base_dict())
    data.update(altitude={"min": 0.0, "max": 3.0, "resolution": 0.5, "max_climb_angle": climb,
                          "max_descent_angle": climb},
                grid={"resolution": 0.5, "frame": "aligned"}, uav={"speed": 1.0, "radius": 0.1},
                static_threats=[{"center": [5.0, 4.5], "radius": 1.0, "z_max": 1.2},
                                {"center": [3.0, 6.0], "radius": 1.2, "z_min": 0.5,
                                 "shape": "dome"}],
                mobile_threats=[{"center": [6.0, 7.0, 1.0], "velocity": [-0.1, -0.2, 0.05],
                                 "radius": 2.0, "core_radius": 0.4, "weight": 2.0}])
    data.update(changes)
    return scenario_from_dict(data)


def test_eq9_in_3d_by_hand() -> None:
    """A subpath 2 m long at 3 m above a still sphere threat (T = 2, R = 5) and below a column:
    the five samples lie √(x² + 3²) from the sphere, |x| from the column's axis."""
    sphere = ThreatTable.from_threats(scenario3d(mobile_threats=[
        {"center": [0.0, 0.0, 0.0], "radius": 5.0, "weight": 2.0}]).mobile_threats)
    column = ThreatTable.from_threats(scenario3d(mobile_threats=[
        {"center": [0.0, 0.1], "radius": 5.0, "weight": 2.0}]).mobile_threats)
    xs = [-1.0 + 2.0 * s for s in (0.1, 0.3, 0.5, 0.7, 0.9)]
    floor = 0.5  # max(core 0, 0.1 R)
    by_hand_sphere = 2.0 * 2.0 * sum(1.0 / max(math.hypot(x, 3.0), floor) ** 2 for x in xs) / 5
    by_hand_column = 2.0 * 2.0 * sum(1.0 / max(math.hypot(x, 0.1), floor) ** 2 for x in xs) / 5
    args = (-1.0, 0.0, 3.0, 0.0, 1.0, 0.0, 3.0, 2.0)
    for table, by_hand in ((sphere, by_hand_sphere), (column, by_hand_column)):
        scan = table.knot_start  # every threat's knots scanned from its first
        assert subpath_threat_cost(*args, scan, *table.arrays()) == pytest.approx(by_hand, 1e-12)


def test_fuel_counts_the_climb_weight_and_the_3d_length() -> None:
    scenario = scenario3d(mobile_threats=[], static_threats=[],
                          altitude={"min": 0.0, "max": 4.0, "resolution": 0.5,
                                    "climb_weight": 3.0},
                          costs={"fuel_weight": 2.0})
    path = np.array([scenario.start, [4.0, 4.0, 4.0], [7.0, 8.0, 1.0], scenario.goal])
    metrics = evaluate(Problem.from_scenario(scenario), path)
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    ascent = 4.0 - path[0, 2]
    assert metrics.length == pytest.approx(lengths.sum(), 1e-12)
    assert metrics.fuel_cost == pytest.approx(2.0 * (lengths.sum() + 3.0 * ascent), 1e-12)
    assert metrics.feasible


def test_the_evaluator_refuses_a_path_of_the_wrong_dimension() -> None:
    from uavplan.evaluation.evaluate import PathError

    scenario = scenario3d()
    with pytest.raises(PathError, match=r"\[x, y, z\] points: the scenario is 3-D"):
        evaluate(Problem.from_scenario(scenario), [scenario.start_xy, scenario.goal_xy])


@settings(max_examples=5, deadline=None)
@given(st.floats(40.0, 90.0), st.floats(40.0, 90.0), st.integers(0, 3))
def test_no_planner_breaks_the_climb_limits(climb: float, descent: float, seed: int) -> None:
    """Every planner's path keeps the limits (the lattice planners never even propose one
    that does not: they are never ``infeasible``), also when climbs and descents differ;
    from 40° up the lattice's diagonal climbs (35°) are allowed, so the goal 2.5 m up is
    reachable."""
    scenario = scenario3d(climb, goal=[9.0, 8.0, 2.5])
    scenario = scenario.model_copy(update={"altitude": scenario.altitude.model_copy(
        update={"max_descent_angle": descent})})
    volumes = StaticVolumes.from_scenario(scenario)
    successes = 0
    for name in planner_names():
        result = get_planner(name, **SMALL.get(name, {})).plan(Problem.from_scenario(scenario),
                                                               seed=seed)
        if name in LATTICE_PLANNERS and name != "astar":
            assert result.status is not Status.INFEASIBLE, (name, result.message)
        if not result.ok:
            continue
        successes += 1
        points = result.path.waypoints
        assert points.shape[1] == 3
        assert climb_allowed(points[:-1], points[1:], climb, descent).all(), name
        assert volumes.segments_free(points[:-1], points[1:]).all(), name
    assert successes >= 3


def test_every_successful_path_keeps_the_terrain_clearance() -> None:
    scenario = load_scenario(bundled_scenario("terrain-valley-3d"))
    volumes = World.from_scenario(scenario).validity
    successes = 0
    for name in planner_names():
        result = get_planner(name, **SMALL.get(name, {})).plan(Problem.from_scenario(scenario),
                                                               seed=1)
        if name in ("optimal", "aco", "aco-apf"):
            assert result.ok, (name, result.message)
        if result.ok:
            successes += 1
            points = result.path.waypoints
            assert (volumes.segment_ground_gap(points[:-1], points[1:]) >= 0).all(), name
    assert successes >= 3


def test_going_down_steeper_than_up_is_planned_on_the_reversed_graph() -> None:
    """With descents allowed steeper than climbs, some moves have no way back: the distance
    to the goal (the heuristics, the reachability test) must follow the moves forward. From
    high to low every lattice planner finds a path, and the optimum is the shortest here
    (no threats, no climb weight)."""
    scenario = scenario3d(30.0, static_threats=[], mobile_threats=[], start=[1.0, 1.0, 3.0],
                          goal=[9.0, 8.0, 0.0])
    scenario = scenario.model_copy(update={"altitude": scenario.altitude.model_copy(
        update={"max_descent_angle": 60.0})})
    assert not Problem.from_scenario(scenario).lattice().symmetric
    results = {name: get_planner(name, **SMALL.get(name, {})).plan(Problem.from_scenario(scenario),
                                                                   seed=0)
               for name in LATTICE_PLANNERS}
    assert all(r.ok for r in results.values()), {n: r.message for n, r in results.items()}
    assert results["optimal"].metrics.total_cost <= results["astar"].metrics.total_cost + 1e-9
    for colony in ("aco", "aco-apf"):
        assert results["optimal"].metrics.total_cost <= results[colony].metrics.total_cost + 1e-9


def test_the_colony_scores_its_3d_paths_as_the_evaluator_does() -> None:
    """Off-level start and goal (connectors), a climb weight, spheres and columns: the
    colony's own best cost is the evaluator's."""
    scenario = scenario3d(60.0, start=[1.0, 1.0, 0.7], goal=[9.0, 8.0, 2.2],
                          altitude={"min": 0.0, "max": 3.0, "resolution": 0.5,
                                    "climb_weight": 2.0})
    planner = get_planner("aco-apf", ants=10, iterations=25, corridor=0)
    result = planner.plan(Problem.from_scenario(scenario), seed=2)
    assert result.ok
    assert result.history["best_cost"][-1] == pytest.approx(result.metrics.total_cost, 1e-9)


def test_a_3d_colony_run_warm_starts_the_next() -> None:
    scenario = scenario3d(60.0)
    first = get_planner("aco-apf", ants=10, iterations=15).plan(Problem.from_scenario(scenario),
                                                                seed=0)
    again = get_planner("aco-apf", ants=10, iterations=15).plan(
        Problem.from_scenario(scenario), seed=0, warm_start=first.warm_state)
    assert again.ok and again.stats.extras["warm_start"]
    assert first.warm_state.tau.shape == again.warm_state.tau.shape


@pytest.mark.parametrize("name", bundled_scenarios(3))
def test_the_optimum_is_the_floor_of_every_colony_run(name: str) -> None:
    """Under ``time_model: step`` the optimum is exact; both colonies search its (aligned)
    lattice."""
    scenario = load_scenario(bundled_scenario(name)).model_copy(update={"time_model": "step"})
    world = World.from_scenario(scenario)
    optimum = get_planner("optimal", frame="aligned").plan(world.problem())
    assert optimum.ok and optimum.stats.extras["exact"]
    for planner in ("aco", "aco-apf"):
        for seed in range(2):
            run = get_planner(planner, frame="aligned", **SMALL[planner]).plan(world.problem(),
                                                                               seed=seed)
            assert run.ok, (planner, run.message)
            assert optimum.metrics.total_cost <= run.metrics.total_cost * (1 + 1e-9)


def test_fly_sense_replan_in_3d() -> None:
    """The closed loop in the valley with the patrol faster than believed: the UAV replans
    on what it senses and arrives on a path that is feasible in the real world, in 3-D (the
    ants' own plan, corridor 0, passes close enough to the patrol to see it depart)."""
    belief = load_scenario(bundled_scenario("terrain-valley-3d"))
    faster = [t.model_copy(update={"velocity": tuple(1.3 * v for v in t.velocity)})
              for t in belief.mobile_threats]
    truth = belief.model_copy(update={"mobile_threats": faster})
    flown = simulate(World.from_scenario(belief), World.from_scenario(truth),
                     get_planner("aco-apf", iterations=40, corridor=0), seed=1,
                     sensing_range=300.0, replan_every=60.0)
    assert flown.status == "arrived" and flown.replans >= 1
    assert flown.waypoints.shape[1] == 3
    assert evaluate(Problem.from_scenario(truth), flown.waypoints, flown.times).feasible


def test_flying_over_the_low_tower_is_shorter_than_going_round() -> None:
    """With the band cut below the 1.2 m tower's top the lattice must go round it; with room
    above, the shortest path flies over."""
    over = get_planner("astar").plan(Problem.from_scenario(scenario3d(start=[1.0, 4.5, 2.0],
                                                                      goal=[9.0, 4.5, 2.0])))
    low = scenario3d(start=[1.0, 4.5, 0.5], goal=[9.0, 4.5, 0.5],
                     altitude={"min": 0.0, "max": 1.0, "resolution": 0.5})
    round_ = get_planner("astar").plan(Problem.from_scenario(low))
    assert over.ok and round_.ok
    assert over.metrics.length < round_.metrics.length
    assert over.path.waypoints[:, 2].max() > 1.2
