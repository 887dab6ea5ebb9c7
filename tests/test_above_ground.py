"""Altitude bands above the ground (``altitude.above: ground``): points given over the ground
by hand-computed bilinear heights, the pure-Python ground reader against numpy's to the bit,
the band held all along every move (exact, against dense sampling), the lattice's free nodes,
the planners' paths inside the band, and one-line errors."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan import ScenarioError, evaluate
from uavplan.model.scenario import BAND_TOLERANCE, Scenario, scenario_from_dict
from uavplan.model.terrain import Heightmap
from uavplan.model.terrainfile import ground_heights
from uavplan.planners import get_planner
from uavplan.world.core import Problem
from uavplan.world.lattice.grid import GRID_MARGIN
from uavplan.world.validity.volumes import StaticVolumes

#: A ridge across the map: rows are y (10 m cells from the origin), columns x.
HEIGHTS = np.array([[0.0, 5.0, 20.0, 5.0],
                    [0.0, 8.0, 25.0, 5.0],
                    [0.0, 5.0, 20.0, 5.0]])
BAND = (3.0, 12.0)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("agl")
    np.save(path / "h.npy", HEIGHTS)
    return path


def _document(**changes) -> dict:
    document = {
        "name": "agl", "map": {"xmin": 0.0, "xmax": 40.0, "ymin": 0.0, "ymax": 30.0},
        "start": {"x": 2.0, "y": 2.0, "above_ground": 5.0}, "goal": [38.0, 28.0],
        "uav": {"speed": 1.0, "radius": 0.0}, "grid": {"resolution": 2.0, "frame": "map"},
        "altitude": {"min": BAND[0], "max": BAND[1], "resolution": 1.0, "above": "ground"},
        "terrain": {"file": "h.npy", "cell_size": 10.0, "origin": [0.0, 0.0]}}
    return document | changes


def _scenario(folder: Path, **changes) -> Scenario:
    return scenario_from_dict(_document(**changes), "agl.yaml", folder)


def test_points_over_the_ground_are_placed_on_the_bilinear_ground(folder) -> None:
    # (2, 2) lies in the half-cell border: the corner cell's value, 0; (38, 28) is held at
    # the far corner's, 5, and [x, y] flies at altitude.min above it; (15, 10) is halfway
    # between the centres (15, 5) and (15, 15): (5 + 8) / 2
    scenario = _scenario(folder)
    assert scenario.start == (2.0, 2.0, 5.0)
    assert scenario.goal == (38.0, 28.0, 5.0 + BAND[0])
    inner = _scenario(folder, goal={"x": 15.0, "y": 10.0, "above_ground": 4.0})
    assert inner.goal == (15.0, 10.0, 6.5 + 4.0)
    again = scenario_from_dict(scenario.model_dump(mode="json"), "again.yaml", folder)
    assert (again.start, again.goal) == (scenario.start, scenario.goal)


def test_a_fleet_s_points_are_placed_over_the_ground_too(folder) -> None:
    fleet = {"separation": 1.0, "uavs": [
        {"name": "a", "start": {"x": 2.0, "y": 2.0, "above_ground": 5.0}, "goal": [38.0, 28.0]},
        {"name": "b", "start": [2.0, 28.0], "goal": {"x": 15.0, "y": 10.0,
                                                     "above_ground": 4.0}}]}
    document = _document(fleet=fleet)
    del document["start"], document["goal"]
    original = copy.deepcopy(document)
    scenario = scenario_from_dict(document, "agl.yaml", folder)
    assert document == original  # the caller's document is left as it was
    a, b = scenario.fleet.uavs
    assert (a.start, a.goal) == ((2.0, 2.0, 5.0), (38.0, 28.0, 8.0))
    assert (b.start, b.goal) == ((2.0, 28.0, 3.0), (15.0, 10.0, 10.5))
    assert scenario.start == a.start


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["<f8", "<f4", "<i2"]), st.booleans(), st.integers(0, 2**31 - 1))
def test_the_ground_reader_is_numpy_s_bilinear_to_the_bit(tmp_path_factory, dtype, fortran,
                                                          seed) -> None:
    rng = np.random.default_rng(seed)
    heights = rng.uniform(-50, 400, (5, 7)).astype(dtype)
    if fortran:
        heights = np.asfortranarray(heights)
    path = tmp_path_factory.mktemp("ground") / "h.npy"
    np.save(path, heights)
    points = [tuple(p) for p in rng.uniform(-5, 40, (20, 2))]
    read = ground_heights(path, 5.0, (1.0, -2.0), points, "s.yaml")
    expected = Heightmap(heights.astype(np.float64), 5.0, (1.0, -2.0)).height_at(
        *np.array(points).T)
    assert read == expected.tolist()


@settings(max_examples=150, deadline=None)
@given(st.lists(st.floats(0.5, 39.5), min_size=2, max_size=2),
       st.lists(st.floats(0.5, 29.5), min_size=2, max_size=2),
       st.lists(st.floats(-5.0, 40.0), min_size=2, max_size=2))
def test_the_band_gap_of_a_move_is_its_least_depth_inside_by_dense_sampling(folder, xs, ys,
                                                                            zs) -> None:
    volumes = StaticVolumes.from_scenario(_scenario(folder))
    a, b = np.array([xs[0], ys[0], zs[0]]), np.array([xs[1], ys[1], zs[1]])
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    p = a + t * (b - a)
    ground = Heightmap(HEIGHTS, 10.0, (0.0, 0.0)).height_at(p[:, 0], p[:, 1])
    sampled = np.minimum(p[:, 2] - ground - BAND[0], BAND[1] - (p[:, 2] - ground)).min()
    exact = volumes.segment_band_gap(a[None], b[None])[0]
    assert exact <= sampled + 1e-9
    step = np.linalg.norm(b - a) / 4000
    assert exact >= sampled - 10 * step - 1e-9


def test_the_lattice_s_free_nodes_are_those_inside_the_band_over_their_ground(folder) -> None:
    problem = Problem.from_scenario(_scenario(folder))
    lattice = problem.lattice()
    z = lattice.positions[:, 2]
    above = z - Heightmap(HEIGHTS, 10.0, (0.0, 0.0)).height_at(lattice.positions[:, 0],
                                                               lattice.positions[:, 1])
    inside = ((above >= BAND[0] - BAND_TOLERANCE) & (above <= BAND[1] + BAND_TOLERANCE)
              & (above >= GRID_MARGIN))
    np.testing.assert_array_equal(lattice.free, inside)
    assert z.min() == HEIGHTS.min() + BAND[0]
    assert z.max() <= HEIGHTS.max() + BAND[1]


@pytest.mark.parametrize("planner", ["astar", "optimal", "aco-apf", "pso"])
def test_planned_paths_stay_in_the_band_over_the_ridge(folder, planner) -> None:
    """The ridge (20–25 m) is higher than the band's top over the valley (12 m): a path in
    the band climbs over it and comes down again, never more than 12 m above the ground."""
    problem = Problem.from_scenario(_scenario(folder))
    result = get_planner(planner).plan(problem, seed=1)
    assert result.status.value == "success", result.message
    metrics = evaluate(problem, result.path.waypoints, result.path.times)
    assert metrics.feasible, metrics.violation
    points = result.path.waypoints
    t = np.linspace(0.0, 1.0, 201)[:, None, None]
    dense = (points[:-1] + t * (points[1:] - points[:-1])).reshape(-1, 3)
    above = dense[:, 2] - Heightmap(HEIGHTS, 10.0, (0.0, 0.0)).height_at(dense[:, 0],
                                                                         dense[:, 1])
    assert above.min() >= BAND[0] - 1e-9 and above.max() <= BAND[1] + 1e-9
    # it crosses the ridge, whose lowest pass is 20 m high: at least the band's bottom above
    assert dense[:, 2].max() >= HEIGHTS[:, 2].min() + BAND[0] - 1e-9


def test_a_point_placed_at_the_band_s_edge_over_any_ground_is_in_it(tmp_path) -> None:
    """z = ground + min reads back a last bit under min over most grounds; the band holds it
    (to BAND_TOLERANCE), so the start, the move from it and every planner accept it."""
    np.save(tmp_path / "h.npy", np.full((3, 4), 126.635))
    scenario = _scenario(tmp_path, start=[5.0, 5.0], goal={"x": 35.0, "y": 25.0,
                                                           "above_ground": BAND[1]})
    assert scenario.start[2] - 126.635 < BAND[0]  # it does read back under min
    problem = Problem.from_scenario(scenario)
    assert problem.endpoint_problem() is None
    result = get_planner("astar").plan(problem)
    assert result.status.value == "success", result.message
    assert evaluate(problem, result.path.waypoints, result.path.times).feasible


def test_a_path_leaving_the_band_between_its_waypoints_is_infeasible(folder) -> None:
    """Both ends 5 m above the ground on either side of the ridge, level: the move passes
    under the ridge's top."""
    problem = Problem.from_scenario(_scenario(folder))
    start = problem.scenario.start
    metrics = evaluate(problem, [start, [38.0, 2.0, 10.0], list(problem.scenario.goal)])
    assert not metrics.feasible
    assert "leaves the altitude band [3, 12] above the ground" in metrics.violation


