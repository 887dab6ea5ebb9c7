"""The objective block: each term against a hand computation, the default against the paper's
cost, SPSO's published cost (MyCost.m, ported in spso_mycost.py) against the evaluator on its
own scenario, and who minimises an objective and who refuses it."""

from __future__ import annotations

import copy
import functools
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import base_dict
from spso_mycost import my_cost
from test_cli import run
from uavplan import ParameterError, ScenarioError, evaluate
from uavplan.evaluation.objective import _over_threshold
from uavplan.model.objective import TurnTerm
from uavplan.model.scenario import load_scenario, scenario_from_dict
from uavplan.planners import get_planner
from uavplan.world.core import Problem

SPSO = Path(__file__).resolve().parents[1] / "examples" / "spso"


def _problem(terms: list[dict], **changes) -> Problem:
    data = copy.deepcopy(base_dict()) | changes
    data["objective"] = {"terms": terms}
    return Problem.from_scenario(scenario_from_dict(data))


def test_without_an_objective_the_cost_is_the_papers_and_no_terms_are_reported() -> None:
    plain = Problem.from_scenario(scenario_from_dict(base_dict()))
    paper = _problem([{"term": "threat"}, {"term": "fuel"}])
    path = [plain.scenario.start, [4.0, 1.0], [8.0, 3.0], plain.scenario.goal]
    default, explicit = evaluate(plain, path), evaluate(paper, path)
    assert default.terms is None and "terms" not in default.to_dict()
    assert explicit.total_cost == default.total_cost == default.threat_cost + default.fuel_cost
    assert explicit.terms == {"threat": default.threat_cost, "fuel": default.fuel_cost}


def test_each_term_is_its_hand_computed_value() -> None:
    """A path (1, 1) → (4, 1) → (4, 8) → (9, 8) at speed 2: legs 3, 7 and 5, two turns of
    90°; its middle leg passes 1 m from the static threat's centre (5, 4.5), on its rim
    (radius 1), the others 2.5 m or more outside it."""
    terms = [{"term": "length", "weight": 2.0}, {"term": "time"},
             {"term": "energy", "per_metre": 3.0},
             {"term": "turn", "name": "sharp", "threshold_deg": 60.0},
             {"term": "turn", "name": "over", "threshold_deg": 60.0, "excess": True},
             {"term": "turn", "name": "gentle", "threshold_deg": 90.0},
             {"term": "danger_band", "width": 2.0, "value": 4.0}]
    problem = _problem(terms, uav={"speed": 2.0, "radius": 0.0}, mobile_threats=[])
    metrics = evaluate(problem, np.array([[1.0, 1.0], [4.0, 1.0], [4.0, 8.0], [9.0, 8.0]]))
    assert metrics.feasible, metrics.violation
    expected = {"length": 15.0, "time": 7.5, "energy": 45.0, "sharp": 180.0, "over": 60.0,
                "gentle": 0.0, "danger_band": 4.0}
    assert metrics.terms == pytest.approx(expected, rel=1e-12)
    assert metrics.total_cost == pytest.approx(30.0 + 7.5 + 45.0 + 180.0 + 60.0 + 4.0)


def test_a_lattice_turn_at_the_threshold_is_not_over_it_on_any_cpu() -> None:
    """Eight-connected moves turn by exactly 45° and 90°; an angle a last bit above the
    threshold (what another CPU's ``arctan2`` may return) still counts as at it."""
    terms = [{"term": "turn", "name": "at45", "threshold_deg": 45.0},
             {"term": "turn", "name": "at90", "threshold_deg": 90.0},
             {"term": "turn", "name": "below", "threshold_deg": 44.0}]
    problem = _problem(terms, uav={"radius": 0.0}, mobile_threats=[], static_threats=[])
    staircase = np.array([[1.0, 1.0], [2.0, 1.0], [3.0, 2.0], [3.0, 3.0], [4.0, 3.0],
                          [9.0, 8.0]])
    metrics = evaluate(problem, staircase)
    assert metrics.feasible, metrics.violation
    # the turns are 45°, 45°, 90° and 45°
    assert metrics.terms == {"at45": 90.0, "at90": 0.0, "below": 225.0}
    scores = np.array([45.0, np.nextafter(45.0, 90.0), 45.0 + 1e-6])
    over = _over_threshold(scores, TurnTerm(term="turn", threshold_deg=45.0))
    assert over == pytest.approx(45.0 + 1e-6)


