"""The exact reference planners (MODEL.md §9).

``astar`` is the shortest path on the lattice (static threats or an occupancy grid; mobile
threats ignored). ``optimal`` is the minimum total cost I (eq. 8) over the time-expanded
lattice with the colony planners' moves, hard constraints, time model and costs: the floor every
stochastic planner is measured against (gap = I / I* − 1).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from uavplan.grid import Lattice, build_lattice, goal_distance_field, lattice_step_times
from uavplan.planners.base import (
    Callback,
    IterationInfo,
    PlannerParams,
    endpoint_problem,
    finish,
    lattice_path,
    register,
)
from uavplan.planners.exact_kernels import (
    EXHAUSTED,
    EXPANDED,
    FOUND,
    FULL,
    INCUMBENT,
    PAUSED,
    STATE_LIMIT,
    STORED,
    SpaceTimeSpec,
    SpaceTimeState,
    astar_lattice,
    begin_space_time_search,
    grow_space_time_state,
    new_space_time_state,
    open_bound,
    space_time_chunk,
    space_time_nodes,
)
from uavplan.result import Result, Status
from uavplan.scenario import Scenario
from uavplan.threats import P_CORE, P_VAX, P_VAY, P_VBX, P_VBY, ThreatTable

__all__ = ["AStar", "AStarParams", "Optimal", "OptimalParams", "SpaceTimeProblem"]

FrameChoice = Literal["scenario", "aligned", "map"]


class AStarParams(PlannerParams):
    """Parameters of ``astar``."""

    frame: FrameChoice = "scenario"


class OptimalParams(PlannerParams):
    """Parameters of ``optimal``."""

    frame: FrameChoice = "scenario"
    max_steps: Annotated[int, Field(ge=0, description="horizon in moves; 0 = 4 × (columns + "
                                                      "rows), the colony planners' step limit")
                         ] = 0
    time_resolution: Annotated[float, Field(ge=0, description="time bucket in seconds for "
                                                              "time_model distance; 0 = h / (4 v)"
                                                              )] = 0.0
    max_states: Annotated[int, Field(ge=1, le=2**31 - 1,
                                     description="cap on stored states: the search stops with "
                                                 "status memory_limit before it would pass it")
                          ] = 40_000_000


def _prepare(name: str, params: PlannerParams, scenario: Scenario, seed: int | None
             ) -> Lattice | Result:
    """The lattice on the chosen frame, or the Result that says why planning cannot start."""
    frame = getattr(params, "frame", "scenario")
    lattice = build_lattice(scenario, scenario.grid.frame if frame == "scenario" else frame)
    problem = endpoint_problem(scenario, lattice)
    if problem is not None:
        return finish(name, scenario, seed, params, None, *problem)
    return lattice


@register
class AStar:
    """Shortest lattice path, 8-connected, octile heuristic, compiled with a binary heap.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> result = AStar().plan(load_scenario(bundled_scenario("paper-set2-mixed")))
    >>> result.planner, round(result.metrics.length, 3)
    ('astar', 13.776)
    """

    name: ClassVar[str] = "astar"

    def __init__(self, **params: object) -> None:
        self.params = AStarParams(**params)

    def plan(self, scenario: Scenario, *, seed: int | None = None,
             time_limit: float | None = None, callback: Callback | None = None) -> Result:
        """Find the shortest path; status ``infeasible`` if it crosses a mobile core."""
        started = time.perf_counter()
        lattice = _prepare(self.name, self.params, scenario, seed)
        if isinstance(lattice, Result):
            return lattice
        search = time.perf_counter()
        length, nodes, expanded = astar_lattice(lattice.neighbors, lattice.step_length,
                                                lattice.ncols, lattice.spacing,
                                                lattice.start_node, lattice.goal_node)
        search_s = time.perf_counter() - search
        stats = {"expanded": int(expanded), "search_time_s": search_s, "frame": lattice.frame,
                 "lattice": [lattice.ncols, lattice.nrows], "spacing": lattice.spacing}
        if not math.isfinite(length):
            stats["plan_time_s"] = time.perf_counter() - started
            return finish(self.name, scenario, seed, self.params, None, Status.UNREACHABLE,
                          "no sequence of free grid moves joins the start to the goal",
                          stats=stats)
        path = lattice_path(lattice, nodes, scenario, lattice_step_times(lattice, scenario))
        stats["plan_time_s"] = time.perf_counter() - started
        return finish(self.name, scenario, seed, self.params, path, Status.SUCCESS,
                      "shortest path; mobile threats ignored", stats=stats)


@dataclass(frozen=True)
class SpaceTimeProblem:
    """The time-expanded problem of one scenario: its lattice, the compiled search's input and
    the horizon in moves."""

    lattice: Lattice
    spec: SpaceTimeSpec
    step_dt: np.ndarray
    horizon: int


@dataclass
class _Search:
    """How one space-time search ended (``code``: a kernel code, ``_TIMEOUT`` or
    ``_CANCELLED``) and what it holds then."""

    code: int
    state: SpaceTimeState
    chunks: int
    peak_bytes: int
    seconds: float


_TIMEOUT, _CANCELLED = -1, -2
#: Expansions of the first chunk; later chunks aim at :data:`_CHUNK_SECONDS` each.
_FIRST_CHUNK = 1_000
_CHUNK_SECONDS = 0.05
_INITIAL_STATES = 1 << 16
#: The heuristic is shrunk by this factor so that rounding in the node coordinates can never
#: make it exceed a move's cost (it stays consistent).
_HEURISTIC_SHRINK = 1.0 - 1e-9


def _threat_speeds(table: ThreatTable) -> np.ndarray:
    """An upper bound on each threat's speed: its velocities outside its knots and the speed of
    every piece between knots (knot times increase strictly)."""
    speeds = np.maximum(np.hypot(table.params[:, P_VBX], table.params[:, P_VBY]),
                        np.hypot(table.params[:, P_VAX], table.params[:, P_VAY]))
    for k in range(table.count):
        steps = np.diff(table.knots[table.knot_start[k]:table.knot_start[k + 1]], axis=0)
        if len(steps):
            speeds[k] = max(speeds[k], float((np.hypot(steps[:, 1], steps[:, 2])
                                              / steps[:, 0]).max()))
    return speeds


def _bytes_held(*states: SpaceTimeState) -> int:
    """Bytes of the distinct arrays the states hold (a grown state shares the unchanged ones)."""
    arrays = {id(array): array for state in states for array in state}
    return sum(array.nbytes for array in arrays.values())


def _run_search(spec: SpaceTimeSpec, started: float, time_limit: float | None,
                callback: Callback | None) -> _Search:
    """Run the compiled search in chunks until it ends, the time limit passes (checked before
    every chunk, so 0 stops before the first), or a KeyboardInterrupt (Ctrl-C, or raised by
    ``callback``) cancels it. ``callback`` gets an :class:`IterationInfo` after every chunk:
    ``iteration`` counts chunks, ``iterations`` is 0 (unknown in advance), ``best_cost`` is
    the cost of the best complete path so far (inf before one, and ``success_rate`` 0 until
    then, 1 after), ``best_length`` is nan."""
    state = new_space_time_state(spec, min(_INITIAL_STATES, spec.max_states), _INITIAL_STATES)
    peak = _bytes_held(state)
    search_started = time.perf_counter()
    code = PAUSED if begin_space_time_search(spec, state) else EXHAUSTED
    chunks, budget = 0, _FIRST_CHUNK
    try:
        while code in (PAUSED, FULL):
            if time_limit is not None and time.perf_counter() - started >= time_limit:
                code = _TIMEOUT
                break
            if code == FULL:
                grown = grow_space_time_state(state, spec)
                peak = max(peak, _bytes_held(state, grown))
                state = grown
            tick = time.perf_counter()
            before = int(state.counters[EXPANDED])
            code = space_time_chunk(spec, state, budget)
            if code != PAUSED:
                continue
            chunks += 1
            per_expansion = (time.perf_counter() - tick) / max(1, state.counters[EXPANDED] - before)
            budget = max(_FIRST_CHUNK, int(_CHUNK_SECONDS / max(per_expansion, 1e-9)))
            if callback is not None:
                best = float(state.incumbent[0])
                callback(IterationInfo(chunks, 0, best, math.nan, float(math.isfinite(best))))
    except KeyboardInterrupt:
        code = _CANCELLED
    return _Search(code, state, chunks, peak,
                   time.perf_counter() - search_started)


@register
class Optimal:
    """The exact minimum of the total cost I over the time-expanded lattice (MODEL.md §9).

    A* over the states (node, time bucket) it reaches, with w_F × the lattice distance to the
    goal as heuristic. Exact for ``time_model: step``; for ``distance`` states share a time
    bucket of ``time_resolution`` seconds (see docs/results.md for cost against resolution).
    ``time_limit``, ``max_states`` and Ctrl-C stop it with status ``timeout``,
    ``memory_limit`` or ``cancelled``, the best lower bound it proved in ``stats["bound"]``
    and the best complete path found so far, if any.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> result = Optimal().plan(load_scenario(bundled_scenario("paper-set2-mobile")))
    >>> result.status.value, result.metrics.total_cost < 14.0
    ('success', True)
    """

    name: ClassVar[str] = "optimal"

    def __init__(self, **params: object) -> None:
        self.params = OptimalParams(**params)

    def _buckets(self, lattice: Lattice, scenario: Scenario, step_dt: np.ndarray
                 ) -> tuple[float, int, int]:
        """(bucket width in seconds, buckets in the horizon, horizon in moves)."""
        p = self.params
        horizon = p.max_steps or 4 * (lattice.ncols + lattice.nrows)
        if scenario.time_model == "step":
            bucket = float(step_dt[0])
        else:
            bucket = p.time_resolution or lattice.spacing / (4 * scenario.uav.speed)
            bucket = min(bucket, float(step_dt.min()))
        return bucket, math.ceil(horizon * float(step_dt.max()) / bucket) + 1, horizon

    def problem(self, scenario: Scenario, seed: int | None = None) -> SpaceTimeProblem | Result:
        """The time-expanded problem of ``scenario``, or the Result that says why there is
        none (an endpoint not free, or no lattice path at all)."""
        lattice = _prepare(self.name, self.params, scenario, seed)
        if isinstance(lattice, Result):
            return lattice
        distance = goal_distance_field(lattice)
        if not np.isfinite(distance[lattice.start_node]):
            return finish(self.name, scenario, seed, self.params, None, Status.UNREACHABLE,
                          "no sequence of free grid moves joins the start to the goal")
        step_dt = lattice_step_times(lattice, scenario)
        bucket, buckets, horizon = self._buckets(lattice, scenario, step_dt)
        table = ThreatTable.from_scenario(scenario)
        check_cores = table.count > 0 and bool(
            ((table.params[:, P_CORE] + scenario.uav.radius) > 0).any())
        speed = scenario.uav.speed
        connector = float(np.linalg.norm(lattice.goal - lattice.xy[lattice.goal_node]))
        w_f = scenario.costs.fuel_weight
        cost_to_go = np.full(lattice.size, np.inf)
        reachable = np.isfinite(distance)
        cost_to_go[reachable] = w_f * _HEURISTIC_SHRINK * (distance[reachable] + connector)
        spec = SpaceTimeSpec(
            lattice.neighbors, lattice.xy, step_dt, cost_to_go, lattice.start_node,
            lattice.goal_node, lattice.start, lattice.goal, scenario.start_time,
            scenario.start_time + float(np.linalg.norm(lattice.xy[lattice.start_node]
                                                       - lattice.start)) / speed,
            connector / speed, w_f, check_cores, scenario.uav.radius, *table.arrays(),
            _threat_speeds(table), float(lattice.step_length.max()), float(step_dt.max()),
            bucket, buckets, self.params.max_states)
        return SpaceTimeProblem(lattice, spec, step_dt, horizon)

    def plan(self, scenario: Scenario, *, seed: int | None = None,
             time_limit: float | None = None, callback: Callback | None = None) -> Result:
        """Search the time-expanded lattice for the minimum total cost."""
        started = time.perf_counter()
        try:
            problem = self.problem(scenario, seed)
        except KeyboardInterrupt:
            return finish(self.name, scenario, seed, self.params, None, Status.CANCELLED,
                          "cancelled while building the lattice, before the search",
                          stats={"plan_time_s": time.perf_counter() - started})
        if isinstance(problem, Result):
            return problem
        spec = problem.spec
        search = _run_search(spec, started, time_limit, callback)
        state = search.state
        found = search.code == FOUND
        incumbent = int(state.counters[INCUMBENT])
        lattice = problem.lattice
        stats = {"expanded": int(state.counters[EXPANDED]),
                 "stored_states": int(state.counters[STORED]),
                 "peak_memory_mib": search.peak_bytes / 2**20,
                 "bound": float(state.incumbent[0]) if found else open_bound(state),
                 "search_cost": float(state.incumbent[0]), "search_time_s": search.seconds,
                 "chunks": search.chunks, "exact": scenario.time_model == "step",
                 "time_bucket_s": spec.bucket, "time_buckets": spec.buckets,
                 "horizon_steps": problem.horizon,
                 "frame": lattice.frame, "lattice": [lattice.ncols, lattice.nrows],
                 "spacing": lattice.spacing}
        path = None
        if incumbent >= 0:
            path = lattice_path(lattice, space_time_nodes(state, spec.buckets, incumbent),
                                scenario, problem.step_dt)
        status, message = self._outcome(search, stats, time_limit)
        stats["plan_time_s"] = time.perf_counter() - started
        return finish(self.name, scenario, seed, self.params, path, status, message,
                      stats=stats)

    def _outcome(self, search: _Search, stats: dict, time_limit: float | None
                 ) -> tuple[Status, str]:
        """The status and message of how ``search`` ended."""
        proved = (f"after {stats['expanded']:,} expansions and {stats['stored_states']:,} "
                  f"stored states; the optimum is at least {stats['bound']:.6g}")
        if search.code == FOUND:
            return Status.SUCCESS, ""
        if search.code == EXHAUSTED:
            return Status.UNREACHABLE, f"no path within {stats['horizon_steps']} moves"
        if search.code == STATE_LIMIT:
            return Status.MEMORY_LIMIT, (f"stopped at max_states = {self.params.max_states:,} "
                                         f"{proved}")
        if search.code == _TIMEOUT:
            return Status.TIMEOUT, f"time limit of {time_limit:g} s reached {proved}"
        return Status.CANCELLED, f"cancelled {proved}"
