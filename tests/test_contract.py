"""The planner contract, checked for every registered planner through the public
``uavplan.planners.checks`` (scikit-learn's ``parametrize_with_checks``): a planner gets every
check by registering, with nothing to add here."""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np
import pytest

from uavplan import Status, bundled_scenario, evaluate, load_scenario
from uavplan.model.scenario import Scenario
from uavplan.planners import get_planner, planner_class, planner_names
from uavplan.planners.base import (
    CancelToken,
    IterationInfo,
    Planner,
    PlannerParams,
    PlannerSpecs,
    Termination,
    TerminationClock,
    endpoint_result,
    finish,
    planner_specs,
    stop_outcome,
)
from uavplan.planners.checks import CHECKS, ContractError, check_planner, default_problem
from uavplan.planners.prepare import prepare_kernels
from uavplan.result import Result, RunStats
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


@pytest.mark.parametrize("name", planner_names())
def test_a_token_set_before_the_run_ends_it_before_any_work(name: str, monkeypatch) -> None:
    """A cancel that arrived while the kernels loaded (or before plan was called) is seen
    before the planner starts: cancelled, no path, and its solver never entered."""
    cls = planner_class(name)
    problem = _problem()
    prepare_kernels(cls(), problem.local)  # loading them runs the planner on a twin

    def solve(*args, **kwargs):
        raise AssertionError(f"{name} started after its run was cancelled")

    monkeypatch.setattr(cls, "_solve", solve)
    token = CancelToken()
    token.cancel()
    result = cls().plan(problem, seed=1, termination=_budget(name), cancel=token)
    assert result.status is Status.CANCELLED and result.stats.termination == "cancelled"
    assert result.path is None


def test_a_planner_that_breaks_the_contract_fails_the_checks() -> None:
    """The checks can fail: a planner that declares progress reports it never makes is
    caught, by name."""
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


def test_the_checks_catch_a_success_at_an_infinite_cost() -> None:
    """A success must cost a finite amount: the straight-line planner on a scenario built
    past validation, a threat of radius 1e-160 m on the midpoint sample of its one subpath
    (eq. 9 there is T / (0.1 R)², inf), is caught."""
    from conftest import base_dict
    from uavplan.model.scenario import scenario_from_dict
    from uavplan.planners.checks import check_success_is_feasible_to_the_evaluator

    valid = scenario_from_dict(base_dict() | {"static_threats": [], "mobile_threats": [
        {"center": [5.0, 4.5], "velocity": [0.0, 0.0], "radius": 1.0}]})
    tiny = valid.model_copy(update={"mobile_threats": [
        valid.mobile_threats[0].model_copy(update={"radius": 1e-160})]})
    with pytest.raises(ContractError, match=r"\(straight\): a success at cost inf"):
        check_success_is_feasible_to_the_evaluator(_straight("straight"),
                                                   Problem.from_scenario(tiny))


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


class _WalkerParams(PlannerParams):
    iterations: int = 5


class _Walker(Planner):
    """An iterative anytime planner that keeps astar's path and pauses each iteration, made
    to break one rule of the contract at a time by overriding one hook."""

    name = "walker"
    specs = PlannerSpecs(iterative=True, anytime=True, supports_callback=True)
    params_type = _WalkerParams
    pause = 0.005

    def _stopped(self, stop: TerminationClock) -> bool:
        return stop.out_of_time()

    def _report(self, info: IterationInfo) -> IterationInfo:
        return info

    def _ended(self, result: Result) -> Result:
        return result

    def _solve(self, problem, *, seed, stop, callback, warm_start):
        refused = endpoint_result(self.name, problem, seed, self.params)
        if refused is not None:
            return refused
        path = get_planner("astar").plan(problem).path
        cost = math.inf if path is None else evaluate(problem, path.waypoints,
                                                      path.times).total_cost
        budget = stop.budget(self.params.iterations)
        iteration = 0
        while True:
            iteration += 1
            time.sleep(self.pause)
            if callback is not None:
                callback(self._report(IterationInfo(iteration, budget, cost, math.nan, 1.0)))
            if iteration >= budget:
                stop.reason = "iterations"
                break
            if self._stopped(stop):
                break
        status, message = stop_outcome(stop, path is not None, "astar found no path")
        kept = path if status in (Status.SUCCESS, Status.CANCELLED) else None
        return self._ended(finish(self.name, problem, seed, self.params, kept, status, message,
                                  stats=RunStats(plan_time_s=stop.elapsed,
                                                 termination=stop.reason,
                                                 iterations=iteration)))


class _EndlessParams(PlannerParams):
    iterations: int = 10**6


class _DeafToTheClock(_Walker):
    name = "deaf-to-the-clock"
    params_type = _EndlessParams

    def _stopped(self, stop):
        return False


class _DeafToTheCancel(_Walker):
    name = "deaf-to-the-cancel"
    params_type = _EndlessParams

    def _stopped(self, stop):
        limit = stop.rule.time_limit
        return limit is not None and stop.elapsed >= limit


class _SlowOneShot(_Walker):
    name = "slow-one-shot"
    specs = PlannerSpecs()

    def _solve(self, problem, *, seed, stop, callback, warm_start):
        time.sleep(1.0)
        return super()._solve(problem, seed=seed, stop=stop, callback=None, warm_start=None)