@pytest.mark.parametrize(("x", "expected"), [(3.5, 4.0), (3.0, 3.0), (2.5, 2.0), (1.5, 0.0),
                                             (1.2, 0.0)])
def test_the_danger_band_is_linear_from_its_value_at_the_rim_to_zero_at_its_width(
        x: float, expected: float) -> None:
    """A leg along x = const passes |x − 5| from the threat's centre: its gap to the rim
    (radius 1 + uav.radius 0.5) is 3.5 − x; the legs along y = 1 and y = 8 stay 2 m from it."""
    problem = _problem([{"term": "danger_band", "width": 2.0, "value": 4.0}],
                       mobile_threats=[], uav={"speed": 1.0, "radius": 0.5})
    path = [problem.scenario.start, [x, 1.0], [x, 8.0], problem.scenario.goal]
    assert evaluate(problem, path).terms["danger_band"] == pytest.approx(expected, abs=1e-12)


def _band_rows_checked(segments: np.ndarray, width: float, uav_radius: float) -> np.ndarray:
    """The band's charge of each subpath (rows a, b) by objective._band_charges, asserted
    equal, bit for bit, to the one computed over every threat; the charges."""
    from uavplan.evaluation.objective import _band_charges, _band_values, _rim_gaps
    from uavplan.model.objective import DangerBandTerm

    statics = [{"center": [5.0, 4.5], "radius": 1.0, "influence": 1.0},
               {"center": [2.0, 8.0], "radius": 0.5, "influence": 1.0}]
    problem = _problem([{"term": "danger_band", "width": width, "value": 4.0}],
                       mobile_threats=[], static_threats=statics,
                       uav={"speed": 1.0, "radius": uav_radius})
    term = problem.scenario.objective.terms[0]
    assert isinstance(term, DangerBandTerm)
    half = segments.shape[1] // 2
    a, b = segments[:, :half], segments[:, half:]
    gap = _rim_gaps(problem, a, b)
    full = np.where(gap <= width, _band_values(term, gap), 0.0).sum(axis=1)
    charges = _band_charges(term, problem, a, b)
    assert charges.tobytes() == full.tobytes()
    return charges


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-2.0, 12.0, allow_nan=False)] * 4), min_size=1,
                max_size=40),
       st.floats(0.01, 3.0, allow_nan=False), st.floats(0.0, 0.5, allow_nan=False))
def test_a_subpaths_band_charge_is_the_same_whether_or_not_it_is_culled(
        segments: list[tuple[float, float, float, float]], width: float,
        uav_radius: float) -> None:
    """The lattice's moves are charged only where their bounding box may reach a rim
    (objective._may_reach_rims): every charge equals, bit for bit, the one computed over
    every threat."""
    _band_rows_checked(np.array(segments), width, uav_radius)


def test_the_band_culls_no_subpath_at_the_edge_of_its_reach() -> None:
    """Subpaths whose nearest point lies one ulp inside the band's outer edge (the rim, 1.25,
    plus the width, 2) are charged a sliver, kept by the cull; one at the edge is charged 0;
    3-D subpaths (z unused), a point subpath and one through the threat are the full
    computation's too."""
    edge = 5.0 + 1.25 + 2.0
    inside = np.nextafter(edge, 0.0)
    rows = np.array([[inside, 0.0, 0.0, inside, 9.0, 3.0],   # vertical, right of the threat
                     [edge, 0.0, 1.0, edge, 9.0, 1.0],
                     [0.0, 4.5 - 3.25 + 1e-15, 2.0, 9.0, 4.5 - 3.25 + 1e-15, 2.0],
                     [inside, 4.5, 5.0, inside, 4.5, 5.0],   # a point
                     [0.0, 4.5, 0.0, 9.0, 4.5, 0.0]])        # through the first threat
    charges = _band_rows_checked(rows, 2.0, 0.25)
    assert 0.0 < charges[0] < 1e-12 and charges[1] == 0.0 and 0.0 < charges[2] < 1e-12
    assert 0.0 < charges[3] < 1e-12 and charges[4] == pytest.approx(4.0)


