"""What every planner shares: the base class with the one contract, parameters,
termination and cancellation, and the Result assembly.

A planner is its hyperparameters (validated at construction, frozen) and one call,
``plan(problem, *, seed, termination, time_limit, callback, warm_start, cancel) -> Result`` on
a :class:`~uavplan.world.core.Problem` (OMPL's ``Planner::solve`` on a ProblemDefinition).
The public :meth:`Planner.plan` checks the arguments and starts the clock; a subclass
implements only ``_solve``. Run state lives inside the call. What a planner can do beyond a
time limit is declared in its :class:`PlannerSpecs` (OMPL's PlannerSpecs); an argument asking
for more is refused, never ignored.
"""

from __future__ import annotations

import math
import numbers
import secrets
import threading
import time
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Literal

import numba
import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator

from uavplan.errors import MissingExtraError, ParameterError
from uavplan.evaluation.evaluate import Metrics, PathError, evaluate
from uavplan.model.objective import (
    CORNER_KINDS,
    EDGE_KINDS,
    LinearForm,
    ObjectiveTerm,
    split_objective,
)
from uavplan.model.scenario import Scenario
from uavplan.planners.prepare import (
    prepare_kernels,
    prepare_variants,
    standard_variants,
    with_compile_time,
)
from uavplan.planners.registry import get_planner, planner_class, planner_names
from uavplan.result import Path, Result, RunStats, Status, WarmState
from uavplan.world.core import Problem
from uavplan.world.geometry import vector_length
from uavplan.world.lattice import LatticeLike
from uavplan.world.lattice.grid import CONNECTOR_MIN, Frame

__all__ = [
    "FRAME_HELP",
    "CancelToken",
    "FrameChoice",
    "IterationInfo",
    "Planner",
    "PlannerParams",
    "PlannerSpecs",
    "Termination",
    "TerminationClock",
    "check_run_arguments",
    "endpoint_result",
    "finish",
    "is_cancelled",
    "lattice_frame",
    "lattice_path",
    "planner_specs",
    "prepare_planners",
    "run_seed",
    "stop_outcome",
]

#: The lattice frame parameter of every lattice planner: ``default`` is the planner's own
#: (the paper's for the colony planners, the scenario's for the exact ones), ``scenario`` the
#: scenario's grid.frame, ``aligned`` and ``map`` themselves (occupancy grids are always map).
FrameChoice = Literal["default", "scenario", "aligned", "map"]
#: What ``frame`` means, for every planner's parameter description.
FRAME_HELP = ("lattice frame: default (the planner's own), scenario (grid.frame), aligned "
              "(the paper's, along S–D) or map")


def lattice_frame(choice: FrameChoice, default: Frame | None) -> Frame | None:
    """The frame ``choice`` asks of :meth:`Problem.lattice <uavplan.world.core.Problem.lattice>`,
    for a planner whose own frame is ``default`` (None: the scenario's)."""
    if choice == "default":
        return default
    return None if choice == "scenario" else choice


