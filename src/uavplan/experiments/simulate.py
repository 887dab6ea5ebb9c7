"""Fly the plan, sense, replan: a closed loop against threats that move as they really do.

BELIEF is what is known at t = 0 (its mobile threats' motion is the prediction); TRUTH is the
same world as it really moves (same static threats, the same mobile threats by index). The UAV
flies its current plan at uav.speed. Every ``replan_every`` seconds — and at once when a sensed
threat is farther than ``deviation`` from where the belief puts it — it observes every mobile
threat within ``sensing_range`` (true position and velocity now), replaces its belief of each by
a constant-velocity prediction from now, and replans from where it is. A periodic observation
that finds the belief still right keeps the current plan: replanning on an unchanged belief
could only reproduce it.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import Metrics, evaluate
from uavplan.model.scenario import MobileThreat, Scenario, ScenarioError
from uavplan.planners.base import Planner, run_seed
from uavplan.result import Result
from uavplan.world.core import Query, World
from uavplan.world.geometry import in_space
from uavplan.world.threats import ThreatTable, first_core_entered

__all__ = ["MAX_STEPS", "SimulationResult", "check_flight", "check_pair",
           "check_simulation_numbers", "collision_message", "fly", "simulate", "updated_belief"]

_VELOCITY_DT = 1e-3
#: Most steps of ``step`` seconds a flight may take (its ``max_time`` / ``step``): the flight
#: of the slowest UAV allowed (uav.speed 1e-6 m/s) would otherwise step for days.
MAX_STEPS = 10_000_000


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of a closed-loop flight; ``seed``: the one every plan of it used (drawn when
    none was given, so that the flight can be repeated)."""

    status: str
    message: str
    waypoints: np.ndarray
    times: np.ndarray
    metrics: Metrics | None
    replans: int
    plan_times_s: list[float] = field(default_factory=list)
    beliefs: list[dict[str, Any]] = field(default_factory=list)
    seed: int | None = None

    @property
    def replan_times(self) -> list[float]:
        """The flight time of every replan (the first plan, at the start, not counted)."""
        return [float(b["t"]) for b in self.beliefs[1:]]

    def belief_tables(self) -> list[tuple[float, ThreatTable]]:
        """Each belief as (time from which it held, its predicted mobile threats)."""
        return [(b["t"], ThreatTable.from_threats([MobileThreat(**t)
                                                   for t in b["mobile_threats"]]))
                for b in self.beliefs]

    def to_dict(self) -> dict[str, Any]:
        """The ``simulate --json`` object: a result file (its ``path`` is the flown path) that
        ``export``, ``animate`` and ``view`` read, with the replans' flight times and
        planning times."""
        flown = {"waypoints": self.waypoints.tolist(), "times": self.times.tolist()}
        return {"status": self.status, "message": self.message, "path": flown, "flown": flown,
                "metrics": None if self.metrics is None else self.metrics.to_dict(),
                "replans": self.replans, "replan_times": self.replan_times,
                "plan_time_s": self.plan_times_s}


#: What TRUTH may state otherwise than BELIEF: its name and how its mobile threats move.
_MAY_DIFFER = frozenset({"schema_version", "name", "description", "mobile_threats"})
#: What TRUTH must share with BELIEF: every other field of the scenario (its static world:
#: threats, no-fly zones, occupancy, terrain, altitude band, grid, …), a field added later too.
_SAME_WORLD = tuple(name for name in Scenario.model_fields if name not in _MAY_DIFFER)


def check_pair(belief: Scenario, truth: Scenario) -> None:
    """Refuse a TRUTH that is not BELIEF's world: only the mobile threats' motion may
    differ (a fleet is the same fleet)."""
    for name in _SAME_WORLD:
        value = getattr(truth, name)
        if _comparable(getattr(belief, name)) != _comparable(value):
            if name.endswith(("threats", "zones")):  # a list of them: too long to quote
                raise ScenarioError(truth.name, name, f"TRUTH needs BELIEF's {name}")
            raise ScenarioError(truth.name, name, f"TRUTH needs BELIEF's {name}", _dump(value))
    if len(belief.mobile_threats) != len(truth.mobile_threats):
        raise ScenarioError(truth.name, "mobile_threats",
                            "TRUTH needs the same mobile threats as BELIEF, by index",
                            len(truth.mobile_threats))


def _comparable(value: Any) -> Any:
    """A field's value as the two scenarios are compared: a file it names (terrain, occupancy)
    by its real path, so one file reached by two names (a relative and an absolute path, a
    link) is the same."""
    file = getattr(value, "file", None)
    if isinstance(file, str):
        return value.model_copy(update={"file": os.path.realpath(file)})
    return value


def _dump(value: Any) -> Any:
    """A field's value as it reads in a file."""
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json", exclude_none=True)
    return value


