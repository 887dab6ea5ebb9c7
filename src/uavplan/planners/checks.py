"""The planner contract as checks anyone can run on their own planner (scikit-learn's
``check_estimator``): :func:`check_planner` runs them all, :func:`planner_checks` yields them
one by one for a test runner's parametrisation.

Every built-in planner passes them (the project's own tests run them), and a planner written
outside the package passes them before it is registered::

    from uavplan.planners.checks import check_planner
    check_planner(MyPlanner)

A check that fails raises :class:`ContractError` naming the planner, the check and what
broke. Budgets come from a :class:`~uavplan.planners.base.Termination`, not from the
planner's own parameters, so its defaults are enough.
"""

from __future__ import annotations

import hashlib
import math
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import Any

import numpy as np
from pydantic import BaseModel

from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import Metrics, PathError, evaluate
from uavplan.model.objective import Objective
from uavplan.model.scenario import MobileThreat, NoFlyZone
from uavplan.planners.base import CancelToken, IterationInfo, Planner, Termination
from uavplan.planners.prepare import prepare_kernels
from uavplan.result import Result, RunStats, Status, WarmState
from uavplan.world.core import Problem

__all__ = ["ContractError", "check_planner", "planner_checks"]

#: An iterative planner's budget in these checks.
BUDGET = Termination(iterations=3)
#: A budget an iterative planner could never finish: only its clock or a cancel stops it.
ENDLESS = Termination(iterations=10**9)
#: How long after its time limit or a cancel a planner may take to return (its next check of
#: the clock, with room for a loaded machine).
GRACE_S = 2.0
#: How long a check waits for a run that ignores its stop before calling it stuck.
STUCK_S = 10.0
#: The statuses a run may end with.
STATUSES = frozenset(Status)


class ContractError(AssertionError):
    """A planner broke the contract: ``planner: check: what broke``."""


Check = Callable[[type[Planner], Problem], None]


def _fail(cls: type[Planner], what: str) -> ContractError:
    return ContractError(f"{cls.__name__} ({getattr(cls, 'name', '?')}): {what}")


def _expect(cls: type[Planner], condition: bool, what: str) -> None:
    if not condition:
        raise _fail(cls, what)


def _refused(cls: type[Planner], call: Callable[[], Any], field: str, what: str) -> None:
    """``call`` must raise a one-line ParameterError naming the planner and ``field``."""
    try:
        call()
    except ParameterError as exc:
        _expect(cls, f"planner {cls.name}: {field}" in str(exc) and "\n" not in str(exc),
                f"{what}: the error must name the planner and {field} in one line, got "
                f"{exc}")
        return
    raise _fail(cls, f"{what}: not refused")


def _budget(cls: type[Planner]) -> Termination | None:
    return BUDGET if cls.specs.iterative else None


def _run(cls: type[Planner], problem: Problem, **kwargs: Any) -> Result:
    """A run of ``cls`` with its defaults (seed 1, :data:`BUDGET`), checked by
    :func:`_expect_consistent`."""
    kwargs.setdefault("termination", _budget(cls))
    result = cls().plan(problem, seed=kwargs.pop("seed", 1), **kwargs)
    _expect_consistent(cls, problem, result, limited=kwargs.get("time_limit") is not None)
    return result


def _expect_consistent(cls: type[Planner], problem: Problem, result: Result, *,
                       limited: bool) -> None:
    """What every result must be, whatever stopped its run: a known status; a path scored
    as the evaluator scores it, whatever the status (a success's feasible); ``timeout``
    only for a run with a time limit (``limited``), with termination ``time_limit`` and no
    path; ``cancelled`` with termination ``cancelled``; timings kept."""
    status = result.status
    _expect(cls, status in STATUSES, f"unknown status {status}")
    _expect(cls, isinstance(result.stats, RunStats) and result.stats.plan_time_s is not None,
            "stats must be RunStats with plan_time_s")
    if result.path is not None:
        _expect(cls, _scored(problem, result) == result.metrics,
                f"a {status.value} result whose metrics are not the evaluator's of its path")
    if status is Status.SUCCESS:
        _expect(cls, result.path is not None and result.metrics.feasible,
                "a success without a feasible path")
    if status is Status.TIMEOUT:
        _expect(cls, limited, "timeout from a run that had no time limit")
        _expect(cls, result.path is None and result.stats.termination == "time_limit",
                "a timeout carries no path and says termination time_limit")
    if status is Status.CANCELLED:
        _expect(cls, result.stats.termination == "cancelled", "termination must say cancelled")