def test_a_band_held_at_the_waypoints_lets_a_move_leave_it_but_not_the_ground(folder) -> None:
    """``altitude.hold: waypoints`` (SPSO's statement): a move between two waypoints in the
    band may dip under its floor over the ridge's flank (2.4 m under it at x = 25, the ground
    20 m there and the move at 20.6 m, by hand), which ``hold: path`` refuses; a move through
    the ridge still meets the ground, and a waypoint outside the band is refused, the penalty
    slope counting its height over the band (13.5 m over the ground at x = 30, 12.5 m)."""
    band = _document()["altitude"]
    path_held, waypoints_held = (
        Problem.from_scenario(_scenario(folder, altitude=band | {"hold": hold}))
        for hold in ("path", "waypoints"))
    start, goal = list(path_held.scenario.start), list(path_held.scenario.goal)
    over_the_flank = [start, [30.0, 2.0, 24.0], [38.0, 10.0, 14.0], goal]
    assert "leaves the altitude band" in evaluate(path_held, over_the_flank).violation
    assert evaluate(waypoints_held, over_the_flank).feasible
    through = evaluate(waypoints_held, [start, [38.0, 2.0, 10.0], goal])
    assert "comes within the terrain clearance" in through.violation
    volumes = waypoints_held.validity
    assert volumes.vertical_excess(np.array(over_the_flank)) == 0.0
    high = np.array([start, [30.0, 2.0, 26.0], [38.0, 10.0, 14.0], goal])
    assert "leaves the altitude band" in evaluate(waypoints_held, high).violation
    assert volumes.vertical_excess(high) == pytest.approx(
        26.0 - 12.5 - BAND[1] - BAND_TOLERANCE, abs=1e-12)