class PlannerParams(BaseModel):
    """Base of every planner's parameters: frozen, unknown names refused.

    A ``threads`` parameter above the cores numba may use (NUMBA_NUM_THREADS, the machine's
    cores by default) is clamped to them: a run's result does not depend on its thread count.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("threads", check_fields=False)
    @classmethod
    def _at_most_the_cores(cls, threads: int) -> int:
        return min(threads, numba.config.NUMBA_NUM_THREADS)


@dataclass(frozen=True)
class IterationInfo:
    """What every planner reports to its callback after each unit of progress, meaning the
    same in each: ``iteration`` counts the reports (1, 2, …: colony iterations, generations,
    chunks of the exact search); ``iterations`` is how many are planned (0 when unknown in
    advance), the same in every report of a run; ``best_cost`` is the planner's own cost of
    the best complete path so far (inf before one; the fuel cost of the shortest path for
    ``astar``); ``best_length`` its length (nan where the planner does not track it);
    ``success_rate`` the share of this report's candidates that reached the goal (an exact
    search: 0 before a path, 1 after)."""

    iteration: int
    iterations: int
    best_cost: float
    best_length: float
    success_rate: float


Callback = Callable[[IterationInfo], None]


@dataclass(frozen=True)
class PlannerSpecs:
    """What a planner can do beyond honouring a time limit (OMPL's PlannerSpecs). A run
    argument needing a capability the planner lacks is refused with a ParameterError."""

    #: It runs iterations: a Termination's ``iterations`` and ``stagnation`` apply to it.
    iterative: bool = False
    #: Stopped early (time limit, Ctrl-C), it returns the best path found so far.
    anytime: bool = False
    #: It calls ``callback`` with an :class:`IterationInfo` as it goes.
    supports_callback: bool = False
    #: It takes ``warm_start``, the ``warm_state`` of an earlier Result of its kind.
    supports_warm_start: bool = False
    #: It draws no random numbers: the seed changes nothing (so none is drawn for it).
    deterministic: bool = False
    #: It minimises a scenario's ``objective`` block (any weighted sum of its terms); a planner
    #: without it searches the paper's cost, so it minimises an objective that weighs only the
    #: threat cost, the length and the ascent and refuses any other.
    supports_objective: bool = False
    #: It searches the paper's cost plus an objective's subpath and waypoint terms
    #: (:data:`~uavplan.model.objective.EDGE_KINDS`: danger bands, altitude deviations), each
    #: added to the move it belongs to, so that it minimises them exactly too.
    supports_edge_terms: bool = False
    #: With ``supports_edge_terms``, it also searches the terms charged at corners
    #: (:data:`~uavplan.model.objective.CORNER_KINDS`: turns, climb-angle changes): the exact
    #: search with the incoming move in its state, the colony in each path's score.
    supports_corner_terms: bool = False

    @property
    def takes_corner_terms(self) -> bool:
        """Whether it minimises an objective with turn or climb-angle-change terms."""
        return self.supports_objective or (self.supports_edge_terms
                                           and self.supports_corner_terms)


@dataclass(frozen=True)
class Termination:
    """When a run stops: its time limit, its iteration budget or its stagnation (that many
    iterations without a better best), whichever comes first (OMPL's
    PlannerTerminationCondition, pymoo's TerminateIfAny). None is no such limit; a planner's
    own budget parameters (``iterations``, ``stagnation``) hold as well, the stricter winning.
    """

    time_limit: float | None = None
    iterations: int | None = None
    stagnation: int | None = None

    def __post_init__(self) -> None:
        if self.time_limit is not None:
            _check_time_limit(self.time_limit)
            object.__setattr__(self, "time_limit", float(self.time_limit))
        for name in ("iterations", "stagnation"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool)
                                      or not isinstance(value, int | np.integer) or value < 1):
                raise ParameterError("termination", name, "must be a positive integer", value)
            if value is not None:
                object.__setattr__(self, name, int(value))

    def __or__(self, other: Termination) -> Termination:
        """Stop when either would: the stricter of each limit."""
        def stricter(a: Any, b: Any) -> Any:
            return b if a is None else a if b is None else min(a, b)

        return Termination(stricter(self.time_limit, other.time_limit),
                           stricter(self.iterations, other.iterations),
                           stricter(self.stagnation, other.stagnation))

    def start(self, started: float | None = None, cancel: CancelToken | None = None
              ) -> TerminationClock:
        """This rule applied to a run that began at ``started`` (perf_counter; now), stopped
        early when ``cancel`` is set."""
        return TerminationClock(self, time.perf_counter() if started is None else started,
                                cancel=cancel)


#: The iterations of the tiny run that loads an iterative planner's kernels.
PREPARE_ITERATIONS = 2


class CancelToken:
    """Stops a run from another thread (a GUI's stop button, a service's request deadline):
    the planner sees it at its next check of the clock — between colony iterations, search
    chunks or generations — and returns what it has, with status ``cancelled``; an anytime
    planner keeps its best path.

    Examples
    --------
    >>> token = CancelToken()
    >>> token.cancelled, token.cancel(), token.cancelled
    (False, None, True)
    """

    def __init__(self) -> None:
        self._event = threading.Event()

    def cancel(self) -> None:
        """Ask the run to stop."""
        self._event.set()

    @property
    def cancelled(self) -> bool:
        """True once :meth:`cancel` has been called."""
        return self._event.is_set()


def is_cancelled(token: CancelToken | None) -> bool:
    """Whether ``token`` is given and set (a run without one is never cancelled by it)."""
    return token is not None and token.cancelled


@dataclass
class TerminationClock:
    """A :class:`Termination` applied to one run; ``reason`` says why it stopped once it has
    (``iterations``, ``time_limit``, ``stagnation``, or what the planner sets)."""

    rule: Termination
    started: float
    reason: str = ""
    cancel: CancelToken | None = field(default=None, repr=False)
    _best: float = field(default=math.inf, repr=False)
    _stale: int = field(default=0, repr=False)

    @property
    def elapsed(self) -> float:
        """Seconds since the run started."""
        return time.perf_counter() - self.started

    def budget(self, planned: int) -> int:
        """The iterations a run planned for ``planned`` may use."""
        return min(planned, self.rule.iterations or planned)

    def stagnation(self, planned: int) -> int:
        """The stricter of a planner's stagnation ``planned`` (0 = off) and the rule's."""
        limits = [n for n in (planned, self.rule.stagnation) if n]
        return min(limits, default=0)

    def out_of_time(self) -> bool:
        """True, with ``reason`` set, once the time limit has passed or the run was cancelled
        (``reason`` ``cancelled``: by the token, or by :meth:`cancelled` on Ctrl-C)."""
        if is_cancelled(self.cancel):
            self.reason = "cancelled"
        limit = self.rule.time_limit
        if self.reason != "cancelled" and limit is not None and self.elapsed >= limit:
            self.reason = "time_limit"  # also after the loop ended, for work done after it
        return self.cut_short

    @property
    def cut_short(self) -> bool:
        """Whether the time limit or a cancel ended the run: nothing more may run after it
        (as it stands when the run was last checked, :meth:`out_of_time`)."""
        return self.reason in ("time_limit", "cancelled")

    def cancelled(self) -> None:
        """Record that the run was cancelled (Ctrl-C inside a planner's loop)."""
        self.reason = "cancelled"

    def stagnated(self) -> None:
        """Record that the run's best stopped improving (a planner that counts its own
        stagnation), unless its time limit or a cancel has already ended it: those say that
        nothing more may run (a colony's corridor search after it, say), so they stand."""
        if not self.cut_short:
            self.reason = "stagnation"

    def update(self, iteration: int, budget: int, best_cost: float | None = None) -> bool:
        """After ``iteration`` (1-based) of ``budget``: True, with ``reason`` set, when the run
        should stop. Stagnation is counted here only when ``best_cost`` is given (the colony
        kernels count their own, so that it does not depend on how iterations are batched)."""
        if best_cost is not None:
            self._stale = 0 if best_cost < self._best else self._stale + 1
            self._best = min(self._best, best_cost)
        stale = (best_cost is not None and self.rule.stagnation is not None
                 and self._stale >= self.rule.stagnation)
        if iteration >= budget and not is_cancelled(self.cancel):
            self.reason = "iterations"
        elif not self.out_of_time() and stale:
            self.reason = "stagnation"
        return bool(self.reason)


class Planner(ABC):
    """The base of every planner (OMPL's Planner, scikit-learn's estimator rule): its
    parameters, validated and frozen at construction, and one public call, :meth:`plan`.

    A subclass sets ``name``, ``specs`` and ``params_type`` and implements :meth:`_solve`;
    :func:`~uavplan.planners.registry.register` makes it available by name, and
    :func:`uavplan.planners.checks.check_planner` checks it against the contract.
    """

    name: ClassVar[str]
    specs: ClassVar[PlannerSpecs] = PlannerSpecs()
    params_type: ClassVar[type[PlannerParams]] = PlannerParams

    def __init__(self, **params: object) -> None:
        self.params = self.params_type(**params)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"

    def _prepare_kernels(self, twin: Problem) -> None:
        """Call every compiled function a run of this planner calls, on ``twin``, a tiny
        problem of the same kind (:func:`~uavplan.planners.prepare.prepare_kernels`): by
        default a run with the planner's parameters (and ``prepare_budget``, when the class
        has one) of at most :data:`PREPARE_ITERATIONS` iterations, so that a planner's
        preparation stays tiny whatever budget its parameters plan. It runs in the thread
        that asked, holding the preparation lock: one that plans in threads of its own and
        waits for them must not have them start plans of their own (they would wait for it)."""
        self.plan(twin, seed=0, termination=Termination(iterations=PREPARE_ITERATIONS)
                  if self.specs.iterative else None)

    def plan(self, problem: Problem, *, seed: int | None = None,
             termination: Termination | None = None, time_limit: float | None = None,
             callback: Callback | None = None, warm_start: WarmState | None = None,
             cancel: CancelToken | None = None) -> Result:
        """Plan a path for ``problem``; never raises for a planning outcome.

        Before any work it refuses a problem that is not a :class:`Problem`, a bad seed or
        time limit (:func:`check_run_arguments`) and any argument the ``specs`` do not declare,
        with a one-line :class:`~uavplan.errors.ParameterError`. Without a ``seed`` it draws
        one and records it in the result (:func:`run_seed`), so that the run can be repeated.
        ``termination`` and the ``time_limit`` shorthand stop the run, whichever comes first,
        and so does ``cancel`` set from another thread; one set before the planner starts
        (before ``plan`` is called, or while its kernels load) ends the run there, ``cancelled``
        with no path, and one set before the call loads no kernels either. The
        planner solves :attr:`Problem.local <uavplan.world.core.Problem.local>`, the problem
        relative to the map, and the path, snapshots and warm state come back in map
        coordinates.
        """
        if not isinstance(problem, Problem):
            raise ParameterError(f"planner {self.name}", "problem",
                                 "must be a Problem: Problem.from_scenario(scenario)",
                                 type(problem).__name__)
        if problem.scenario.fleet is not None:
            raise ParameterError(problem.scenario.name, "fleet", "Planner.plan plans one UAV; "
                                 "plan a fleet with uavplan.planners.fleet.plan_fleet (or "
                                 "uavplan plan)")
        check_run_arguments(seed, time_limit)
        seed = run_seed(seed, self.specs)
        rule = _run_termination(termination, time_limit)
        _check_capabilities(self.name, self.specs, rule, callback, warm_start)
        form = _paper_cost_form(self.name, self.specs, problem)
        if cancel is not None and not isinstance(cancel, CancelToken):
            raise ParameterError(f"planner {self.name}", "cancel", "must be a CancelToken",
                                 cancel)
        local = problem.local
        if warm_start is not None and local is not problem:
            warm_start = warm_start.moved(*(-v for v in problem.world.origin))
        compile_s = (0.0 if is_cancelled(cancel)  # never charged to the time limit
                     else prepare_kernels(self, local))
        searched = local if form is None else local.with_paper_cost(*form)
        stop = rule.start(cancel=cancel)
        try:
            result = (self._interrupted(searched, seed, stop) if is_cancelled(cancel)
                      else self._solve(searched, seed=seed, stop=stop, callback=callback,
                                       warm_start=warm_start))
        except KeyboardInterrupt:
            result = self._interrupted(searched, seed, stop)
        if result.stats.plan_time_s is None:  # a run that ended before it began (endpoints)
            result = replace(result, stats=replace(result.stats, plan_time_s=stop.elapsed))
        if local is not problem:  # scored there for the problem's own cost
            result = in_map_coordinates(result, problem)
        elif searched is not local:
            result = _rescored(result, local)
        return with_compile_time(result, compile_s)

    def _interrupted(self, problem: Problem, seed: int | None, stop: TerminationClock
                     ) -> Result:
        """The ``cancelled`` result of a run whose Ctrl-C reached ``plan`` rather than the
        planner's own loops (before or after them: setup, scoring), or whose token was set
        before it began: no path, as the planner had none to give back."""
        stop.cancelled()
        return finish(self.name, problem, seed, self.params, None, Status.CANCELLED,
                      "cancelled", stats=RunStats(plan_time_s=stop.elapsed,
                                                  termination="cancelled"))

    @abstractmethod
    def _solve(self, problem: Problem, *, seed: int | None, stop: TerminationClock,
               callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Solve ``problem`` until ``stop`` says so; arguments already checked."""


def run_seed(seed: int | None, specs: PlannerSpecs) -> int | None:
    """The seed a run uses and its result records: ``seed``, or, when none is given, a fresh
    32-bit one, so that the run can be repeated — but none for a planner that draws no random
    numbers (``specs.deterministic``), whose result would otherwise show a seed that changed
    nothing."""
    if seed is None:
        return None if specs.deterministic else secrets.randbits(32)
    return int(seed)  # a numpy integer too, recorded as the int a result file can hold


def stop_outcome(stop: TerminationClock, found: bool, missing: str) -> tuple[Status, str]:
    """The status every planner gives a run that ended: ``cancelled`` when cancelled (an
    anytime planner still returns its best path), else ``success`` when a path was found —
    whatever stopped the search, its ``termination`` says which — else ``timeout`` when the
    time limit passed and ``not_found`` otherwise, with ``missing`` as the message."""
    if stop.reason == "cancelled":
        return Status.CANCELLED, "cancelled"
    if found:
        return Status.SUCCESS, ""
    return (Status.TIMEOUT if stop.reason == "time_limit" else Status.NOT_FOUND), missing


def _run_termination(termination: Termination | None, time_limit: float | None
                     ) -> Termination:
    """``termination`` with the ``time_limit`` shorthand folded in."""
    if termination is not None and not isinstance(termination, Termination):
        raise ParameterError("planner", "termination", "must be a Termination", termination)
    return (termination or Termination()) | Termination(time_limit=time_limit)


def _check_capabilities(name: str, specs: PlannerSpecs, rule: Termination,
                        callback: Callback | None, warm_start: WarmState | None) -> None:
    """Refuse, naming the planner and the argument, what ``specs`` do not declare."""
    where = f"planner {name}"
    if not specs.iterative:
        for field_name in ("iterations", "stagnation"):
            if getattr(rule, field_name) is not None:
                raise ParameterError(where, f"termination.{field_name}",
                                    "not an iterative planner: only a time limit stops it",
                                    getattr(rule, field_name))
    if callback is not None and not specs.supports_callback:
        raise ParameterError(where, "callback", "not supported: this planner reports no "
                                               "progress")
    if warm_start is not None:
        if not specs.supports_warm_start:
            raise ParameterError(where, "warm_start", "not supported: this planner cannot "
                                                     "start from an earlier run")
        if not isinstance(warm_start, WarmState):
            raise ParameterError(where, "warm_start", "must be an earlier result's "
                                                     "warm_state", warm_start)


def _paper_cost_form(name: str, specs: PlannerSpecs, problem: Problem
                     ) -> tuple[LinearForm, tuple[ObjectiveTerm, ...]] | None:
    """How a planner of the paper's cost searches ``problem``'s objective: None when there is
    none or the planner minimises any objective (``specs.supports_objective``); else the
    objective as a weighted sum of I_T, L and the ascent, which that planner searches as the
    paper's cost with those weights (:meth:`Problem.with_paper_cost
    <uavplan.world.core.Problem.with_paper_cost>`), exactly, and for a planner that
    ``supports_edge_terms`` its subpath and waypoint terms beside. Any other objective is
    refused, naming its first other term and the planners that minimise it."""
    objective = problem.scenario.objective
    if objective is None or specs.supports_objective:
        return None
    edge_terms: tuple[ObjectiveTerm, ...] = ()
    linear = objective
    if specs.supports_edge_terms:
        linear, edge_terms = split_objective(
            objective, EDGE_KINDS + (CORNER_KINDS if specs.takes_corner_terms else ()))
    try:
        form = problem.scenario.model_copy(update={"objective": linear}).linear_objective()
    except ValueError as exc:
        able = [other for other in planner_names() if planner_specs(other).supports_objective]
        where = objective.first_corner_term
        reason = (f"terms[{where}] ({objective.terms[where].label}) is charged at corners, "
                  "which this planner's search does not hold in its state"
                  if where is not None and specs.supports_edge_terms else
                  f"{exc}: this planner minimises only such sums"
                  + _edge_terms_beside(specs))
        if where is not None:
            lattice = [other for other in planner_names()
                       if planner_specs(other).takes_corner_terms and other not in able]
            reason += f" ({', '.join(lattice)} minimise it on their lattices)"
        raise ParameterError(f"planner {name}", "objective", f"{reason}; these minimise any "
                             f"objective: {', '.join(able)}") from None
    return form, edge_terms


def _edge_terms_beside(specs: PlannerSpecs) -> str:
    """What a planner that ``supports_edge_terms`` minimises beside a linear sum, in words
    (empty for one that does not)."""
    if not specs.supports_edge_terms:
        return ""
    kinds = ["danger bands", "altitude deviations"]
    if specs.takes_corner_terms:
        kinds += ["turns", "climb-angle changes"]
    return f", with {', '.join(kinds[:-1])} and {kinds[-1]}"


def _rescored(result: Result, problem: Problem) -> Result:
    """``result`` with its path scored for ``problem`` (the status and message that leave,
    as :func:`finish` says): a run searched on another statement of the same cost."""
    metrics, status, message = _scored(problem, result.path, result.status, result.message)
    return replace(result, metrics=metrics, status=status, message=message)


def check_run_arguments(seed: int | None, time_limit: float | None) -> None:
    """Refuse a seed that is not a non-negative integer and a time limit that is not a
    positive finite number of seconds (ParameterError, one line)."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                             or seed < 0):
        raise ParameterError("planner", "seed", "must be a non-negative integer", seed)
    if time_limit is not None:
        _check_time_limit(time_limit)


def _check_time_limit(time_limit: float) -> None:
    if (isinstance(time_limit, bool) or not isinstance(time_limit, numbers.Real)
            or not math.isfinite(time_limit) or time_limit <= 0):
        raise ParameterError("planner", "time_limit", "must be a positive number of seconds",
                            time_limit)


def prepare_planners(names: Iterable[str] | None = None) -> float:
    """Compile (or load from numba's cache) the kernels of the planners ``names`` (every one)
    at their default parameters, for every kind of scenario
    (:func:`~uavplan.planners.prepare.standard_variants`), so that a worker's first task
    loads nothing and numba's on-disk cache is full; returns the seconds it took. A planner
    whose optional extra is not installed is skipped with a warning naming the extra."""
    planners = []
    for name in planner_names() if names is None else names:
        try:
            planners.append(get_planner(name))
        except MissingExtraError as exc:
            warnings.warn(f"{exc}; skipped", stacklevel=2)
    return prepare_variants(planners, standard_variants())


def planner_specs(name: str) -> PlannerSpecs:
    """What the planner ``name`` declares it can do (see :class:`PlannerSpecs`)."""
    return planner_class(name).specs


def lattice_path(lattice: LatticeLike, nodes: np.ndarray, scenario: Scenario,
                 step_dt: np.ndarray, wait_dt: float = 0.0) -> Path:
    """A lattice node sequence as a timed path S, nodes, D from ``scenario.start_time``
    (docs/model.md §4 time models): lattice moves take ``step_dt[d]``, a node repeated (a wait in
    place, for a UAV that can hover) ``wait_dt``; connectors length / v. Each wait of the
    sequence stays a subpath of its own, so that the evaluator samples eq. 9 over it as the
    search did and the path costs what the search found.
    """
    nodes = np.asarray(nodes, dtype=np.int64)
    waypoints = lattice.node_path_to_waypoints(nodes)
    speed = scenario.uav.speed
    times = [scenario.start_time]
    first = vector_length(lattice.positions[nodes[0]] - lattice.start)
    if first > CONNECTOR_MIN:
        times.append(times[-1] + first / speed)
    waits = np.diff(nodes) == 0
    if waits.any() and not wait_dt > 0:
        raise ValueError("a node sequence that stays in place needs the wait's duration")
    times.extend(times[-1] + np.cumsum(np.where(waits, wait_dt,
                                                step_dt[lattice.move_directions(nodes)])))
    last = vector_length(lattice.goal - lattice.positions[nodes[-1]])
    if last > CONNECTOR_MIN:
        times.append(times[-1] + last / speed)
    return Path(waypoints, np.asarray(times))


def finish(planner: str, problem: Problem, seed: int | None, params: PlannerParams,
           path: Path | None, status: Status, message: str = "", **extra: Any) -> Result:
    """Score ``path`` with the evaluator and build the Result.

    A path the evaluator finds infeasible never leaves as a success: its status becomes
    ``infeasible`` with the violation as the message (a cancelled run's best path too keeps
    its status, with the violation added to its message). A path it cannot score at all
    (bad times) is ``infeasible``, kept without metrics: a planning outcome, never an
    exception.
    """
    metrics, status, message = _scored(problem, path, status, message)
    return Result(planner=planner, status=status, scenario=problem.scenario.name, seed=seed,
                  params=params.model_dump(mode="json"), path=path, metrics=metrics,
                  message=message, **extra)


def _scored(problem: Problem, path: Path | None, status: Status, message: str
            ) -> tuple[Metrics | None, Status, str]:
    """The evaluator's metrics of ``path`` and the status and message they leave (see
    :func:`finish`)."""
    if path is None:
        return None, status, message
    try:
        metrics = evaluate(problem, path.waypoints, path.times)
    except PathError as exc:
        return None, Status.INFEASIBLE, f"evaluator: {exc.field}: {exc.problem}"
    if status is Status.SUCCESS and not metrics.feasible:
        return metrics, Status.INFEASIBLE, f"evaluator: {metrics.violation}"
    if not metrics.feasible and "evaluator:" not in message:
        message = "; ".join(filter(None, (message, f"evaluator: {metrics.violation}")))
    return metrics, status, message


def in_map_coordinates(result: Result, problem: Problem) -> Result:
    """A Result of :attr:`problem.local <uavplan.world.core.Problem.local>` with its path,
    snapshots and warm state moved to ``problem``'s map coordinates, and its path scored
    there (where the user will score it, with the coordinates' rounding)."""
    world = problem.world
    path = result.path
    if path is not None:
        path = Path(problem.path_to_map(path.waypoints), path.times)
    snapshots = {k: world.to_map(np.asarray(v)).tolist() for k, v in result.snapshots.items()}
    metrics, status, message = _scored(problem, path, result.status, result.message)
    warm = None if result.warm_state is None else result.warm_state.moved(*world.origin)
    return replace(result, path=path, snapshots=snapshots, metrics=metrics, status=status,
                   message=message, warm_state=warm)


def endpoint_result(planner: str, problem: Problem, seed: int | None, params: PlannerParams,
                    lattice: LatticeLike | None = None) -> Result | None:
    """The Result of a run that cannot start (:meth:`Problem.endpoint_problem
    <uavplan.world.core.Problem.endpoint_problem>` on ``lattice``, or on the points without
    one), or None."""
    refusal = problem.endpoint_problem(lattice)
    if refusal is None:
        return None
    return finish(planner, problem, seed, params, None, Status(refusal[0]), refusal[1])
