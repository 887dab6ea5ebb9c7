"""A fleet's closed loop (docs/model.md, "Fleets"): with a right belief it flies the fleet
plan; against a threat that turns, every vehicle replans around the others' plans and the
flown fleet keeps its separation, where vehicles flown each on its own lose it; the command
writes a fleet result that evaluate, export and view read."""

from __future__ import annotations

import json
import math
from pathlib import Path as FilePath
from typing import Any

import numpy as np
import pytest
import yaml

from test_cli import run
from uavplan.errors import ScenarioError
from uavplan.evaluation.fleet import evaluate_fleet
from uavplan.experiments.fleet_flight import simulate_fleet
from uavplan.experiments.simulate import simulate
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.fleet import plan_fleet
from uavplan.result import Path
from uavplan.world.core import World

WORLD: dict[str, Any] = {
    "name": "fleet-turning-threat", "map": {"xmin": 0.0, "xmax": 20.0, "ymin": 0.0, "ymax": 20.0},
    "grid": {"resolution": 0.5, "frame": "map"},
    "fleet": {"separation": 1.0, "uavs": [
        {"name": "east", "start": [2.0, 10.0], "goal": [18.0, 10.0]},
        {"name": "west", "start": [18.0, 10.0], "goal": [2.0, 10.0], "start_time": 1.0}]}}
# Believed: the threat drifts north, away from the line y = 10 both vehicles fly along (in
# opposite directions, west a second later). Truly: it turns south at t = 2 s and crosses that
# line at x = 10 at t = 8 s, when both would be near.
BELIEVED = {"center": [10.0, 16.0], "velocity": [0.0, 0.5], "radius": 2.0, "core_radius": 1.0}
TRUE = {"trajectory": [[0.0, 10.0, 16.0], [2.0, 10.0, 17.0], [8.0, 10.0, 10.0],
                       [14.0, 10.0, 3.0]], "radius": 2.0, "core_radius": 1.0}


def _worlds() -> tuple[World, World]:
    return (World.from_scenario(scenario_from_dict(WORLD | {"mobile_threats": [BELIEVED]})),
            World.from_scenario(scenario_from_dict(WORLD | {"mobile_threats": [TRUE]})))


@pytest.mark.parametrize("planner", ["optimal", "aco-apf"])
def test_with_a_right_belief_the_fleet_flies_its_plan(planner: str) -> None:
    belief, _ = _worlds()
    chosen = get_planner(planner, **({"iterations": 60} if planner == "aco-apf" else {}))
    flight = simulate_fleet(belief, belief, chosen, seed=2, sensing_range=6.0, replan_every=1.0)
    plan = plan_fleet(belief, chosen, seed=2)
    assert flight.status == "arrived" and flight.replans == 0
    for vehicle, run_ in zip(flight.vehicles, plan.vehicles, strict=True):
        np.testing.assert_allclose(vehicle.waypoints, run_.result.path.waypoints, atol=1e-12)
        np.testing.assert_allclose(vehicle.times, run_.result.path.times, atol=1e-12)


@pytest.mark.parametrize("planner", ["optimal", "aco-apf"])
def test_vehicles_replan_around_the_threat_and_each_other(planner: str) -> None:
    belief, truth = _worlds()
    chosen = get_planner(planner, **({"iterations": 60} if planner == "aco-apf" else {}))
    blind = simulate_fleet(belief, truth, chosen, seed=1, sensing_range=0.0,
                           replan_every=math.inf)
    assert blind.status == "collided" and "entered a mobile core" in blind.message
    flight = simulate_fleet(belief, truth, chosen, seed=1, sensing_range=6.0, replan_every=1.0)
    assert flight.status == "arrived", flight.message
    assert all(v.status == "arrived" and v.replans >= 1 for v in flight.vehicles)
    paths = [v.flown for v in flight.vehicles]
    own, fleet = evaluate_fleet(truth, paths)  # the evaluator's own check, from the paths
    assert fleet.feasible and not fleet.conflicts and all(m.feasible for m in own)
    assert fleet.closest.clearance >= 1.0
    for vehicle, uav in zip(flight.vehicles, WORLD["fleet"]["uavs"], strict=True):
        np.testing.assert_allclose(vehicle.waypoints[-1], uav["goal"])
    again = simulate_fleet(belief, truth, chosen, seed=1, sensing_range=6.0, replan_every=1.0)
    for first, second in zip(flight.vehicles, again.vehicles, strict=True):
        np.testing.assert_array_equal(first.waypoints, second.waypoints)


