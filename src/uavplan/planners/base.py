"""What every planner shares: parameters, the registry, termination and the Result assembly.

A planner is its hyperparameters (validated at construction, frozen) and one call,
``plan(scenario, *, seed, time_limit, callback) -> Result``. Run state lives inside the call.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import numba
import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from uavplan.errors import ParameterError
from uavplan.evaluate import evaluate
from uavplan.grid import Lattice
from uavplan.result import Path, Result, Status
from uavplan.scenario import Scenario
from uavplan.threats import P_CORE, ThreatTable

__all__ = [
    "IterationInfo",
    "Planner",
    "PlannerParams",
    "Termination",
    "check_run_arguments",
    "endpoint_problem",
    "finish",
    "get_planner",
    "lattice_path",
    "planner_names",
    "register",
]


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
    """What an iterative planner reports to its callback after each iteration."""

    iteration: int
    iterations: int
    best_cost: float
    best_length: float
    success_rate: float


Callback = Callable[[IterationInfo], None]


class Planner(Protocol):
    """The one planner interface (OMPL's Planner, scikit-learn's estimator rule)."""

    name: ClassVar[str]
    params: PlannerParams

    def plan(self, scenario: Scenario, *, seed: int | None = None,
             time_limit: float | None = None, callback: Callback | None = None) -> Result:
        """Plan a path for ``scenario``; never raises for a planning outcome."""
        ...


_REGISTRY: dict[str, type] = {}


def register(cls: type) -> type:
    """Class decorator: make a planner available by its ``name``; its ``plan`` refuses a bad
    seed or time limit (:func:`check_run_arguments`) before any work."""
    plan = cls.plan

    @functools.wraps(plan)
    def checked_plan(self: Any, scenario: Scenario, *, seed: int | None = None,
                     time_limit: float | None = None, **options: Any) -> Result:
        check_run_arguments(seed, time_limit)
        return plan(self, scenario, seed=seed, time_limit=time_limit, **options)

    cls.plan = checked_plan
    _REGISTRY[cls.name] = cls
    return cls


def check_run_arguments(seed: int | None, time_limit: float | None) -> None:
    """Refuse a seed that is not a non-negative integer and a time limit that is not a
    positive finite number of seconds (ParameterError, one line)."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                             or seed < 0):
        raise ParameterError("planner", "seed", "must be a non-negative integer", seed)
    if time_limit is not None:
        _check_time_limit(time_limit)


def _check_time_limit(time_limit: float) -> None:
    if (isinstance(time_limit, bool) or not isinstance(time_limit, int | float)
            or not math.isfinite(time_limit) or time_limit <= 0):
        raise ParameterError("planner", "time_limit", "must be a positive number of seconds",
                            time_limit)


def planner_names() -> list[str]:
    """Names of every registered planner (importing this module runs ``uavplan.planners``
    first, whose imports of every planner module register them all)."""
    return sorted(_REGISTRY)


def get_planner(name: str, **params: Any) -> Planner:
    """A planner by registry name with validated parameters.

    Raises :class:`~uavplan.errors.ParameterError` naming the parameter for an unknown name or
    a bad value.

    Examples
    --------
    >>> get_planner("aco", ants=20).params.ants
    20
    """
    names = planner_names()
    if name not in _REGISTRY:
        raise ParameterError("planner", "name", f"unknown planner; choose from {', '.join(names)}",
                            name)
    cls = _REGISTRY[name]
    try:
        return cls(**params)
    except ValidationError as exc:
        error = exc.errors(include_url=False)[0]
        loc = ".".join(str(p) for p in error["loc"])
        problem = "unknown parameter" if error["type"] == "extra_forbidden" else error["msg"]
        raise ParameterError(f"planner {name}", loc, problem.removeprefix("Value error, "),
                            error.get("input")) from None


@dataclass
class Termination:
    """Stopping rule of an iterative search: iterations | time limit, whichever comes first.

    (Stagnation is decided inside the colony kernels, so that it does not depend on how the
    iterations are batched into kernel calls.)
    """

    iterations: int
    time_limit: float | None = None
    started: float = field(default_factory=time.perf_counter)
    reason: str = ""

    def __post_init__(self) -> None:
        if self.time_limit is not None:
            _check_time_limit(self.time_limit)

    def update(self, iteration: int) -> bool:
        """After ``iteration`` (1-based): True, with ``reason`` set, when the run should stop."""
        if iteration >= self.iterations:
            self.reason = "iterations"
        elif self.time_limit is not None and self.elapsed >= self.time_limit:
            self.reason = "time_limit"
        return bool(self.reason)

    @property
    def elapsed(self) -> float:
        """Seconds since the run started."""
        return time.perf_counter() - self.started


def endpoint_problem(scenario: Scenario, lattice: Lattice) -> tuple[Status, str] | None:
    """Why planning cannot start, or None: S or D not free on the lattice, or S inside a
    mobile core (plus uav.radius) at t = 0."""
    if lattice.start_node < 0:
        return Status.INVALID_START, ("the start is not free (inside a static threat, a blocked "
                                      "cell, or with no free connector to the grid)")
    if lattice.goal_node < 0:
        return Status.INVALID_GOAL, ("the goal is not free (inside a static threat, a blocked "
                                     "cell, or with no free connector to the grid)")
    table = ThreatTable.from_scenario(scenario)
    if table.count:
        positions = table.positions(scenario.start_time)
        limits = table.params[:, P_CORE] + scenario.uav.radius
        distance = np.linalg.norm(positions - np.asarray(scenario.start), axis=1)
        inside = np.flatnonzero((limits > 0) & (distance <= limits))
        if len(inside):
            return Status.INVALID_START, (f"the start is inside the core of mobile threat "
                                          f"{inside[0]} at t={scenario.start_time:g}")
    return None


def lattice_path(lattice: Lattice, nodes: np.ndarray, scenario: Scenario,
                 step_dt: np.ndarray) -> Path:
    """A lattice node sequence as a timed path S, nodes, D from ``scenario.start_time``
    (MODEL.md §4 time models): lattice moves take ``step_dt[d]``; connectors length / v.
    """
    nodes = np.asarray(nodes, dtype=np.int64)
    waypoints = lattice.node_path_to_waypoints(nodes)
    speed = scenario.uav.speed
    times = [scenario.start_time]
    first = np.linalg.norm(lattice.xy[nodes[0]] - lattice.start)
    if first > 1e-12:
        times.append(times[-1] + first / speed)
    times.extend(times[-1] + np.cumsum(step_dt[lattice.move_directions(nodes)]))
    last = np.linalg.norm(lattice.goal - lattice.xy[nodes[-1]])
    if last > 1e-12:
        times.append(times[-1] + last / speed)
    return Path(waypoints, np.asarray(times))


def finish(planner: str, scenario: Scenario, seed: int | None, params: PlannerParams,
           path: Path | None, status: Status, message: str = "", **extra: Any) -> Result:
    """Score ``path`` with the evaluator and build the Result.

    A path the evaluator finds infeasible never leaves as a success: its status becomes
    ``infeasible`` with the violation as the message.
    """
    metrics = None
    if path is not None:
        metrics = evaluate(scenario, path.waypoints, path.times)
        if status is Status.SUCCESS and not metrics.feasible:
            status, message = Status.INFEASIBLE, f"evaluator: {metrics.violation}"
    return Result(planner=planner, status=status, scenario=scenario.name, seed=seed,
                  params=params.model_dump(mode="json"), path=path, metrics=metrics,
                  message=message, **extra)
