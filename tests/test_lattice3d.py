"""The 3-D lattice: every allowed move respects the climb limits and the static volumes,
neighbours are symmetric through ``opposite``, 2-D layout reused, memory guard."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import base_dict
from uavplan import bundled_scenario, bundled_scenarios, load_scenario
from uavplan.model.scenario import scenario_from_dict
from uavplan.world.lattice import build_lattice
from uavplan.world.lattice.grid import (
    OFFSETS,
    LatticeTooLargeError,
    goal_distance_field,
    lattice_step_times,
)
from uavplan.world.lattice.lattice3d import ALL_MOVES
from uavplan.world.validity.volumes import StaticVolumes, climb_allowed


def scenario3d(climb=45.0, descent=45.0, frame="aligned", start_z=None, **altitude):
    data = copy.deepcopy(base_dict())
    band = {"min": 0.0, "max": 3.0, "resolution": 0.5, "max_climb_angle": climb,
            "max_descent_angle": descent} | altitude
    data.update(altitude=band, grid={"resolution": 0.5, "frame": frame},
                uav={"speed": 1.0, "radius": 0.1},
                static_threats=[{"center": [5.0, 4.5], "radius": 1.0, "z_max": 1.2},
                                {"center": [3.0, 6.0], "radius": 1.2, "z_min": 0.5,
                                 "shape": "dome"},
                                {"center": [7.0, 6.0], "radius": 0.6}])
    if start_z is not None:
        data["start"] = [1.0, 1.0, start_z]
    return scenario_from_dict(data)


def check_moves(scenario, lattice) -> None:
    band = scenario.altitude
    volumes = StaticVolumes.from_scenario(scenario)
    k, m = np.nonzero(lattice.neighbors >= 0)
    j = lattice.neighbors[k, m]
    a, b = lattice.positions[k], lattice.positions[j]
    assert climb_allowed(a, b, band.max_climb_angle, band.max_descent_angle).all()
    assert volumes.segments_free(a, b).all()
    assert lattice.free[k].all() and lattice.free[j].all()
    np.testing.assert_allclose(np.linalg.norm(b - a, axis=1), lattice.step_length[m])
    assert (lattice.move_directions(np.stack([k, j], axis=1).ravel())[::2] == m).all()
    back = lattice.opposite[m]
    has = back >= 0
    assert (lattice.neighbors[j[has], back[has]] == k[has]).all()


@settings(max_examples=12, deadline=None)
@given(st.floats(10, 90), st.floats(10, 90), st.sampled_from(["aligned", "map"]),
       st.sampled_from([None, 0.0, 0.7, 2.5]))
def test_every_allowed_move_respects_the_limits_and_volumes(climb, descent, frame, z) -> None:
    scenario = scenario3d(climb, descent, frame, z)
    lattice = build_lattice(scenario)
    check_moves(scenario, lattice)
    # the table holds exactly the moves the limits allow
    spacing = lattice.spacing
    vectors = np.column_stack([ALL_MOVES[:, :2] * spacing, ALL_MOVES[:, 2] * 0.5])
    allowed = climb_allowed(np.zeros_like(vectors), vectors, climb, descent)
    assert {tuple(o) for o in lattice.offsets.tolist()} == {
        tuple(o) for o in ALL_MOVES[allowed].tolist()}
    for m, o in enumerate(lattice.offsets.tolist()):
        back = lattice.opposite[m]
        if back >= 0:
            assert lattice.offsets[back].tolist() == [-v for v in o]
        else:
            assert [-v for v in o] not in lattice.offsets.tolist()


def test_layout_is_the_2d_lattice_stacked() -> None:
    scenario = scenario3d()
    lattice = build_lattice(scenario)
    plan = build_lattice(scenario.model_copy(update={
        "start": scenario.start_xy, "goal": scenario.goal_xy, "altitude": None,
        "static_threats": []}))
    assert (lattice.ncols, lattice.nrows, lattice.spacing) == (plan.ncols, plan.nrows,
                                                               plan.spacing)
    assert lattice.nlevels == 7 and lattice.size == 7 * plan.size
    np.testing.assert_allclose(lattice.levels, np.arange(7) * 0.5)
    for level in range(lattice.nlevels):
        block = lattice.positions[level * plan.size:(level + 1) * plan.size]
        np.testing.assert_array_equal(block[:, :2], plan.xy)
    assert lattice.offsets[:8, :2].tolist() == OFFSETS.tolist()
    assert (lattice.offsets[:8, 2] == 0).all()
    # aligned frame: S and D at altitude.min are nodes
    np.testing.assert_array_equal(lattice.positions[lattice.start_node], lattice.start)
    np.testing.assert_array_equal(lattice.positions[lattice.goal_node], lattice.goal)


def test_unrestricted_angles_give_26_moves_and_a_vertical_climb() -> None:
    lattice = build_lattice(scenario3d(90.0, 90.0))
    assert len(lattice.offsets) == 26
    up = lattice.offsets.tolist().index([0, 0, 1])
    node = lattice.start_node
    assert lattice.neighbors[node, up] == node + lattice.level_size


def test_off_level_start_is_connected_and_waypoints_are_3d() -> None:
    scenario = scenario3d(start_z=0.7)
    lattice = build_lattice(scenario)
    assert lattice.start_node >= 0
    connector = np.stack([lattice.start, lattice.positions[lattice.start_node]])
    assert StaticVolumes.from_scenario(scenario).segments_free(connector[:1],
                                                                connector[1:])[0]
    dist = goal_distance_field(lattice)
    assert np.isfinite(dist[lattice.start_node])
    waypoints = lattice.node_path_to_waypoints([lattice.start_node, lattice.goal_node])
    assert waypoints.shape == (3, 3)
    np.testing.assert_array_equal(waypoints[0], lattice.start)


def test_fuel_and_step_times() -> None:
    scenario = scenario3d(climb_weight=2.0)
    lattice = build_lattice(scenario)
    fuel = lattice.move_fuel(1.0, 2.0)
    rise = np.maximum(0, lattice.offsets[:, 2]) * 0.5
    np.testing.assert_allclose(fuel, lattice.step_length + 2.0 * rise)
    np.testing.assert_allclose(lattice_step_times(lattice, scenario), lattice.step_length)
    step = scenario.model_copy(update={"time_model": "step"})
    assert (lattice_step_times(lattice, step) == lattice.spacing).all()


@pytest.mark.parametrize("name", bundled_scenarios(dimensions=3))
def test_bundled_3d_scenarios_have_a_lattice_path(name) -> None:
    scenario = load_scenario(bundled_scenario(name))
    lattice = build_lattice(scenario)
    assert lattice.start_node >= 0 and lattice.goal_node >= 0
    assert np.isfinite(goal_distance_field(lattice)[lattice.start_node])
    assert (lattice.offsets[:, 2] != 0).any()  # it can climb
    check_moves(scenario, lattice)


def test_too_large_a_lattice_is_refused(monkeypatch) -> None:
    import uavplan.world.lattice.lattice3d as lattice3d

    monkeypatch.setattr(lattice3d, "memory_budget", lambda: 10_000)
    with pytest.raises(LatticeTooLargeError, match=r"altitude.resolution: the 3-D lattice "
                                                    r"would have [\d,]+ nodes"):
        build_lattice(scenario3d())


@pytest.mark.filterwarnings("ignore::uavplan.model.scenario.ClimbLimitWarning")
@pytest.mark.parametrize(("goal", "climb", "descent"), [
    ((2.5, 2.6, 0.4), 40.0, 90.0),   # nearest node below D: a 63° climb into it
    ((1.5, 1.5, 1.5), 90.0, 10.0),   # D above the top level: straight up into it
])
@pytest.mark.parametrize("planner", ["optimal", "astar", "sipp"])
def test_the_goal_connector_is_tested_as_it_is_flown(goal, climb, descent, planner) -> None:
    """D joins the lattice by a connector flown from the node into D, so a climb into D is
    held to the climb limit (it was tested from D, as a descent): each planner's path is
    feasible to the evaluator, where a limited climb into D was an infeasible path and an
    unlimited one a refused goal."""
    from uavplan import Problem, evaluate
    from uavplan.planners import get_planner

    scenario = scenario_from_dict({
        "schema_version": 1, "name": "goal-connector", "start": [0.5, 0.5, 0.0],
        "goal": list(goal), "map": {"xmin": 0, "xmax": 3, "ymin": 0, "ymax": 3},
        "uav": {"speed": 1.0, "can_hover": planner == "sipp"},
        "grid": {"resolution": 1.0, "frame": "map"}, "time_model": "step",
        "altitude": {"min": 0.0, "max": max(1.0, goal[2]), "resolution": 1.0,
                     "max_climb_angle": climb, "max_descent_angle": descent}})
    lattice = build_lattice(scenario, "map")
    node = lattice.positions[lattice.goal_node]
    assert climb_allowed(node, np.array(goal), climb, descent).all()
    problem = Problem.from_scenario(scenario)
    result = get_planner(planner).plan(problem)
    assert result.ok, result.message
    assert evaluate(problem, result.path.waypoints, result.path.times).feasible
