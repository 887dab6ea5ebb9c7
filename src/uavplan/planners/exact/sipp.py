"""``sipp``: the earliest arrival under hard constraints by safe-interval search (SIPP;
Phillips & Likhachev 2011), beside ``optimal``'s space-time A* (docs/model.md, "Safe
intervals")."""

from __future__ import annotations

import itertools
import time
from typing import Annotated, ClassVar

import numpy as np
from pydantic import Field

from uavplan.planners.base import (
    Callback,
    IterationInfo,
    Planner,
    PlannerSpecs,
    TerminationClock,
    finish,
    stop_outcome,
)
from uavplan.planners.exact.intervals import (
    EXHAUSTED,
    FULL,
    GOAL,
    PAUSED,
    STORED,
    IntervalSpec,
    IntervalState,
    begin_interval_search,
    grow_interval_state,
    interval_chunk,
    new_interval_state,
    threat_boxes,
)
from uavplan.planners.exact.kernels import EXPANDED, FOUND, parent_chain
from uavplan.planners.exact.search import (
    HEURISTIC_SHRINK,
    HorizonParams,
    cancelled_before_search,
    lattice_stats,
    prepared_lattice,
)
from uavplan.planners.registry import register
from uavplan.result import Path, Result, RunStats, Status, WarmState
from uavplan.world.core import Problem
from uavplan.world.geometry import in_space
from uavplan.world.lattice import LatticeLike, connector_times

__all__ = ["SafeIntervalParams", "SafeIntervalPlanner"]

#: Expansions of the first chunk; later chunks aim at :data:`_CHUNK_SECONDS` each (at most
#: :data:`_MAX_CHUNK` expansions) between the clock, callback and Ctrl-C checks.
_FIRST_CHUNK = 10
_CHUNK_SECONDS = 0.05
_MAX_CHUNK = 1_000_000


class SafeIntervalParams(HorizonParams):
    """Parameters of ``sipp``."""

    departure_step: Annotated[float, Field(ge=0, description="seconds by which a departure "
                                                             "a core blocks is put off each "
                                                             "try; 0 = h / (4 v)")] = 0.0


