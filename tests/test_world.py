"""The World and the Problem: the static tables built once per scenario and passed down, a
query's lattices kept, the validity the evaluator's; the run arguments every planner shares
(termination, frames, parameters)."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest

from uavplan import ScenarioError, bundled_scenario, evaluate, load_scenario
from uavplan.evaluation.evaluate import path_times
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import Termination, prepare_planners
from uavplan.world.core import Problem, Query, World
from uavplan.world.threats import ThreatTable
from uavplan.world.validity.obstacles import StaticObstacles


@pytest.fixture(scope="module")
def world() -> World:
    return World.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))


def test_lattices_and_distance_fields_are_built_once_per_frame(world) -> None:
    problem = world.problem()
    assert problem.lattice("map") is problem.lattice("map")
    assert problem.lattice() is problem.lattice("aligned")  # the scenario's grid.frame
    assert problem.goal_distance("map") is problem.goal_distance("map")
    assert problem.scenario is world.scenario  # the scenario's own query: no copy


def test_a_new_query_shares_the_static_world(world) -> None:
    first = world.problem()
    later = world.problem(Query((3.0, 2.0), first.query.goal, 2.5))
    assert later.world is world and later.threats is first.threats
    assert later.scenario.start == (3.0, 2.0) and later.scenario.start_time == 2.5
    assert later.lattice("aligned") is not first.lattice("aligned")
    np.testing.assert_array_equal(later.lattice("aligned").start, [3.0, 2.0])
    assert later.endpoint_problem() is None


def test_a_new_belief_shares_the_static_tables(world) -> None:
    believed = world.with_threats(world.scenario.mobile_threats[:1])
    assert believed.obstacles is world.obstacles and believed.validity is world.validity
    assert believed.threats.count == 1 and world.threats.count == 2


def _count_constructions(monkeypatch) -> dict[str, int]:
    """Count every ThreatTable, StaticObstacles and StaticVolumes built from here on."""
    from uavplan.world.validity.volumes import StaticVolumes

    calls = {"threats": 0, "obstacles": 0, "volumes": 0}
    for cls, key in ((ThreatTable, "threats"), (StaticObstacles, "obstacles"),
                     (StaticVolumes, "volumes")):
        build = cls.from_scenario.__func__

        def counted(klass, scenario, *args, build=build, key=key, **kwargs):
            calls[key] += 1
            return build(klass, scenario, *args, **kwargs)

        monkeypatch.setattr(cls, "from_scenario", classmethod(counted))
    return calls


def test_plan_smooth_out_builds_the_world_once(monkeypatch, tmp_path) -> None:
    from uavplan.cli.main import main

    prepare_planners(["astar"])  # the kernel twins are built before the count
    calls = _count_constructions(monkeypatch)
    with pytest.raises(SystemExit) as done:
        main(["plan", "paper-set1-mixed", "--planner", "astar", "--smooth", "--out",
              str(tmp_path)])
    assert done.value.code == 0
    assert (tmp_path / "plot.png").exists() and (tmp_path / "threat.png").exists()
    assert calls == {"threats": 1, "obstacles": 1, "volumes": 0}


def test_a_closed_loop_flight_builds_each_static_world_once(monkeypatch) -> None:
    from uavplan.experiments.simulate import simulate

    belief = load_scenario(bundled_scenario("paper-set1-mixed"))
    truth = belief.model_copy(update={"mobile_threats": [
        t.model_copy(update={"velocity": (t.velocity[0] + 0.2, t.velocity[1])})
        for t in belief.mobile_threats]})
    prepare_planners(["astar"])  # the kernel twins are built before the count
    calls = _count_constructions(monkeypatch)
    flight = simulate(World.from_scenario(belief), World.from_scenario(truth),
                      get_planner("astar"), sensing_range=6.0, replan_every=1.0)
    assert flight.replans >= 2
    assert calls["obstacles"] == 2  # the belief's world and the truth's, not one per replan


def test_a_fleet_closed_loop_builds_each_radius_static_world_once(monkeypatch) -> None:
    """A vehicle of a radius of its own replans on tables built once for that radius, not
    once per replan."""
    from test_fleet_flight import BELIEVED, TRUE, WORLD
    from uavplan.experiments.fleet_flight import simulate_fleet

    fleet = WORLD["fleet"] | {"uavs": [WORLD["fleet"]["uavs"][0],
                                       WORLD["fleet"]["uavs"][1] | {"radius": 0.2}]}
    belief, truth = (World.from_scenario(scenario_from_dict(
        WORLD | {"fleet": fleet, "mobile_threats": [threat]})) for threat in (BELIEVED, TRUE))

    def fly() -> Any:
        return simulate_fleet(World.from_scenario(belief.scenario), truth,
                              get_planner("optimal"), sensing_range=6.0, replan_every=1.0)

    fly()  # the kernel twins of this flight's plans are built before the count
    calls = _count_constructions(monkeypatch)
    flight = fly()
    assert flight.status == "arrived" and flight.vehicles[1].replans >= 1
    assert calls["obstacles"] == 2  # the belief's world and its radius-0.2 world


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
        get_planner(name).plan(Problem.from_scenario(world.scenario), seed=1,
                               termination=Termination(iterations=2)
                               if get_planner(name).specs.iterative else None)
        assert calls == {"threats": 1, "obstacles": 1}, name


def test_the_motion_validator_agrees_with_the_evaluator(world) -> None:
    s = world.scenario
    rng = np.random.default_rng(3)
    for _ in range(40):
        inner = rng.uniform([s.map.xmin, s.map.ymin], [s.map.xmax, s.map.ymax], size=(2, 2))
        points = np.vstack([s.start, inner, s.goal])
        times = path_times(points, s.uav.speed, s.start_time)
        metrics = evaluate(world.problem(), points, times)
        assert world.motion_free(points, times).all() == metrics.feasible
        assert evaluate(Problem.from_scenario(s), points, times) == metrics


def test_the_time_limit_still_stops_work_after_the_loop_ended() -> None:
    """A run that stopped by its iteration budget and then does more work (the colony's
    corridor search) is still held to its time limit: once the limit has passed, the clock
    says so, and its reason becomes ``time_limit``."""
    import time as clock_time

    clock = Termination(time_limit=5.0).start(started=clock_time.perf_counter() - 10.0)
    assert clock.update(3, 3) and clock.reason == "iterations"
    assert clock.out_of_time() and clock.reason == "time_limit"
    fresh = Termination(time_limit=5.0).start()
    assert fresh.update(3, 3) and not fresh.out_of_time() and fresh.reason == "iterations"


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
    assert get_planner("astar", frame="default").plan(world.problem()).stats.frame == "aligned"
    assert get_planner("aco").plan(world.problem(), termination=Termination(iterations=1)
                                   ).stats.frame == "map"
    with pytest.raises(ScenarioError, match="planner aco: lambda_t: unknown parameter"):
        get_planner("aco", lambda_t=1.0)
    assert get_planner("aco-apf", lambda_t=1.0).params.lambda_t == 1.0
    assert get_planner("pso", iterations=7).params.iterations == 7
    with pytest.raises(ScenarioError, match="planner pso: generations: unknown parameter"):
        get_planner("pso", generations=7)


def test_a_world_away_from_the_origin_builds_its_local_world_once_and_shares_the_terrain(
        tmp_path) -> None:
    """A 3-D map whose corner is not (0, 0): the world relative to the map is built on first
    use and kept, every replan and new belief shares it, and its terrain reads the map's own
    heights (no second copy of the file)."""
    from uavplan.model.scenario import scenario_from_dict

    np.save(tmp_path / "ground.npy", np.full((4, 4), 2.0))
    scenario = scenario_from_dict({
        "name": "away", "map": {"xmin": -30.0, "xmax": -10.0, "ymin": 5.0, "ymax": 25.0},
        "start": [-28.0, 7.0, 4.0], "goal": [-12.0, 23.0, 4.0],
        "altitude": {"min": 3.0, "max": 9.0, "resolution": 1.0},
        "terrain": {"file": "ground.npy", "cell_size": 5.0, "origin": [-30.0, 5.0]},
        "static_threats": [{"center": [-20.0, 15.0], "radius": 2.0}],
        "mobile_threats": [{"center": [-15.0, 10.0], "velocity": [0.0, 0.5], "radius": 1.0}]},
        base_dir=tmp_path)
    world = World.from_scenario(scenario)
    assert world.origin == (-30.0, 5.0) and world.local is world.local
    assert world.local.scenario.start == (2.0, 2.0, 4.0)
    assert world.local.scenario.terrain.origin == (0.0, 0.0)
    assert world.local.validity.terrain.heights is world.validity.terrain.heights
    problem = world.problem()
    assert problem.local is problem.local and problem.local.world is world.local
    later = world.problem(Query((-25.0, 9.0, 4.0), scenario.goal, 1.0))
    assert later.local.world is world.local
    believed = world.with_threats(scenario.mobile_threats[:0])
    assert believed.local.obstacles is world.local.obstacles and believed.local.threats.count == 0


def test_the_kept_queries_stay_within_their_share_of_the_memory_budget(monkeypatch) -> None:
    """Replans on new aligned lattices: the world keeps the newest queries whose lattices and
    goal distances fit in KEPT_SHARE of the budget (at least the newest one, at most
    KEPT_QUERIES), and a query dropped is built again, the same, when asked for again. A
    map-frame query holds only its goal distances: it shares the world's map lattice."""
    import uavplan.world.core as core

    world = World.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    starts = [(2.0 + 0.5 * i, 2.0) for i in range(5)]
    first = world.problem(Query(starts[0], world.scenario.goal)).lattice("aligned")
    (tables,) = world._queries.values()
    one = tables.held_bytes
    assert one > 8 * first.size + first.neighbors.nbytes
    monkeypatch.setattr(core, "memory_budget", lambda: int(2.5 * one / core.KEPT_SHARE))
    for start in starts[1:]:
        world.problem(Query(start, world.scenario.goal)).lattice("aligned")
    assert [key[1] for key in world._queries] == starts[-2:]
    again = world.problem(Query(starts[0], world.scenario.goal)).lattice("aligned")
    assert again is not first and np.array_equal(again.neighbors, first.neighbors)
    monkeypatch.setattr(core, "memory_budget", lambda: int(0.5 * one / core.KEPT_SHARE))
    newest = world.problem(Query(starts[2], world.scenario.goal)).lattice("aligned")
    assert [key[1] for key in world._queries] == [starts[2]]
    assert world.problem(Query(starts[2], world.scenario.goal)).lattice("aligned") is newest
    on_map = World.from_scenario(world.scenario)
    for start in starts:
        on_map.problem(Query(start, world.scenario.goal)).lattice("map")
    assert [t.held_bytes for t in on_map._queries.values()] == [
        8 * on_map.problem(Query(start, world.scenario.goal)).lattice("map").size
        for start in starts]


