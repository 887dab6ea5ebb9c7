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
    FRAME_HELP,
    Callback,
    FrameChoice,
    IterationInfo,
    Planner,
    PlannerParams,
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
    per_expansion,
)
from uavplan.planners.exact.kernels import EXPANDED, FOUND, parent_chain
from uavplan.planners.exact.search import lattice_stats, prepared_lattice
from uavplan.planners.registry import register
from uavplan.result import Path, Result, RunStats, Status, WarmState
from uavplan.world.core import Problem
from uavplan.world.geometry import in_space
from uavplan.world.lattice import LatticeLike

__all__ = ["SafeIntervalParams", "SafeIntervalPlanner"]

#: The heuristic is shrunk by this factor so that rounding can never make it exceed a move's
#: duration (it stays consistent).
_HEURISTIC_SHRINK = 1.0 - 1e-9
#: Expansions per chunk between the clock, callback and Ctrl-C checks.
_CHUNK = 20_000


class SafeIntervalParams(PlannerParams):
    """Parameters of ``sipp``."""

    frame: Annotated[FrameChoice, Field(description=FRAME_HELP)] = "scenario"
    max_steps: Annotated[int, Field(ge=0, le=100_000, description="horizon in moves; 0 = "
                                                      "4 × (columns + rows + levels − 1), "
                                                      "optimal's")] = 0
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
        connector = float(np.linalg.norm(lattice.goal - lattice.positions[lattice.goal_node]))
        distance = problem.goal_distance(lattice.frame)
        cost_to_go = np.full(lattice.size, np.inf)
        reachable = np.isfinite(distance)
        cost_to_go[reachable] = _HEURISTIC_SHRINK * (distance[reachable] * seconds_per_metre
                                                     + connector / speed)
        start_gap = float(np.linalg.norm(lattice.positions[lattice.start_node] - lattice.start))
        horizon = self.params.max_steps or 4 * (lattice.ncols + lattice.nrows
                                                + lattice.nlevels - 1)
        t_first = scenario.start_time + start_gap / speed
        knot_start, knots, params = problem.threats.arrays()
        return IntervalSpec(
            neighbors=lattice.neighbors, xy=lattice.xy, node_z=lattice.node_z, step_dt=step_dt,
            cost_to_go=cost_to_go, start_node=lattice.start_node, goal_node=lattice.goal_node,
            start=in_space(lattice.start), goal=in_space(lattice.goal),
            t_origin=scenario.start_time, t_first=t_first, t_goal=connector / speed,
            t_end=t_first + horizon * float(step_dt.max()), uav_radius=scenario.uav.radius,
            knot_start=knot_start, knots=knots, threat_params=params,
            can_wait=scenario.uav.can_hover,
            departure_step=min(self.params.departure_step or lattice.spacing / (4 * speed),
                               float(step_dt.min())))

    def _solve(self, problem: Problem, *, seed: int | None, stop: TerminationClock,
               callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Search the safe intervals for the earliest arrival."""
        started = time.perf_counter()
        lattice = prepared_lattice(self.name, self.params, problem, seed)
        if isinstance(lattice, Result):
            return lattice
        spec = self.interval_spec(problem, lattice)
        state = new_interval_state(spec, max(1 << 14, 4 * per_expansion(spec)))
        search_started = time.perf_counter()
        code = PAUSED if begin_interval_search(spec, state) else EXHAUSTED
        chunks = 0
        try:
            while code in (PAUSED, FULL):
                if stop.out_of_time():
                    break
                if code == FULL:
                    state = grow_interval_state(state, spec)
                code = interval_chunk(spec, state, _CHUNK)
                chunks += 1
                if callback is not None:
                    callback(IterationInfo(chunks, 0, np.inf, np.nan, float(code == FOUND)))
        except KeyboardInterrupt:
            stop.cancelled()
        path = _interval_path(spec, state, lattice) if code == FOUND else None
        if code == FOUND:
            status, message = Status.SUCCESS, "earliest arrival; threats' influence ignored"
        elif code == EXHAUSTED and spec.can_wait:
            status, message = Status.UNREACHABLE, (f"no path within the horizon of "
                                                   f"{spec.t_end - spec.t_first:.6g} s")
        elif code == EXHAUSTED:
            status, message = Status.NOT_FOUND, ("none found keeping one arrival per safe "
                                                 "interval, which misses paths of a UAV that "
                                                 "cannot hover; optimal searches every arrival")
        else:
            status, message = stop_outcome(stop, False, "")
            message = f"{message or 'time limit'} after {int(state.counters[EXPANDED]):,} " \
                      "expansions"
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