def _flight_3d(**changes) -> dict:
    data = copy.deepcopy(base_dict())
    data["altitude"] = {"min": 1.0, "max": 9.0, "resolution": 1.0}
    data["start"], data["goal"] = [1.0, 1.0, 2.0], [9.0, 8.0, 2.0]
    return data | changes


def test_altitude_deviation_per_node_and_per_metre_and_the_climb_terms() -> None:
    """Level at z 5 from (1, 1) to (9, 1) over two interior waypoints, then up to the goal:
    |5 − 3| per interior node; per metre the five-point rule on each leg."""
    data = _flight_3d(objective={"terms": [
        {"term": "altitude_deviation", "reference": 3.0, "name": "node"},
        {"term": "altitude_deviation", "reference": 3.0, "per": "length", "name": "metre"},
        {"term": "climb"}, {"term": "climb_angle_change", "name": "climbs"}]},
        mobile_threats=[], static_threats=[])
    problem = Problem.from_scenario(scenario_from_dict(data))
    path = np.array([[1.0, 1.0, 2.0], [1.0, 1.0, 5.0], [9.0, 1.0, 5.0], [9.0, 8.0, 2.0]])
    terms = evaluate(problem, path).terms
    assert terms["node"] == pytest.approx(2.0 + 2.0)
    # legs: straight up 3 m (heights 2.3 … 4.7, |h − 3| mean 0.96), level 8 m at 2 m off,
    # 7 m horizontally while descending 3 m (heights 4.7 … 2.3 again: mean 0.96)
    descent = math.hypot(7.0, 3.0)
    mean = np.mean(np.abs(np.array([2.3, 2.9, 3.5, 4.1, 4.7]) - 3.0))
    assert terms["metre"] == pytest.approx(3.0 * mean + 8.0 * 2.0 + descent * mean)
    assert terms["climb"] == pytest.approx(3.0)
    # climb angles: straight up (no earlier move has a horizontal projection, so 90°), level,
    # then atan2(−3, 7): changes of 90° and 23.2°
    assert terms["climbs"] == pytest.approx(90.0 + abs(math.degrees(math.atan2(-3.0, 7.0))))


def test_flying_over_a_capped_threat_counts_as_its_rim_at_most() -> None:
    """A subpath over a cylinder that ends at z 3 is feasible and 0 m from its rim
    horizontally: the band gives it its value, never more (the bound the population planners'
    penalty rests on)."""
    data = _flight_3d(static_threats=[{"center": [5.0, 4.5], "radius": 1.0, "z_max": 3.0}],
                      mobile_threats=[], objective={"terms": [
                          {"term": "danger_band", "width": 2.0, "value": 4.0}]})
    problem = Problem.from_scenario(scenario_from_dict(data))
    over = evaluate(problem, [[1.0, 1.0, 2.0], [1.0, 1.0, 5.0], [9.0, 8.0, 5.0],
                              [9.0, 8.0, 2.0]])
    assert over.feasible, over.violation
    assert over.terms["danger_band"] == pytest.approx(4.0)