@pytest.mark.parametrize(("changes", "message"), [
    ({"terrain": None}, "altitude.above: ground needs the scenario's terrain"),
    ({"start": {"x": 2.0, "above_ground": 5.0}},
     "start: a point over the ground is {x, y, above_ground} with finite numbers"),
    ({"start": {"x": 2.0, "y": 2.0, "above_ground": -1.0}},
     "start.above_ground: must be at least 0"),
    ({"start": [2.0, 2.0, 30.0]},
     r"start: lies 30 m above the ground, outside the altitude band \[3, 12\] above it"),
    ({"goal": [38.0, 28.0, 5.0]},
     r"goal: lies 0 m above the ground, outside the altitude band \[3, 12\] above it"),
])
def test_bad_points_over_the_ground_are_one_line(folder, changes, message) -> None:
    document = {key: value for key, value in (_document() | changes).items()
                if value is not None}
    if "terrain" not in document:
        document |= {"start": [2.0, 2.0, 5.0], "goal": [38.0, 28.0, 8.0]}
    with pytest.raises(ScenarioError, match=message) as caught:
        scenario_from_dict(document, "agl.yaml", folder)
    assert "\n" not in str(caught.value)


def test_a_height_over_the_ground_without_terrain_is_refused(folder) -> None:
    document = _document(altitude={"min": 3.0, "max": 12.0, "resolution": 1.0})
    del document["terrain"]
    with pytest.raises(ScenarioError, match="start: a height above the ground needs the "
                                            "scenario's terrain"):
        scenario_from_dict(document, "agl.yaml", folder)


def test_a_scenario_built_without_its_terrain_read_must_give_z(folder) -> None:
    document = _document(start=[2.0, 2.0], goal=[38.0, 28.0, 8.0])
    with pytest.raises(ValueError, match=r"give \[x, y, z\]: \[x, y\] under a band above the "
                                         "ground is placed by load_scenario"):
        Scenario.model_validate(document)


def test_the_schema_holds_the_form_over_the_ground_and_only_it() -> None:
    import jsonschema

    from uavplan.model.scenario import scenario_json_schema

    validator = jsonschema.Draft202012Validator(scenario_json_schema())
    document = _document()
    validator.validate(document)
    for bad in ({"x": 2.0, "y": 2.0}, {"x": 2.0, "y": 2.0, "above_ground": -1.0},
                {"x": 2.0, "y": 2.0, "above_ground": 5.0, "z": 1.0}):
        assert not validator.is_valid(document | {"start": bad})