def _observe(truth: ThreatTable, k: int, t: float, source: MobileThreat) -> MobileThreat:
    """Threat ``k`` as seen at ``t``: a constant-velocity prediction through where it is now
    (in 3-D for a threat with a height), in the airspace when it is."""
    dims = 3 if truth.has_height[k] else 2
    now = truth.positions_3d(t)[k, :dims]
    ahead = truth.positions_3d(t + _VELOCITY_DT)[k, :dims]
    velocity = (ahead - now) / _VELOCITY_DT
    centre = now - velocity * t
    return MobileThreat(center=tuple(float(c) for c in centre),
                        velocity=tuple(float(v) for v in velocity),
                        radius=source.radius, core_radius=source.core_radius,
                        weight=source.weight, radius_rate=source.radius_rate,
                        active=source.active)





def simulate(belief: World, truth: World, planner: Planner, *, seed: int | None = None,
             sensing_range: float = 5.0, replan_every: float = 2.0, deviation: float = 0.5,
             step: float = 0.1, max_time: float | None = None, warm_start: bool = False,
             progress: Callable[[float], None] | None = None) -> SimulationResult:
    """Fly ``planner``'s plan for the ``belief`` world through the ``truth`` world, sensing
    and replanning. Each replan asks the believed world a new query (from where the UAV is,
    then), and an observation changes only the believed mobile threats: the static tables are
    built once per flight.

    With ``replan_every = inf`` and ``sensing_range = 0`` this is the one-shot plan flown open
    loop. Statuses: ``arrived``, ``collided`` (a true core was entered), ``stuck`` (no plan from
    where the UAV is), ``timeout`` (``max_time`` passed), ``infeasible`` (the evaluator finds
    the flown path infeasible under the truth: a safety net, a flight it rejects never
    arrives). ``warm_start`` seeds each replan
    with the previous plan's ``warm_state`` (a planner whose specs do not declare
    ``supports_warm_start`` refuses it before the flight). ``progress(fraction)`` is told,
    after each stretch flown, how much of the start–goal distance is behind the UAV.
    """
    stated = belief.scenario
    if stated.fleet is not None:
        raise ScenarioError(stated.name, "fleet", "simulate flies one UAV; fly a fleet with "
                            "uavplan.experiments.fleet_flight.simulate_fleet")
    check_flight(stated, truth.scenario, planner, warm_start, sensing_range=sensing_range,
                 replan_every=replan_every, deviation=deviation, step=step)
    seed = run_seed(seed, planner.specs)
    truth_table = truth.threats
    world = belief
    query = Query.from_scenario(stated)
    speed = stated.uav.speed
    max_time = max_time or (stated.start_time + 20.0 * math.dist(stated.start, stated.goal)
                            / speed + 60.0)
    if not max_time / step <= MAX_STEPS:
        raise ParameterError(stated.name, "max_time", f"the flight may last {max_time:.4g} s, "
                             f"over {MAX_STEPS:,} steps of {step:g} s (a faster uav.speed, a "
                             "longer step or a shorter max_time bounds it)", max_time)
    flown = [np.asarray(stated.start, dtype=float)]
    stamps = [stated.start_time]
    plan_times: list[float] = []
    beliefs: list[dict[str, Any]] = []
    replans = -1
    status, message = "timeout", f"not at the goal after {max_time:g} s"
    result: Result | None = None
    while stamps[-1] < max_time:
        tick = time.perf_counter()
        previous = result.warm_state if warm_start and result is not None else None
        result = planner.plan(world.problem(query), seed=seed, warm_start=previous)
        plan_times.append(time.perf_counter() - tick)
        replans += 1
        beliefs.append({"t": stamps[-1], "mobile_threats": [
            t.model_dump(mode="json", exclude_none=True) for t in world.scenario.mobile_threats]})
        if result.path is None or result.metrics is None or not result.metrics.feasible:
            status, message = "stuck", f"no plan from {flown[-1].tolist()}: {result.message}"
            break
        outcome = fly(result.path.waypoints, result.path.times, world.threats, truth_table,
                       stated, sensing_range, replan_every, deviation, step, max_time, flown,
                       stamps)
        if outcome in ("arrived", "collided"):
            status = outcome
            message = "" if outcome == "arrived" else collision_message(flown, stamps)
            break
        if progress is not None:
            progress(_fraction_done(stated, flown[-1]))
        world = updated_belief(world, truth_table, stamps[-1], flown[-1], sensing_range)
        query = Query(tuple(float(c) for c in flown[-1]), query.goal, float(stamps[-1]))
    waypoints = np.array(flown)
    times = np.array(stamps)
    metrics = (evaluate(truth.problem(), waypoints, times) if len(waypoints) >= 2
               else None)
    if status == "arrived" and metrics is not None and not metrics.feasible:
        status, message = "infeasible", f"the flown path is infeasible: {metrics.violation}"
    return SimulationResult(status, message, waypoints, times, metrics, max(replans, 0),
                            plan_times, beliefs, seed)