def test_queries_share_the_map_lattice_and_join_it_as_a_build_does(monkeypatch) -> None:
    """Every vehicle of a fleet (and every replan) reads one map-frame lattice of nodes and
    moves; each joins its own S and D to it exactly as a lattice built for it alone would."""
    import uavplan.world.core as core
    from test_fleet import CROSSING, _fleet_dict
    from uavplan.planners.fleet import plan_fleet
    from uavplan.world.lattice import build_lattice

    prepare_planners(["optimal"])
    world = World.from_scenario(scenario_from_dict(_fleet_dict(CROSSING)))
    plan_fleet(world, get_planner("optimal"))  # the kernel twins of these plans, built first
    builds = []
    monkeypatch.setattr(core, "build_lattice",
                        lambda *args: builds.append(args[1]) or build_lattice(*args))
    world = World.from_scenario(world.scenario)
    assert plan_fleet(world, get_planner("optimal")).ok
    assert builds == ["map"]
    _joined_as_built(world)
    stacked = _fleet_dict([{"name": "low", "start": [2.0, 10.0, 2.0], "goal": [18.0, 10.0, 2.4]},
                           {"name": "high", "start": [18.0, 9.7, 5.3], "goal": [2.0, 10.0, 2.0]}],
                          altitude={"min": 2.0, "max": 6.0, "resolution": 1.0})
    _joined_as_built(World.from_scenario(scenario_from_dict(stacked)))


