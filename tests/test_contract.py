"""The planner contract, checked for every registered planner through the public
``uavplan.planners.checks`` (scikit-learn's ``parametrize_with_checks``): a planner gets every
check by registering, with nothing to add here."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from uavplan import Status, bundled_scenario, evaluate, load_scenario
from uavplan.model.scenario import Scenario
from uavplan.planners import get_planner, planner_class, planner_names
from uavplan.planners.base import Planner, Termination, planner_specs
from uavplan.planners.checks import CHECKS, ContractError, check_planner, default_problem
from uavplan.result import Result
from uavplan.world.core import Problem

BUDGET = Termination(iterations=3)


def _budget(name: str) -> Termination | None:
    return BUDGET if planner_specs(name).iterative else None


@functools.cache
def _problem() -> Problem:
    return default_problem()


def _marked(check):
    """The determinism check runs again with numpy's AVX2 kernels off (``pinned``)."""
    pinned = check.__name__ == "check_the_same_seed_gives_the_same_result"
    return pytest.param(check, id=check.__name__, marks=[pytest.mark.pinned] if pinned else [])


@pytest.mark.parametrize("name", planner_names())
@pytest.mark.parametrize("check", [_marked(check) for check in CHECKS])
def test_planner_contract(name: str, check) -> None:
    check(planner_class(name), _problem())


def test_a_planner_that_breaks_the_contract_fails_the_checks() -> None:
    """The checks can fail: a planner that declares progress reports it never makes (and
    keeps no timings) is caught, by name."""
    from uavplan.evaluation.evaluate import path_times
    from uavplan.planners.base import PlannerSpecs, finish
    from uavplan.result import Path

    class Silent(Planner):
        name = "silent"
        specs = PlannerSpecs(supports_callback=True)

        def _solve(self, problem, *, seed, stop, callback, warm_start):
            s = problem.scenario
            waypoints = np.array([s.start, s.goal])
            path = Path(waypoints, path_times(waypoints, s.uav.speed, s.start_time))
            return finish(self.name, problem, seed, self.params, path, Status.SUCCESS)

    from uavplan.planners.checks import check_the_callback_is_called_or_refused

    with pytest.raises(ContractError, match="silent"):
        check_planner(Silent)
    with pytest.raises(ContractError, match=r"silent\): the callback was not called"):
        check_the_callback_is_called_or_refused(Silent, _problem())


def _straight(name: str, **solve):
    """A one-file planner that flies straight from S to D (the docs' example), with
    ``solve(self, result, stop)`` to break it."""
    from uavplan.evaluation.evaluate import path_times
    from uavplan.planners.base import PlannerSpecs, endpoint_result, finish
    from uavplan.result import Path, RunStats

    def _solve(self, problem, *, seed, stop, callback, warm_start):
        refused = endpoint_result(self.name, problem, seed, self.params)
        if refused is not None:
            return refused
        s = problem.scenario
        waypoints = np.array([s.start, s.goal])
        result = finish(self.name, problem, seed, self.params,
                        Path(waypoints, path_times(waypoints, s.uav.speed, s.start_time)),
                        Status.SUCCESS, stats=RunStats(plan_time_s=stop.elapsed,
                                                       termination="complete"))
        return solve.get("broken", lambda result, stop: result)(result, stop)

    return type(name, (Planner,), {"name": name, "specs": PlannerSpecs(), "_solve": _solve})


def test_the_checks_catch_a_wrong_seed_a_late_return_and_no_success() -> None:
    """The docs' straight-line planner passes; one that records another seed, one that
    returns seconds after a tiny time limit while its own stats say it did not, and one
    that never succeeds are each caught by the check for it."""
    import dataclasses
    import time

    from uavplan.planners.checks import (
        check_a_tiny_time_limit_stops_it,
        check_success_is_feasible_to_the_evaluator,
        check_the_recorded_seed_repeats_the_run,
    )

    def late(result, stop):
        if stop.rule.time_limit is not None and stop.rule.time_limit < 1e-3:
            time.sleep(6.0)
        return result

    for check in (check_a_tiny_time_limit_stops_it, check_success_is_feasible_to_the_evaluator,
                  check_the_recorded_seed_repeats_the_run):
        check(_straight("straight"), _problem())
    broken = {
        check_the_recorded_seed_repeats_the_run: ("wrong-seed", lambda result, stop:
                                                  dataclasses.replace(result, seed=12345)),
        check_a_tiny_time_limit_stops_it: ("late", late),
        check_success_is_feasible_to_the_evaluator: ("never", lambda result, stop:
                                                     dataclasses.replace(
                                                         result, status=Status.NOT_FOUND,
                                                         path=None, metrics=None)),
    }
    for check, (name, breaking) in broken.items():
        with pytest.raises(ContractError, match=rf"\({name}\): "):
            check(_straight(name, broken=breaking), _problem())


def test_every_planner_declares_specs() -> None:
    for name in planner_names():
        planner: Planner = get_planner(name)
        assert isinstance(planner, Planner) and planner.specs is planner_specs(name)


@functools.cache
def _scenario_3d() -> Scenario:
    return load_scenario(bundled_scenario("paper-set2-mixed-3d"))


@pytest.mark.parametrize("name", planner_names())
def test_the_contract_holds_in_3d(name: str) -> None:
    """The same seed gives the same 3-D result, a success is feasible to the evaluator in 3-D
    (the population planners may end ``infeasible`` on this budget), the result round-trips
    through JSON with its altitudes, and a warm start is taken."""
    budget = _budget(name)
    first = get_planner(name).plan(Problem.from_scenario(_scenario_3d()), seed=1,
                                   termination=budget)
    again = get_planner(name).plan(Problem.from_scenario(_scenario_3d()), seed=1,
                                   termination=budget)
    assert first.to_dict()["path"] == again.to_dict()["path"]
    assert first.path is not None and first.path.waypoints.shape[1] == 3
    if name in ("astar", "optimal", "aco", "aco-apf"):  # the lattice planners find a path
        assert first.ok, first.message
    if first.ok:
        metrics = evaluate(Problem.from_scenario(_scenario_3d()), first.path.waypoints,
                           first.path.times)
        assert metrics.feasible and metrics == first.metrics
    else:
        assert first.status is Status.INFEASIBLE
    assert Result.from_dict(first.to_dict()).to_dict() == first.to_dict()
    if planner_specs(name).supports_warm_start:
        warm = get_planner(name).plan(Problem.from_scenario(_scenario_3d()), seed=1,
                                      termination=budget,
                                      warm_start=first.warm_state)
        assert warm.stats.extras["warm_start"] and warm.path.waypoints.shape[1] == 3