def check_flight(belief: Scenario, truth: Scenario, planner: Planner, warm_start: bool,
                 **values: float) -> None:
    """Refuse, before a flight: a TRUTH that is not BELIEF's world (:func:`check_pair`), a
    warm start the planner cannot take, and bad numbers (:func:`check_simulation_numbers`)."""
    check_pair(belief, truth)
    check_simulation_numbers(belief.name, **values)
    if warm_start and not planner.specs.supports_warm_start:
        raise ParameterError(f"planner {planner.name}", "warm_start",
                             "not supported: this planner cannot start from an earlier run")


def check_simulation_numbers(source: str, **values: float) -> None:
    """Refuse a NaN or negative sensing range, deviation or interval (NaN would silently turn
    sensing off), and a step or interval of zero."""
    for name, value in values.items():
        positive = name in ("replan_every", "step")
        if math.isnan(value) or value < 0 or (positive and value == 0) or (
                name == "step" and math.isinf(value)):
            raise ParameterError(source, name, "must be a number " + (
                "above 0" if positive else "of at least 0"), value)


def _fraction_done(belief: Scenario, uav: np.ndarray) -> float:
    """How much of the start–goal distance is behind a UAV at ``uav`` (0 … 1)."""
    total = math.dist(belief.start, belief.goal)
    return min(1.0, max(0.0, 1.0 - math.dist(uav, belief.goal) / total)) if total else 1.0


def collision_message(flown: list[np.ndarray], stamps: list[float]) -> str:
    """Where and when the flight entered a core."""
    return f"entered a mobile core near {np.round(flown[-1], 3).tolist()} at t={stamps[-1]:.2f}"


def fly(waypoints: np.ndarray, times: np.ndarray, believed: ThreatTable, truth: ThreatTable,
         belief: Scenario, sensing_range: float, replan_every: float, deviation: float,
         step: float, max_time: float, flown: list[np.ndarray], stamps: list[float]) -> str:
    """Fly the plan from its start, appending the waypoints passed and the point where flying
    stopped; return why: ``arrived``, ``collided``, ``replan`` or ``timeout``.

    Every ``step`` seconds the sensed threats are compared with the belief; a departure beyond
    ``deviation`` stops the flight for a replan at once, and so does the periodic observation
    every ``replan_every`` seconds when it finds any departure at all (a belief that is still
    right keeps its plan). A UAV at the plan's last point has arrived, whatever it senses.
    """
    next_look = stamps[-1] + replan_every
    space = in_space(waypoints)  # [x, y, z] for the core test, z 0 on a plane
    dims = waypoints.shape[1]
    for i in range(1, len(waypoints)):
        ta, tb = float(times[i - 1]), float(times[i])
        pieces = max(1, math.ceil((tb - ta) / step))
        for j in range(1, pieces + 1):
            t = ta + (tb - ta) * j / pieces
            here = space[i - 1] + (space[i] - space[i - 1]) * j / pieces
            point = here[:dims]
            if first_core_entered(*space[i - 1], ta, *here, t, belief.uav.radius, -1e-12,
                                  *truth.arrays()) >= 0:
                flown.append(point)
                stamps.append(t)
                return "collided"
            looking = t >= next_look
            if looking:
                next_look += replan_every
            threshold = 1e-6 if looking else deviation
            stop = (_deviates(truth, believed, t, point, sensing_range, threshold)
                    or t >= max_time)
            if stop or j == pieces:
                flown.append(point)
                stamps.append(t)
            if stop and not (i == len(waypoints) - 1 and j == pieces):
                return "timeout" if t >= max_time else "replan"
    return "arrived"


def _sensed(truth: ThreatTable, t: float, uav: np.ndarray, sensing_range: float
            ) -> np.ndarray:
    """The threats in the airspace at ``t`` within ``sensing_range`` of ``uav``."""
    near = np.linalg.norm(truth.offsets_from(t, uav), axis=1) <= sensing_range
    return near & truth.active_at(t)


def _deviates(truth: ThreatTable, believed: ThreatTable, t: float, uav: np.ndarray,
              sensing_range: float, deviation: float) -> bool:
    if truth.count == 0 or sensing_range <= 0:
        return False
    seen = _sensed(truth, t, uav, sensing_range)
    moved = truth.positions_3d(t) - believed.positions_3d(t)
    moved[:, 2] *= truth.has_height
    return bool((seen & (np.linalg.norm(moved, axis=1) > deviation)).any())


def updated_belief(world: World, truth: ThreatTable, t: float, uav: np.ndarray,
                    sensing_range: float) -> World:
    """The world as believed after sensing at ``t`` from ``uav``: the threats observed there
    take their observed motion, every static table is shared."""
    if not truth.count or sensing_range <= 0:
        return world
    threats = list(world.scenario.mobile_threats)
    near = _sensed(truth, t, uav, sensing_range)
    for k in np.flatnonzero(near):
        threats[k] = _observe(truth, int(k), t, threats[k])
    return world.with_threats(threats) if len(np.flatnonzero(near)) else world