def _joined_as_built(world: World) -> None:
    """Each vehicle's lattice read from the world's is the one a build for it alone gives."""
    from uavplan.world.lattice import build_lattice

    for i, _ in enumerate(world.scenario.fleet.uavs):
        shared = world.vehicle_problem(i).lattice()
        alone = build_lattice(world.scenario.vehicle(i), "map", world.validity)
        assert (shared.start_node, shared.goal_node) == (alone.start_node, alone.goal_node)
        assert shared.start_node >= 0 and shared.goal_node >= 0
        assert np.array_equal(shared.neighbors, alone.neighbors)
        np.testing.assert_array_equal(shared.start, alone.start)


@pytest.mark.parametrize(("start", "goal", "start_time", "message"), [
    ((float("nan"), 2.0), None, 0.0, "query: start[0]: Input should be a finite number"),
    ((2.0, 2.0, 1.0), None, 0.0, "query: start: must be [x, y]; a z needs the scenario's "
                                 "altitude block"),
    ("goal", None, 0.0, "query: goal: is the start: there is no path to plan"),
    (None, None, -5.0, "query: start_time: Input should be greater than or equal to 0"),
    (None, None, float("inf"), "query: start_time: Input should be a finite number"),
    ((-5.0, -5.0), None, 0.0, "query: start: point lies outside the map (got [-5.0, -5.0])"),
    (None, (20.0, 20.000001001), 0.0, "query: goal: point lies outside the map"),
])
def test_a_query_is_held_to_the_rules_of_a_scenarios_own(start, goal, start_time,
                                                         message) -> None:
    """A query that a scenario file could not state is refused in one line naming the query's
    field, before any planner sees it (every planner alike); one it could state plans."""
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    world = World.from_scenario(scenario)
    start = scenario.goal if start == "goal" else start or scenario.start
    with pytest.raises(ScenarioError, match="^" + re.escape(f"paper-set1-mixed: {message}")):
        world.problem(Query(start, goal or scenario.goal, start_time))
    fine = world.problem(Query((3, 2), scenario.goal, 2))
    assert fine.query == Query((3.0, 2.0), scenario.goal, 2.0)
    assert get_planner("astar").plan(fine).ok


