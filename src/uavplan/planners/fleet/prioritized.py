"""Prioritized planning of a fleet (docs/model.md, "Fleets"; Erdmann & Lozano-Pérez 1987,
with the re-ordering of Bennewitz, Burgard & Thrun 2002).

The vehicles are planned one at a time, in priority order, each by the same single-UAV planner.
Every vehicle planned becomes, for the ones after it, a mobile threat whose hard core is the
separation plus its radius, in the airspace from its start time until it arrives
(:func:`~uavplan.planners.fleet.result.vehicle_threat`); so each later vehicle keeps its
distance from all earlier ones, and the plan is conflict-free by construction. When a vehicle
finds no path around those before it, it moves to the front and the fleet is planned again,
until an order succeeds, one repeats, or the budget runs out. The one evaluator then scores
every vehicle and checks every pair's separation exactly
(:func:`~uavplan.evaluation.fleet.evaluate_fleet`): ``success`` promises that check passed.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

from uavplan.errors import ParameterError
from uavplan.planners.base import CancelToken, Planner
from uavplan.planners.fleet.result import (
    FleetResult,
    fleet_of,
    scored_fleet,
    vehicle_seed,
    vehicle_threat,
)
from uavplan.result import Result, Status
from uavplan.world.core import Problem, World

__all__ = ["FleetClock", "prioritized_planning"]

#: Statuses a different priority order cannot change: the run was stopped. (A start that is
#: not free may be taken by a vehicle planned before, and a goal cut off by one; so those are
#: re-ordered like a missing path.)
_FINAL = frozenset({Status.TIMEOUT, Status.CANCELLED, Status.MEMORY_LIMIT})


#: The message of a vehicle the fleet's budget left no time for.
_NO_TIME_LEFT = "the fleet's time limit ran out before this vehicle"


@dataclass
class FleetClock:
    """The whole fleet's time budget, shared by its vehicles' plans. Loading kernels is never
    charged to a time limit, a fleet's included: each plan's ``compile_time_s`` is left out of
    the time spent (so a fleet's outcome does not depend on a cold kernel cache)."""

    started: float
    #: The budget in seconds (inf: none).
    limit: float
    #: Seconds of kernel loading the plans reported so far.
    loading_s: float = 0.0

    @classmethod
    def starting(cls, time_limit: float | None) -> FleetClock:
        """A clock started now with ``time_limit`` seconds (None: no limit)."""
        return cls(time.perf_counter(), math.inf if time_limit is None else time_limit)

    def elapsed(self) -> float:
        """Seconds since the start, less the kernel loading."""
        return time.perf_counter() - self.started - self.loading_s

    def left(self) -> float | None:
        """Seconds left (None without a limit)."""
        return None if math.isinf(self.limit) else self.limit - self.elapsed()

    def out_of_time(self) -> bool:
        """Whether the budget is spent."""
        return self.elapsed() >= self.limit

    def plan(self, planner: Planner, problem: Problem, **arguments: Any) -> Result:
        """``planner.plan(problem, **arguments)`` with the time left as its limit, its kernel
        loading given back to the budget."""
        left = self.left()
        limit = None if left is None else max(left, 1e-9)  # a limit must be positive
        result = planner.plan(problem, time_limit=limit, **arguments)
        self.loading_s += result.stats.compile_time_s or 0.0
        return result


def prioritized_planning(world: World, planner: Planner, *, seed: int | None = None,
                         time_limit: float | None = None, order: Sequence[str] | None = None,
                         max_orderings: int | None = None, cancel: CancelToken | None = None,
                         progress: Callable[[int, int], None] | None = None) -> FleetResult:
    """Plan every vehicle of ``world``'s fleet with ``planner``, by prioritized planning with
    re-ordering (module docstring).

    ``order`` is the first priority order (default: the fleet's own); ``max_orderings`` caps
    the orders tried (default: one per vehicle); ``time_limit`` is the whole fleet's budget,
    each vehicle getting what is left of it; ``cancel`` stops the run between vehicles and
    inside the one being planned; ``progress(planned, vehicles)`` is told after each vehicle
    of an attempt is planned.
    """
    return prioritized_on(world, planner, FleetClock.starting(time_limit), seed=seed,
                          order=order, max_orderings=max_orderings, cancel=cancel,
                          progress=progress)


def prioritized_on(world: World, planner: Planner, clock: FleetClock, *,
                   seed: int | None = None, order: Sequence[str] | None = None,
                   max_orderings: int | None = None, cancel: CancelToken | None = None,
                   progress: Callable[[int, int], None] | None = None) -> FleetResult:
    """:func:`prioritized_planning` on the budget of ``clock`` (which conflict-based search
    shares with the prioritized plans it starts from)."""
    names = list(fleet_of(world).names)
    priority = _initial_order(names, order, world.scenario.name)
    limit = len(names) if max_orderings is None else max_orderings
    if limit < 1:
        raise ParameterError(f"planner {planner.name}", "max_orderings", "must be at least 1",
                             max_orderings)
    started = clock.elapsed()
    tried: set[tuple[int, ...]] = set()
    while True:
        tried.add(tuple(priority))
        runs, failed = _attempt(world, planner, priority, seed, clock, cancel, progress)
        if failed is None or not _worth_reordering(runs[failed], failed, priority):
            break
        reordered = [failed, *(i for i in priority if i != failed)]
        if len(tried) >= limit or tuple(reordered) in tried:
            break
        priority = reordered
    return _fleet_result(world, planner, seed, runs, failed, priority, len(tried),
                         clock.elapsed() - started)


def _initial_order(names: list[str], order: Sequence[str] | None, source: str) -> list[int]:
    """The vehicles' indices in the priority ``order`` given by name (all of them, once)."""
    if order is None:
        return list(range(len(names)))
    if sorted(order) != sorted(names):
        raise ParameterError(source, "order", f"must name every vehicle once: "
                             f"{', '.join(names)}", list(order))
    return [names.index(name) for name in order]


def _attempt(world: World, planner: Planner, priority: list[int], seed: int | None,
             clock: FleetClock, cancel: CancelToken | None,
             progress: Callable[[int, int], None] | None
             ) -> tuple[dict[int, Result], int | None]:
    """Plan the vehicles in ``priority`` order, each around the ones before it; stop at the
    first that fails. Returns the results by vehicle index and the one that failed (or
    None)."""
    runs: dict[int, Result] = {}
    planned = []
    for index in priority:
        problem = world.vehicle_problem(index, planned)
        if clock.out_of_time():
            runs[index] = _out_of_time(planner, problem.scenario.name)
            return runs, index
        result = clock.plan(planner, problem, seed=vehicle_seed(seed, index), cancel=cancel)
        runs[index] = result
        if not result.ok or result.path is None:
            return runs, index
        planned.append(vehicle_threat(world, index, result.path))
        if progress is not None:
            progress(len(planned), len(priority))
    return runs, None


def _out_of_time(planner: Planner, scenario: str) -> Result:
    """The result of a vehicle the fleet's budget left no time for."""
    return Result(planner=planner.name, status=Status.TIMEOUT, scenario=scenario, seed=None,
                  params={}, path=None, metrics=None,
                  message=_NO_TIME_LEFT)


def _vehicles_named(message: str, world: World, before: list[int]) -> str:
    """A vehicle's planner ``message`` with each mobile threat that is a vehicle planned
    before it (its threats are the scenario's, then those vehicles in order) named as that
    vehicle's separation."""
    fleet, own = world.scenario.fleet, len(world.scenario.mobile_threats)
    assert fleet is not None

    def named(match: re.Match[str]) -> str:
        k = int(match.group(1)) - own
        if not 0 <= k < len(before):
            return match.group(0)
        return f"vehicle {fleet.uavs[before[k]].name}'s separation"

    return re.sub(r"the core of mobile threat (\d+)", named, message)


def _worth_reordering(result: Result, failed: int, priority: list[int]) -> bool:
    """Whether giving the failed vehicle the first place may help: not when it already had
    it (it failed alone) or when its run was stopped."""
    return priority[0] != failed and result.status not in _FINAL


def _fleet_result(world: World, planner: Planner, seed: int | None, runs: dict[int, Result],
                  failed: int | None, priority: list[int], orderings: int,
                  elapsed: float) -> FleetResult:
    """Score the last attempt's paths and state the fleet's status and message."""
    fleet = world.scenario.fleet
    assert fleet is not None
    status, message = Status.SUCCESS, ""
    if failed is not None:
        before = priority[:priority.index(failed)]
        result = runs[failed] = replace(runs[failed], message=_vehicles_named(
            runs[failed].message, world, before))
        alone = priority[0] == failed
        status = result.status if alone or result.status in _FINAL else Status.NOT_FOUND
        where = "alone" if alone else (
            f"around {', '.join(fleet.uavs[i].name for i in before)}"
            f" after {orderings} priority order{'s' if orderings > 1 else ''}")
        message = f"vehicle {fleet.uavs[failed].name} found no path {where}: {result.message}"
        if result.message == _NO_TIME_LEFT:
            message = (f"the fleet's time limit ran out before vehicle "
                       f"{fleet.uavs[failed].name} was planned")
    return scored_fleet(world, planner, seed, runs, status, message,
                        order=tuple(fleet.uavs[i].name for i in priority), orderings=orderings,
                        plan_time_s=elapsed)
