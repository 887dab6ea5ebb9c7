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
from typing import Any, NamedTuple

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
    rule = kwargs["termination"]
    limited = kwargs.get("time_limit") is not None or (rule is not None
                                                        and rule.time_limit is not None)
    _expect_consistent(cls, problem, result, limited=limited)
    return result


def _expect_consistent(cls: type[Planner], problem: Problem, result: Result, *,
                       limited: bool) -> None:
    """What every result must be, whatever stopped its run: a known status; a path scored
    as the evaluator scores it, whatever the status (a success's feasible, at a finite cost);
    ``timeout`` only for a run with a time limit (``limited``), with termination
    ``time_limit`` and no path; ``cancelled`` with termination ``cancelled``."""
    status = result.status
    _expect(cls, status in STATUSES, f"unknown status {status}")
    _expect(cls, isinstance(result.stats, RunStats), "stats must be RunStats")
    if result.path is not None:
        _expect(cls, _evaluated(problem, result) == result.metrics,
                f"a {status.value} result whose metrics are not the evaluator's of its path")
    if status is Status.SUCCESS:
        _expect(cls, result.path is not None and result.metrics.feasible,
                "a success without a feasible path")
        _expect(cls, math.isfinite(result.metrics.total_cost),
                f"a success at cost {result.metrics.total_cost}")
    if status is Status.TIMEOUT:
        _expect(cls, limited, "timeout from a run that had no time limit")
        _expect(cls, result.path is None and result.stats.termination == "time_limit",
                "a timeout carries no path and says termination time_limit")
    if status is Status.CANCELLED:
        _expect(cls, result.stats.termination == "cancelled", "termination must say cancelled")


def _evaluated(problem: Problem, result: Result) -> Metrics | None:
    """The evaluator's metrics of the result's path (None for one it cannot score)."""
    try:
        return evaluate(problem, result.path.waypoints, result.path.times)
    except PathError:
        return None


class _Timed(NamedTuple):
    """A run waited for by :func:`_within`: its Result and when it began and ended
    (perf_counter, in its own thread)."""

    result: Result
    began: float
    ended: float

    @property
    def seconds(self) -> float:
        return self.ended - self.began