@pytest.mark.parametrize(("nodes", "z_above_ground", "band_along_moves"), [
    ([(218, 133), (283, 248), (296, 263), (433, 413), (467, 436), (512, 481), (559, 528),
      (679, 648), (721, 691), (753, 736)], [150.0] * 10, True),
    ([(218, 133), (283, 248), (296, 263), (433, 413), (467, 436), (512, 481), (559, 528),
      (679, 648), (721, 691), (753, 736)],
     [110.0, 190.0, 120.0, 200.0, 100.0, 160.0, 150.0, 180.0, 130.0, 145.0], False),
    ([(218, 133), (283, 248), (283, 248), (433, 413), (467, 436), (512, 481), (559, 528),
      (679, 648), (721, 691), (753, 736)],
     [160.0, 105.0, 195.0, 100.0, 130.0, 170.0, 200.0, 110.0, 150.0, 155.0], True),
])
def test_the_evaluator_scores_spso_s_scenario_as_its_own_mycost(nodes, z_above_ground,
                                                                band_along_moves) -> None:
    """On SPSO's scenario (examples/spso) a path of nodes on its terrain's pixels (where the
    bilinear ground is the pixel's value, as MyCost reads H(round(y), round(x))) scores what
    MyCost.m gives, including a climb straight up (a repeated node), and is feasible: its
    nodes are in the band, which SPSO holds at the nodes (``hold: waypoints``). Held all
    along each move (``hold: path``), the second leaves it between its nodes."""
    scenario = load_scenario(SPSO / "spso-benchmark.yaml")
    heights = np.load(SPSO / "chrismas-terrain.npy")
    problem = Problem.from_scenario(scenario)
    x, y = [float(p[0]) for p in nodes], [float(p[1]) for p in nodes]
    ground = [float(heights[int(yi) - 1, int(xi) - 1]) for xi, yi in zip(x, y, strict=True)]
    path = np.array([scenario.start, *[(xi, yi, zi + gi) for xi, yi, zi, gi in
                                       zip(x, y, z_above_ground, ground, strict=True)],
                     scenario.goal])
    metrics = evaluate(problem, path)
    assert metrics.feasible, metrics.violation
    expected = my_cost(x, y, z_above_ground, heights)
    assert metrics.total_cost == pytest.approx(expected, rel=1e-9)
    band = scenario.altitude.model_copy(update={"hold": "path"})
    along = evaluate(Problem.from_scenario(scenario.model_copy(update={"altitude": band})),
                     path)
    assert along.feasible == band_along_moves
    assert along.feasible or "leaves the altitude band [100, 200] above the ground" in (
        along.violation or ""), along.violation


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(2, 1040), st.integers(2, 875),
                          st.floats(100.0, 200.0)), min_size=10, max_size=10))
def test_any_polyline_on_spso_s_pixels_scores_mycost(nodes) -> None:
    """Whatever the nodes (feasible or not: a path through a cylinder is infinite to MyCost
    and infeasible to the evaluator), the evaluator's objective is MyCost's wherever MyCost
    is finite."""
    scenario = load_scenario(SPSO / "spso-benchmark.yaml")
    heights = np.load(SPSO / "chrismas-terrain.npy")
    x, y, z = ([float(n[i]) for n in nodes] for i in range(3))
    expected = my_cost(x, y, z, heights)
    path = np.array([scenario.start,
                     *[(xi, yi, zi + float(heights[int(yi) - 1, int(xi) - 1]))
                       for xi, yi, zi in zip(x, y, z, strict=True)], scenario.goal])
    metrics = evaluate(_spso_problem(), path)
    if math.isfinite(expected):
        assert metrics.total_cost == pytest.approx(expected, rel=1e-9)
    else:
        assert not metrics.feasible


@functools.cache
def _spso_problem() -> Problem:
    return Problem.from_scenario(load_scenario(SPSO / "spso-benchmark.yaml"))


LATTICE_PLANNERS = ["aco-apf", "aco", "astar", "optimal"]


@pytest.mark.parametrize("name", LATTICE_PLANNERS)
@pytest.mark.parametrize(("terms", "changes", "why"), [
    ([{"term": "length"}, {"term": "turn"}], {}, r"terms\[1\] \(turn\) is not a weighted sum"),
    ([{"term": "time"}], {"time_model": "step"}, r"terms\[0\] \(time\) is not a weighted sum"),
])
def test_a_planner_of_the_papers_cost_refuses_an_objective_it_cannot_state(
        name: str, terms: list[dict], changes: dict, why: str) -> None:
    """Turns, and time under the step model (a diagonal move as long as an axis move), are
    not weights on I_T, L and the ascent: refused in one line naming the planners that can
    (``optimal`` and ``aco-apf``, which take corner terms, minimise a turn)."""
    specs = get_planner(name).specs
    if specs.supports_corner_terms and "turn" in why:
        result = get_planner(name).plan(_problem(terms, **changes))
        assert result.ok and set(result.metrics.terms) == {"length", "turn"}
        return
    with pytest.raises(ParameterError, match=why + ".*these minimise any objective: cmaes, "
                                               "de, fa, ga, pso"):
        get_planner(name).plan(_problem(terms, **changes))


@pytest.mark.parametrize(("name", "beside"), [
    ("optimal", ", with danger bands, altitude deviations, turns and climb-angle changes;"),
    ("aco-apf", ", with danger bands, altitude deviations, turns and climb-angle changes;"),
    ("astar", ";"), ("aco", ";")])
