"""The colony's local search during a run (``local_search``): what it offers is scored as the
evaluator scores it, it runs at its iterations, keeps the planner contract and is refused
without a corridor."""

from __future__ import annotations

import time

import numpy as np
import pytest

from uavplan import bundled_scenario, load_scenario
from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import evaluate
from uavplan.planners import get_planner
from uavplan.planners.base import Termination, TerminationClock, lattice_frame, lattice_path
from uavplan.planners.colony.engine import _walk_spec
from uavplan.planners.colony.kernels import (
    BEST_COST,
    BEST_KEY,
    BEST_LENGTH,
    HISTORY_FIELDS,
    new_colony_state,
    offer_best,
    run_iterations,
)
from uavplan.planners.exact.search import Optimal, corridor_optimum
from uavplan.world.core import Problem


def _colony(name: str, iterations: int):
    """An ``aco-apf`` run's spec and state on bundled ``name`` after ``iterations``."""
    problem = Problem.from_scenario(load_scenario(bundled_scenario(name)))
    planner = get_planner("aco-apf")
    frame = lattice_frame(planner.params.frame, planner.default_frame)
    lattice = problem.lattice(frame)
    setup = planner.setup(problem, lattice, problem.goal_distance(frame))
    spec = _walk_spec(setup, problem, planner.params, 0)
    state = new_colony_state(spec, 10, 1.0, 3)
    run_iterations(spec, state, iterations, np.zeros((iterations, len(HISTORY_FIELDS))))
    return problem, lattice, setup, spec, state


@pytest.mark.parametrize("name", ["paper-set1-mixed", "paper-set3-mobile"])
def test_an_offered_path_is_scored_as_the_evaluator_scores_it(name: str) -> None:
    """The lattice optimum offered to a colony that has walked a few iterations becomes its
    best-so-far, with the evaluator's length and total cost of that path; offered again, or
    a path no better, it changes nothing."""
    problem, lattice, setup, spec, state = _colony(name, 3)
    walked = state.best.copy()
    expanded = Optimal(frame=lattice.frame, max_steps=spec.max_steps).space_time_problem(problem)
    nodes, _ = corridor_optimum(problem, expanded, np.array([lattice.start_node]), 10_000,
                                TerminationClock(Termination(), time.perf_counter()))
    moves = lattice.move_directions(nodes)
    assert offer_best(spec, state, nodes, moves)
    path = lattice_path(lattice, nodes, problem.scenario, setup.step_dt)
    metrics = evaluate(problem, path.waypoints, path.times)
    assert state.best[BEST_COST] == pytest.approx(metrics.total_cost, rel=1e-12)
    assert state.best[BEST_LENGTH] == pytest.approx(metrics.length, rel=1e-12)
    assert state.best[BEST_KEY] < walked[BEST_KEY]
    offered = state.best.copy()
    assert not offer_best(spec, state, nodes, moves)
    assert np.array_equal(state.best, offered)


def test_the_local_search_runs_at_its_iterations_and_keeps_the_contract() -> None:
    """Every ``local_search`` iterations one search, counted in its stats; the run is the same
    twice with one seed, its best cost never rises, and success means feasible."""
    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mixed")))
    planner = get_planner("aco-apf", iterations=60, corridor=2, local_search=20)
    first, second = planner.plan(problem, seed=4), planner.plan(problem, seed=4)
    assert first.ok and first.metrics.feasible
    extras = first.stats.extras
    assert extras["local_search_runs"] == 3
    assert 0 <= extras["local_search_improved"] <= 3 and extras["local_search_s"] > 0
    assert np.array_equal(first.path.waypoints, second.path.waypoints)
    best = np.array(first.history["best_cost"], dtype=float)
    assert np.all(np.diff(best[np.isfinite(best)]) <= 0)


def test_a_local_search_without_a_corridor_is_refused() -> None:
    with pytest.raises(ParameterError, match="local_search needs corridor > 0"):
        get_planner("aco-apf", local_search=10)
