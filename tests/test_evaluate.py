"""The one evaluator (eqs. 6–10) against arithmetic done by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from conftest import make_scenario
from uavplan import evaluate
from uavplan.evaluation.evaluate import PathError, path_times
from uavplan.world.core import Problem

TWO_THREATS = [
    # A: still at (2, 1), R = 2, T = 2, no core -> d_min = 0.1 R = 0.2.
    {"center": [2.0, 1.0], "velocity": [0.0, 0.0], "radius": 2.0, "weight": 2.0},
    # B: starts at (6, 3), moves down at 0.5 m/s, R = 2.5, T = 1.
    {"center": [6.0, 3.0], "velocity": [0.0, -0.5], "radius": 2.5, "weight": 1.0},
]


def test_eq9_and_eq10_by_hand_on_two_segments_and_two_threats() -> None:
    scenario = make_scenario(static_threats=[], mobile_threats=TWO_THREATS,
                             costs={"fuel_weight": 1.5}, start=[0.0, 0.0], goal=[4.0, 3.0])
    # Path W0 = (0, 0) -> W1 = (4, 0) -> W2 = (4, 3) at 1 m/s: t = 0, 4, 7; L0 = 4, L1 = 3.
    metrics = evaluate(Problem.from_scenario(scenario), [[0, 0], [4, 0], [4, 3]])
    # Subpath 0, samples x = 0.4, 1.2, 2.0, 2.8, 3.6 (y = 0), times t = x.
    #   A: d² = 1.6² + 1 = 3.56, 0.8² + 1 = 1.64, 1, 1.64, 3.56, all ≤ R² = 4.
    #   B at (6, 3 − 0.5 t): d² = 5.6² + 2.8² = 39.2, 23.04 + 5.76 = 28.8, 16 + 4 = 20,
    #      10.24 + 2.56 = 12.8, 5.76 + 1.44 = 7.2, all > R² = 6.25: no cost.
    i_t0 = 4 * 2 * (1 / 3.56 + 1 / 1.64 + 1 / 1 + 1 / 1.64 + 1 / 3.56) / 5
    # Subpath 1, samples y = 0.3, 0.9, 1.5, 2.1, 2.7 (x = 4) at t = 4.3, 4.9, 5.5, 6.1, 6.7.
    #   A: d² = 4 + 0.49, 4 + 0.01, 4 + 0.25, 4 + 1.21, 4 + 2.89, all > 4: no cost.
    #   B at y = 0.85, 0.55, 0.25, −0.05, −0.35: d² = 4 + 0.3025, 4 + 0.1225, 4 + 1.5625,
    #      4 + 4.6225 = 8.6225 > 6.25, 4 + 9.3025 > 6.25: three samples count.
    i_t1 = 3 * 1 * (1 / 4.3025 + 1 / 4.1225 + 1 / 5.5625) / 5
    assert metrics.threat_cost == pytest.approx(i_t0 + i_t1, rel=1e-12)
    assert metrics.fuel_cost == pytest.approx(1.5 * 7)  # eq. 10: w_F · ΣL_i
    assert metrics.total_cost == pytest.approx(i_t0 + i_t1 + 10.5)  # eq. 8
    assert metrics.length == 7 and metrics.duration == 7
    assert metrics.total_turn_deg == pytest.approx(90) and metrics.max_turn_deg == pytest.approx(90)
    assert metrics.feasible and metrics.violation is None


def test_the_cost_floor_d_min_applies_near_a_threat_centre() -> None:
    threat = {"center": [2.0, 0.0], "velocity": [0.0, 0.0], "radius": 4.0, "core_radius": 0.0}
    scenario = make_scenario(static_threats=[], mobile_threats=[threat], start=[0.0, 0.0],
                             goal=[4.0, 0.0])
    # Samples at x = 0.4 .. 3.6: d = 1.6, 0.8, 0 (floored at 0.1·4 = 0.4), 0.8, 1.6.
    expected = 4 * (2 / 1.6**2 + 2 / 0.8**2 + 1 / 0.4**2) / 5
    metrics = evaluate(Problem.from_scenario(scenario), [[0, 0], [4, 0]])
    assert metrics.threat_cost == pytest.approx(expected)


def test_a_sample_exactly_on_a_threat_radius_counts() -> None:
    """Eq. 9 counts a sample within R_k, its edge included: the middle sample of (0, 0) →
    (6, 0) is 5 from a threat at (3, 5) of R 5 (d² = 25 = R²); the others are farther."""
    threat = {"center": [3.0, 5.0], "velocity": [0.0, 0.0], "radius": 5.0}
    scenario = make_scenario(static_threats=[], mobile_threats=[threat], start=[0.0, 0.0],
                             goal=[6.0, 0.0])
    metrics = evaluate(Problem.from_scenario(scenario), [[0, 0], [6, 0]])
    assert metrics.threat_cost == pytest.approx(6 * (1 / 25) / 5, rel=1e-15)


def test_given_times_are_used() -> None:
    # Under time_model step a diagonal lattice move takes h / v: flown at √2 v, it passes B's
    # disc at other times than the same polyline flown at v.
    scenario = make_scenario(static_threats=[], mobile_threats=TWO_THREATS, start=[3.0, 0.0],
                             goal=[7.0, 4.0], time_model="step")
    diagonal = evaluate(Problem.from_scenario(scenario), [[3, 0], [7, 4]], times=[0.0, 4.0])
    straight = evaluate(Problem.from_scenario(scenario), [[3, 0], [7, 4]])
    assert diagonal.duration == 4 and straight.duration == pytest.approx(4 * math.sqrt(2))
    assert diagonal.threat_cost != straight.threat_cost


def test_violations_are_named() -> None:
    scenario = make_scenario()
    assert "static threat" in evaluate(Problem.from_scenario(scenario), [[1, 1], [9, 8]]).violation
    assert "begin" in evaluate(Problem.from_scenario(scenario), [[0, 0], [9, 8]]).violation
    assert "end" in evaluate(Problem.from_scenario(scenario), [[1, 1], [9, 1]]).violation
    assert "outside the map" in evaluate(Problem.from_scenario(scenario), [[1, 1], [1, 12], [9,
                                                                                             8]]).violation
    core = {"center": [5.0, 0.0], "velocity": [0.0, 0.5], "radius": 3.0, "core_radius": 1.0}
    moving = make_scenario(static_threats=[], mobile_threats=[core], start=[1.0, 3.0],
                           goal=[9.0, 3.0], uav={"speed": 8 / 12})
    # The core reaches (5, 3) at t = 6: a UAV that crosses x = 5 then flies through it.
    slow = evaluate(Problem.from_scenario(moving), [[1, 3], [9, 3]], times=[0.0, 12.0])
    assert "core of mobile threat 0" in slow.violation
    moving = make_scenario(static_threats=[], mobile_threats=[core], start=[1.0, 3.0],
                           goal=[9.0, 3.0], uav={"speed": 4.0})
    # Flying it in 2 s: UAV (1 + 4t, 3), core (5, 0.5t); |rel|² = 16(t − 1)² + (3 − 0.5t)² is
    # least at 32(t − 1) = 3 − 0.5t, t = 35/32.5, where |rel| = 2.4807: 1.4807 beyond the rim.
    fast = evaluate(Problem.from_scenario(moving), [[1, 3], [9, 3]], times=[0.0, 2.0])
    t = 35 / 32.5
    expected = math.hypot(4 * t - 4, 3 - 0.5 * t) - 1.0
    assert fast.feasible and fast.min_mobile_clearance == pytest.approx(expected, rel=1e-12)


def test_a_subpath_with_two_violations_names_the_first_by_kind_not_by_wording() -> None:
    """Waypoint 1 lies outside the map and subpath 0, which reaches it, crosses a static
    threat: the map edge is named (docs/model.md, the order of the violations), where the
    alphabetical order of the messages named the threat."""
    scenario = make_scenario(static_threats=[{"center": [3.0, 6.0], "radius": 1.0}],
                             mobile_threats=[])
    metrics = evaluate(Problem.from_scenario(scenario), [[1, 1], [5, 11], [9, 8]])
    assert not metrics.feasible and metrics.violation == "waypoint 1 lies outside the map"
    inside = evaluate(Problem.from_scenario(scenario), [[1, 1], [5, 9], [9, 8]])
    assert inside.violation.startswith("subpath 0 enters a static threat")


def test_a_3d_occupancy_plan_under_the_step_model_is_timed_by_its_cells(tmp_path) -> None:
    """An occupancy grid's lattice is laid on its cells: under ``time_model: step`` a climb
    over a 1 m cell takes h / v with h the cell size, not ``grid.resolution`` (0.5 m here),
    and the evaluator accepts the plan's times (it refused every 3-D occupancy plan whose cell
    size differed from the resolution)."""
    from uavplan.model.scenario import scenario_from_dict
    from uavplan.planners import get_planner

    blocked = np.zeros((20, 20), dtype=bool)
    blocked[5:15, 9] = True
    np.save(tmp_path / "cells.npy", blocked)
    scenario = scenario_from_dict({
        "name": "cells", "start": [1.5, 1.5, 5.0], "goal": [18.5, 17.5, 20.0],
        "occupancy": {"file": str(tmp_path / "cells.npy"), "format": "npy", "cell_size": 1.0},
        "grid": {"resolution": 0.5}, "time_model": "step",
        "altitude": {"min": 0.0, "max": 30.0, "resolution": 5.0}})
    result = get_planner("astar").plan(Problem.from_scenario(scenario))
    assert result.ok, result.message
    climbs = np.diff(result.path.waypoints[:, 2]) != 0
    assert climbs.any() and np.allclose(np.diff(result.path.times)[climbs], 1.0)


def test_a_repeated_waypoint_scores_alike_with_its_times_given_or_derived() -> None:
    """A repeated waypoint takes no time: the times derived for it are equal, and given
    explicitly they are accepted and score the same (they were refused as not increasing)."""
    problem = Problem.from_scenario(make_scenario())
    waypoints = np.array([[1.0, 1.0], [5.0, 1.0], [5.0, 1.0], [9.0, 8.0]])
    derived = evaluate(problem, waypoints)
    assert evaluate(problem, waypoints, path_times(waypoints, 1.0, 0.0)) == derived
    with pytest.raises(PathError, match=r"times: must increase strictly \(two may be equal "
                                        r"only at a repeated waypoint"):
        evaluate(problem, waypoints[[0, 1, 3]], [0.0, 4.0, 4.0])


@pytest.mark.parametrize(("points", "times", "field"), [
    ([[1, 1]], None, "waypoints: need at least two points"),
    ([[1, 1], [math.nan, 2]], None, "waypoints"),
    ([[1, 1, 1], [2, 2, 1]], None, r"waypoints: must be \[x, y\] points: the scenario is 2-D"),
    # squares of such coordinates overflow: lengths and turns would be inf and nan
    ([[1, 1], [1e160, 1e160], [9, 8]], None, "waypoints: must lie within 1e\\+15 m"),
    ([[1, 1], [2, 2]], [0.0], "times"),
    ([[1, 1], [2, 2], [3, 3]], [0.0, 2.0, 2.0], "times"),
    # 62 times too fast, shifted by 1000 s, negative: the times are not the UAV's.
    ([[1, 1], [9, 8]], [0.0, math.hypot(8, 7) / 62], "times\\[1\\]: subpath 0 lasts"),
    ([[1, 1], [9, 8]], [1000.0, 1000.0 + math.hypot(8, 7)], "times\\[0\\]: must be the"),
    ([[1, 1], [9, 8]], [-math.hypot(8, 7), 0.0], "times\\[0\\]"),
])
def test_malformed_paths_raise(points, times, field) -> None:
    with pytest.raises(PathError, match=field):
        evaluate(Problem.from_scenario(make_scenario()), np.array(points, dtype=float), times)


@pytest.mark.parametrize("points", [[[1, 1], [1.0], [9, 8]], [[1, 1], ["x", 2], [9, 8]]])
def test_waypoints_that_are_no_array_of_points_raise_a_path_error(points) -> None:
    with pytest.raises(PathError, match=r"waypoints: must be \[x, y\] points"):
        evaluate(Problem.from_scenario(make_scenario()), points)


def test_min_clearances() -> None:
    scenario = make_scenario(mobile_threats=[], start=[1.0, 4.5], goal=[9.0, 4.5],
                             static_threats=[{"center": [5.0, 2.5], "radius": 1.0}])
    metrics = evaluate(Problem.from_scenario(scenario), [[1, 4.5], [9, 4.5]])
    assert metrics.min_static_clearance == pytest.approx(1.0)
    assert metrics.min_mobile_clearance is None


def test_subpath_costs_sum_to_the_threat_cost() -> None:
    from uavplan.evaluation.evaluate import subpath_threat_costs

    scenario = make_scenario(static_threats=[], mobile_threats=TWO_THREATS, start=[0.0, 0.0],
                             goal=[4.0, 3.0])
    parts = subpath_threat_costs(Problem.from_scenario(scenario), [[0, 0], [4, 0], [4, 3]])
    assert parts[0] == pytest.approx(4 * 2 * (2 / 3.56 + 2 / 1.64 + 1) / 5)
    assert parts.sum() == pytest.approx(evaluate(Problem.from_scenario(scenario), [[0, 0], [4, 0],
                                                                                   [4,
                                                                                    3]]).threat_cost)


def test_times_may_round_but_not_drift() -> None:
    scenario = make_scenario(static_threats=[], mobile_threats=[], start_time=50.0)
    length = math.hypot(8, 7)
    within = 50.0 + length * (1 + 0.5e-6)
    assert evaluate(Problem.from_scenario(scenario), [[1, 1], [9, 8]], times=[50.0,
                                                                              within]).feasible
    with pytest.raises(PathError, match="disagree with the UAV's speed"):
        evaluate(Problem.from_scenario(scenario), [[1, 1], [9, 8]],
                 times=[50.0, 50.0 + length * (1 + 3e-6)])


def test_uav_radius_keeps_the_path_off_blocked_cells(tmp_path) -> None:
    # One blocked cell [4, 5] x [4, 5]; the path runs 0.05 m below it.
    grid = np.zeros((10, 10), dtype=np.uint8)
    grid[4, 4] = 1
    np.save(tmp_path / "one.npy", grid)
    occupancy = {"file": str(tmp_path / "one.npy"), "format": "npy"}
    path = [[1.0, 3.95], [8.0, 3.95]]
    for radius, feasible in ((0.0, True), (0.04, True), (0.9, False)):
        scenario = make_scenario(map=None, occupancy=occupancy, static_threats=[],
                                 mobile_threats=[], start=path[0], goal=path[1],
                                 uav={"radius": radius})
        metrics = evaluate(Problem.from_scenario(scenario), path)
        assert metrics.feasible is feasible, radius
    assert metrics.violation == "subpath 0 comes within uav.radius 0.9 of a blocked cell"
    # A corner passed diagonally at distance 0.3·√2 ≈ 0.424 (from (5.3, 3.7) outwards).
    diagonal = [[5.3, 3.7], [8.3, 0.7]]
    for radius, feasible in ((0.42, True), (0.43, False)):
        scenario = make_scenario(map=None, occupancy=occupancy, static_threats=[],
                                 mobile_threats=[], start=diagonal[0], goal=diagonal[1],
                                 uav={"radius": radius})
        assert evaluate(Problem.from_scenario(scenario), diagonal).feasible is feasible, radius


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(0.5, 9.5), st.floats(0.5, 9.5)), min_size=2, max_size=6),
       st.floats(0.2, 5.0), st.sampled_from(["distance", "step"]), st.floats(0.0, 1e6),
       st.integers(0, 4), st.floats(-0.9, 100.0).filter(lambda r: abs(r) > 1e-4),
       st.booleans())
def test_evaluate_rejects_any_time_vector_inconsistent_with_the_speed(
        points, speed, time_model, start_time, index, change, shift) -> None:
    points = np.array(points)
    assume((np.linalg.norm(np.diff(points, axis=0), axis=1) > 0.01).all())
    assume(math.dist(points[0], points[-1]) > 1e-3)
    scenario = make_scenario(start=points[0].tolist(), goal=points[-1].tolist(),
                             static_threats=[], mobile_threats=[], uav={"speed": speed},
                             time_model=time_model, start_time=start_time)
    times = path_times(points, speed, start_time)
    assert evaluate(Problem.from_scenario(scenario), points, times).feasible  # the UAV's own times
    bad = times.copy()
    if shift:  # every time moved by the same amount: the first is not start_time
        bad += change
    else:  # one subpath flown (1 + change) times slower than the speed allows
        i = index % (len(points) - 1)
        if time_model == "step":  # a diagonal step at √2 v is the step model's own speed
            assume(abs((1 + change) - 1 / math.sqrt(2)) > 1e-4)
        bad[i + 1:] += (times[i + 1] - times[i]) * change
    with pytest.raises(PathError, match="times"):
        evaluate(Problem.from_scenario(scenario), points, bad)


def test_subpath_costs_along_long_tracks_are_those_scanned_from_the_first_knot() -> None:
    """The evaluator reads each threat's knots on from where the subpath before left them; a
    subpath priced alone, every track scanned from its first knot, costs the same bits."""
    from uavplan.evaluation.evaluate import (
        hover_threat_cost,
        subpath_threat_cost,
        subpath_threat_costs,
    )
    from uavplan.world.geometry import in_space

    times = np.linspace(0.0, 20.0, 300)
    tracks = [{"trajectory": np.column_stack([times, 1.0 + 0.3 * times + np.sin(w * times),
                                              3.0 + np.cos(w * times)]).tolist(),
               "radius": 2.5, "weight": 1.0} for w in (1.0, 2.5)]
    scenario = make_scenario(static_threats=[], mobile_threats=tracks, start=[0.0, 0.0],
                             goal=[9.0, 3.0], uav={"speed": 1.0, "radius": 0.0, "can_hover": True})
    problem = Problem.from_scenario(scenario)
    waypoints = [[0, 0], [2, 1], [4, 3], [4, 3], [6, 4], [9, 3]]
    stamps = [0.0, math.sqrt(5), math.sqrt(5) + math.sqrt(8)]
    stamps += [stamps[-1] + 2.5, stamps[-1] + 2.5 + math.sqrt(5)]
    stamps.append(stamps[-1] + math.sqrt(10))
    parts = subpath_threat_costs(problem, waypoints, np.array(stamps))
    knot_start, knots, params = problem.local.threats.arrays()
    points = in_space(problem.world.to_local(np.asarray(waypoints, dtype=float)))
    alone = [hover_threat_cost(*points[i], stamps[i], stamps[i + 1], 1.0, knot_start,
                               knot_start, knots, params)
             if (points[i] == points[i + 1]).all() else
             subpath_threat_cost(*points[i], stamps[i], *points[i + 1], stamps[i + 1],
                                 knot_start, knot_start, knots, params)
             for i in range(len(points) - 1)]
    assert parts.tolist() == alone
    assert (parts > 0).sum() >= 3