def _within(cls: type[Planner], seconds: float, what: str,
            call: Callable[[CancelToken], Result]) -> _Timed:
    """``call(token)`` run in a thread given ``seconds`` to return: a planner that ignores its
    stop fails the check rather than hang it. The run gets a cancel token, set when the wait
    gives up, so that a run deaf only to its clock still ends; one deaf to both is left to end
    on its own, on a problem of its own (the caller passes one)."""
    token = CancelToken()
    outcome: dict[str, Any] = {}

    def target() -> None:
        began = time.perf_counter()
        try:
            outcome["result"] = call(token)
        except BaseException as exc:  # raised again in the caller's thread
            outcome["error"] = exc
        outcome["timed"] = (began, time.perf_counter())

    thread = threading.Thread(target=target, name=f"check {cls.__name__}", daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        token.cancel()
        raise _fail(cls, f"still running {seconds:g} s after {what}")
    if "error" in outcome:
        raise outcome["error"]
    return _Timed(outcome["result"], *outcome["timed"])


def _allowance(cls: type[Planner], problem: Problem) -> float:
    """How long after a stop a run on ``problem`` may take to return: :data:`GRACE_S`, or half
    an ordinary run (kernels loaded and the problem's lattices built by it), whichever is
    longer."""
    prepare_kernels(cls(), problem.local)
    started = time.perf_counter()
    _run(cls, problem)
    return max(GRACE_S, 0.5 * (time.perf_counter() - started))


def check_a_tiny_time_limit_stops_it(cls: type[Planner], problem: Problem) -> None:
    """A time limit is honoured by the caller's clock: a run with a 1 µs limit returns within
    its allowance (:func:`_allowance`), with ``timeout`` and no path, ``success`` with one, or
    ``infeasible`` with a path the evaluator rejects; an iterative planner stops after at most
    one iteration and says so (termination ``time_limit``), so that one deaf to its clock is
    caught however short its default budget."""
    problem = Problem.from_scenario(problem.scenario)  # its own: a stuck run keeps it
    allowed = _allowance(cls, problem)
    timed = _within(cls, max(STUCK_S, 2 * allowed), "a 1 µs time limit",
                    lambda token: cls().plan(problem, seed=1, time_limit=1e-6, cancel=token))
    result = timed.result
    _expect_consistent(cls, problem, result, limited=True)
    _expect(cls, timed.seconds <= allowed, f"returned {timed.seconds:.3g} s after a 1 µs time "
                                           f"limit by the caller's clock (at most "
                                           f"{allowed:.3g} s)")
    _expect(cls, result.status in (Status.TIMEOUT, Status.SUCCESS, Status.INFEASIBLE),
            f"a tiny time limit ended with status {result.status.value}")
    if cls.specs.iterative:
        _expect(cls, result.stats.termination == "time_limit"
                and (result.stats.iterations or 0) <= 1,
                f"a 1 µs time limit ran {result.stats.iterations} iterations and ended "
                f"{result.stats.termination}")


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
    _run(cls, problem)  # every run a check makes is held to _expect_consistent
    result = _run(cls, open_field)
    _expect(cls, result.ok, f"an open field ended {result.status.value}: {result.message}")


def check_the_result_round_trips_through_json(cls: type[Planner], problem: Problem) -> None:
    """The Result survives JSON."""
    result = _run(cls, problem)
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


def _walled_goal(problem: Problem) -> Problem | None:
    """``problem`` with its goal free but walled in: in the hole of a square no-fly ring
    around it, at most 8 lattice steps wide and clear of the start; None when the map leaves
    no room for one (the start too near the goal, or the goal not free inside it)."""
    scenario = problem.scenario
    (sx, sy), (gx, gy) = scenario.start_xy, scenario.goal_xy
    step = scenario.grid.resolution
    outer = min(8 * step, 0.45 * max(abs(sx - gx), abs(sy - gy)))
    inner = outer / 2
    if inner < 2 * step + scenario.uav.radius:
        return None

    def square(half: float) -> tuple[tuple[float, float], ...]:
        return ((gx - half, gy - half), (gx + half, gy - half), (gx + half, gy + half),
                (gx - half, gy + half))

    ring = NoFlyZone(polygon=square(outer), holes=(square(inner),))
    walled = Problem.from_scenario(scenario.model_copy(update={
        "no_fly_zones": (*scenario.no_fly_zones, ring), "static_threats": (),
        "mobile_threats": ()}))
    return None if walled.endpoint_problem() is not None else walled


def check_a_walled_goal_is_not_a_success(cls: type[Planner], problem: Problem) -> None:
    """A goal no path can reach ends ``unreachable`` (proved), ``not_found`` (a search that
    gave up) or ``infeasible`` (a candidate the evaluator rejects): never a success, a
    refused endpoint (both are free), or a ``timeout`` without a time limit (where the map
    leaves room for the wall, :func:`_walled_goal`)."""
    walled = _walled_goal(problem)
    if walled is None:
        return
    result = _run(cls, walled)
    _expect(cls, result.status in (Status.UNREACHABLE, Status.NOT_FOUND, Status.INFEASIBLE),
            f"a walled-in goal ended {result.status.value}")


#: How deep :func:`_fingerprint` follows attributes and items.
_DEPTH = 8


def _fingerprint(problem: Problem) -> dict[str, str]:
    """A digest of every array (its dtype, shape and bytes) and plain value (number, string)
    the problem's world, query and local problem hold, by where they are held, and of its
    scenario: what no run may change."""
    digests: dict[str, str] = {"scenario": problem.scenario.model_dump_json()}
    seen: set[int] = set()

    def visit(value: Any, where: str, depth: int) -> None:
        if isinstance(value, (bool, int, float, str, np.generic)) or value is None:
            digests[where] = repr(value)
            return
        if id(value) in seen or depth > _DEPTH:
            return
        seen.add(id(value))
        if isinstance(value, np.ndarray):
            data = repr(value.tolist()).encode() if value.dtype.hasobject else value.tobytes()
            digests[where] = f"{value.dtype.str}{value.shape}" + hashlib.sha256(data).hexdigest()
        elif isinstance(value, BaseModel):
            digests[where] = value.model_dump_json()
        elif isinstance(value, dict):
            for key, item in value.items():
                visit(item, f"{where}[{key!r}]", depth + 1)
        elif isinstance(value, (list, tuple)):
            for i, item in enumerate(value):
                visit(item, f"{where}[{i}]", depth + 1)
        elif not isinstance(value, type) and not callable(value):
            for key in _attribute_names(value):
                visit(getattr(value, key, None), f"{where}.{key}", depth + 1)

    visit(problem.world, "world", 0)
    visit(problem.query, "query", 0)
    visit(problem.local.world, "local.world", 0)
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
    later query and planner): a first run leaves every array, value and the scenario it found
    as they were, and a second one too what the first built in the problem's caches
    (lattices, distances, query tables)."""
    problem = Problem.from_scenario(problem.scenario)
    changed: list[str] = []
    before = _fingerprint(problem)
    for _ in range(2):
        _run(cls, problem)
        after = _fingerprint(problem)
        changed += [where for where, digest in before.items() if after.get(where) != digest]
        before = after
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
    """A cancel token set from another thread stops the run within its allowance
    (:func:`_allowance`) by the caller's clock, with status ``cancelled`` (a run that ended
    before the cancel keeps its own), and an anytime planner keeps the best path it had
    reported."""
    problem = Problem.from_scenario(problem.scenario)  # its own: a stuck run keeps it
    allowed = _allowance(cls, problem)
    cancelled_at: list[float] = []
    reported: list[float] = []
    callback = ((lambda info: reported.append(info.best_cost))
                if cls.specs.supports_callback else None)

    def run(token: CancelToken) -> Result:
        def cancel() -> None:
            cancelled_at.append(time.perf_counter())
            token.cancel()

        timer = threading.Timer(0.05, cancel)
        timer.start()
        try:
            return cls().plan(problem, seed=1, cancel=token, callback=callback)
        finally:
            timer.cancel()

    timed = _within(cls, max(STUCK_S, 2 * allowed), "a cancel", run)
    result = timed.result
    _expect_consistent(cls, problem, result, limited=False)
    if cancelled_at:
        late = timed.ended - cancelled_at[0]
        _expect(cls, late <= allowed, f"returned {late:.3g} s after the cancel (at most "
                                      f"{allowed:.3g} s; {result.status.value})")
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