def _scored(problem: Problem, result: Result) -> Metrics | None:
    """The evaluator's metrics of the result's path (None for one it cannot score)."""
    try:
        return evaluate(problem, result.path.waypoints, result.path.times)
    except PathError:
        return None


def _within(cls: type[Planner], seconds: float, what: str, call: Callable[[], Result]
            ) -> tuple[Result, float]:
    """(the Result of ``call``, its seconds by the caller's clock), run in a thread given
    ``seconds`` to return: a planner that ignores its stop fails the check rather than hang
    it (its thread is left to end on its own)."""
    outcome: dict[str, Any] = {}

    def target() -> None:
        started = time.perf_counter()
        try:
            outcome["result"] = call()
        except BaseException as exc:  # raised again in the caller's thread
            outcome["error"] = exc
        outcome["seconds"] = time.perf_counter() - started

    thread = threading.Thread(target=target, name=f"check {cls.__name__}", daemon=True)
    thread.start()
    thread.join(seconds)
    _expect(cls, not thread.is_alive(), f"still running {seconds:g} s after {what}")
    if "error" in outcome:
        raise outcome["error"]
    return outcome["result"], outcome["seconds"]


def _loaded(cls: type[Planner], problem: Problem) -> None:
    """Load the kernels a default run of ``cls`` on ``problem`` calls, so that a timed check
    measures the run alone (loading is never charged to a time limit)."""
    prepare_kernels(cls(), problem.local)


def _seconds(cls: type[Planner], problem: Problem, **kwargs: Any) -> float:
    """How long a default run takes by the caller's clock, the kernels loaded."""
    _loaded(cls, problem)
    started = time.perf_counter()
    _run(cls, problem, **kwargs)
    return time.perf_counter() - started


def check_a_tiny_time_limit_stops_it(cls: type[Planner], problem: Problem) -> None:
    """A time limit is honoured by the caller's clock: a run with a 1 µs limit (an iterative
    one with a budget it could never finish) returns within :data:`GRACE_S`, or half the
    time an ordinary run takes, whichever is longer, the kernels loaded beforehand; with
    ``timeout`` and no path, ``success`` with one, or ``infeasible`` with a path the
    evaluator rejects."""
    allowed = max(GRACE_S, 0.5 * _seconds(cls, problem))
    endless = ENDLESS if cls.specs.iterative else None
    result, seconds = _within(cls, STUCK_S, "a 1 µs time limit",
                              lambda: cls().plan(problem, seed=1, time_limit=1e-6,
                                                 termination=endless))
    _expect_consistent(cls, problem, result, limited=True)
    _expect(cls, seconds <= allowed, f"returned {seconds:.3g} s after a 1 µs time limit by "
                                     f"the caller's clock (at most {allowed:.3g} s)")
    _expect(cls, result.status in (Status.TIMEOUT, Status.SUCCESS, Status.INFEASIBLE),
            f"a tiny time limit ended with status {result.status.value}")


def check_an_iteration_budget_is_honoured_or_refused(cls: type[Planner],
                                                     problem: Problem) -> None:
    """An iterative planner runs exactly the iterations asked; any other refuses them."""
    if not cls.specs.iterative:
        _refused(cls, lambda: cls().plan(problem, termination=Termination(iterations=2)),
                 "termination.iterations", "an iteration budget for a planner without them")
        return
    result = cls().plan(problem, seed=1, termination=Termination(iterations=2))
    _expect(cls, result.stats.iterations == 2 and result.stats.termination == "iterations",
            f"2 iterations asked, {result.stats.iterations} run ({result.stats.termination})")


