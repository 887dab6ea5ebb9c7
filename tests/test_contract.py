"""The planner contract, checked for every registered planner (scikit-learn's
``parametrize_with_checks``): a planner gets every check by registering, with nothing to add
here. Budgets come from a Termination, not from per-planner parameters, so a new planner's
defaults are enough."""

from __future__ import annotations

import functools
from collections.abc import Callable

import pytest

from conftest import base_dict
from uavplan import ScenarioError, Status, bundled_scenario, evaluate, load_scenario
from uavplan.model.scenario import Scenario, scenario_from_dict
from uavplan.planners import get_planner, planner_names
from uavplan.planners.base import IterationInfo, Planner, Termination, planner_specs
from uavplan.result import Result, RunStats, WarmState
from uavplan.world.core import World

#: An iterative planner's budget in these checks.
BUDGET = Termination(iterations=3)
#: How long past a tiny time limit a planner may take to return (setup and one step).
OVERSHOOT_S = 5.0


@functools.cache
def _scenario() -> Scenario:
    return load_scenario(bundled_scenario("paper-set2-mixed"))


def _budget(name: str) -> Termination | None:
    return BUDGET if planner_specs(name).iterative else None


@functools.cache
def _result(name: str) -> Result:
    """One run of ``name`` with seed 1 and the check budget, shared by the checks."""
    return get_planner(name).plan(_scenario(), seed=1, termination=_budget(name))


def check_a_tiny_time_limit_stops_it(name: str) -> None:
    result = get_planner(name).plan(_scenario(), seed=1, time_limit=1e-6,
                                    termination=_budget(name))
    assert result.status in (Status.TIMEOUT, Status.SUCCESS, Status.INFEASIBLE), result.status
    if result.status is Status.TIMEOUT:
        assert result.stats.termination == "time_limit"
    assert result.stats.plan_time_s is not None and result.stats.plan_time_s < OVERSHOOT_S


def check_an_iteration_budget_is_honoured_or_refused(name: str) -> None:
    planner = get_planner(name)
    if not planner.specs.iterative:
        with pytest.raises(ScenarioError, match=f"planner {name}: termination.iterations"):
            planner.plan(_scenario(), seed=1, termination=Termination(iterations=2))
        return
    result = planner.plan(_scenario(), seed=1, termination=Termination(iterations=2))
    assert result.stats.iterations == 2 and result.stats.termination == "iterations"


def check_stagnation_stops_an_iterative_planner(name: str) -> None:
    planner = get_planner(name)
    if not planner.specs.iterative:
        with pytest.raises(ScenarioError, match=r"termination\.stagnation"):
            planner.plan(_scenario(), termination=Termination(stagnation=2))
        return
    result = planner.plan(_scenario(), seed=1,
                          termination=Termination(iterations=200, stagnation=1))
    assert result.stats.termination == "stagnation" and result.stats.iterations < 200


def check_the_callback_is_called_or_refused(name: str) -> None:
    planner = get_planner(name)
    seen: list[IterationInfo] = []
    if not planner.specs.supports_callback:
        with pytest.raises(ScenarioError, match=f"planner {name}: callback"):
            planner.plan(_scenario(), callback=seen.append)
        return
    planner.plan(_scenario(), seed=1, termination=_budget(name), callback=seen.append)
    assert seen and all(isinstance(info, IterationInfo) for info in seen)
    assert [info.iteration for info in seen] == sorted(info.iteration for info in seen)


def check_the_same_seed_gives_the_same_result(name: str) -> None:
    again = get_planner(name).plan(World.from_scenario(_scenario()), seed=1,
                                   termination=_budget(name))
    first = _result(name).to_dict()
    second = again.to_dict()
    for key in ("status", "path", "metrics", "params", "history", "snapshots"):
        assert first[key] == second[key], key


def check_success_is_feasible_to_the_evaluator(name: str) -> None:
    result = _result(name)
    assert result.status in (Status.SUCCESS, Status.INFEASIBLE, Status.NOT_FOUND)
    if result.ok:
        metrics = evaluate(_scenario(), result.path.waypoints, result.path.times)
        assert metrics.feasible and metrics == result.metrics


def check_the_result_round_trips_through_json(name: str) -> None:
    result = _result(name)
    assert isinstance(result.stats, RunStats) and result.stats.plan_time_s is not None
    again = Result.from_dict(result.to_dict())
    assert again.to_dict() == result.to_dict() and again.stats == result.stats