def test_each_vehicle_flown_alone_loses_the_separation() -> None:
    """The control: each vehicle's own closed loop, blind to the other, replans around the
    threat only, and the two flown paths come closer than the separation."""
    belief, truth = _worlds()
    planner = get_planner("optimal")
    alone = [simulate(World.from_scenario(belief.scenario.vehicle(i)),
                      World.from_scenario(truth.scenario.vehicle(i)), planner,
                      sensing_range=6.0, replan_every=1.0) for i in range(2)]
    assert all(flight.status == "arrived" for flight in alone)
    _, fleet = evaluate_fleet(truth, [Path(f.waypoints, f.times) for f in alone])
    assert fleet.conflicts and fleet.closest.clearance < 1.0


def test_a_later_start_time_is_flown_from_it() -> None:
    """A single UAV leaving at t = 3 s: its flown path starts then, at the UAV's speed."""
    data = dict(WORLD) | {"start": [2.0, 10.0], "goal": [18.0, 10.0], "start_time": 3.0,
                          "mobile_threats": [BELIEVED]}
    del data["fleet"]
    world = World.from_scenario(scenario_from_dict(data))
    flight = simulate(world, world, get_planner("optimal"), sensing_range=6.0)
    assert flight.status == "arrived" and flight.times[0] == 3.0 and flight.metrics.feasible


def test_simulate_refuses_a_fleet_and_a_truth_with_another_fleet() -> None:
    belief, truth = _worlds()
    with pytest.raises(ScenarioError, match="simulate flies one UAV; fly a fleet"):
        simulate(belief, truth, get_planner("optimal"))
    other = WORLD["fleet"] | {"separation": 2.0}
    wrong = World.from_scenario(scenario_from_dict(WORLD | {"mobile_threats": [TRUE],
                                                            "fleet": other}))
    with pytest.raises(ScenarioError, match="TRUTH needs BELIEF's fleet"):
        simulate_fleet(belief, wrong, get_planner("optimal"))


def test_the_simulate_command_flies_a_fleet(capsys, tmp_path: FilePath) -> None:
    for name, threat in (("belief", BELIEVED), ("truth", TRUE)):
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(
            WORLD | {"mobile_threats": [threat],
                     "geo_origin": {"lat": 47.397, "lon": 8.545, "alt": 488.0}}))
    out = tmp_path / "sim"
    code, text, _ = run(["simulate", str(tmp_path / "belief.yaml"), "--truth",
                         str(tmp_path / "truth.yaml"), "--planner", "optimal", "--seed", "1",
                         "--replan-every", "1", "--sensing-range", "6", "--json", "--out",
                         str(out)], capsys)
    document = json.loads(text)
    assert code == 0 and document["status"] == "arrived"
    assert [v["name"] for v in document["fleet"]] == ["east", "west"]
    assert all(v["replans"] >= 1 and v["path"] == v["flown"] for v in document["fleet"])
    assert document["fleet_metrics"]["feasible"]
    assert sorted(p.name for p in out.iterdir()) == [
        "flight.gif", "flown-east.csv", "flown-west.csv", "plot.png", "result.json"]
    code, text, _ = run(["evaluate", str(tmp_path / "truth.yaml"), str(out / "result.json"),
                         "--json"], capsys)
    assert code == 0 and json.loads(text)["fleet_metrics"]["conflicts"] == []
    code, _, _ = run(["export", str(out / "result.json"), "-o", str(tmp_path / "m.plan")],
                     capsys)
    assert code == 0 and (tmp_path / "m-west.plan").exists()
    code, text, _ = run(["simulate", str(tmp_path / "belief.yaml"), "--truth",
                         str(tmp_path / "truth.yaml"), "--planner", "optimal", "--seed", "1",
                         "--replan-every", "1", "--sensing-range", "6"], capsys)
    assert code == 0 and "optimal: arrived after 2 replans" in text and "east  arrived" in text


#: A core that comes to rest on east's goal at t = 6 s and stays: east, which believes it far
#: away, senses it on the way and finds its goal taken.
PARKED = {"trajectory": [[0.0, 18.0, 4.0], [6.0, 18.0, 10.0], [500.0, 18.0, 10.0]],
          "radius": 1.0, "core_radius": 0.5}