def check_stagnation_stops_an_iterative_planner(cls: type[Planner], problem: Problem) -> None:
    """Stagnation ends an iterative planner early; any other refuses it."""
    if not cls.specs.iterative:
        _refused(cls, lambda: cls().plan(problem, termination=Termination(stagnation=2)),
                 "termination.stagnation", "a stagnation limit for a planner without iterations")
        return
    result = cls().plan(problem, seed=1, termination=Termination(iterations=200, stagnation=1))
    _expect(cls, result.stats.termination == "stagnation" and result.stats.iterations < 200,
            f"stagnation 1 ended as {result.stats.termination} after "
            f"{result.stats.iterations} iterations")


def check_the_callback_is_called_or_refused(cls: type[Planner], problem: Problem) -> None:
    """A planner that reports progress calls back with IterationInfo in order, the last
    report of a run that found its path holding that path's cost (finite); any other refuses
    a callback."""
    seen: list[IterationInfo] = []
    if not cls.specs.supports_callback:
        _refused(cls, lambda: cls().plan(problem, callback=seen.append), "callback",
                 "a callback for a planner that reports no progress")
        return
    result = _run(cls, problem, callback=seen.append)
    _expect(cls, bool(seen) and all(isinstance(info, IterationInfo) for info in seen),
            "the callback was not called with IterationInfo")
    steps = [info.iteration for info in seen]
    _expect(cls, steps == list(range(1, len(steps) + 1)),
            f"IterationInfo.iteration must count 1, 2, …; got {steps[:5]}")
    planned = {info.iterations for info in seen}
    _expect(cls, len(planned) == 1 and planned.pop() >= 0,
            "IterationInfo.iterations must be one count of planned reports (0 when unknown)")
    _expect(cls, result.status is not Status.SUCCESS or math.isfinite(seen[-1].best_cost),
            "the last report of a run that found a path must hold its cost (best_cost "
            f"finite; got {seen[-1].best_cost})")


def check_the_same_seed_gives_the_same_result(cls: type[Planner], problem: Problem) -> None:
    """Two runs with one seed give the same status, path, metrics, history and snapshots."""
    first, second = _run(cls, problem).to_dict(), _run(cls, problem).to_dict()
    _expect_same_run(cls, first, second, "the same seed")


def check_the_recorded_seed_repeats_the_run(cls: type[Planner], problem: Problem) -> None:
    """A result records the seed it ran with: the one given, or, without one, the one
    ``plan`` drew, which repeats the run (none for a ``deterministic`` planner, whose seed
    changes nothing)."""
    given, drawn = _run(cls, problem, seed=7), _run(cls, problem, seed=None)
    _expect(cls, given.seed == 7, f"seed 7 given, {given.seed} recorded")
    if cls.specs.deterministic:
        _expect(cls, drawn.seed is None, f"a deterministic planner drew seed {drawn.seed}")
        return
    _expect(cls, isinstance(drawn.seed, int), f"no seed given, {drawn.seed!r} recorded")
    _expect_same_run(cls, drawn.to_dict(), _run(cls, problem, seed=drawn.seed).to_dict(),
                     "the recorded seed")


def _expect_same_run(cls: type[Planner], first: dict[str, Any], second: dict[str, Any],
                     how: str) -> None:
    """Two results' ``to_dict`` agree on everything a seed decides."""
    for key in ("status", "path", "metrics", "params", "history", "snapshots"):
        _expect(cls, first[key] == second[key], f"{how} gave another {key}")


