"""A fleet's closed loop: every vehicle flies, senses and replans, around the others' plans.

The fleet is first planned by prioritized planning (:func:`~uavplan.planners.fleet.plan_fleet`)
on BELIEF. Then each vehicle flies its plan as a single UAV does in :mod:`.simulate`: it
senses the mobile threats within ``sensing_range``, and replans from where it is when one has
left its prediction. The vehicles share their plans (intent sharing, as in UTM): a vehicle
that replans does so around every other vehicle's current plan, each a moving threat whose
hard core is the separation plus that vehicle's radius, and the others learn its new plan at
once. So the plans in force are kept apart at every instant, and the one evaluator checks the
flown paths of every pair exactly afterwards.

The vehicles' flights are events in time order. Between its replans a vehicle flies its plan
whatever the others do (their replans keep away from it), so each vehicle is flown ahead to
its next event on its own, and the earliest event is handled first: every replan then sees
the plans the others are flying at that instant. A vehicle that finds no plan from where it
is lands there and leaves the airspace (``stuck``).
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import Metrics
from uavplan.evaluation.fleet import FleetMetrics, evaluate_fleet
from uavplan.experiments.simulate import (
    MAX_STEPS,
    check_flight,
    collision_message,
    fly,
    updated_belief,
)
from uavplan.planners.base import Planner, run_seed
from uavplan.planners.fleet import plan_fleet, vehicle_seed, vehicle_threat
from uavplan.result import Path, Result
from uavplan.world.core import Query, World

__all__ = ["FleetFlight", "VehicleFlight", "simulate_fleet"]


@dataclass
class VehicleFlight:
    """One vehicle's closed-loop flight: its status (``arrived``, ``collided``, ``stuck``,
    ``timeout``, ``infeasible`` when the evaluator rejects what it flew; None while it
    flies), the flown path, its metrics in the truth (alone among the mobile threats), and
    its replans with their planning times and beliefs."""

    name: str
    index: int
    world: World
    plan: Path | None
    waypoints: list[np.ndarray]
    times: list[float]
    status: str | None = None
    message: str = ""
    metrics: Metrics | None = None
    replans: int = 0
    plan_times_s: list[float] = field(default_factory=list)
    beliefs: list[dict[str, Any]] = field(default_factory=list)
    last: Result | None = None

    @property
    def flown(self) -> Path:
        """The path flown so far (at least its start)."""
        return Path(np.array(self.waypoints), np.array(self.times))

    @property
    def replan_times(self) -> list[float]:
        """The flight time of every replan (the fleet's first plan not counted)."""
        return [float(b["t"]) for b in self.beliefs[1:]]

    def to_dict(self) -> dict[str, Any]:
        """The vehicle's entry of a fleet flight's JSON (a fleet result entry, its ``path``
        the flown path, None for a vehicle that never left its start)."""
        flown = {"waypoints": np.array(self.waypoints).tolist(), "times": list(self.times)}
        return {"name": self.name, "status": self.status, "message": self.message,
                "path": flown if len(self.waypoints) >= 2 else None, "flown": flown,
                "metrics": None if self.metrics is None else self.metrics.to_dict(),
                "replans": self.replans, "replan_times": self.replan_times,
                "plan_time_s": self.plan_times_s}


@dataclass(frozen=True)
class FleetFlight:
    """A fleet's closed-loop flight: ``arrived`` when every vehicle arrived and no two came
    closer than the separation, else the worst vehicle's status (``collided`` also when a
    pair lost its separation), one :class:`VehicleFlight` per vehicle in fleet order, and
    the fleet's metrics of the flown paths in the truth; ``seed``: the fleet's, from which
    every vehicle's plans draw theirs (drawn when none was given, so that the flight can be
    repeated)."""

    status: str
    message: str
    vehicles: tuple[VehicleFlight, ...]
    metrics: FleetMetrics
    first_plan_time_s: float
    seed: int | None = None

    @property
    def replans(self) -> int:
        """Replans of every vehicle together."""
        return sum(v.replans for v in self.vehicles)

    def to_dict(self) -> dict[str, Any]:
        """The ``simulate --json`` object of a fleet: a fleet result file (``fleet`` with
        each vehicle's flown path, ``fleet_metrics``) that ``evaluate``, ``export``,
        ``animate`` and ``view`` read."""
        return {"status": self.status, "message": self.message,
                "fleet": [v.to_dict() for v in self.vehicles],
                "fleet_metrics": self.metrics.to_dict(), "replans": self.replans,
                "stats": {"first_plan_time_s": self.first_plan_time_s}}


#: A vehicle's outcome ranked by how bad it is for the fleet's status.
_SEVERITY = {"arrived": 0, "timeout": 1, "stuck": 2, "infeasible": 3, "collided": 4}


def simulate_fleet(belief: World, truth: World, planner: Planner, *, seed: int | None = None,
                   sensing_range: float = 5.0, replan_every: float = 2.0,
                   deviation: float = 0.5, step: float = 0.1, max_time: float | None = None,
                   warm_start: bool = False,
                   progress: Callable[[float], None] | None = None) -> FleetFlight:
    """Fly ``belief``'s fleet through ``truth`` (module docstring), with the options of
    :func:`~uavplan.experiments.simulate.simulate` applied to every vehicle; ``max_time`` is
    the last time any vehicle may fly to (default: the latest start time plus 20 times the
    longest start–goal flight plus 60 s). Each vehicle's replans draw its own seed
    (:func:`~uavplan.planners.fleet.vehicle_seed`)."""
    stated = belief.scenario
    fleet = stated.fleet
    if fleet is None:
        raise ParameterError(stated.name, "fleet", "missing: simulate_fleet flies a "
                             "scenario's fleet; fly one UAV with simulate")
    check_flight(stated, truth.scenario, planner, warm_start, sensing_range=sensing_range,
                 replan_every=replan_every, deviation=deviation, step=step)
    vehicles_of = [stated.vehicle(i) for i in range(len(fleet.uavs))]
    max_time = max_time or max(v.start_time + 20.0 * math.dist(v.start, v.goal) / v.uav.speed
                               for v in vehicles_of) + 60.0
    if not max_time / step <= MAX_STEPS:
        raise ParameterError(stated.name, "max_time", f"the flight may last {max_time:.4g} s, "
                             f"over {MAX_STEPS:,} steps of {step:g} s", max_time)
    tick = time.perf_counter()
    seed = run_seed(seed, planner.specs)
    first = plan_fleet(belief, planner, seed=seed)
    first_time = time.perf_counter() - tick
    vehicles = [VehicleFlight(uav.name, i, belief, None,
                              [np.asarray(vehicles_of[i].start, dtype=float)],
                              [vehicles_of[i].start_time]) for i, uav in enumerate(fleet.uavs)]
    options = _Options(sensing_range, replan_every, deviation, step, max_time)
    events: list[tuple[float, int, str]] = []
    for vehicle, run in zip(vehicles, first.vehicles, strict=True):
        vehicle.beliefs.append(_belief_record(vehicle))
        if not first.ok or run.result is None or run.result.path is None:
            vehicle.status, vehicle.message = "stuck", f"no fleet plan: {first.message}"
            continue
        vehicle.plan_times_s.append(run.result.stats.plan_time_s or 0.0)
        vehicle.plan, vehicle.last = run.result.path, run.result
        heapq.heappush(events, _next_event(vehicle, truth, options))
    while events:
        _, index, outcome = heapq.heappop(events)
        vehicle = vehicles[index]
        if outcome != "replan":
            vehicle.status = outcome
            vehicle.message = {"arrived": "",
                               "collided": collision_message(vehicle.waypoints, vehicle.times),
                               "timeout": f"not at the goal after {max_time:g} s"}[outcome]
        elif _replan(vehicle, vehicles, truth, planner, seed, options.sensing_range,
                     warm_start):
            heapq.heappush(events, _next_event(vehicle, truth, options))
        if progress is not None:
            progress(_fraction_done(vehicles))
    return _finished(vehicles, truth, first_time, seed)


@dataclass(frozen=True)
class _Options:
    """The closed loop's sensing and stepping, as :func:`simulate_fleet` takes them."""

    sensing_range: float
    replan_every: float
    deviation: float
    step: float
    max_time: float


def _next_event(vehicle: VehicleFlight, truth: World, options: _Options
                ) -> tuple[float, int, str]:
    """Fly ``vehicle``'s plan ahead to its next event (appending what it flies), as (time,
    vehicle, outcome: ``arrived``, ``collided``, ``replan`` or ``timeout``)."""
    assert vehicle.plan is not None
    outcome = fly(vehicle.plan.waypoints, vehicle.plan.times, vehicle.world.threats,
                  truth.threats, vehicle.world.scenario.vehicle(vehicle.index),
                  options.sensing_range, options.replan_every, options.deviation,
                  options.step, options.max_time, vehicle.waypoints, vehicle.times)
    return vehicle.times[-1], vehicle.index, outcome


def _replan(vehicle: VehicleFlight, vehicles: list[VehicleFlight], truth: World,
            planner: Planner, seed: int | None, sensing_range: float, warm_start: bool
            ) -> bool:
    """Sense from where ``vehicle`` is and replan it from there around every other vehicle's
    current plan; False (and the vehicle ``stuck``) when no plan is found."""
    here, now = vehicle.waypoints[-1], vehicle.times[-1]
    vehicle.world = updated_belief(vehicle.world, truth.threats, now, here, sensing_range)
    scenario = vehicle.world.scenario
    assert scenario.fleet is not None
    others = [vehicle_threat(vehicle.world, other.index, other.plan)
              for other in vehicles if other is not vehicle and other.status is None
              and other.plan is not None]
    query = Query(tuple(float(c) for c in here), tuple(scenario.vehicle(vehicle.index).goal),
                  float(now))
    tick = time.perf_counter()
    result = planner.plan(vehicle.world.vehicle_problem(vehicle.index, others, query),
                          seed=vehicle_seed(seed, vehicle.index),
                          warm_start=vehicle.last.warm_state if warm_start and vehicle.last
                          else None)
    vehicle.plan_times_s.append(time.perf_counter() - tick)
    vehicle.replans += 1
    vehicle.beliefs.append(_belief_record(vehicle))
    if result.path is None or result.metrics is None or not result.metrics.feasible:
        vehicle.status = "stuck"
        vehicle.message = f"no plan from {np.round(here, 6).tolist()}: {result.message}"
        vehicle.plan = None
        return False
    vehicle.plan, vehicle.last = result.path, result
    return True


def _belief_record(vehicle: VehicleFlight) -> dict[str, Any]:
    """What ``vehicle`` believes of the mobile threats from now on, as JSON."""
    return {"t": vehicle.times[-1], "mobile_threats": [
        t.model_dump(mode="json", exclude_none=True)
        for t in vehicle.world.scenario.mobile_threats]}


def _fraction_done(vehicles: list[VehicleFlight]) -> float:
    """How many of the vehicles have finished, as a fraction."""
    return sum(v.status is not None for v in vehicles) / len(vehicles)


def _finished(vehicles: list[VehicleFlight], truth: World, first_time: float,
              seed: int | None) -> FleetFlight:
    """Score the flown paths in the truth and state the fleet's outcome (the flight's
    ``seed``)."""
    flown = [v.flown if len(v.waypoints) >= 2 else None for v in vehicles]
    own, metrics = evaluate_fleet(truth, flown)
    for vehicle, scored in zip(vehicles, own, strict=True):
        vehicle.metrics = scored
        if vehicle.status == "arrived" and scored is not None and not scored.feasible:
            vehicle.status = "infeasible"
            vehicle.message = f"the flown path is infeasible: {scored.violation}"
    worst = max(vehicles, key=lambda v: _SEVERITY[str(v.status)])
    status = str(worst.status)
    message = "" if status == "arrived" else f"{worst.name}: {worst.message}"
    if metrics.conflicts:
        status = "collided"
        message = "lost separation: " + ", ".join(
            f"{c.first}-{c.second} {c.clearance:.4g}" for c in metrics.conflicts)
    return FleetFlight(status, message, tuple(vehicles), metrics, first_time, seed)
