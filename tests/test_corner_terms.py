"""Objectives with corner terms (turn, climb-angle change). `optimal`: the exact minimum over
every walk of its lattice, against brute force that scores each walk with the evaluator; the
search's own cost equals the evaluator's on its path, with mobile threats and waits too.
`aco-apf`: an ant's score of any walk is the evaluator's, and a heavier turn weight turns
less."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from conftest import base_dict
from uavplan import bundled_scenario, evaluate, load_scenario
from uavplan.model.objective import CORNER_KINDS, Objective
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import lattice_path
from uavplan.planners.colony.corners import corner_walk, path_corner_cost
from uavplan.planners.exact.corners import corner_table
from uavplan.world.core import Problem

TURN = {"term": "turn", "threshold_deg": 30.0, "weight": 0.02}
CLIMB = {"term": "climb_angle_change", "threshold_deg": 30.0, "weight": 0.02}
#: Lighter corner weights for the 3-D brute force (a longer bound would take minutes); the
#: optima it checks climb straight up between horizontal moves, and after the last one.
LIGHT = [{**TURN, "weight": 0.005}, {**CLIMB, "weight": 0.005}]


def _problem(terms: list[dict], *, three_d: bool, start: list[float], goal: list[float],
             static: bool = True, hover: bool = False, frame: str = "map",
             origin: tuple[float, float] = (0.0, 0.0), time_model: str = "step") -> Problem:
    """A 3 m × 2 m map at 1 m (4 × 3 nodes; with altitude 1–3 m, 3 levels) with ``terms``, on
    the lattice ``frame``, the map's lower-left corner at ``origin`` (start and goal given
    from it) and ``time_model``."""
    data = copy.deepcopy(base_dict())
    x0, y0 = origin
    data["map"] = {"xmin": x0, "xmax": x0 + 3.0, "ymin": y0, "ymax": y0 + 2.0}
    data["grid"] = {"resolution": 1.0, "frame": frame}
    start = [start[0] + x0, start[1] + y0, *start[2:]]
    goal = [goal[0] + x0, goal[1] + y0, *goal[2:]]
    data["static_threats"] = []
    data["mobile_threats"] = [] if static else [
        {"center": [1.5, -1.0], "velocity": [0.0, 0.5], "radius": 1.0}]
    data["start"], data["goal"] = start, goal
    data["time_model"] = time_model
    if three_d:
        data["altitude"] = {"min": 1.0, "max": 3.0, "resolution": 1.0}
    if hover:
        data["uav"]["can_hover"] = True
    data["objective"] = {"terms": terms}
    return Problem.from_scenario(scenario_from_dict(data))


def _walks(problem: Problem, bound: float):
    """Every lattice walk (nodes may repeat) from the start node to the goal node whose
    length is under ``bound``, as (nodes, evaluator metrics of its path)."""
    lattice = problem.lattice()
    step_dt = problem.step_times(lattice)
    stack = [([lattice.start_node], 0.0)]
    while stack:
        nodes, length = stack.pop()
        last = nodes[-1]
        if last == lattice.goal_node:
            path = lattice_path(lattice, np.array(nodes), problem.scenario, step_dt)
            yield np.array(nodes), evaluate(problem, path.waypoints, path.times)
        for d, j in enumerate(lattice.neighbors[last]):
            if j >= 0 and length + lattice.step_length[d] < bound:
                stack.append(([*nodes, int(j)], length + float(lattice.step_length[d])))


def _cheapest_walk(problem: Problem, bound: float) -> float:
    """The least evaluator total over every lattice walk under ``bound`` (each term is ≥ 0
    and the objective weighs the length 1, so no cheaper walk is longer)."""
    return min((metrics.total_cost for _, metrics in _walks(problem, bound)
                if metrics.feasible), default=math.inf)


@pytest.mark.parametrize(("three_d", "start", "goal", "terms"), [
    (False, [0.0, 0.0], [3.0, 2.0], [{"term": "length"}, TURN]),
    (False, [0.0, 1.0], [3.0, 0.0], [{"term": "length"}, {**TURN, "excess": True}]),
    (True, [0.0, 0.0, 1.0], [2.0, 1.0, 3.0], [{"term": "length"}, *LIGHT]),
    (True, [1.0, 0.0, 1.0], [1.0, 1.0, 3.0], [{"term": "length"}, *LIGHT]),
    (True, [0.0, 1.0, 1.0], [2.0, 1.0, 3.0], [{"term": "length"}, *LIGHT]),
    (True, [0.5, 0.5, 1.0], [0.5, 0.5, 3.0], [{"term": "length"}, *LIGHT]),
])
def test_optimal_is_the_cheapest_walk_with_corner_terms(three_d, start, goal, terms) -> None:
    problem = _problem(terms, three_d=three_d, start=start, goal=goal)
    result = get_planner("optimal").plan(problem)
    assert result.ok and result.metrics.feasible
    assert result.stats.extras["exact"]
    assert result.metrics.total_cost == pytest.approx(result.stats.extras["search_cost"],
                                                      rel=1e-12)
    brute = _cheapest_walk(problem, result.metrics.total_cost + 1e-9)
    assert result.metrics.total_cost == pytest.approx(brute, rel=1e-12)


def test_straight_up_from_a_start_between_levels_on_a_moved_map() -> None:
    """The aligned frame on a map far from the origin, the start and goal between altitude
    levels (vertical connectors, which keep a last-bit horizontal offset in map coordinates)
    and the distance time model: still the cheapest walk, at the evaluator's cost."""
    problem = _problem([{"term": "length"}, *LIGHT], three_d=True, start=[0.3, 0.4, 1.5],
                       goal=[2.6, 1.7, 2.5], frame="aligned", origin=(1234.567, -89.01),
                       time_model="distance")
    result = get_planner("optimal").plan(problem)
    assert result.ok and result.stats.extras["exact"]
    assert result.metrics.total_cost == pytest.approx(result.stats.extras["search_cost"],
                                                      rel=1e-12)
    brute = _cheapest_walk(problem, result.metrics.total_cost + 1e-9)
    assert result.metrics.total_cost == pytest.approx(brute, rel=1e-12)


