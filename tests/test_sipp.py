"""``sipp`` (docs/model.md, "Safe intervals"): the earliest arrival past a core that closes a
corridor until a known time, computed by hand; never later than ``optimal`` minimising the
arrival time over its own waits; the exact closed form of a node's unsafe windows against
dense sampling; a fleet planned with it keeps its separation."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from test_fleet import CROSSING, _fleet_dict
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.checks import GRACE_S
from uavplan.planners.exact.intervals import safe_intervals, threat_boxes, unsafe_windows
from uavplan.planners.fleet import plan_fleet
from uavplan.world.core import Problem, World
from uavplan.world.threats import ThreatTable, segment_min_distance

#: A corridor 0.8 m wide along y = 3 between two no-fly zones (x 4–8), the lattice's nodes at
#: every 0.5 m from (0, 0) so that y = 3 is its one row inside; a core of 1.2 m at (6, 3)
#: closes it until t = 20 s, then leaves the airspace.
CORRIDOR: dict[str, Any] = {
    "schema_version": 1, "name": "closed-corridor",
    "map": {"xmin": -0.25, "xmax": 12.25, "ymin": -0.25, "ymax": 6.25},
    "start": [1.0, 3.0], "goal": [11.0, 3.0],
    "uav": {"speed": 1.0, "radius": 0.0, "can_hover": True},
    "grid": {"resolution": 0.5, "frame": "map"},
    "no_fly_zones": [{"polygon": [[4.0, -0.25], [8.0, -0.25], [8.0, 2.6], [4.0, 2.6]]},
                     {"polygon": [[4.0, 3.4], [8.0, 3.4], [8.0, 6.25], [4.0, 6.25]]}],
    "mobile_threats": [{"center": [6.0, 3.0], "velocity": [0.0, 0.0], "radius": 1.2,
                        "core_radius": 1.2, "active": [0.0, 20.0]}]}


def _problem(**changes: Any) -> Problem:
    return Problem.from_scenario(scenario_from_dict(copy.deepcopy(CORRIDOR) | changes))


def test_the_earliest_arrival_past_a_closed_corridor_is_the_hand_computed_one() -> None:
    """Every path must reach the core's rim, x = 6 − 1.2 = 4.8 on y = 3, no sooner than
    t = 20 s and fly 6.2 m more to the goal: 26.2 s at the earliest. ``sipp`` flies up to
    the rim, hovers, and arrives then; ``optimal`` minimising the same arrival time (length
    + hover seconds, at v = 1) waits in steps of a lattice move and arrives no sooner."""
    result = get_planner("sipp").plan(_problem())
    assert result.ok and result.metrics.feasible
    assert result.path.times[-1] == pytest.approx(26.2, abs=1e-6)
    waits = np.flatnonzero(np.all(np.diff(result.path.waypoints, axis=0) == 0, axis=1))
    assert len(waits) == 1 and result.path.waypoints[waits[0], 0] < 4.8
    timed = get_planner("optimal").plan(_problem(objective={"terms": [
        {"term": "length", "weight": 1.0}, {"term": "hover", "weight": 1.0}]}))
    assert timed.ok and timed.path.times[-1] >= 26.2 - 1e-6
    assert result.stats.extras["expanded"] < timed.stats.extras["expanded"]


@pytest.mark.parametrize("name", ["paper-set1-mixed", "paper-set2-mobile", "paper-set3-mobile",
                                  "paper-set1-mixed-3d"])
def test_no_later_than_optimal_minimising_the_arrival(name: str) -> None:
    from uavplan import bundled_scenario, load_scenario

    scenario = load_scenario(bundled_scenario(name))
    hovering = scenario.model_copy(update={
        "uav": scenario.uav.model_copy(update={"can_hover": True}), "time_model": "distance"})
    result = get_planner("sipp").plan(Problem.from_scenario(hovering))
    timed = get_planner("optimal").plan(Problem.from_scenario(scenario_from_dict(
        hovering.model_dump(mode="json", exclude_none=True) | {"objective": {"terms": [
            {"term": "length", "weight": 1.0 / hovering.uav.speed},
            {"term": "hover", "weight": 1.0}]}})))
    assert result.ok and result.metrics.feasible and timed.ok
    assert result.path.times[-1] <= timed.path.times[-1] + 1e-9


def test_without_hovering_a_missed_path_is_not_found_not_unreachable() -> None:
    """A UAV that cannot hover must fly loops before the corridor until t = 20 s: ``optimal``
    finds such a path, ``sipp``, which keeps one arrival per interval, cannot, and says why
    instead of calling the goal unreachable."""
    flying = {"uav": {"speed": 1.0, "radius": 0.0}}
    assert get_planner("optimal").plan(_problem(**flying)).ok
    result = get_planner("sipp").plan(_problem(**flying))
    assert result.status.value == "not_found" and "cannot hover" in result.message
    assert result.stats.extras["exact_arrival"] is False


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-4, 4), min_size=4, max_size=4), st.floats(0.2, 2.0),
       st.floats(-3, 3), st.floats(-3, 3), st.booleans())
def test_unsafe_windows_are_the_sampled_ones(xy: list[float], core: float, qx: float,
                                             qy: float, active: bool) -> None:
    """A threat through three knots (held still outside them) and one at constant velocity,
    optionally in the airspace for a window only, and a node at (qx, qy): at every sampled
    time inside the safe intervals the node is farther than the core from both threats, and
    at every sampled time outside them it is not (up to the margin)."""
    window = {"active": [1.0, 4.0]} if active else {}
    threats = [{"trajectory": [[0.0, xy[0], xy[1]], [2.0, xy[2], xy[3]], [5.0, 0.0, 0.0]],
                "radius": core, "core_radius": core, **window},
               {"center": [xy[2], xy[1]], "velocity": [0.4, -0.3], "radius": core,
                "core_radius": core}]
    table = ThreatTable.from_threats(list(scenario_from_dict(copy.deepcopy(CORRIDOR) | {
        "mobile_threats": threats}).mobile_threats))
    out = np.empty((16, 2))
    count = unsafe_windows(qx, qy, 0.0, -1.0, 7.0, 0.0, *table.arrays(),
                           threat_boxes(*table.arrays()), out)
    free = safe_intervals(out, count, -1.0, 7.0)
    for t in np.linspace(-1.0, 7.0, 801):
        distance = min(segment_min_distance(qx, qy, 0.0, t, qx, qy, 0.0, t, k, *table.arrays())
                       for k in range(2))
        inside = bool(((free[:, 0] <= t) & (t <= free[:, 1])).any())
        if inside:
            assert distance > core - 1e-9
        elif distance > core + 1e-6:
            pytest.fail(f"t = {t}: {distance} from the threats, outside every safe interval")


def test_a_fleet_planned_with_sipp_keeps_its_separation() -> None:
    data = _fleet_dict(CROSSING)
    data["uav"] = data["uav"] | {"can_hover": True}
    result = plan_fleet(World.from_scenario(scenario_from_dict(data)), get_planner("sipp"))
    assert result.ok, result.message
    assert not result.metrics.conflicts and result.metrics.closest.clearance >= 1.0
    assert math.isfinite(result.metrics.makespan)


def test_a_time_limit_stops_a_search_among_many_long_trajectories() -> None:
    """60 random walkers of 200 knots and a core parked on the goal from t = 1 s (no path
    exists): every expansion computes intervals from 12,000 pieces, and the search still stops
    within the contract's allowance past its limit (it took 30 s when its chunks were a fixed
    20,000 expansions)."""
    rng = np.random.default_rng(0)
    threats = []
    for _ in range(60):
        steps = np.cumsum(rng.normal(0.0, 0.7, (200, 2)), axis=0) + rng.uniform(0, 48, 2)
        threats.append({"trajectory": [[float(t), *map(float, p)] for t, p in enumerate(steps)],
                        "radius": 0.3, "core_radius": 0.3, "weight": 0.0})
    threats.append({"center": [47.5, 47.5], "velocity": [0.0, 0.0], "radius": 0.6,
                    "core_radius": 0.6, "weight": 0.0, "active": [1.0, 1e9]})
    problem = Problem.from_scenario(scenario_from_dict({
        "schema_version": 1, "name": "walkers", "start": [0.5, 0.5], "goal": [47.5, 47.5],
        "map": {"xmin": 0.0, "xmax": 48.0, "ymin": 0.0, "ymax": 48.0},
        "uav": {"speed": 1.0, "radius": 0.0, "can_hover": True},
        "grid": {"resolution": 1.0, "frame": "map"}, "mobile_threats": threats}))
    result = get_planner("sipp").plan(problem, time_limit=0.5)
    assert result.status.value == "timeout" and result.stats.termination == "time_limit"
    assert result.stats.plan_time_s < 0.5 + GRACE_S  # the contract's allowance
