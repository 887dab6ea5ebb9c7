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
    run_iterations(spec, state, iterations, np.zeros((iterations, len(HISTORY_FIELDS))), None)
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
    assert offer_best(spec, state, nodes, moves, None)
    path = lattice_path(lattice, nodes, problem.scenario, setup.step_dt)
    metrics = evaluate(problem, path.waypoints, path.times)
    assert state.best[BEST_COST] == pytest.approx(metrics.total_cost, rel=1e-12)
    assert state.best[BEST_LENGTH] == pytest.approx(metrics.length, rel=1e-12)
    assert state.best[BEST_KEY] < walked[BEST_KEY]
    offered = state.best.copy()
    assert not offer_best(spec, state, nodes, moves, None)
    assert np.array_equal(state.best, offered)


def test_the_local_search_runs_at_its_iterations_and_keeps_the_contract() -> None:
    """Every ``local_search`` iterations one search, counted in its stats; on this map and seed
    two of them give a new best-so-far, each seen in the history as a drop at a search's
    iteration; the run is the same twice with one seed, its best cost never rises, and
    success means feasible."""
    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mixed")))
    planner = get_planner("aco-apf", iterations=60, corridor=2, local_search=20)
    first, second = planner.plan(problem, seed=4), planner.plan(problem, seed=4)
    assert first.ok and first.metrics.feasible
    extras = first.stats.extras
    assert extras["local_search_runs"] == 3 and extras["local_search_improved"] == 2
    assert np.array_equal(first.path.waypoints, second.path.waypoints)
    best = np.array(first.history["best_cost"], dtype=float)
    assert np.all(np.diff(best[np.isfinite(best)]) <= 0)
    drops = {i + 1 for i in range(1, len(best)) if best[i] < best[i - 1]}
    assert len(drops & {20, 40, 60}) >= extras["local_search_improved"]


@pytest.mark.parametrize("callback", [None, lambda info: None])
def test_stagnation_stops_a_run_that_searches_or_reports_every_iteration(callback) -> None:
    """Stagnation ends the run whether the iterations run in chunks, one at a time for a
    local search at every iteration, or one at a time for a callback."""
    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mixed")))
    params = {"corridor": 2, "local_search": 1} if callback is None else {}
    result = get_planner("aco-apf", iterations=300, stagnation=10, **params).plan(
        problem, seed=1, callback=callback)
    assert result.stats.termination == "stagnation" and result.stats.iterations < 300


def test_a_uav_that_can_hover_searches_without_waits_during_the_run() -> None:
    """The local search hands the colony wait-free paths only; the end-of-run corridor may
    still add the waits that pay. The result is feasible."""
    scenario = load_scenario(bundled_scenario("paper-set3-mobile"))
    scenario = scenario.model_copy(update={"uav": scenario.uav.model_copy(
        update={"can_hover": True})})
    result = get_planner("aco-apf", iterations=40, corridor=2, local_search=10).plan(
        Problem.from_scenario(scenario), seed=2)
    assert result.ok and result.metrics.feasible
    assert result.stats.extras["local_search_runs"] == 4


def test_a_local_search_without_a_corridor_is_refused() -> None:
    with pytest.raises(ParameterError, match="local_search needs corridor > 0"):
        get_planner("aco-apf", local_search=10, corridor=0)


@pytest.mark.parametrize("when", ["building", "searching"])
def test_ctrl_c_in_the_end_of_run_corridor_search_keeps_the_ants_path(monkeypatch, when: str
                                                                      ) -> None:
    """Ctrl-C while the default corridor search builds its problem or searches ends the run
    as cancelled with the ants' best path (feasible), not with a KeyboardInterrupt out of
    ``plan``."""
    from uavplan.planners.colony import engine

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    target = "_space_time" if when == "building" else "corridor_optimum"
    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    walked = get_planner("aco-apf", iterations=20, corridor=0).plan(problem, seed=1)
    planner = get_planner("aco-apf", iterations=20)
    planner.plan(problem, seed=1)  # kernels ready before the interrupt is planted
    monkeypatch.setattr(engine, target, interrupted)
    result = planner.plan(problem, seed=1)
    assert result.status.value == "cancelled" and result.stats.termination == "cancelled"
    assert result.metrics.feasible
    assert np.array_equal(result.path.waypoints, walked.path.waypoints)


def test_the_corridor_search_stores_no_more_states_than_the_memory_budget_leaves(monkeypatch
                                                                                 ) -> None:
    """The end-of-run corridor search may store only the states the memory budget leaves
    beside the colony's lattice and ants. With room for ten, it stops at once and the run
    keeps the ants' own path; with the machine's budget it mends it."""
    from uavplan.planners.colony import engine
    from uavplan.planners.exact.search import STATE_BYTES

    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    walked = get_planner("aco-apf", iterations=20, corridor=0).plan(problem, seed=1)
    mended = get_planner("aco-apf", iterations=20).plan(problem, seed=1)
    assert mended.stats.extras["corridor_rounds"] >= 1
    assert mended.stats.extras["corridor_max_states"] > 10_000  # any machine has the room
    assert mended.metrics.total_cost < walked.metrics.total_cost
    check = engine._check_ant_memory

    def room_for_ten_states(*args: object) -> int:
        check(*args)
        return 10 * STATE_BYTES

    monkeypatch.setattr(engine, "_check_ant_memory", room_for_ten_states)
    capped = get_planner("aco-apf", iterations=20).plan(problem, seed=1)
    assert capped.ok and capped.metrics.feasible
    assert capped.stats.extras["corridor_max_states"] == 10
    assert capped.stats.extras["corridor_rounds"] == 0
    assert np.array_equal(capped.path.waypoints, walked.path.waypoints)


@pytest.mark.parametrize(("room", "states"), [
    (0, 1), (99, 1), (100, 1), (250, 2), (10**9, 10**7), (10**12, 40_000_000)])
def test_the_corridors_state_cap_is_the_room_at_state_bytes_a_state(room: int, states: int
                                                                     ) -> None:
    """At least one state, STATE_BYTES (100) a state, and no more than optimal's default."""
    from uavplan.planners.colony.engine import _corridor_states

    assert _corridor_states(room) == states