def check_success_is_feasible_to_the_evaluator(cls: type[Planner], problem: Problem) -> None:
    """A success is a path the evaluator finds feasible, with the metrics it computes; every
    status is one of the shared vocabulary; and on an open field (``problem``'s map without
    its threats) the planner succeeds, so that this is ever put to the test."""
    open_field = Problem.from_scenario(problem.scenario.model_copy(
        update={"static_threats": (), "mobile_threats": (), "no_fly_zones": ()}))
    _expect_scored_as_reported(cls, problem, "the problem")
    result = _expect_scored_as_reported(cls, open_field, "an open field")
    _expect(cls, result.ok, f"an open field ended {result.status.value}: {result.message}")


def _expect_scored_as_reported(cls: type[Planner], problem: Problem, case: str) -> Result:
    """A run on ``problem`` ends with a known status, and a success with a path the evaluator
    scores as the result reports."""
    result = _run(cls, problem)
    _expect(cls, result.status in STATUSES, f"unknown status {result.status}")
    if result.ok:
        metrics = evaluate(problem, result.path.waypoints, result.path.times)
        _expect(cls, metrics.feasible and metrics == result.metrics,
                f"{case}: a success that the evaluator does not score as reported")
    return result


def check_the_result_round_trips_through_json(cls: type[Planner], problem: Problem) -> None:
    """The Result is typed (RunStats) and survives JSON."""
    result = _run(cls, problem)
    _expect(cls, isinstance(result.stats, RunStats) and result.stats.plan_time_s is not None,
            "stats must be RunStats with plan_time_s")
    again = Result.from_dict(result.to_dict())
    _expect(cls, again.to_dict() == result.to_dict() and again.stats == result.stats,
            "the result does not round-trip through to_dict/from_dict")


def _bad_endpoint_problems(problem: Problem) -> dict[str, tuple[Problem, Status]]:
    """Queries that cannot start: S or D inside a static obstacle (the middle of the first
    static threat, when there is one) and S inside a mobile core."""
    scenario = problem.scenario
    cases: dict[str, tuple[Problem, Status]] = {}
    if scenario.static_threats:
        centre = tuple(scenario.static_threats[0].center)
        inside = centre + tuple(scenario.start[2:])
        cases["start in a static threat"] = (problem.world.problem(
            replace(problem.query, start=inside)), Status.INVALID_START)
        cases["goal in a static threat"] = (problem.world.problem(
            replace(problem.query, goal=centre + tuple(scenario.goal[2:]))), Status.INVALID_GOAL)
    core = MobileThreat(center=tuple(scenario.start_xy), radius=2.0, core_radius=0.5)
    cored = scenario.model_copy(update={"mobile_threats": [core]})
    cases["start in a mobile core"] = (Problem.from_scenario(cored), Status.INVALID_START)
    return cases


def check_bad_endpoints_get_the_same_status(cls: type[Planner], problem: Problem) -> None:
    """An endpoint that is not free gives ``invalid_start`` / ``invalid_goal`` and no path."""
    for case, (bad, status) in _bad_endpoint_problems(problem).items():
        result = _run(cls, bad)
        _expect(cls, result.status is status and result.path is None,
                f"{case}: status {result.status.value}, expected {status.value}")


def _walled_goal(problem: Problem) -> Problem:
    """``problem`` with its goal free but walled in: in the hole of a no-fly ring around it,
    the ring one lattice step or more thick."""
    scenario = problem.scenario
    gx, gy = scenario.goal_xy
    inner, outer = 4 * scenario.grid.resolution, 8 * scenario.grid.resolution

    def square(half: float) -> tuple[tuple[float, float], ...]:
        return ((gx - half, gy - half), (gx + half, gy - half), (gx + half, gy + half),
                (gx - half, gy + half))

    ring = NoFlyZone(polygon=square(outer), holes=(square(inner),))
    walled = scenario.model_copy(update={"no_fly_zones": (*scenario.no_fly_zones, ring),
                                         "static_threats": (), "mobile_threats": ()})
    return Problem.from_scenario(walled)