@register
class SafeIntervalPlanner(Planner):
    """The earliest arrival at the goal over the lattice's moves, hard constraints only
    (static obstacles, mobile cores, other vehicles, active windows), by safe-interval
    search: states are (node, safe interval), so a UAV that can hover waits through a
    threat's passage in one step instead of one state per time bucket. Exact for the
    earliest arrival when the UAV can hover (departures tried every ``departure_step``);
    without hovering it keeps one arrival per interval and is a fast search, not an exact
    one. Mobile threats' influence costs nothing to it; the evaluator scores the path by the
    scenario's cost.

    Examples
    --------
    >>> from uavplan import Problem, bundled_scenario, load_scenario
    >>> problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mobile")))
    >>> result = SafeIntervalPlanner().plan(problem)
    >>> result.status.value, result.metrics.feasible
    ('success', True)
    """

    name: ClassVar[str] = "sipp"
    specs: ClassVar[PlannerSpecs] = PlannerSpecs(supports_callback=True, deterministic=True)
    params_type = SafeIntervalParams

    def interval_spec(self, problem: Problem, lattice: LatticeLike) -> IntervalSpec:
        """The compiled search's input for ``problem`` on ``lattice``."""
        scenario = problem.scenario
        speed = scenario.uav.speed
        step_dt = problem.step_times(lattice)
        seconds_per_metre = float((step_dt / lattice.step_length).min())
        t_first, t_goal = connector_times(lattice, scenario)
        distance = problem.goal_distance(lattice.frame)
        cost_to_go = np.full(lattice.size, np.inf)
        reachable = np.isfinite(distance)
        cost_to_go[reachable] = HEURISTIC_SHRINK * (distance[reachable] * seconds_per_metre
                                                     + t_goal)
        horizon = self.params.horizon(lattice)
        knot_start, knots, params = problem.threats.arrays()
        return IntervalSpec(
            neighbors=lattice.neighbors, xy=lattice.xy, node_z=lattice.node_z, step_dt=step_dt,
            cost_to_go=cost_to_go, start_node=lattice.start_node, goal_node=lattice.goal_node,
            start=in_space(lattice.start), goal=in_space(lattice.goal),
            t_origin=scenario.start_time, t_first=t_first, t_goal=t_goal,
            t_end=t_first + horizon * float(step_dt.max()), uav_radius=scenario.uav.radius,
            knot_start=knot_start, knots=knots, threat_params=params,
            threat_boxes=threat_boxes(knot_start, knots, params),
            can_wait=scenario.uav.can_hover,
            departure_step=min(self.params.departure_step or lattice.spacing / (4 * speed),
                               float(step_dt.min())))

    def _prepare_kernels(self, twin: Problem) -> None:
        """Load the kernels a run on a problem like ``twin`` calls: a run on it, and the
        growth of the arrays, which a tiny run does not reach."""
        self.plan(twin, seed=0)
        lattice = prepared_lattice(self.name, self.params, twin, None)
        if not isinstance(lattice, Result):
            grow_interval_state(new_interval_state(self.interval_spec(twin, lattice), 1))

    def _solve(self, problem: Problem, *, seed: int | None, stop: TerminationClock,
               callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Search the safe intervals for the earliest arrival."""
        started = time.perf_counter()
        try:
            lattice = prepared_lattice(self.name, self.params, problem, seed)
            if isinstance(lattice, Result):
                return lattice
            if not np.isfinite(problem.goal_distance(lattice.frame)[lattice.start_node]):
                return finish(self.name, problem, seed, self.params, None, Status.UNREACHABLE,
                              "no sequence of free grid moves joins the start to the goal")
            spec = self.interval_spec(problem, lattice)
        except KeyboardInterrupt:
            return cancelled_before_search(self, problem, seed, started)
        search_started = time.perf_counter()
        code, state, chunks = _run_intervals(spec, stop, callback)
        path = _interval_path(spec, state, lattice) if code == FOUND else None
        status, message = _outcome(code, spec, state, stop)
        stats = RunStats(plan_time_s=time.perf_counter() - started,
                         setup_time_s=search_started - started,
                         search_time_s=time.perf_counter() - search_started,
                         termination=stop.reason if code not in (FOUND, EXHAUSTED)
                         else "complete", **lattice_stats(lattice),
                         extras={"expanded": int(state.counters[EXPANDED]),
                                 "intervals": int(state.counters[STORED]),
                                 "exact_arrival": spec.can_wait, "chunks": chunks,
                                 "departure_step_s": spec.departure_step})
        return finish(self.name, problem, seed, self.params, path, status, message, stats=stats)


def _run_intervals(spec: IntervalSpec, stop: TerminationClock, callback: Callback | None
                   ) -> tuple[int, IntervalState, int]:
    """Run the compiled search in chunks until it ends, the time limit passes or the run is
    cancelled (checked before every chunk; the first chunk is small, later ones aim at
    :data:`_CHUNK_SECONDS`), growing the arrays when a chunk finds them full; ``callback``
    is told after each chunk (``best_cost``: the arrival once found, else inf)."""
    state = new_interval_state(spec)
    code = PAUSED if begin_interval_search(spec, state) else EXHAUSTED
    chunks, budget = 0, _FIRST_CHUNK
    try:
        while code in (PAUSED, FULL):
            if stop.out_of_time():
                break
            if code == FULL:
                state = grow_interval_state(state)
            tick = time.perf_counter()
            before = int(state.counters[EXPANDED])
            code = interval_chunk(spec, state, budget)
            chunks += 1
            per_expansion = (time.perf_counter() - tick) / max(1, state.counters[EXPANDED]
                                                                - before)
            budget = max(1, min(_MAX_CHUNK, int(_CHUNK_SECONDS / max(per_expansion, 1e-9))))
            if callback is not None:
                found = code == FOUND
                arrival = float(state.goal_departure[0]) + spec.t_goal if found else np.inf
                callback(IterationInfo(chunks, 0, arrival, np.nan, float(found)))
    except KeyboardInterrupt:
        stop.cancelled()
    return code, state, chunks


def _outcome(code: int, spec: IntervalSpec, state: IntervalState, stop: TerminationClock
             ) -> tuple[Status, str]:
    """The status and message of how the search ended."""
    if code == FOUND:
        return Status.SUCCESS, ("earliest arrival; threats' influence ignored" if spec.can_wait
                                else "earliest arrival kept per safe interval (not exact: "
                                     "the UAV cannot hover); threats' influence ignored")
    if code == EXHAUSTED and spec.can_wait:
        return Status.UNREACHABLE, (f"no path within the horizon of "
                                    f"{spec.t_end - spec.t_first:.6g} s")
    if code == EXHAUSTED:
        return Status.NOT_FOUND, ("none found keeping one arrival per safe interval, which "
                                  "misses paths of a UAV that cannot hover; optimal searches "
                                  "every arrival")
    status, message = stop_outcome(stop, False, "")
    return status, (f"{message or 'time limit'} after {int(state.counters[EXPANDED]):,} "
                    "expansions")


def _interval_path(spec: IntervalSpec, state: IntervalState, lattice: LatticeLike) -> Path:
    """The timed path of the found search: S, the start node, each move (after a wait in
    place where it departs later than it arrived), the goal node and D, without zero-length
    connectors."""
    positions, chain = lattice.positions, parent_chain(state.parent, int(state.counters[GOAL]))
    points, times = [lattice.start], [spec.t_origin]
    if spec.t_first > spec.t_origin:
        points.append(positions[lattice.start_node])
        times.append(spec.t_first)
    for before, after in itertools.pairwise(chain):
        _wait_until(points, times, positions[state.node[before]], state.departure[after])
        points.append(positions[state.node[after]])
        times.append(float(state.arrival[after]))
    _wait_until(points, times, positions[lattice.goal_node], float(state.goal_departure[0]))
    if spec.t_goal > 0:
        points.append(lattice.goal)
        times.append(float(state.goal_departure[0]) + spec.t_goal)
    return Path(np.array(points, dtype=float), np.array(times))


def _wait_until(points: list[np.ndarray], times: list[float], where: np.ndarray,
                until: float) -> None:
    """Hold at ``where`` (the last point) until ``until``, when that is later."""
    if until > times[-1]:
        points.append(where)
        times.append(float(until))