def test_the_optimum_turns_once_where_the_shortest_path_may_zigzag() -> None:
    """From node (0.5, 0.5) to node (7.5, 3.5) on a 1 m lattice no path keeps one heading,
    and lattice turns are multiples of 45°: the optimum of length + 0.02 per degree turned
    over 30° is a shortest path (3 diagonals, 4 axis steps) with one 45° turn, 3√2 + 4 + 0.9
    (hand-computed); a shortest path that zigzags scores more."""
    data = copy.deepcopy(base_dict())
    data.update(static_threats=[], mobile_threats=[], start=[0.5, 0.5], goal=[7.5, 3.5],
                grid={"resolution": 1.0, "frame": "map"},
                objective={"terms": [{"term": "length"}, TURN]})
    problem = Problem.from_scenario(scenario_from_dict(data))
    result = get_planner("optimal").plan(problem)
    assert result.metrics.terms["turn"] == pytest.approx(45.0)
    assert result.metrics.total_cost == pytest.approx(3 * math.sqrt(2) + 4 + 0.9, rel=1e-12)
    zigzag = np.array([[0.5, 0.5], [1.5, 1.5], [2.5, 1.5], [3.5, 2.5], [4.5, 2.5], [5.5, 3.5],
                       [7.5, 3.5]])
    scored = evaluate(problem, zigzag)
    assert scored.length == pytest.approx(result.metrics.length)
    assert scored.total_cost > result.metrics.total_cost + 1.0


@pytest.mark.parametrize("hover", [False, True])
def test_with_mobile_threats_the_search_cost_is_the_evaluators(hover) -> None:
    """Time matters (a threat crosses the map; a UAV that hovers may wait): the search's
    cost of its path equals the evaluator's, and no path the paper's optimum flies is
    cheaper by the objective."""
    terms = [{"term": "threat"}, {"term": "fuel"}, TURN, CLIMB]
    args = {"three_d": True, "start": [0.0, 0.0, 1.0], "goal": [3.0, 2.0, 2.0],
            "static": False, "hover": hover}
    problem = _problem(terms, **args)
    result = get_planner("optimal").plan(problem)
    assert result.ok and result.metrics.feasible
    assert result.metrics.total_cost == pytest.approx(result.stats.extras["search_cost"],
                                                      rel=1e-12)
    paper = get_planner("optimal").plan(_problem(terms[:2], **args))
    scored = evaluate(problem, paper.path.waypoints, paper.path.times)
    assert result.metrics.total_cost <= scored.total_cost + 1e-12


@pytest.mark.parametrize(("three_d", "start", "goal", "terms", "bound", "frame"), [
    (False, [0.0, 0.0], [3.0, 2.0], [{"term": "length"}, TURN], 5.5, "map"),
    (False, [0.0, 1.0], [3.0, 0.0], [{"term": "length"}, {**TURN, "excess": True}], 5.5, "map"),
    (False, [0.2, 0.3], [2.9, 1.6], [{"term": "length"}, TURN], 6.0, "aligned"),
    (True, [0.0, 0.0, 1.0], [2.0, 1.0, 3.0], [{"term": "length"}, TURN, CLIMB], 5.0, "map"),
    (True, [0.5, 0.5, 1.0], [0.5, 0.5, 3.0], [{"term": "length"}, TURN, CLIMB], 4.5, "map"),
    (True, [0.5, 0.5, 1.5], [1.5, 0.5, 2.5], [{"term": "length"}, TURN, CLIMB], 4.5, "map"),
    (True, [0.3, 0.4, 1.5], [2.6, 1.7, 2.5], [{"term": "length"}, TURN, CLIMB], 4.5, "map"),
    (True, [0.3, 0.4, 1.5], [2.6, 1.7, 2.5], [{"term": "length"}, TURN, CLIMB], 4.5,
     "aligned"),
])
def test_an_ants_corner_score_of_every_walk_is_the_evaluators(three_d, start, goal, terms,
                                                              bound, frame) -> None:
    """The colony's score of a walk's corners (the automaton walked along it, each run
    without a horizontal projection on the promise of the move that ends it) equals the
    evaluator's weighted corner terms on every walk under ``bound``: straight up and down
    between and after horizontal moves, repeated nodes, connectors off the lattice and
    straight up to it, both frames."""
    problem = _problem(terms, three_d=three_d, start=start, goal=goal, frame=frame)
    lattice = problem.lattice()
    corners = corner_walk(corner_table(problem, lattice), lattice.neighbors.shape[1])
    weights = {t["term"]: t["weight"] for t in terms if t["term"] in CORNER_KINDS}
    checked = 0
    for nodes, metrics in _walks(problem, bound):
        expected = sum(w * metrics.terms[kind] for kind, w in weights.items())
        moves = lattice.move_directions(nodes)
        assert path_corner_cost(moves, len(nodes), corners) == pytest.approx(
            expected, rel=1e-12, abs=1e-12)
        checked += 1
    assert checked > 20