def check_a_walled_goal_is_not_a_success(cls: type[Planner], problem: Problem) -> None:
    """A goal no path can reach ends ``unreachable`` (proved), ``not_found`` (a search that
    gave up) or ``infeasible`` (a candidate the evaluator rejects): never a success, never
    a ``timeout`` without a time limit."""
    result = _run(cls, _walled_goal(problem))
    _expect(cls, result.status in (Status.UNREACHABLE, Status.NOT_FOUND, Status.INFEASIBLE),
            f"a walled-in goal ended {result.status.value}")


def _fingerprint(problem: Problem) -> dict[str, str]:
    """A digest of every array the problem's world and query hold, and of its scenario, by
    where they are held: what no run may change (caches the run fills are not there yet)."""
    digests: dict[str, str] = {"scenario": problem.scenario.model_dump_json()}
    seen: set[int] = set()

    def visit(value: Any, where: str) -> None:
        if id(value) in seen or where.count(".") > 6:
            return
        seen.add(id(value))
        if isinstance(value, np.ndarray):
            digests[where] = hashlib.sha256(np.ascontiguousarray(value).view(np.uint8)
                                            ).hexdigest()
        elif isinstance(value, dict):
            for key, item in value.items():
                visit(item, f"{where}[{key!r}]")
        elif isinstance(value, (list, tuple)):
            for i, item in enumerate(value):
                visit(item, f"{where}[{i}]")
        elif not isinstance(value, (type, BaseModel)) and not callable(value):
            for key in _attribute_names(value):
                visit(getattr(value, key, None), f"{where}.{key}")

    visit(problem.world, "world")
    visit(problem.query, "query")
    visit(problem.local.world, "local.world")
    return digests


def _attribute_names(value: Any) -> list[str]:
    """The instance attributes of ``value``: its ``__dict__`` and every class's slots."""
    names = list(getattr(value, "__dict__", {}))
    for klass in type(value).__mro__:
        slots = klass.__dict__.get("__slots__", ())
        names += [slots] if isinstance(slots, str) else list(slots)
    return [name for name in names if name not in ("__dict__", "__weakref__")]


def check_the_problem_is_left_as_it_was(cls: type[Planner], problem: Problem) -> None:
    """A run changes nothing of the Problem it was given (its world is shared by every
    later query and planner): every array and the scenario hold the same bytes after it."""
    problem = Problem.from_scenario(problem.scenario)
    before = _fingerprint(problem)
    _run(cls, problem)
    after = _fingerprint(problem)
    changed = [where for where, digest in before.items() if after.get(where) != digest]
    _expect(cls, not changed, f"the run changed the problem it was given: {changed[:3]}")


def check_a_warm_start_is_taken_or_refused(cls: type[Planner], problem: Problem) -> None:
    """A planner that declares warm starts takes its own ``warm_state`` and refuses another
    kind; any other refuses a warm start."""
    first = _run(cls, problem)
    if not cls.specs.supports_warm_start:
        _expect(cls, first.warm_state is None, "a warm_state without supports_warm_start")
        _refused(cls, lambda: cls().plan(problem, warm_start=WarmState()), "warm_start",
                 "a warm start for a planner that cannot take one")
        return
    _expect(cls, isinstance(first.warm_state, WarmState), "no warm_state to warm-start from")
    warm = _run(cls, problem, warm_start=first.warm_state)
    _expect(cls, warm.status is first.status, "a warm start changed the run's status")
    for alien in (WarmState(), object()):
        _refused(cls, lambda alien=alien: cls().plan(problem, warm_start=alien), "warm_start",
                 "another planner's warm state")