class _ZeroesTheThreats(_Walker):
    name = "zeroes-the-threats"

    def _solve(self, problem, *, seed, stop, callback, warm_start):
        problem.world.threats.params[:, 3] = 0.0  # every mobile threat's weight
        return super()._solve(problem, seed=seed, stop=stop, callback=callback,
                              warm_start=warm_start)


class _CancelledWithMadeUpMetrics(_Walker):
    name = "made-up-metrics"
    params_type = _EndlessParams

    def _ended(self, result):
        if result.status is Status.CANCELLED:
            return dataclasses.replace(result, metrics=dataclasses.replace(result.metrics,
                                                                           total_cost=0.0))
        return result


class _TimeoutWithoutALimit(_Walker):
    name = "timeout-without-a-limit"

    def _ended(self, result):
        if result.status is Status.SUCCESS:
            return dataclasses.replace(result, status=Status.TIMEOUT, path=None, metrics=None)
        return result


class _NegativePlan(_Walker):
    name = "negative-plan"

    def _report(self, info):
        return dataclasses.replace(info, iterations=-5)


class _WalledGoalRefused(_Walker):
    name = "walled-goal-refused"

    def _ended(self, result):
        if result.status is Status.NOT_FOUND:
            return dataclasses.replace(result, status=Status.INVALID_GOAL)
        return result


class _ShortDeafToTheClock(_Walker):
    name = "short-deaf-to-the-clock"

    def _stopped(self, stop):
        return False


@pytest.mark.parametrize(("planner", "check", "broken"), [
    (_DeafToTheClock, "check_a_tiny_time_limit_stops_it", "still running 3 s after a 1 µs"),
    (_SlowOneShot, "check_a_tiny_time_limit_stops_it", r"returned [\d.]+ s after a 1 µs time"),
    (_ShortDeafToTheClock, "check_a_tiny_time_limit_stops_it",
     "a 1 µs time limit ran 5 iterations and ended iterations"),
    (_DeafToTheCancel, "check_a_cancel_stops_it", "still running 3 s after a cancel"),
    (_ZeroesTheThreats, "check_the_problem_is_left_as_it_was",
     r"changed the problem it was given: \['world.threats.params'\]"),
    (_CancelledWithMadeUpMetrics, "check_a_cancel_stops_it",
     "a cancelled result whose metrics are not the evaluator's"),
    (_TimeoutWithoutALimit, "check_success_is_feasible_to_the_evaluator",
     "timeout from a run that had no time limit"),
    (_NegativePlan, "check_the_callback_is_called_or_refused",
     "IterationInfo.iterations must be one count"),
    (_WalledGoalRefused, "check_a_walled_goal_is_not_a_success",
     "a walled-in goal ended invalid_goal"),
])
def test_the_checks_fail_a_planner_that_breaks_their_rule(planner, check, broken,
                                                          monkeypatch) -> None:
    """Each check fails a planner built to break its rule, where the well-behaved walker
    passes it (a planner that runs its default budget of a million iterations, deaf to its
    clock and to a cancel, is left to end on its own)."""
    from uavplan.planners import checks

    monkeypatch.setattr(checks, "STUCK_S", 3.0)
    monkeypatch.setattr(checks, "GRACE_S", 0.5)
    run = getattr(checks, check)
    run(type("walker", (_Walker,), {"params_type": planner.params_type}), _problem())
    with pytest.raises(ContractError, match=rf"\({planner.name}\): .*{broken}"):
        run(planner, _problem())


def test_a_planner_is_prepared_by_a_tiny_run_whatever_its_budget() -> None:
    """The run that loads a planner's kernels before the clock starts is at most
    PREPARE_ITERATIONS iterations, not the million its parameters plan (the caller's time
    limit would wait for them)."""
    from uavplan.planners.base import PREPARE_ITERATIONS

    walked: list[int] = []

    class Counted(_Walker):
        name = "counted"
        params_type = _EndlessParams
        pause = 0.0

        def _stopped(self, stop):
            walked.append(1)
            return super()._stopped(stop)

    result = Counted().plan(_problem(), seed=1, termination=Termination(iterations=3))
    assert result.ok and result.stats.iterations == 3
    assert len(walked) == (PREPARE_ITERATIONS - 1) + (3 - 1)  # the last iteration ends first


def test_a_cancelled_path_the_evaluator_rejects_says_why() -> None:
    """A cancelled run keeps its best path even when the evaluator rejects it (a population
    planner's candidate), its message saying what the evaluator found."""
    from uavplan.evaluation.evaluate import path_times
    from uavplan.result import Path

    problem = _problem()
    s = problem.scenario
    waypoints = np.array([s.start, s.static_threats[0].center, s.goal])
    path = Path(waypoints, path_times(waypoints, s.uav.speed, s.start_time))
    result = finish("walker", problem, 1, _WalkerParams(), path, Status.CANCELLED, "cancelled")
    assert result.status is Status.CANCELLED and not result.metrics.feasible
    assert result.message.startswith("cancelled; evaluator: ") and "static" in result.message
