"""The World: built once per plan, its lattices kept, its validity the evaluator's; the run
arguments every planner shares (termination, frames, parameters)."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan import ScenarioError, bundled_scenario, evaluate, load_scenario
from uavplan.evaluation.evaluate import path_times
from uavplan.planners import get_planner
from uavplan.planners.base import Termination, prepare_planners
from uavplan.world.core import World, as_world
from uavplan.world.threats import ThreatTable
from uavplan.world.validity.obstacles import StaticObstacles


@pytest.fixture(scope="module")
def world() -> World:
    return World.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))


def test_lattices_and_distance_fields_are_built_once_per_frame(world) -> None:
    assert world.lattice("map") is world.lattice("map")
    assert world.lattice() is world.lattice("aligned")  # the scenario's grid.frame
    assert world.goal_distance("map") is world.goal_distance("map")
    assert as_world(world) is world


def test_a_plan_builds_the_threat_table_and_obstacles_once(monkeypatch, world) -> None:
    prepare_planners(["aco-apf"])  # its own tiny plans aside
    calls = {"threats": 0, "obstacles": 0}
    for cls, key in ((ThreatTable, "threats"), (StaticObstacles, "obstacles")):
        build = cls.from_scenario.__func__

        def counted(klass, scenario, build=build, key=key):
            calls[key] += 1
            return build(klass, scenario)

        monkeypatch.setattr(cls, "from_scenario", classmethod(counted))
    for name in ("aco-apf", "optimal", "pso"):
        calls.update(threats=0, obstacles=0)
        get_planner(name).plan(world.scenario, seed=1, termination=Termination(iterations=2)
                               if get_planner(name).specs.iterative else None)
        assert calls == {"threats": 1, "obstacles": 1}, name


def test_the_motion_validator_agrees_with_the_evaluator(world) -> None:
    s = world.scenario
    rng = np.random.default_rng(3)
    for _ in range(40):
        inner = rng.uniform([s.map.xmin, s.map.ymin], [s.map.xmax, s.map.ymax], size=(2, 2))
        points = np.vstack([s.start, inner, s.goal])
        times = path_times(points, s.uav.speed, s.start_time)
        metrics = evaluate(world, points, times)
        assert world.motion_free(points, times).all() == metrics.feasible
        assert evaluate(s, points, times) == metrics


def test_termination_takes_the_stricter_of_each_limit() -> None:
    rule = Termination(time_limit=5.0, iterations=10) | Termination(time_limit=2.0,
                                                                    stagnation=3)
    assert rule == Termination(time_limit=2.0, iterations=10, stagnation=3)
    clock = rule.start()
    assert clock.budget(400) == 10 and clock.budget(4) == 4
    assert clock.stagnation(0) == 3 and clock.stagnation(2) == 2
    for bad in ({"iterations": 0}, {"stagnation": 1.5}, {"time_limit": -1.0}):
        with pytest.raises(ScenarioError):
            Termination(**bad)


def test_one_frame_vocabulary_and_planner_specific_parameters(world) -> None:
    for name in ("aco", "aco-apf", "astar", "optimal"):
        for frame in ("default", "scenario", "aligned", "map"):
            assert get_planner(name, frame=frame).params.frame == frame
    assert get_planner("astar", frame="default").plan(world).stats.frame == "aligned"
    assert get_planner("aco").plan(world, termination=Termination(iterations=1)
                                   ).stats.frame == "map"
    with pytest.raises(ScenarioError, match="planner aco: lambda_t: unknown parameter"):
        get_planner("aco", lambda_t=1.0)
    assert get_planner("aco-apf", lambda_t=1.0).params.lambda_t == 1.0
    assert get_planner("pso", iterations=7).params.iterations == 7
    with pytest.raises(ScenarioError, match="planner pso: generations: unknown parameter"):
        get_planner("pso", generations=7)