def check_unknown_parameters_are_refused(cls: type[Planner], problem: Problem) -> None:
    """Unknown parameters and run arguments are refused, not ignored."""
    try:
        cls(colour="red")
    except Exception as exc:  # pydantic's ValidationError; get_planner makes it one line
        _expect(cls, "colour" in str(exc), f"the error does not name the parameter: {exc}")
    else:
        raise _fail(cls, "an unknown parameter was accepted")
    try:
        cls().plan(problem, budget=3)  # type: ignore[call-arg]
    except TypeError:
        return
    raise _fail(cls, "an unknown run argument was accepted")


#: Terms a check's objectives are made of: the paper's kind, a corner term, a band.
_PAPER_KIND = ({"term": "threat"}, {"term": "length", "weight": 2.0})
_WITH_TURNS = ({"term": "length", "weight": 2.0}, {"term": "turn", "weight": 0.01})
_WITH_A_BAND = ({"term": "length", "weight": 2.0},
                {"term": "danger_band", "width": 1.0, "value": 0.5})


def check_an_objective_is_minimised_or_refused(cls: type[Planner], problem: Problem) -> None:
    """Every planner scores its path by a scenario's objective (``metrics.terms``,
    ``total_cost`` their weighted sum) when the objective is a weighted sum of the threat
    cost, the length and the ascent; one that does not declare ``supports_objective``
    refuses any other objective, but one that declares ``supports_edge_terms`` takes danger
    bands and altitude deviations, and with ``supports_corner_terms`` turns too."""
    _expect_objective_scored(cls, problem, _PAPER_KIND)
    specs = cls.specs
    for terms, able, what in (
            (_WITH_TURNS, specs.takes_corner_terms, "turns"),
            (_WITH_A_BAND, specs.supports_objective or specs.supports_edge_terms,
             "a danger band")):
        if able:
            _expect_objective_scored(cls, problem, terms)
        else:
            _refused(cls, lambda terms=terms: cls().plan(_with_objective(problem, terms)),
                     "objective", f"an objective with {what} for a planner of the paper's cost")


def _with_objective(problem: Problem, terms: tuple[dict, ...]) -> Problem:
    """``problem``'s scenario with an objective of these terms."""
    objective = Objective.model_validate({"terms": list(terms)})
    return Problem.from_scenario(problem.scenario.model_copy(update={"objective": objective}))


def _expect_objective_scored(cls: type[Planner], problem: Problem, terms: tuple[dict, ...]
                             ) -> None:
    """A run on ``problem`` with that objective reports each term and their weighted sum."""
    weights = {t["term"]: t.get("weight", 1.0) for t in terms}
    result = _run(cls, _with_objective(problem, terms))
    _expect(cls, result.metrics is not None, f"no scored path for an objective of "
                                             f"{', '.join(weights)}: {result.status.value}")
    scored = result.metrics.terms or {}
    _expect(cls, set(scored) == set(weights) and math.isclose(
        result.metrics.total_cost, sum(w * scored[term] for term, w in weights.items())),
        "the metrics do not report the objective's terms and their weighted sum")


def check_a_scenario_is_refused(cls: type[Planner], problem: Problem) -> None:
    """``plan`` takes a Problem; a Scenario is refused in one line, not converted."""
    _refused(cls, lambda: cls().plan(problem.scenario), "problem", "a Scenario")


def check_a_cancel_stops_it(cls: type[Planner], problem: Problem) -> None:
    """A cancel token set from another thread stops the run within :data:`GRACE_S` by the
    caller's clock, with status ``cancelled`` (a run that ended before the cancel keeps its
    own), and an anytime planner keeps the best path it had reported."""
    token = CancelToken()
    cancelled_at: list[float] = []
    reported: list[float] = []
    callback = ((lambda info: reported.append(info.best_cost))
                if cls.specs.supports_callback else None)

    def cancel() -> None:
        cancelled_at.append(time.perf_counter())
        token.cancel()

    _loaded(cls, problem)
    timer = threading.Timer(0.05, cancel)
    timer.start()
    try:
        result, _ = _within(cls, STUCK_S, "a cancel", lambda: cls().plan(
            problem, seed=1, cancel=token, callback=callback,
            termination=ENDLESS if cls.specs.iterative else None))
    finally:
        timer.cancel()
    returned = time.perf_counter()
    _expect_consistent(cls, problem, result, limited=False)
    if cancelled_at:
        late = returned - cancelled_at[0]
        _expect(cls, late <= GRACE_S, f"returned {late:.3g} s after the cancel "
                                      f"({result.status.value})")
    _expect(cls, result.status in (Status.CANCELLED, Status.SUCCESS, Status.INFEASIBLE),
            f"a cancelled run ended {result.status.value}")
    if result.status is Status.CANCELLED and cls.specs.anytime:
        _expect(cls, result.path is not None or not any(map(math.isfinite, reported)),
                "an anytime planner dropped its best path on cancel")