def test_a_refused_objective_names_what_else_the_planner_minimises(name: str,
                                                                   beside: str) -> None:
    """Beside the linear sums, the planners that take edge and corner terms minimise danger
    bands, altitude deviations, turns and climb-angle changes, and the refusal says so."""
    with pytest.raises(ParameterError, match="this planner minimises only such sums"
                                             + re.escape(beside)):
        get_planner(name).plan(_problem([{"term": "time"}], time_model="step"))


def test_a_climb_term_on_a_plane_adds_nothing_and_is_not_refused() -> None:
    """On a plane the ascent is always 0, so threat + climb is the threat cost alone."""
    result = get_planner("optimal").plan(_problem([{"term": "threat"}, {"term": "climb"}]))
    assert result.ok and result.metrics.terms["climb"] == 0.0
    assert result.metrics.total_cost == result.metrics.terms["threat"]


def test_a_climb_without_length_is_refused_in_3d() -> None:
    """c · ascent with no weight on L is no w_F (L + climb weight · ascent)."""
    data = _flight_3d(objective={"terms": [{"term": "threat"}, {"term": "climb"}]})
    with pytest.raises(ParameterError, match="charges the ascent must charge the length"):
        get_planner("optimal").plan(Problem.from_scenario(scenario_from_dict(data)))


def test_a_term_of_weight_zero_is_not_refused() -> None:
    result = get_planner("optimal").plan(_problem([{"term": "length"},
                                                   {"term": "turn", "weight": 0.0}]))
    assert result.ok and set(result.metrics.terms) == {"length", "turn"}
    assert result.metrics.total_cost == result.metrics.terms["length"]


def test_a_scaled_paper_cost_gives_the_same_optimum_at_the_scaled_cost() -> None:
    """2 I_T + 2 I_F is searched with every edge cost doubled, exactly (a product by 2 has no
    rounding), so the exact search returns the same path, at twice the cost. (The colony's
    deposit is Q over the cost, so a scaled cost changes its search, as a scaled w_F does.)"""
    plain = get_planner("optimal").plan(Problem.from_scenario(scenario_from_dict(base_dict())))
    doubled = get_planner("optimal").plan(_problem([{"term": "threat", "weight": 2.0},
                                                    {"term": "fuel", "weight": 2.0}]))
    assert plain.ok and doubled.ok
    assert np.array_equal(plain.path.waypoints, doubled.path.waypoints)
    assert doubled.metrics.total_cost == 2.0 * plain.metrics.total_cost
    assert doubled.metrics.terms == {"threat": plain.metrics.threat_cost,
                                     "fuel": plain.metrics.fuel_cost}