FAR = {"center": [18.0, 4.0], "velocity": [0.0, 0.0], "radius": 1.0, "core_radius": 0.5}


def test_a_vehicle_whose_goal_is_taken_is_stuck_where_it_is(capsys, tmp_path: FilePath) -> None:
    belief = World.from_scenario(scenario_from_dict(WORLD | {"mobile_threats": [FAR]}))
    truth = World.from_scenario(scenario_from_dict(WORLD | {"mobile_threats": [PARKED]}))
    flight = simulate_fleet(belief, truth, get_planner("optimal"), sensing_range=6.0)
    east, west = flight.vehicles
    assert flight.status == "stuck" and flight.message.startswith("east: no plan from")
    assert east.status == "stuck" and east.replans >= 1 and len(east.waypoints) >= 2
    assert west.status == "arrived"
    document = flight.to_dict() | {"planner": "optimal",
                                   "scenario_file": str(tmp_path / "truth.yaml")}
    (tmp_path / "truth.yaml").write_text(yaml.safe_dump(WORLD | {"mobile_threats": [PARKED]}))
    (tmp_path / "stuck.json").write_text(json.dumps(document))
    code, text, _ = run(["evaluate", str(tmp_path / "truth.yaml"), str(tmp_path / "stuck.json"),
                         "--json"], capsys)
    scored = json.loads(text)
    assert code == 1 and not scored["fleet"][0]["metrics"]["feasible"]
    assert scored["fleet"][1]["metrics"]["feasible"]


def test_no_fleet_plan_means_no_flight_and_a_result_that_says_so(capsys,
                                                                 tmp_path: FilePath) -> None:
    """A still core on west's goal: the fleet plan fails, nobody leaves, and the result file
    has no path to draw (one line), which evaluate still reads."""
    blocker = {"center": [2.0, 10.0], "velocity": [0.0, 0.0], "radius": 1.0,
               "core_radius": 0.5}
    data = WORLD | {"mobile_threats": [blocker]}
    world = World.from_scenario(scenario_from_dict(data))
    flight = simulate_fleet(world, world, get_planner("optimal"))
    assert flight.status == "stuck" and all(v.status == "stuck" for v in flight.vehicles)
    assert all(v.to_dict()["path"] is None for v in flight.vehicles)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "r.json").write_text(json.dumps(
        flight.to_dict() | {"planner": "optimal", "scenario_file": str(tmp_path / "s.yaml")}))
    code, _, err = run(["view", str(tmp_path / "r.json"), "-o", str(tmp_path / "v.html")],
                       capsys)
    assert code == 2 and "has no vehicle with a path to draw" in err and len(
        err.strip().splitlines()) == 1
    code, _, _ = run(["evaluate", str(tmp_path / "s.yaml"), str(tmp_path / "r.json")], capsys)
    assert code == 1


def test_a_vehicle_out_of_time_says_so() -> None:
    belief, truth = _worlds()
    flight = simulate_fleet(belief, truth, get_planner("optimal"), max_time=5.0)
    assert flight.status == "timeout"
    assert flight.message == "east: not at the goal after 5 s"


def test_a_vehicle_whose_flown_path_the_evaluator_rejects_never_arrives(monkeypatch) -> None:
    """Were a TRUTH with a no-fly zone BELIEF lacks let through, the vehicles flying through
    it would arrive: each is ``infeasible`` with the evaluator's reason, and so is the fleet."""
    import uavplan.experiments.simulate as simulation

    zone = [{"polygon": [[9.0, 5.0], [11.0, 5.0], [11.0, 15.0], [9.0, 15.0]]}]
    belief, _ = _worlds()
    truth = World.from_scenario(scenario_from_dict(WORLD | {"mobile_threats": [BELIEVED],
                                                            "no_fly_zones": zone}))
    monkeypatch.setattr(simulation, "check_pair", lambda belief, truth: None)
    flight = simulate_fleet(belief, truth, get_planner("optimal"), seed=1)
    assert flight.status == "infeasible" and flight.message.startswith(
        "east: the flown path is infeasible: ")
    assert all(v.status == "infeasible" and not v.metrics.feasible for v in flight.vehicles)
