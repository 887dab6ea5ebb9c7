"""The lattice (docs/model.md §3) against independent checks."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from conftest import MOVINGAI, make_scenario
from uavplan.evaluation.evaluate import evaluate
from uavplan.model.occupancy import read_movingai_map
from uavplan.model.scenario import ScenarioError, scenario_from_dict
from uavplan.planners import get_planner
from uavplan.world.core import Problem
from uavplan.world.lattice import build_lattice
from uavplan.world.lattice.grid import OFFSETS, LatticeTooLargeError
from uavplan.world.validity.obstacles import NODE_EDGE_SLACK


@st.composite
def scenarios(draw):
    circles = [{"center": [draw(st.floats(0, 10)), draw(st.floats(0, 10))],
                "radius": draw(st.floats(0.2, 2.0))}
               for _ in range(draw(st.integers(0, 6)))]
    start = [draw(st.floats(0, 10)), draw(st.floats(0, 10))]
    goal = [draw(st.floats(0, 10)), draw(st.floats(0, 10))]
    assume(math.dist(start, goal) > 1e-3)
    return make_scenario(static_threats=circles, mobile_threats=[],
                         uav={"speed": 1.0, "radius": draw(st.floats(0, 0.5))},
                         grid={"resolution": draw(st.floats(0.3, 1.5)),
                               "frame": draw(st.sampled_from(["aligned", "map"]))},
                         start=start, goal=goal)


def _aligned_possible(scenario) -> bool:
    length = math.dist(scenario.start, scenario.goal)
    return length >= scenario.grid.resolution / 2


@settings(max_examples=60, deadline=None)
@given(scenarios())
def test_no_allowed_move_crosses_an_inflated_circle(scenario) -> None:
    assume(scenario.grid.frame == "map" or _aligned_possible(scenario))
    lattice = build_lattice(scenario)
    source, direction = np.nonzero(lattice.neighbors >= 0)
    target = lattice.neighbors[source, direction]
    s = np.linspace(0, 1, 65)[:, None, None]
    samples = lattice.xy[source] + s * (lattice.xy[target] - lattice.xy[source])
    for threat in scenario.static_threats:
        inflated = threat.radius + scenario.uav.radius
        assert (np.linalg.norm(samples - threat.center, axis=-1) > inflated).all()
    b, slack = scenario.map, NODE_EDGE_SLACK
    assert ((samples[..., 0] >= b.xmin - slack) & (samples[..., 0] <= b.xmax + slack)).all()
    assert ((samples[..., 1] >= b.ymin - slack) & (samples[..., 1] <= b.ymax + slack)).all()
    # moves are symmetric and join lattice neighbours
    back = (direction + 4) % 8
    assert (lattice.neighbors[target, back] == source).all()
    dcol = target % lattice.ncols - source % lattice.ncols
    drow = target // lattice.ncols - source // lattice.ncols
    np.testing.assert_array_equal(np.column_stack([dcol, drow]), OFFSETS[direction])


@settings(max_examples=60, deadline=None)
@given(scenarios())
def test_aligned_lattice_has_s_and_d_as_nodes(scenario) -> None:
    if not _aligned_possible(scenario):
        with pytest.raises(ScenarioError, match="under half the resolution"):
            build_lattice(scenario, "aligned")
        return
    lattice = build_lattice(scenario, "aligned")
    length = math.dist(scenario.start, scenario.goal)
    n = max(1, round(length / scenario.grid.resolution))
    assert lattice.spacing == pytest.approx(length / n if length else scenario.grid.resolution)
    free = lattice.free
    for node, point in ((lattice.start_node, scenario.start), (lattice.goal_node, scenario.goal)):
        if node >= 0:
            assert free[node]
            np.testing.assert_allclose(lattice.xy[node], point)


def test_map_frame_nodes_are_cell_centres() -> None:
    scenario = make_scenario(static_threats=[], grid={"resolution": 2.0, "frame": "map"})
    lattice = build_lattice(scenario)
    assert (lattice.ncols, lattice.nrows) == (5, 5)
    np.testing.assert_allclose(lattice.xy[0], [1.0, 1.0])
    np.testing.assert_allclose(lattice.xy[6], [3.0, 3.0])
    assert lattice.xy[lattice.start_node].tolist() == [1.0, 1.0]


def test_movingai_map_has_the_right_free_cell_count() -> None:
    path = MOVINGAI / "arena.map"
    text = path.read_text().splitlines()
    grid_lines = text[4:]
    expected_free = sum(ch not in "@OTW" for line in grid_lines for ch in line.strip("\r\n"))
    blocked = read_movingai_map(path)
    assert blocked.shape == (49, 49)
    assert (~blocked).sum() == expected_free
    scenario = scenario_from_dict({
        "name": "arena", "start": [1.5, 11.5], "goal": [1.5, 12.5],
        "occupancy": {"file": str(path), "format": "movingai", "cell_size": 1.0}})
    lattice = build_lattice(scenario)
    assert lattice.free.sum() == expected_free
    assert lattice.frame == "map"


@pytest.mark.parametrize(("text", "problem"), [
    ("type octile\nheight 2\nwidth 3\nmap\n...\n....\n", "expected 2 rows of 3 cells"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n...\n@@@\n", "expected 2 rows of 3 cells"),
    ("type octile\nheight 2\nwidth 3\nmap\n.x.\n...\n", "cells are one of . G S (free)"),
    ("type octile\nheight 2\nwidth 3\nmap\n.\t.\n...\n", "cells are one of . G S (free)"),
    ("type octile\nheight 1_0\nwidth 3\nmap\n...\n", "needs integer 'height' and 'width'"),
])
def test_a_malformed_movingai_map_is_refused(tmp_path, text, problem) -> None:
    """A row longer than the header's width, a row past its height or an unknown character
    was cut, dropped or read as free without a word."""
    (tmp_path / "m.map").write_text(text)
    with pytest.raises(ScenarioError, match=re.escape(problem)):
        read_movingai_map(tmp_path / "m.map")


def test_a_movingai_map_may_end_with_blank_lines_and_crlf(tmp_path) -> None:
    (tmp_path / "m.map").write_bytes(b"type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n"
                                     b".@S\r\nGTW\r\n\r\n\n")
    np.testing.assert_array_equal(read_movingai_map(tmp_path / "m.map"),
                                  [[False, True, False], [False, True, True]])


def test_occupancy_moves_follow_the_no_corner_cutting_rule(tmp_path) -> None:
    grid = np.zeros((3, 3), dtype=np.uint8)
    grid[0, 1] = 1  # the cell right of (0, 0)
    np.save(tmp_path / "g.npy", grid)
    scenario = scenario_from_dict({"name": "g", "start": [0.5, 0.5], "goal": [2.5, 2.5],
                                   "occupancy": {"file": "g.npy", "format": "npy"}},
                                  base_dir=tmp_path)
    lattice = build_lattice(scenario)
    node = 0  # (col 0, row 0)
    assert lattice.neighbors[node, 0] == -1  # E is blocked
    assert lattice.neighbors[node, 1] == -1  # NE cuts the blocked corner
    assert lattice.neighbors[node, 2] == 3  # N is free
    assert lattice.neighbors[3, 7] == -1  # SE from (0, 1) cuts the corner of (1, 0)


def _square_distance(points: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """Brute force: distance from each point to the nearest blocked unit square."""
    rows, cols = np.nonzero(blocked)
    dx = np.maximum(np.maximum(cols - points[:, :1], 0), points[:, :1] - (cols + 1))
    dy = np.maximum(np.maximum(rows - points[:, 1:], 0), points[:, 1:] - (rows + 1))
    return np.hypot(dx, dy).min(axis=1)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.booleans(), min_size=64, max_size=64), st.floats(0.0, 1.2))
def test_occupancy_nodes_and_moves_keep_the_uav_radius(tmp_path_factory, cells, radius):
    blocked = np.array(cells).reshape(8, 8)
    blocked[0, 0] = blocked[7, 7] = False
    assume(blocked.any())
    folder = tmp_path_factory.mktemp("occ")
    np.save(folder / "g.npy", blocked.astype(np.uint8))
    scenario = scenario_from_dict({"name": "g", "start": [0.5, 0.5], "goal": [7.5, 7.5],
                                   "uav": {"radius": radius},
                                   "occupancy": {"file": "g.npy", "format": "npy"}},
                                  base_dir=folder)
    lattice = build_lattice(scenario)
    assert (lattice.free == (_square_distance(lattice.xy, blocked) > radius)).all()
    source, direction = np.nonzero(lattice.neighbors >= 0)
    for k, d in zip(source, direction, strict=True):
        move = lattice.xy[[k, lattice.neighbors[k, d]]]
        samples = move[0] + np.linspace(0, 1, 21)[:, None] * (move[1] - move[0])
        assert (_square_distance(samples, blocked) > radius).all()
        assert evaluate(Problem.from_scenario(scenario.model_copy(update={"start": tuple(move[0]),
                                                    "goal": tuple(move[1])})), move).feasible


def test_memory_guard_refuses_a_huge_lattice_with_a_suggestion() -> None:
    scenario = make_scenario(map={"xmin": 0.0, "xmax": 1e5, "ymin": 0.0, "ymax": 1e5},
                             grid={"resolution": 1.0, "frame": "map"})
    with pytest.raises(LatticeTooLargeError, match="use a resolution of at least"):
        build_lattice(scenario)


def test_start_inside_a_threat_has_no_start_node() -> None:
    scenario = make_scenario(start=[5.0, 4.5])
    assert build_lattice(scenario, "aligned").start_node == -1
    assert build_lattice(scenario, "map").start_node == -1


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.integers(0, 2**32 - 1))
def test_pruned_circle_clearance_equals_brute_force(circles, seed) -> None:
    import shapely

    from uavplan.model.scenario import MapBounds
    from uavplan.world.validity.obstacles import StaticObstacles

    rng = np.random.default_rng(seed)
    centers = rng.uniform(0, 20, (circles, 2))
    radii = rng.uniform(0.01, 3.0, circles)
    obstacles = StaticObstacles(MapBounds(xmin=0, xmax=20, ymin=0, ymax=20), centers, radii)
    a, b = rng.uniform(-2, 22, (50, 2)), rng.uniform(-2, 22, (50, 2))
    segments = shapely.linestrings(np.stack([a, b], axis=1))
    brute = np.min([shapely.distance(segments, shapely.Point(c)) - r
                    for c, r in zip(centers, radii, strict=True)], axis=0)
    assert np.allclose(obstacles.segment_circle_clearance(a, b), brute, rtol=0, atol=1e-12)
    assert np.allclose(obstacles.circle_clearance(a),
                       np.min(np.linalg.norm(a[:, None] - centers, axis=-1) - radii, axis=1),
                       rtol=0, atol=1e-12)


#: Map offsets whose start rounds to 3 m above the edge exactly, a little above and below.
EDGE_SHIFTS = [0.0, 30.98, 1.1, 5.72]


@pytest.mark.parametrize("altitude", [None, {"min": 1.0, "max": 3.0, "resolution": 1.0}])
@pytest.mark.parametrize("shift", EDGE_SHIFTS)
def test_a_moved_map_keeps_the_lattice_nodes_on_its_edge(shift, altitude) -> None:
    """Start and goal 3 m above the map's lower edge, 1 m apart in rows: the aligned lattice
    has a row on that edge wherever the map lies. Moved by a decimal offset, the row's
    coordinates round exactly onto the edge, a little inside it (30.98) or a little outside
    (1.1, 5.72); it must stay, with the optimum that flies along it (past the threat standing
    on the route)."""
    data = {"name": "edge", "map": {"xmin": 0.0, "xmax": 20.0, "ymin": shift,
                                    "ymax": 14.0 + shift},
            "start": [2.0, 3.0 + shift], "goal": [18.0, 3.0 + shift],
            "grid": {"resolution": 1.0},
            "static_threats": [{"center": [10.0, 3.0 + shift], "radius": 2.0}],
            "mobile_threats": [{"center": [12.0, shift], "velocity": [0.0, 0.5],
                                "radius": 3.0, "core_radius": 0.5}]}
    if altitude is not None:
        data |= {"altitude": altitude, "start": [*data["start"], 2.0],
                 "goal": [*data["goal"], 2.0]}
    problem = Problem.from_scenario(scenario_from_dict(data))
    lattice = problem.local.lattice("aligned")
    nodes = lattice.positions if altitude else lattice.xy
    on_edge = np.abs(nodes[:, 1]) < 1e-9
    assert lattice.free[on_edge].sum() == (21 if altitude is None else 3 * 21)
    result = get_planner("optimal").plan(problem)
    assert result.status == "success"
    assert result.metrics.total_cost == pytest.approx(18.48528137423857, rel=1e-12)