def test_optimal_on_length_alone_is_the_lattices_shortest_path_by_dijkstra() -> None:
    """An objective of length alone drops the mobile threats' cost (weight 0): ``optimal``'s
    length is scipy's Dijkstra distance on the same lattice, connectors included."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    problem = _problem([{"term": "length"}], grid={"resolution": 0.5, "frame": "map"})
    result = get_planner("optimal").plan(problem)
    lattice = problem.lattice("map")
    rows, moves = np.nonzero(lattice.neighbors >= 0)
    graph = csr_matrix((lattice.step_length[moves], (rows, lattice.neighbors[rows, moves])),
                       shape=(lattice.size, lattice.size))
    between = dijkstra(graph, indices=lattice.start_node)[lattice.goal_node]
    expected = (between + math.dist(lattice.start, lattice.xy[lattice.start_node])
                + math.dist(lattice.xy[lattice.goal_node], lattice.goal))
    assert result.ok and result.metrics.terms == {"length": result.metrics.length}
    assert result.metrics.length == pytest.approx(expected, rel=1e-12)
    assert result.metrics.threat_cost > 0  # the threat was there, and not avoided at a cost


def test_length_and_climb_are_the_papers_cost_with_that_climb_weight() -> None:
    """In 3-D, L + 3 · ascent (a climb of at least 4 m) is eq. 8 with w_F = 1, a climb weight
    of 3 and no mobile-threat cost: ``optimal`` finds the same path for both statements."""
    stated = _flight_3d(goal=[9.0, 8.0, 6.0], objective={
        "terms": [{"term": "length"}, {"term": "climb", "weight": 3.0}]})
    paper = _flight_3d(goal=[9.0, 8.0, 6.0])
    paper["altitude"] = paper["altitude"] | {"climb_weight": 3.0}
    for threat in paper["mobile_threats"]:
        threat["weight"] = 0.0
    by_objective = get_planner("optimal").plan(Problem.from_scenario(scenario_from_dict(stated)))
    by_paper = get_planner("optimal").plan(Problem.from_scenario(scenario_from_dict(paper)))
    assert by_objective.ok and by_paper.ok
    assert np.array_equal(by_objective.path.waypoints, by_paper.path.waypoints)
    assert by_objective.metrics.total_cost == pytest.approx(by_paper.metrics.total_cost,
                                                            rel=1e-12)


@pytest.mark.parametrize("name", ["pso", "de"])
def test_a_population_planner_minimises_the_objective_it_is_given(name: str) -> None:
    """Told of a danger band around the static threat, the swarm keeps out of it, where the
    same swarm told only of length grazes the rim: the band's path scores lower on the band's
    objective, and its reported cost is that objective's weighted sum."""
    band = [{"term": "length"}, {"term": "danger_band", "width": 1.5, "value": 10.0}]
    banded = _problem(band, mobile_threats=[])
    short = get_planner(name, iterations=40).plan(_problem([{"term": "length"}],
                                                           mobile_threats=[]), seed=2)
    safe = get_planner(name, iterations=40).plan(banded, seed=2)
    assert short.ok and safe.ok
    grazing = evaluate(banded, short.path.waypoints, short.path.times)
    assert safe.metrics.total_cost < grazing.total_cost
    assert safe.metrics.terms["danger_band"] == 0.0 < grazing.terms["danger_band"]
    assert safe.metrics.min_static_clearance >= 1.5 > short.metrics.min_static_clearance
    assert safe.metrics.total_cost == pytest.approx(sum(safe.metrics.terms.values()))


@pytest.mark.parametrize(("objective", "message"), [
    ({"terms": [{"term": "speed"}]}, "objective.terms[0]"),
    ({"terms": []}, "objective.terms"),
    ({"terms": [{"term": "length"}, {"term": "length"}]}, "'length' is used twice"),
    ({"terms": [{"term": "turn", "threshold_deg": 180}]},
     "objective.terms[0].threshold_deg: Input should be less than 180"),
    ({"terms": [{"term": "altitude_deviation", "reference": 2.0}]}, "needs the scenario's "
                                                                    "altitude block"),
    ({"terms": [{"term": "length", "weight": -1}]}, "objective.terms[0].weight: Input should be"),
    ({"terms": [{"term": "turn", "excess": "yes"}]}, "objective.terms[0].excess: Input should be"),
])
def test_a_bad_objective_is_one_line_naming_the_field(objective, message) -> None:
    data = copy.deepcopy(base_dict()) | {"objective": objective}
    with pytest.raises(ScenarioError) as caught:
        scenario_from_dict(data)
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_ground_reference_needs_terrain() -> None:
    data = _flight_3d(objective={"terms": [{"term": "altitude_deviation", "reference": 2.0,
                                            "above": "ground"}]})
    with pytest.raises(ScenarioError, match=r"objective.terms\[0\].above: ground needs the "
                                            "scenario's terrain"):
        scenario_from_dict(data)


def test_plan_reports_the_terms_and_refuses_in_one_line(tmp_path, capsys) -> None:
    import json

    import yaml

    data = copy.deepcopy(base_dict()) | {"objective": {"terms": [{"term": "length"}]}}
    file = tmp_path / "s.yaml"
    file.write_text(yaml.safe_dump(data))
    code, out, _ = run(["plan", str(file), "--planner", "de", "--json"], capsys)
    metrics = json.loads(out)["metrics"]
    assert code == 0 and metrics["terms"] == {"length": metrics["total_cost"]}
    code, out, _ = run(["plan", str(file), "--planner", "aco-apf", "--json"], capsys)
    assert code == 0 and set(json.loads(out)["metrics"]["terms"]) == {"length"}
    data["objective"]["terms"].append({"term": "turn"})
    file.write_text(yaml.safe_dump(data))
    code, _, err = run(["plan", str(file), "--planner", "aco"], capsys)
    assert code == 2 and err.count("\n") == 1 and "(turn) is not a weighted sum" in err