def _bundled(name: str, terms: list[dict]) -> Problem:
    """The bundled scenario ``name`` with an objective of ``terms``."""
    scenario = load_scenario(bundled_scenario(name))
    return Problem.from_scenario(scenario.model_copy(update={
        "objective": Objective.model_validate({"terms": terms})}))


@pytest.mark.parametrize("name", ["paper-set1-mixed", "paper-set3-mixed-3d"])
@pytest.mark.parametrize("local_search", [0, 5])
def test_the_colony_ranks_its_ants_by_the_evaluators_total_with_corners(name, local_search
                                                                        ) -> None:
    """Among mobile threats, in 2-D and 3-D, with and without the local search (whose paths
    `offer_best` scores): the colony's own cost of its best path (the history's
    ``best_cost``, which its ants are ranked and rewarded by) is the evaluator's total,
    corner terms included, on a path that turns and pays threat cost."""
    problem = _bundled(name, [{"term": "threat"}, {"term": "fuel"}, TURN, CLIMB])
    params = {"corridor": 2 if local_search else 0, "local_search": local_search}
    result = get_planner("aco-apf", ants=10, iterations=30, **params).plan(problem, seed=3)
    assert result.ok and result.metrics.feasible
    assert result.metrics.terms["turn"] > 0 and result.metrics.terms["threat"] > 0
    assert result.history["best_cost"][-1] == pytest.approx(result.metrics.total_cost,
                                                            rel=1e-12)
    if local_search:
        assert result.stats.extras["local_search_improved"] >= 1


def test_a_heavier_turn_weight_turns_less_and_the_corridor_finds_the_optimum() -> None:
    """On the paper's first scenario, seeds 1–3: with turns weighed 0.5 a degree, the
    colony's path turns less than its path without the term, and costs less by that
    objective; with its corridor search (exact for corners) it reaches `optimal`'s cost."""
    def problem(weight: float) -> Problem:
        return _bundled("paper-set1-mixed", [{"term": "threat"}, {"term": "fuel"},
                                             {"term": "turn", "weight": weight}])

    blind, turns = problem(0.0), problem(0.5)
    floor = get_planner("optimal").plan(turns).metrics.total_cost
    for seed in (1, 2, 3):
        plain = get_planner("aco-apf", ants=30, iterations=150, corridor=0).plan(blind,
                                                                                 seed=seed)
        weighed = get_planner("aco-apf", ants=30, iterations=150, corridor=0).plan(turns,
                                                                                   seed=seed)
        assert weighed.metrics.terms["turn"] < plain.metrics.terms["turn"]
        rescored = evaluate(turns, plain.path.waypoints, plain.path.times)
        assert weighed.metrics.total_cost < rescored.total_cost
        mended = get_planner("aco-apf", ants=30, iterations=150, corridor=3).plan(turns,
                                                                                   seed=seed)
        assert mended.metrics.total_cost == pytest.approx(floor, rel=1e-9)


def test_a_colony_run_builds_its_corner_table_once(monkeypatch) -> None:
    """The colony's corridor and local searches take the corner table the ants walk with,
    rather than building it again; a table of another lattice is refused."""
    import uavplan.planners.colony.aco as aco_module
    import uavplan.planners.exact.search as search_module

    built = []

    def counted(problem, lattice):
        built.append(lattice.size)
        return corner_table(problem, lattice)

    monkeypatch.setattr(aco_module, "corner_table", counted)
    monkeypatch.setattr(search_module, "corner_table", counted)
    problem = _bundled("paper-set1-mixed", [{"term": "threat"}, {"term": "fuel"}, TURN])
    result = get_planner("aco-apf", ants=10, iterations=10, corridor=2,
                         local_search=5).plan(problem, seed=1)
    assert result.ok and result.stats.extras["local_search_runs"] >= 1
    assert built.count(problem.lattice().size) == 1  # the others: the kernels' tiny twins
    volumes = _bundled("paper-set1-mixed-3d", [{"term": "threat"}, {"term": "fuel"}, TURN])
    with pytest.raises(ValueError, match="corner table of another lattice"):
        get_planner("optimal").space_time_problem(
            problem, corners=corner_table(volumes, volumes.lattice()))
