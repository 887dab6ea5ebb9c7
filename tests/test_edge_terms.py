"""`optimal` and `aco-apf` on objectives with subpath and waypoint terms (danger bands,
altitude deviations): `optimal` the exact minimum on its lattice, against Dijkstra on edge
weights computed here by hand, and with mobile threats no costlier than the paper's optimum;
the colony ranks its ants by the evaluator's total and pays less band when the band weighs
more; a planner of edge terms that does not declare corner terms refuses them (`optimal` and
`aco-apf` take them: tests/test_corner_terms.py)."""

from __future__ import annotations

import copy
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from conftest import base_dict
from uavplan import ParameterError, evaluate
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.colony.aco import ACOAPF
from uavplan.world.core import Problem

#: The tiny scenario's static threat: centre and rim (radius 1, uav.radius 0).
CENTRE, RIM = np.array([5.0, 4.5]), 1.0
BAND = {"term": "danger_band", "width": 3.0, "value": 0.4}


def _problem(terms: list[dict], *, three_d: bool, mobile: bool = False,
             frame: str = "aligned") -> Problem:
    """The tiny scenario with ``terms``; on the map frame its start and goal lie between the
    lattice's nodes, so that connectors join them."""
    data = copy.deepcopy(base_dict())
    if not mobile:
        data["mobile_threats"] = []
    if frame == "map":
        data["grid"] = {"resolution": 0.5, "frame": "map"}
        data["start"], data["goal"] = [1.2, 1.1], [8.9, 7.8]
    if three_d:
        data["altitude"] = {"min": 1.0, "max": 5.0, "resolution": 1.0}
        data["start"], data["goal"] = [*data["start"], 2.0], [*data["goal"], 2.0]
    data["objective"] = {"terms": terms}
    return Problem.from_scenario(scenario_from_dict(data))


def _distances_to_centre(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Horizontal distance from the threat's centre to each segment [a, b] (to a for a move
    straight up or down)."""
    ab, ac = b[:, :2] - a[:, :2], CENTRE - a[:, :2]
    squared = (ab * ab).sum(axis=1)
    along = np.clip((ac * ab).sum(axis=1) / np.where(squared > 0, squared, 1.0), 0.0, 1.0)
    return np.hypot(*(ac - ab * along[:, None]).T)


def _move_weights(a: np.ndarray, b: np.ndarray, deviation_weight: float) -> np.ndarray:
    """Each move a → b: its length, the band's value · (1 − gap / width) within the band, and
    ``deviation_weight`` · |z − 4| at the point it arrives at."""
    weight = np.linalg.norm(b - a, axis=1)
    gap = np.maximum(_distances_to_centre(a, b) - RIM, 0.0)
    weight += np.where(gap <= BAND["width"], BAND["value"] * (1 - gap / BAND["width"]), 0.0)
    return weight + deviation_weight * np.abs(b[:, 2] - 4.0)


def _hand_dijkstra(problem: Problem, deviation_weight: float) -> float:
    """The cheapest lattice path by scipy's Dijkstra on :func:`_move_weights`, with the
    connectors from S to its node and from the goal's node to D where S and D are not nodes
    (the goal itself is no interior waypoint: its arrival is not charged)."""
    lattice = problem.lattice()
    points = lattice.positions
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    tail, move = np.nonzero(lattice.neighbors >= 0)
    head = lattice.neighbors[tail, move]
    weight = _move_weights(points[tail], points[head], deviation_weight)
    graph = csr_matrix((weight, (tail, head)), shape=(len(points), len(points)))
    total = dijkstra(graph, indices=lattice.start_node)[lattice.goal_node]
    start, goal = (np.append(p, 0.0)[:3][None, :] for p in (lattice.start, lattice.goal))
    first, last = points[[lattice.start_node]], points[[lattice.goal_node]]
    if np.linalg.norm(first - start) > 1e-12:
        total += _move_weights(start, first, deviation_weight)[0]
    if np.linalg.norm(goal - last) > 1e-12:
        total += _move_weights(last, goal, deviation_weight)[0] - deviation_weight * abs(
            goal[0, 2] - 4.0)
    else:
        total -= deviation_weight * abs(last[0, 2] - 4.0)
    return float(total)


@pytest.mark.parametrize("frame", ["aligned", "map"])
@pytest.mark.parametrize("three_d", [False, True])
def test_optimal_is_the_lattice_minimum_of_length_danger_band_and_deviation(three_d,
                                                                             frame) -> None:
    terms = [{"term": "length"}, BAND]
    deviation = 0.5 if three_d else 0.0
    if three_d:
        terms.append({"term": "altitude_deviation", "reference": 4.0, "weight": deviation})
    problem = _problem(terms, three_d=three_d, frame=frame)
    result = get_planner("optimal").plan(problem)
    assert result.ok and result.metrics.feasible
    assert result.metrics.terms["danger_band"] > 0  # the optimum pays the band here
    assert result.metrics.total_cost == pytest.approx(_hand_dijkstra(problem, deviation),
                                                      rel=1e-12)
    shortest = get_planner("optimal").plan(_problem([{"term": "length"}], three_d=three_d,
                                                    frame=frame))
    scored = evaluate(problem, shortest.path.waypoints)
    assert result.metrics.total_cost < scored.total_cost  # it did trade length for the band


def test_with_mobile_threats_optimal_adds_the_band_to_the_papers_cost() -> None:
    """The paper's threat and fuel costs plus a danger band: the optimum is no costlier, by
    that objective, than the paper's optimum path, and it pays less band."""
    terms = [{"term": "threat"}, {"term": "fuel"}, {**BAND, "value": 2.0}]
    problem = _problem(terms, three_d=False, mobile=True)
    result = get_planner("optimal").plan(problem)
    paper = get_planner("optimal").plan(_problem([{"term": "threat"}, {"term": "fuel"}],
                                                 three_d=False, mobile=True))
    scored = evaluate(problem, paper.path.waypoints, paper.path.times)
    assert result.ok and result.metrics.feasible
    assert result.metrics.total_cost <= scored.total_cost + 1e-9
    assert result.metrics.terms["danger_band"] < scored.terms["danger_band"]