def test_a_query_in_3d_is_placed_in_the_band_as_a_scenarios_start_is() -> None:
    """[x, y] flies at the bottom of the band; a z a rounding out of it is taken (a point
    flown along a move at the band's edge), one farther out is refused."""
    scenario = load_scenario(bundled_scenario("paper-set1-mixed-3d"))
    world = World.from_scenario(scenario)
    band = scenario.altitude
    assert world.problem(Query((2.0, 2.0), scenario.goal)).query.start == (2.0, 2.0, band.min)
    edge = world.problem(Query((2.0, 2.0, band.max * (1 + 1e-15)), scenario.goal))
    assert edge.scenario.start[2] > band.max
    with pytest.raises(ScenarioError, match="query: start: z lies outside the altitude band"):
        world.problem(Query((2.0, 2.0, band.max + 1e-6), scenario.goal))


def test_threads_with_their_own_queries_share_one_world(monkeypatch) -> None:
    """Threads asking one world for lattices of their own start points add and evict kept
    queries one at a time: with the sum over the kept queries made slow (20 ms a query, a
    window another thread's insertion fell into), each gets its lattice, the same as alone."""
    import threading
    import time

    from uavplan.world import core

    held = core._QueryTables.held_bytes.fget
    monkeypatch.setattr(core._QueryTables, "held_bytes",
                        property(lambda tables: (time.sleep(0.02), held(tables))[1]))
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    world = World.from_scenario(scenario)
    world.problem().lattice()
    queries = [Query((1.0 + i, 2.0), tuple(scenario.goal), 0.0) for i in range(4)]
    alone = [World.from_scenario(scenario).problem(q).lattice().xy for q in queries]
    got: dict[int, Any] = {}

    def plan_lattice(i: int) -> None:
        try:
            got[i] = world.problem(queries[i]).lattice().xy
        except Exception as error:
            got[i] = error

    threads = [threading.Thread(target=plan_lattice, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert all(np.array_equal(got[i], alone[i]) for i in range(4)), got


def test_a_thread_waits_for_kernels_another_is_loading_before_its_clock() -> None:
    """Two threads making a planner's first plans at once: the one that finds the kernels
    being loaded waits for them and reports the wait as its loading time, so that it is never
    charged to its time limit (one that returned at once would start its clock and wait
    inside it)."""
    import threading
    import time

    from uavplan.planners.prepare import prepare_kernels

    loading = threading.Event()

    class SlowToLoad(type(get_planner("astar"))):
        def _prepare_kernels(self, twin: Problem) -> None:
            loading.set()
            time.sleep(1.0)

    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    waits: list[float] = []
    threads = [threading.Thread(target=lambda: waits.append(prepare_kernels(SlowToLoad(),
                                                                            problem)))
               for _ in range(2)]
    threads[0].start()
    assert loading.wait(timeout=30)
    threads[1].start()
    for thread in threads:
        thread.join()
    assert len(waits) == 2 and min(waits) >= 0.5, waits
    assert prepare_kernels(SlowToLoad(), problem) == 0.0