def _bad_endpoints() -> dict[str, tuple[dict, Status]]:
    inside = [5.0, 4.5]  # in the static threat of base_dict
    core = {"mobile_threats": [{"center": [1.2, 1.0], "radius": 2.0, "core_radius": 0.5}]}
    return {"start in a static threat": ({"start": inside}, Status.INVALID_START),
            "goal in a static threat": ({"goal": inside}, Status.INVALID_GOAL),
            "start in a mobile core": (core, Status.INVALID_START)}


def check_bad_endpoints_get_the_same_status(name: str) -> None:
    for case, (change, status) in _bad_endpoints().items():
        result = get_planner(name).plan(scenario_from_dict(base_dict() | change), seed=1,
                                        termination=_budget(name))
        assert result.status is status and result.path is None, case


def check_a_warm_start_is_taken_or_refused(name: str) -> None:
    planner = get_planner(name)
    if not planner.specs.supports_warm_start:
        assert _result(name).warm_state is None
        with pytest.raises(ScenarioError, match=f"planner {name}: warm_start: not supported"):
            planner.plan(_scenario(), warm_start=WarmState())
        return
    own = _result(name).warm_state
    assert isinstance(own, WarmState)
    warm = planner.plan(_scenario(), seed=1, termination=_budget(name), warm_start=own)
    assert warm.status is _result(name).status
    for alien in (WarmState(), object()):  # not this planner's kind of state
        with pytest.raises(ScenarioError, match=f"planner {name}: warm_start"):
            planner.plan(_scenario(), warm_start=alien)


def check_unknown_parameters_are_refused(name: str) -> None:
    with pytest.raises(ScenarioError, match=f"planner {name}: colour: unknown parameter"):
        get_planner(name, colour="red")
    with pytest.raises(TypeError):
        get_planner(name).plan(_scenario(), budget=3)


CHECKS: list[Callable[[str], None]] = [
    check_a_tiny_time_limit_stops_it,
    check_an_iteration_budget_is_honoured_or_refused,
    check_stagnation_stops_an_iterative_planner,
    check_the_callback_is_called_or_refused,
    check_the_same_seed_gives_the_same_result,
    check_success_is_feasible_to_the_evaluator,
    check_the_result_round_trips_through_json,
    check_bad_endpoints_get_the_same_status,
    check_a_warm_start_is_taken_or_refused,
    check_unknown_parameters_are_refused,
]


@pytest.mark.parametrize("name", planner_names())
@pytest.mark.parametrize("check", CHECKS, ids=lambda check: check.__name__)
def test_planner_contract(name: str, check: Callable[[str], None]) -> None:
    check(name)


def test_every_planner_declares_specs() -> None:
    for name in planner_names():
        planner: Planner = get_planner(name)
        assert planner.specs is planner_specs(name)


@functools.cache
def _scenario_3d() -> Scenario:
    return load_scenario(bundled_scenario("paper-set2-mixed-3d"))


@pytest.mark.parametrize("name", planner_names())
def test_the_contract_holds_in_3d(name: str) -> None:
    """The same seed gives the same 3-D result, a success is feasible to the evaluator in 3-D
    (the population planners may end ``infeasible`` on this budget), the result round-trips
    through JSON with its altitudes, and a warm start is taken."""
    budget = _budget(name)
    first = get_planner(name).plan(_scenario_3d(), seed=1, termination=budget)
    again = get_planner(name).plan(World.from_scenario(_scenario_3d()), seed=1,
                                   termination=budget)
    assert first.to_dict()["path"] == again.to_dict()["path"]
    assert first.path is not None and first.path.waypoints.shape[1] == 3
    if name in ("astar", "optimal", "aco", "aco-apf"):  # the lattice planners find a path
        assert first.ok, first.message
    if first.ok:
        metrics = evaluate(_scenario_3d(), first.path.waypoints, first.path.times)
        assert metrics.feasible and metrics == first.metrics
    else:
        assert first.status is Status.INFEASIBLE
    assert Result.from_dict(first.to_dict()).to_dict() == first.to_dict()
    if planner_specs(name).supports_warm_start:
        warm = get_planner(name).plan(_scenario_3d(), seed=1, termination=budget,
                                      warm_start=first.warm_state)
        assert warm.stats.extras["warm_start"] and warm.path.waypoints.shape[1] == 3