def test_extras_of_zero_change_nothing() -> None:
    """A band whose value is 0 puts the extras in the search, all zero: the path, its times
    and its cost are those of the weighted paper cost alone, bit for bit."""
    paper = [{"term": "threat"}, {"term": "fuel", "weight": 2.0}]
    weighted = _problem(paper, three_d=False, mobile=True)
    zero_band = _problem([*paper, {**BAND, "value": 0.0}], three_d=False, mobile=True)
    first, second = (get_planner("optimal").plan(p) for p in (weighted, zero_band))
    assert np.array_equal(first.path.waypoints, second.path.waypoints)
    assert np.array_equal(first.path.times, second.path.times)
    assert first.metrics.total_cost == second.metrics.total_cost


@pytest.mark.parametrize("three_d", [False, True])
@pytest.mark.parametrize("mobile", [False, True])
def test_the_colony_ranks_its_ants_by_the_evaluators_total(three_d: bool, mobile: bool) -> None:
    """With a danger band (and an altitude deviation in 3-D), the colony's own cost of its
    best path, the key its ants are ranked and rewarded by (the history's ``best_cost``), is
    the evaluator's total of the path it returns; `optimal` on the same lattice is no
    costlier."""
    terms = [{"term": "threat"}, {"term": "fuel"}, BAND]
    if three_d:
        terms.append({"term": "altitude_deviation", "reference": 4.0, "weight": 0.5})
    problem = _problem(terms, three_d=three_d, mobile=mobile)
    result = get_planner("aco-apf", iterations=30, corridor=0).plan(problem, seed=5)
    assert result.ok and result.metrics.feasible
    assert result.metrics.terms["danger_band"] > 0
    assert result.history["best_cost"][-1] == pytest.approx(result.metrics.total_cost,
                                                            rel=1e-12)
    floor = get_planner("optimal", frame="aligned").plan(problem)
    assert floor.metrics.total_cost <= result.metrics.total_cost + 1e-9