def check_an_interrupt_from_the_callback_cancels_it(cls: type[Planner],
                                                    problem: Problem) -> None:
    """A callback that raises KeyboardInterrupt (Ctrl-C while it runs) cancels the run: status
    ``cancelled``, never the exception, and an anytime planner keeps the path it reported."""
    if not cls.specs.supports_callback:
        return
    reported: list[float] = []

    def interrupt(info: IterationInfo) -> None:
        reported.append(info.best_cost)
        raise KeyboardInterrupt

    try:
        result = _run(cls, problem, callback=interrupt)
    except KeyboardInterrupt:
        raise _fail(cls, "a KeyboardInterrupt from the callback escaped instead of "
                         "cancelling the run") from None
    _expect(cls, result.status is Status.CANCELLED and result.stats.termination == "cancelled",
            f"an interrupt from the callback ended {result.status.value}, termination "
            f"{result.stats.termination}")
    if cls.specs.anytime and reported and math.isfinite(reported[0]):
        _expect(cls, result.path is not None, "an anytime planner dropped its best path on an "
                                              "interrupt")


CHECKS: tuple[Check, ...] = (
    check_a_tiny_time_limit_stops_it,
    check_an_iteration_budget_is_honoured_or_refused,
    check_stagnation_stops_an_iterative_planner,
    check_the_callback_is_called_or_refused,
    check_the_same_seed_gives_the_same_result,
    check_the_recorded_seed_repeats_the_run,
    check_success_is_feasible_to_the_evaluator,
    check_the_result_round_trips_through_json,
    check_bad_endpoints_get_the_same_status,
    check_a_walled_goal_is_not_a_success,
    check_the_problem_is_left_as_it_was,
    check_a_warm_start_is_taken_or_refused,
    check_unknown_parameters_are_refused,
    check_an_objective_is_minimised_or_refused,
    check_a_scenario_is_refused,
    check_a_cancel_stops_it,
    check_an_interrupt_from_the_callback_cancels_it,
)


def default_problem() -> Problem:
    """The checks' problem: the paper's set 2 with static and mobile threats."""
    from uavplan import bundled_scenario
    from uavplan.model.scenario import load_scenario

    return Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mixed")))


def planner_checks(cls: type[Planner], problem: Problem | None = None
                   ) -> Iterator[tuple[str, Callable[[], None]]]:
    """Each contract check of ``cls`` as (name, call), on ``problem`` (default: the paper's
    set 2), for a test runner to parametrise over."""
    problem = problem or default_problem()
    for check in CHECKS:
        yield check.__name__, lambda check=check: check(cls, problem)


def check_planner(cls: type[Planner], problem: Problem | None = None) -> None:
    """Run every contract check on the planner class ``cls`` (on ``problem``, default the
    paper's set 2); raises :class:`ContractError` at the first one it fails.

    Examples
    --------
    >>> from uavplan.planners import planner_class
    >>> check_planner(planner_class("astar"))
    """
    _expect(cls, isinstance(cls, type) and issubclass(cls, Planner),
            "must be a subclass of uavplan.planners.base.Planner")
    for _, run in planner_checks(cls, problem):
        run()

