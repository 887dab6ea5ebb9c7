"""Closed-loop flight: fly the plan, sense, replan (issue: dynamic)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavplan.experiments.simulate import simulate
from uavplan.model.scenario import ScenarioError, scenario_from_dict
from uavplan.planners import get_planner
from uavplan.world.core import Problem, World

WORLD = {"name": "turning-threat", "map": {"xmin": 0.0, "xmax": 20.0, "ymin": 0.0, "ymax": 20.0},
         "start": [2.0, 10.0], "goal": [18.0, 10.0], "grid": {"resolution": 0.5}}
# Believed: the threat drifts north, away from the route. Truly: it turns south at t = 2 s and
# crosses the route at x = 10 at t = 8 s, when a UAV flying straight at 1 m/s is there.
BELIEVED = {"center": [10.0, 16.0], "velocity": [0.0, 0.5], "radius": 2.0, "core_radius": 1.0}
TRUE = {"trajectory": [[0.0, 10.0, 16.0], [2.0, 10.0, 17.0], [8.0, 10.0, 10.0],
                       [14.0, 10.0, 3.0]], "radius": 2.0, "core_radius": 1.0}


def _pair():
    belief = scenario_from_dict(WORLD | {"mobile_threats": [BELIEVED]})
    truth = scenario_from_dict(WORLD | {"mobile_threats": [TRUE]})
    return belief, truth


def test_with_a_correct_belief_the_flight_is_the_one_shot_plan() -> None:
    belief, _ = _pair()
    planner = get_planner("aco-apf", iterations=150)
    one_shot = planner.plan(Problem.from_scenario(belief), seed=3)
    flight = simulate(World.from_scenario(belief), World.from_scenario(belief), planner, seed=3,
                      sensing_range=6.0, replan_every=1.0)
    assert flight.status == "arrived" and flight.replans == 0
    assert flight.metrics.total_cost == pytest.approx(one_shot.metrics.total_cost, rel=1e-9)
    np.testing.assert_allclose(flight.waypoints[[0, -1]], one_shot.path.waypoints[[0, -1]])


def test_a_turning_threat_hits_the_one_shot_plan_but_not_the_replanning_flight() -> None:
    belief, truth = _pair()
    planner = get_planner("aco-apf", iterations=150)
    blind = simulate(World.from_scenario(belief), World.from_scenario(truth), planner, seed=1,
                     sensing_range=0.0, replan_every=math.inf)
    assert blind.status == "collided" and not blind.metrics.feasible
    flight = simulate(World.from_scenario(belief), World.from_scenario(truth), planner, seed=1,
                      sensing_range=6.0, replan_every=1.0)
    assert flight.status == "arrived", flight.message
    assert flight.replans >= 1 and flight.metrics.feasible
    assert flight.metrics.min_mobile_clearance > 0
    np.testing.assert_allclose(flight.waypoints[-1], truth.goal)
    assert (np.diff(flight.times) > 0).all()


def test_a_look_at_the_last_point_is_an_arrival_not_a_replan() -> None:
    """The periodic look falls on the plan's last point (16 s of straight flight, a look
    after 15.95 s) and finds the threat off its predicted track: the UAV is at the goal, so
    the flight has arrived; a replan from there would ask for a path from the goal to
    itself."""
    believed = {"center": [10.0, 18.0], "velocity": [0.0, 0.0], "radius": 1.0}
    drifting = believed | {"velocity": [0.05, 0.0]}
    world = WORLD | {"grid": {"resolution": 0.5, "frame": "aligned"}}
    belief = scenario_from_dict(world | {"mobile_threats": [believed]})
    truth = scenario_from_dict(world | {"mobile_threats": [drifting]})
    flight = simulate(World.from_scenario(belief), World.from_scenario(truth),
                      get_planner("astar"), sensing_range=100.0, replan_every=15.95,
                      deviation=1e9, step=0.1)
    assert flight.status == "arrived" and flight.replans == 0
    np.testing.assert_allclose(flight.waypoints[-1], belief.goal)


def test_a_flight_without_a_seed_records_the_one_it_drew() -> None:
    """Every plan of a flight uses one seed, drawn when none is given and recorded, so that
    the flight repeats; a planner that draws no random numbers records none."""
    belief, truth = _pair()
    planner = get_planner("aco", ants=10, iterations=20)
    flights = [simulate(World.from_scenario(belief), World.from_scenario(truth), planner,
                        sensing_range=6.0, replan_every=1.0) for _ in range(2)]
    assert all(isinstance(f.seed, int) for f in flights) and flights[0].replans > 0
    again = simulate(World.from_scenario(belief), World.from_scenario(truth), planner,
                     seed=flights[0].seed, sensing_range=6.0, replan_every=1.0)
    np.testing.assert_array_equal(again.waypoints, flights[0].waypoints)
    fixed = simulate(World.from_scenario(belief), World.from_scenario(truth),
                     get_planner("astar"), sensing_range=6.0, replan_every=1.0)
    assert fixed.seed is None


def test_planning_from_a_later_start_time_equals_moving_the_threats(tmp_path) -> None:
    t0 = 3.0
    later = scenario_from_dict(WORLD | {"start_time": t0, "mobile_threats": [BELIEVED]})
    moved = {**BELIEVED, "center": [10.0, 16.0 + 0.5 * t0]}
    now = scenario_from_dict(WORLD | {"mobile_threats": [moved]})
    for name, params in (("aco-apf", {"iterations": 40}), ("optimal", {}), ("aco", {}),
                         ("pso", {"iterations": 10, "pop_size": 10})):
        a = get_planner(name, **params).plan(Problem.from_scenario(later), seed=2)
        b = get_planner(name, **params).plan(Problem.from_scenario(now), seed=2)
        assert a.metrics.total_cost == pytest.approx(b.metrics.total_cost, rel=1e-9), name
        np.testing.assert_allclose(a.path.times - t0, b.path.times, atol=1e-9)


def test_simulate_command(tmp_path, capsys) -> None:
    import json

    import yaml

    from uavplan.cli.main import main

    (tmp_path / "belief.yaml").write_text(yaml.safe_dump(WORLD | {"mobile_threats": [BELIEVED]}))
    (tmp_path / "truth.yaml").write_text(yaml.safe_dump(WORLD | {"mobile_threats": [TRUE]}))
    with pytest.raises(SystemExit) as info:
        main(["simulate", str(tmp_path / "belief.yaml"), "--truth", str(tmp_path / "truth.yaml"),
              "--planner", "aco-apf", "--seed", "1", "--sensing-range", "6",
              "--replan-every", "1", "--set", "iterations=100", "--json",
              "--out", str(tmp_path / "out")])
    printed = capsys.readouterr().out
    document = json.loads(printed)
    assert info.value.code == 0 and document["status"] == "arrived"
    assert {"status", "path", "metrics", "replans", "replan_times", "plan_time_s",
            "seed"} <= set(document)
    assert len(document["plan_time_s"]) == document["replans"] + 1
    # the flight time of every replan: after the start, before the arrival, in order
    replans = document["replan_times"]
    assert len(replans) == document["replans"] >= 1
    assert replans[0] > 0 and replans == sorted(replans) and replans[-1] < document["path"][
        "times"][-1]
    assert set(replans) <= set(document["path"]["times"])  # each where the UAV then was
    (tmp_path / "flight.json").write_text(printed)
    for command in (["export", str(tmp_path / "flight.json"), "--format", "csv", "-o",
                     str(tmp_path / "flown.csv")],
                    ["view", str(tmp_path / "flight.json"), "-o", str(tmp_path / "v.html")]):
        with pytest.raises(SystemExit) as info:
            main(command)
        assert info.value.code == 0, capsys.readouterr().err
    rows = (tmp_path / "flown.csv").read_text().splitlines()
    assert len(rows) == len(document["path"]["waypoints"]) + 1
    assert {p.name for p in (tmp_path / "out").iterdir()} == {"flown.csv", "result.json",
                                                              "plot.png", "flight.gif"}
    (tmp_path / "other.yaml").write_text(yaml.safe_dump(WORLD | {"mobile_threats": []}))
    with pytest.raises(SystemExit) as info:
        main(["simulate", str(tmp_path / "belief.yaml"), "--truth", str(tmp_path / "other.yaml"),
              "--planner", "aco-apf"])
    assert info.value.code == 2 and "same mobile threats" in capsys.readouterr().err


def test_warm_start_carries_the_pheromone_over() -> None:
    from uavplan.planners.colony import transfer_pheromone
    from uavplan.world.lattice import build_lattice

    belief, truth = _pair()
    planner = get_planner("aco-apf", iterations=60)
    first = planner.plan(Problem.from_scenario(belief), seed=5)
    same = transfer_pheromone(first.warm_state, build_lattice(belief), 1.0)
    np.testing.assert_array_equal(same, first.warm_state.tau)  # same lattice: identity
    # from a point ahead the aligned lattice turns; an edge keeps the pheromone of the old edge
    # nearest in position and world heading
    later = belief.model_copy(update={"start": (6.0, 11.0), "start_time": 4.0})
    lattice = build_lattice(later)
    moved = transfer_pheromone(first.warm_state, lattice, 1.0)
    assert moved.shape == (lattice.size, 8) and moved.max() > 1.0 - 1e-12
    warm = planner.plan(Problem.from_scenario(later), seed=5, warm_start=first.warm_state)
    assert warm.stats.extras["warm_start"] and warm.ok
    flight = simulate(World.from_scenario(belief), World.from_scenario(truth), planner, seed=1,
                      sensing_range=6.0, replan_every=1.0,
                      warm_start=True)
    assert flight.status == "arrived" and flight.metrics.feasible


def test_a_warm_start_the_planner_cannot_take_is_refused_before_the_flight() -> None:
    belief, truth = _pair()
    with pytest.raises(ScenarioError, match="planner astar: warm_start: not supported"):
        simulate(World.from_scenario(belief), World.from_scenario(truth), get_planner("astar"),
                 warm_start=True)


#: A no-fly zone across the straight route, which only TRUTH states.
ZONE = [{"polygon": [[9.0, 8.0], [11.0, 8.0], [11.0, 13.0], [9.0, 13.0]]}]


@pytest.mark.parametrize(("field", "value"), [
    ("goal", [18.0, 12.0]), ("start", [2.0, 9.0]), ("uav", {"speed": 2.0}),
    ("map", {"xmin": 0.0, "xmax": 30.0, "ymin": 0.0, "ymax": 20.0}),
    ("no_fly_zones", ZONE), ("static_threats", [{"center": [10.0, 4.0], "radius": 1.0}]),
    ("grid", {"resolution": 0.25}),
    ("geo_origin", {"lat": 47.0, "lon": 8.0, "alt": 0.0}),
])
def test_a_truth_of_another_world_is_refused(field, value) -> None:
    from uavplan.model.scenario import ScenarioError

    belief = scenario_from_dict(WORLD | {"mobile_threats": [BELIEVED]})
    truth = scenario_from_dict(WORLD | {"mobile_threats": [TRUE], field: value})
    with pytest.raises(ScenarioError, match=f"{field}: TRUTH needs BELIEF's {field}"):
        simulate(World.from_scenario(belief), World.from_scenario(truth), get_planner("astar"))


def test_a_flight_the_evaluator_finds_infeasible_never_arrives(monkeypatch) -> None:
    """Were a TRUTH with a no-fly zone BELIEF lacks let through (as it was), the flight
    through the zone would end at the goal: it is then ``infeasible`` with the evaluator's
    reason, never ``arrived``."""
    import uavplan.experiments.simulate as simulation

    belief = scenario_from_dict(WORLD | {"mobile_threats": [BELIEVED]})
    truth = scenario_from_dict(WORLD | {"mobile_threats": [BELIEVED], "no_fly_zones": ZONE})
    monkeypatch.setattr(simulation, "check_pair", lambda belief, truth: None)
    flight = simulate(World.from_scenario(belief), World.from_scenario(truth),
                      get_planner("astar"))
    assert not flight.metrics.feasible and flight.status == "infeasible"
    assert flight.message.startswith("the flown path is infeasible: ")


def test_one_truth_file_reached_by_two_names_is_belief_s_world() -> None:
    """The terrain scenario as BELIEF and, through another path to the same files, as TRUTH:
    the same world (its terrain file was compared as the path written, and refused)."""
    from uavplan import bundled_scenario
    from uavplan.experiments.simulate import check_pair
    from uavplan.model.scenario import load_scenario

    file = bundled_scenario("terrain-valley-3d")
    detour = file.parent / ".." / file.parent.name / file.name
    check_pair(load_scenario(file), load_scenario(detour))


def test_a_truth_with_other_zones_is_refused_without_quoting_them() -> None:
    """A list of zones or threats is named, not dumped as object reprs."""
    from uavplan.experiments.simulate import check_pair

    belief = scenario_from_dict(WORLD | {"mobile_threats": [BELIEVED]})
    truth = scenario_from_dict(WORLD | {"mobile_threats": [TRUE], "no_fly_zones": ZONE})
    for first, second in ((belief, truth), (truth, belief)):  # zones only in one, either way
        with pytest.raises(ScenarioError) as refused:
            check_pair(first, second)
        assert str(refused.value) == ("turning-threat: no_fly_zones: TRUTH needs BELIEF's "
                                      "no_fly_zones")