def test_the_colony_pays_less_band_when_the_band_weighs_more() -> None:
    """The same seed with the band weighed 0 and 20: the heavier band's path pays less of it,
    and less of it than the light one's path would by the heavier objective."""
    def problem(weight: float) -> Problem:
        return _problem([{"term": "threat"}, {"term": "fuel"}, {**BAND, "weight": weight}],
                        three_d=False, mobile=True)
    light, heavy = (get_planner("aco-apf", iterations=60, corridor=0).plan(problem(w), seed=2)
                    for w in (0.0, 20.0))
    assert light.ok and heavy.ok
    assert heavy.metrics.terms["danger_band"] < light.metrics.terms["danger_band"]
    rescored = evaluate(problem(20.0), light.path.waypoints, light.path.times)
    assert heavy.metrics.total_cost < rescored.total_cost


def test_the_colonys_corridor_shares_its_move_extras_and_its_memory_check_counts_them(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The objective's move extras (a float64 per node and move) are computed once per run,
    for the ants and the corridor search alike; the colony's memory check leaves that much
    less room than for the same lattice without them, and refuses, naming the objective, a
    run whose lattice fits the budget but not with its extras beside it."""
    from uavplan.planners.colony import engine
    from uavplan.planners.exact import search

    calls: list[int] = []
    rooms: list[int] = []
    extras, check = search.move_extras, engine._check_ant_memory

    def counted(*args: Any, **kwargs: Any) -> search.MoveExtras:
        found = extras(*args, **kwargs)
        calls.append(found.moves.size)
        return found

    def recorded(*args: Any, **kwargs: Any) -> int:
        rooms.append(check(*args, **kwargs))
        return rooms[-1]

    band = _problem([{"term": "threat"}, {"term": "fuel"}, BAND], three_d=False)
    plain = _problem([{"term": "threat"}, {"term": "fuel"}], three_d=False)
    planner = get_planner("aco-apf", iterations=5, corridor=2, local_search=2)
    for problem in (band, plain):  # the kernels' preparation, on problems of its own
        planner.plan(problem, seed=3)
    monkeypatch.setattr(search, "move_extras", counted)
    monkeypatch.setattr("uavplan.planners.colony.aco.move_extras", counted)
    monkeypatch.setattr(engine, "_check_ant_memory", recorded)
    monkeypatch.setattr(engine, "memory_budget", lambda: 2**40)
    runs = [planner.plan(problem, seed=3) for problem in (band, plain)]
    assert all(r.ok for r in runs) and "corridor_rounds" in runs[0].stats.extras
    lattice = band.lattice("aligned")
    # with the band: the colony's, shared; without it: no extras, the colony's and the
    # search's own
    assert calls == [lattice.neighbors.size, 1, 1]
    assert rooms[1] - rooms[0] == 8 * lattice.neighbors.size - 8
    beside = lattice.size * lattice.node_bytes + 4 * lattice.neighbors.size
    monkeypatch.setattr(engine, "memory_budget", lambda: beside)
    with pytest.raises(ParameterError, match=r"objective: the lattice of .* move extras"):
        planner.plan(band, seed=3)
    with pytest.raises(ParameterError, match="ants: 50 ants of"):  # the lattice alone fits
        planner.plan(plain, seed=3)


class _EdgeTermsOnly(ACOAPF):
    """A third party's colony that searches edge terms and declares no corner terms."""

    specs = replace(ACOAPF.specs, supports_corner_terms=False)


def test_a_planner_of_edge_terms_only_refuses_a_corner_term() -> None:
    problem = _problem([{"term": "length"}, {"term": "turn", "threshold_deg": 30.0}],
                       three_d=False)
    with pytest.raises(ParameterError, match=r"terms\[1\] \(turn\) is charged at corners"):
        _EdgeTermsOnly().plan(problem)


@pytest.mark.parametrize(("planner", "term", "why"), [
    ("astar", BAND, "only such sums"),
    ("aco", BAND, "only such sums")])
def test_terms_a_planner_cannot_search_are_refused(planner, term, why) -> None:
    problem = _problem([{"term": "length"}, term], three_d=False)
    with pytest.raises(ParameterError, match=why):
        get_planner(planner).plan(problem)
