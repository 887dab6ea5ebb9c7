"""The exact reference planners (docs/model.md §9).

``astar`` is the shortest path on the lattice (static threats or an occupancy grid; mobile
threats ignored). ``optimal`` is the minimum total cost I (eq. 8) over the time-expanded
lattice with the colony planners' moves, hard constraints, time model and costs: the floor every
stochastic planner is measured against (gap = I / I* − 1).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Annotated, ClassVar

import numpy as np
from pydantic import Field
from scipy.ndimage import binary_dilation

from uavplan.errors import ParameterError
from uavplan.evaluation.objective import PiecewiseCost
from uavplan.model.objective import EDGE_KINDS, split_objective
from uavplan.model.scenario import Scenario
from uavplan.planners.base import (
    FRAME_HELP,
    Callback,
    FrameChoice,
    IterationInfo,
    Planner,
    PlannerParams,
    PlannerSpecs,
    TerminationClock,
    endpoint_result,
    finish,
    lattice_frame,
    lattice_path,
    stop_outcome,
)
from uavplan.planners.exact.corners import CornerTable, corner_table
from uavplan.planners.exact.kernels import (
    CORNER_EXTRA,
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
from uavplan.planners.registry import register
from uavplan.planners.threat_index import ThreatIndex, build_threat_index
from uavplan.result import Path, Result, RunStats, Status, WarmState
from uavplan.world.core import Problem
from uavplan.world.geometry import in_space
from uavplan.world.lattice import LatticeLike, connector_lengths, connector_times, step_limit
from uavplan.world.lattice.grid import CONNECTOR_MIN
from uavplan.world.threats import threat_speeds

__all__ = [
    "HEURISTIC_SHRINK",
    "AStar",
    "AStarParams",
    "MoveExtras",
    "Optimal",
    "OptimalParams",
    "SpaceTimeProblem",
    "corridor_mask",
    "corridor_optimum",
    "lattice_stats",
    "move_extras",
    "no_extras",
    "prepared_lattice",
]


class AStarParams(PlannerParams):
    """Parameters of ``astar``."""

    frame: Annotated[FrameChoice, Field(description=FRAME_HELP)] = "scenario"


class HorizonParams(PlannerParams):
    """Parameters of the searches over time, ``optimal`` and ``sipp``: the frame and the
    horizon."""

    frame: Annotated[FrameChoice, Field(description=FRAME_HELP)] = "scenario"
    max_steps: Annotated[int, Field(ge=0, le=100_000, description="horizon in moves; 0 = "
                                                      "4 × (columns + rows + levels − 1), the "
                                                      "colony planners' step limit")] = 0

    def horizon(self, lattice: LatticeLike) -> int:
        """The horizon in moves on ``lattice`` (``max_steps``, or its default)."""
        return step_limit(lattice, self.max_steps)


#: Bytes a stored state of the search holds at its peak (its arrays, its share of the hash
#: table and the open list, growth copies included; docs/model.md: 80–100).
STATE_BYTES = 100

#: Fewest mobile threats for which the search builds a threat index. With few threats, placing
#: every one at every expansion costs less than building the index: on the 160 m scale map (20
#: threats) its 3.6 million (slice, bucket) cells took 0.07 s against a 0.11 s search. From 300
#: threats on it pays (docs/results.md, "Long tracks").
INDEXED_THREATS = 100

#: The largest int64, the type of the search's state keys, (node × buckets + bucket) × corner
#: states + corner state (:mod:`~uavplan.planners.exact.kernels`).
MAX_STATE_KEY = 2**63 - 1


class OptimalParams(HorizonParams):
    """Parameters of ``optimal``."""

    time_resolution: Annotated[float, Field(ge=0, description="time bucket in seconds for "
                                                              "time_model distance; 0 = h / (4 v)"
                                                              )] = 0.0
    max_states: Annotated[int, Field(ge=1, le=400_000_000,
                                     description="cap on stored states: the search stops with "
                                                 "status memory_limit before it would pass it")
                          ] = 40_000_000
    threat_index: Annotated[bool, Field(description="with at least 100 mobile threats, look "
                                                    "only at those that can reach a state's "
                                                    "moves (exact: the same search); off = "
                                                    "every threat at every expansion")] = True


def cancelled_before_search(planner: Planner, problem: Problem, seed: int | None,
                            started: float) -> Result:
    """The result of a time search cancelled (Ctrl-C) while its lattice and tables were
    built, before the search began: no path, no bound."""
    return finish(planner.name, problem, seed, planner.params, None, Status.CANCELLED,
                  "cancelled while building the lattice, before the search",
                  stats=RunStats(plan_time_s=time.perf_counter() - started,
                                 termination="cancelled"))


def prepared_lattice(name: str, params: PlannerParams, problem: Problem, seed: int | None
                     ) -> LatticeLike | Result:
    """The lattice on the chosen frame, or the Result that says why planning cannot start."""
    lattice = problem.lattice(lattice_frame(params.frame, None))
    refused = endpoint_result(name, problem, seed, params, lattice)
    return lattice if refused is None else refused


def lattice_stats(lattice: LatticeLike) -> dict[str, object]:
    """The RunStats fields that describe the lattice searched."""
    return {"frame": lattice.frame, "lattice": lattice.shape,
            "spacing": lattice.spacing}


@register
class AStar(Planner):
    """Shortest lattice path over the lattice's moves (8 on a level, and the climbs of a 3-D
    lattice), octile heuristic bounded by the height between levels, compiled with a binary
    heap.

    The search is one compiled call: the time limit is checked before it (after the lattice
    is built) and the callback told once, when it is done.

    Examples
    --------
    >>> from uavplan import Problem, bundled_scenario, load_scenario
    >>> problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mixed")))
    >>> result = AStar().plan(problem)
    >>> result.planner, round(result.metrics.length, 3)
    ('astar', 13.776)
    """

    name: ClassVar[str] = "astar"
    specs: ClassVar[PlannerSpecs] = PlannerSpecs(supports_callback=True, deterministic=True)
    params_type = AStarParams

    def _solve(self, problem: Problem, *, seed: int | None, stop: TerminationClock,
               callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Find the shortest path; status ``infeasible`` if it crosses a mobile core."""
        started = time.perf_counter()
        lattice = prepared_lattice(self.name, self.params, problem, seed)
        if isinstance(lattice, Result):
            return lattice
        if stop.out_of_time():
            status, _ = stop_outcome(stop, False, "")
            return finish(self.name, problem, seed, self.params, None, status,
                          f"{stop.reason.replace('_', ' ')} before the search",
                          stats=RunStats(plan_time_s=time.perf_counter() - started,
                                         termination=stop.reason,
                                         **lattice_stats(lattice)))
        search = time.perf_counter()
        length, nodes, expanded = astar_lattice(lattice.neighbors, lattice.step_length,
                                                lattice.ncols, lattice.spacing,
                                                lattice.level_size, lattice.vertical_spacing,
                                                lattice.start_node, lattice.goal_node)
        search_s = time.perf_counter() - search
        found = math.isfinite(length)
        if callback is not None:
            cost = problem.scenario.costs.fuel_weight * length
            try:
                callback(IterationInfo(1, 1, cost, length, float(found)))
            except KeyboardInterrupt:
                stop.cancelled()
        stats = RunStats(plan_time_s=time.perf_counter() - started, search_time_s=search_s,
                         setup_time_s=search - started, termination=stop.reason or "complete",
                         **lattice_stats(lattice), extras={"expanded": int(expanded)})
        if stop.reason == "cancelled":  # by the callback: no path, astar is not anytime
            return finish(self.name, problem, seed, self.params, None, Status.CANCELLED,
                          "cancelled", stats=stats)
        if not found:
            return finish(self.name, problem, seed, self.params, None, Status.UNREACHABLE,
                          "no sequence of free grid moves joins the start to the goal",
                          stats=stats)
        path = lattice_path(lattice, nodes, problem.scenario, problem.step_times(lattice))
        return finish(self.name, problem, seed, self.params, path, Status.SUCCESS,
                      "shortest path; mobile threats ignored", stats=stats)


@dataclass(frozen=True)
class SpaceTimeProblem:
    """The time-expanded problem of one scenario: its lattice, the compiled search's input and
    the horizon in moves."""

    lattice: LatticeLike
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
    started: float
    seconds: float


#: Codes of the ends decided outside the kernels: the time limit, a cancel, and the machine's
#: memory (or an address-space limit) running out before ``max_states`` when the state grows.
_TIMEOUT, _CANCELLED, _OUT_OF_MEMORY = -1, -2, -3
#: ``RunStats.termination`` of each way a search ends.
_TERMINATION = {FOUND: "complete", EXHAUSTED: "complete", STATE_LIMIT: "memory_limit",
                _OUT_OF_MEMORY: "memory_limit", _TIMEOUT: "time_limit",
                _CANCELLED: "cancelled"}
#: Expansions of the first chunk; later chunks aim at :data:`_CHUNK_SECONDS` each.
_FIRST_CHUNK = 1_000
_CHUNK_SECONDS = 0.05
_INITIAL_STATES = 1 << 16
#: The heuristic is shrunk by this factor so that rounding in the node coordinates can never
#: make it exceed a move's cost (it stays consistent).
HEURISTIC_SHRINK = 1.0 - 1e-9


def _bytes_held(*states: SpaceTimeState) -> int:
    """Bytes of the distinct arrays the states hold (a grown state shares the unchanged ones)."""
    arrays = {id(array): array for state in states for array in state}
    return sum(array.nbytes for array in arrays.values())


def _run_search(spec: SpaceTimeSpec, stop: TerminationClock, callback: Callback | None
                ) -> _Search:
    """Run the compiled search in chunks until it ends, the time limit passes (checked before
    every chunk, so one shorter than the setup stops before the first), or a KeyboardInterrupt
    (Ctrl-C, or raised by ``callback``) cancels it. ``callback`` gets an
    :class:`IterationInfo` after every chunk, the last one too (the one that ends the search):
    ``iteration`` counts chunks, ``iterations`` is 0
    (unknown in advance), ``best_cost`` is the cost of the best complete path so far (inf
    before one, and ``success_rate`` 0 until then, 1 after), ``best_length`` is nan."""
    room = max(min(_INITIAL_STATES, spec.max_states), spec.branching + 1)
    state = new_space_time_state(spec, room, max(_INITIAL_STATES, spec.branching + 1))
    peak = _bytes_held(state)
    search_started = time.perf_counter()
    code = PAUSED if begin_space_time_search(spec, state) else EXHAUSTED
    chunks, budget = 0, _FIRST_CHUNK
    try:
        while code in (PAUSED, FULL):
            if stop.out_of_time():
                code = _CANCELLED if stop.reason == "cancelled" else _TIMEOUT
                break
            if code == FULL:
                try:
                    grown = grow_space_time_state(state, spec)
                except MemoryError:  # the search so far stands, as at max_states
                    code = _OUT_OF_MEMORY
                    break
                peak = max(peak, _bytes_held(state, grown))
                state = grown
            tick = time.perf_counter()
            before = int(state.counters[EXPANDED])
            code = space_time_chunk(spec, state, budget)
            if code == FULL:
                continue
            chunks += 1
            if code == PAUSED:
                per_expansion = ((time.perf_counter() - tick)
                                 / max(1, state.counters[EXPANDED] - before))
                budget = max(_FIRST_CHUNK, int(_CHUNK_SECONDS / max(per_expansion, 1e-9)))
            if callback is not None:
                best = float(state.incumbent[0])
                callback(IterationInfo(chunks, 0, best, math.nan, float(math.isfinite(best))))
    except KeyboardInterrupt:
        stop.cancelled()
        code = _CANCELLED
    return _Search(code, state, chunks, peak, search_started,
                   time.perf_counter() - search_started)


@register
class Optimal(Planner):
    """The exact minimum of the total cost I over the time-expanded lattice (docs/model.md §9).

    A* over the states (node, time bucket) it reaches, with w_F × the lattice distance to the
    goal as heuristic. Exact for ``time_model: step``; for ``distance`` states share a time
    bucket of ``time_resolution`` seconds (see docs/results.md for cost against resolution).
    An objective's corner terms add the incoming move to the state
    (:mod:`~uavplan.planners.exact.corners`); where nothing then depends on time (no mobile
    threats, no waits) the search keeps one time bucket, exact with either time model and
    with no horizon in moves.
    The time limit, ``max_states`` and Ctrl-C stop it with status ``timeout``,
    ``memory_limit`` or ``cancelled``, the best lower bound it proved in ``stats["bound"]``
    and the best complete path found so far, if any.

    Examples
    --------
    >>> from uavplan import Problem, bundled_scenario, load_scenario
    >>> problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set2-mobile")))
    >>> result = Optimal().plan(problem)
    >>> result.status.value, result.metrics.total_cost < 14.0
    ('success', True)
    """

    name: ClassVar[str] = "optimal"
    specs: ClassVar[PlannerSpecs] = PlannerSpecs(anytime=True, supports_callback=True,
                                                  deterministic=True, supports_edge_terms=True,
                                                  supports_corner_terms=True)
    params_type = OptimalParams
    #: The tiny run that loads the kernels keeps its own horizon and time buckets: a
    #: resolution that suits a user's lattice need not suit the twin's.
    prepare_budget: ClassVar[dict[str, object]] = {"time_resolution": 0.0, "max_steps": 0}

    def _buckets(self, lattice: LatticeLike, scenario: Scenario, step_dt: np.ndarray
                 ) -> tuple[float, int, int]:
        """(bucket width in seconds, buckets in the horizon, horizon in moves); more than
        :data:`MAX_STATE_KEY` buckets count as one more than it."""
        p = self.params
        horizon = p.horizon(lattice)
        if scenario.time_model == "step":
            bucket = float(step_dt[0])
        else:
            bucket = p.time_resolution or lattice.spacing / (4 * scenario.uav.speed)
            bucket = min(bucket, float(step_dt.min()))
        count = horizon * float(step_dt.max()) / bucket
        buckets = math.ceil(count) + 1 if count < MAX_STATE_KEY else MAX_STATE_KEY + 1
        return bucket, buckets, horizon

    def _check_state_keys(self, lattice: LatticeLike, bucket: float, buckets: int,
                          corner_states: int) -> None:
        """Refuse a time-expanded lattice whose states cannot all have a key of at most
        :data:`MAX_STATE_KEY`: the keys would wrap around and the search would answer for
        another lattice. The field named is ``time_resolution`` when it set the bucket width,
        else ``max_steps``, the horizon."""
        if lattice.size * buckets * corner_states <= MAX_STATE_KEY:
            return
        if 0 < self.params.time_resolution == bucket:
            field, remedy = "time_resolution", "a coarser time_resolution or a smaller max_steps"
        else:
            field, remedy = "max_steps", "a smaller max_steps"
        raise ParameterError(f"planner {self.name}", field,
                             f"the time-expanded lattice has too many states for 64-bit keys "
                             f"({lattice.size} nodes × {buckets} time buckets × {corner_states} "
                             f"corner states ≥ 2^63): give {remedy}", getattr(self.params, field))

    def space_time_problem(self, problem: Problem, seed: int | None = None,
                           extras: MoveExtras | None = None, corners: CornerTable | None = None,
                           threat_index: ThreatIndex | None = None
                           ) -> SpaceTimeProblem | Result:
        """The time-expanded problem, or the Result that says why there is none (an endpoint
        not free, or no lattice path at all); ``extras``, ``corners`` and ``threat_index``: the
        objective's :func:`move_extras` and
        :func:`~uavplan.planners.exact.corners.corner_table`, and the threat index of the same
        lattice's moves over the search's horizon, when the caller already holds them."""
        scenario = problem.scenario
        lattice = prepared_lattice(self.name, self.params, problem, seed)
        if isinstance(lattice, Result):
            return lattice
        distance = problem.goal_distance(lattice.frame)
        if not np.isfinite(distance[lattice.start_node]):
            return finish(self.name, problem, seed, self.params, None, Status.UNREACHABLE,
                          "no sequence of free grid moves joins the start to the goal")
        step_dt = problem.step_times(lattice)
        bucket, buckets, horizon = self._buckets(lattice, scenario, step_dt)
        table = problem.threats
        check_cores = problem.cores_block
        connector = connector_lengths(lattice)[1]
        t_start, t_goal = connector_times(lattice, scenario)
        w_f = scenario.costs.fuel_weight
        cost_to_go = np.full(lattice.size, np.inf)
        reachable = np.isfinite(distance)
        cost_to_go[reachable] = w_f * HEURISTIC_SHRINK * (distance[reachable] + connector)
        knot_start, knots, threat_params = table.arrays()
        if corners is None:
            corners = corner_table(problem, lattice)
        elif corners.moves != lattice.neighbors.shape[1] + CORNER_EXTRA:
            raise ValueError("a corner table of another lattice")
        wait_dt = float(step_dt.min()) if scenario.uav.can_hover else 0.0
        timeless = corners.states > 1 and not table.count and wait_dt == 0.0
        if timeless:
            buckets = 1
        self._check_state_keys(lattice, bucket, buckets, corners.states)
        if threat_index is None:
            threat_index = build_threat_index(
                lattice.xy, lattice.step_length, step_dt, t_start,
                t_start + horizon * float(step_dt.max()), scenario.uav.radius, knot_start,
                knots, threat_params,
                enabled=self.params.threat_index and table.count >= INDEXED_THREATS)
        if extras is None:
            extras = move_extras(problem, lattice, reachable)
        elif extras.present and extras.moves.shape != lattice.neighbors.shape:
            raise ValueError("move extras of another lattice")
        cost_to_go[reachable] -= extras.goal_offset
        spec = SpaceTimeSpec(
            neighbors=lattice.neighbors, xy=lattice.xy, node_z=lattice.node_z, step_dt=step_dt,
            cost_to_go=cost_to_go, start_node=lattice.start_node, goal_node=lattice.goal_node,
            start=in_space(lattice.start), goal=in_space(lattice.goal),
            t_origin=scenario.start_time,
            t_start=t_start, t_goal=t_goal,
            fuel_weight=w_f, climb_weight=scenario.climb_weight, check_cores=check_cores,
            uav_radius=scenario.uav.radius, knot_start=knot_start, knots=knots,
            threat_params=threat_params,
            threat_speed=threat_speeds(knot_start, knots, threat_params),
            move_reach=float(lattice.step_length.max()), move_time=float(step_dt.max()),
            threat_index=threat_index,
            bucket=bucket, buckets=buckets, max_states=self.params.max_states,
            wait_dt=wait_dt, hover_weight=scenario.costs.hover_weight, speed=scenario.uav.speed,
            with_extras=extras.present, move_extra=extras.moves,
            wait_extra=extras.waits, start_extra=extras.start,
            goal_extra=extras.goal - extras.goal_offset, corner_states=corners.states,
            corner_moves=corners.moves, corner_first=corners.first, corner_next=corners.next,
            corner_cost=corners.cost, corner_terminal=corners.terminal,
            branching=corners.branching, timeless=timeless)
        return SpaceTimeProblem(lattice, spec, step_dt, horizon)

    def _prepare_kernels(self, twin: Problem) -> None:
        """Load the kernels a run on a problem like ``twin`` calls
        (:func:`~uavplan.planners.prepare.prepare_kernels`): a run on it, and what a tiny run
        does not reach, the growth of the stored states and the bound of a search stopped
        early."""
        self.plan(twin, seed=0)
        expanded = self.space_time_problem(twin)
        if isinstance(expanded, Result):
            return
        state = new_space_time_state(expanded.spec, 1, 1)
        begin_space_time_search(expanded.spec, state)
        open_bound(grow_space_time_state(state, expanded.spec))

    def _solve(self, problem: Problem, *, seed: int | None, stop: TerminationClock,
               callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Search the time-expanded lattice for the minimum total cost."""
        started = time.perf_counter()
        try:
            expanded = self.space_time_problem(problem, seed)
        except KeyboardInterrupt:
            return cancelled_before_search(self, problem, seed, started)
        if isinstance(expanded, Result):
            return expanded
        spec = expanded.spec
        search = _run_search(spec, stop, callback)
        state = search.state
        found = search.code == FOUND
        incumbent = int(state.counters[INCUMBENT])
        lattice = expanded.lattice
        extras = {"expanded": int(state.counters[EXPANDED]),
                  "stored_states": int(state.counters[STORED]),
                  "peak_memory_mib": search.peak_bytes / 2**20,
                  "bound": float(state.incumbent[0]) if found else open_bound(state),
                  "search_cost": float(state.incumbent[0]), "chunks": search.chunks,
                  "exact": problem.scenario.time_model == "step" or spec.timeless,
                  "time_bucket_s": spec.bucket,
                  "time_buckets": spec.buckets,
                  "horizon_steps": None if spec.timeless else expanded.horizon}
        path = None
        if incumbent >= 0:
            path = lattice_path(lattice, space_time_nodes(spec, state, incumbent),
                                problem.scenario, expanded.step_dt, spec.wait_dt)
        status, message = self._outcome(search, extras, stop, path is not None)
        stats = RunStats(plan_time_s=time.perf_counter() - started,
                         setup_time_s=search.started - started, search_time_s=search.seconds,
                         termination=_TERMINATION[search.code],
                         **lattice_stats(lattice), extras=extras)
        return finish(self.name, problem, seed, self.params, path, status, message, stats=stats)

    def _outcome(self, search: _Search, stats: dict[str, object], stop: TerminationClock,
                 found: bool) -> tuple[Status, str]:
        """The status and message of how ``search`` ended (``found``: it holds a complete
        path, the optimum or, stopped early, the best so far)."""
        proved = (f"after {stats['expanded']:,} expansions and {stats['stored_states']:,} "
                  f"stored states; the optimum is at least {stats['bound']:.6g}")
        if search.code == FOUND:
            return Status.SUCCESS, ""
        if search.code == EXHAUSTED:
            within = stats["horizon_steps"]
            return Status.UNREACHABLE, ("no path" if within is None
                                        else f"no path within {within} moves")
        if search.code in (STATE_LIMIT, _OUT_OF_MEMORY):
            cap = (f"max_states = {self.params.max_states:,}" if search.code == STATE_LIMIT
                   else "the memory this process may use")
            stopped = f"stopped at {cap} {proved}"
            return (Status.SUCCESS if found else Status.MEMORY_LIMIT), stopped
        if search.code == _TIMEOUT:
            status, _ = stop_outcome(stop, found, "")
            return status, f"time limit of {stop.rule.time_limit:g} s reached {proved}"
        return Status.CANCELLED, f"cancelled {proved}"


def corridor_mask(lattice: LatticeLike, nodes: np.ndarray, radius: int) -> np.ndarray:
    """True for each lattice node within ``radius`` steps of one of ``nodes`` along every
    axis (columns, rows and levels): a corridor around a path (radius 0: its own nodes)."""
    inside = np.zeros(lattice.size, dtype=bool)
    inside[np.asarray(nodes, dtype=np.int64)] = True
    if radius == 0:  # scipy dilates until nothing changes for 0 iterations
        return inside
    box = inside.reshape(lattice.nlevels, lattice.nrows, lattice.ncols)
    return binary_dilation(box, structure=np.ones((3, 3, 3), dtype=bool),
                           iterations=radius).ravel()


@dataclass(frozen=True)
class MoveExtras:
    """What an objective's subpath and waypoint terms add to the lattice's moves
    (:class:`~uavplan.planners.exact.kernels.SpaceTimeSpec`): ``moves[node, d]`` (a 1 × 1
    zero without such terms), ``waits[node]``, the start and goal connectors'. Each move pays
    for the waypoint it arrives at, so every path pays for its last node too; where the goal
    node is the goal itself (no connector) that is ``goal_offset``, the same for every path,
    taken off the goal connector and the heuristic. ``present`` is False without such terms."""

    present: bool
    moves: np.ndarray
    waits: np.ndarray
    start: float
    goal: float
    goal_offset: float


#: Moves × static threats whose extras are computed at a time (the danger band holds one
#: distance for each).
EXTRA_CHUNK = 2_000_000


def no_extras() -> MoveExtras:
    """The :class:`MoveExtras` of an objective without subpath or waypoint terms."""
    return MoveExtras(False, np.zeros((1, 1)), np.zeros(1), 0.0, 0.0, 0.0)


def move_extras(problem: Problem, lattice: LatticeLike, reachable: np.ndarray) -> MoveExtras:
    """The extras of ``problem``'s objective terms of :data:`~uavplan.model.objective.EDGE_KINDS`
    on ``lattice`` (none without them) for the moves into ``reachable`` nodes (the others are
    never taken) and the connectors where the start or goal is no node, each from the
    evaluator's own term functions (:class:`~uavplan.evaluation.objective.PiecewiseCost`)."""
    objective = problem.scenario.objective
    if objective is None or not split_objective(objective)[1]:
        return no_extras()
    cost = PiecewiseCost(problem, kinds=EDGE_KINDS)
    start_gap, goal_gap = connector_lengths(lattice)
    start_connector, goal_connector = start_gap > CONNECTOR_MIN, goal_gap > CONNECTOR_MIN
    points = in_space(lattice.positions)
    taken = (lattice.neighbors >= 0) & reachable[np.maximum(lattice.neighbors, 0)]
    nodes, moves = np.nonzero(taken)
    extra = np.zeros(lattice.neighbors.shape)
    chunk = max(1, EXTRA_CHUNK // max(1, len(problem.obstacles.centers)))
    for first in range(0, len(nodes), chunk):
        tail, move = nodes[first:first + chunk], moves[first:first + chunk]
        head = lattice.neighbors[tail, move]
        extra[tail, move] = cost.subpaths(points[tail], points[head]) + cost.nodes(points[head])
    waits = cost.subpaths(points, points) + cost.nodes(points)
    start, goal = in_space(lattice.start)[None, :], in_space(lattice.goal)[None, :]
    first_node = points[lattice.start_node][None, :]
    last_node = points[lattice.goal_node][None, :]
    start_extra = (float(cost.subpaths(start, first_node)[0] + cost.nodes(first_node)[0])
                   if start_connector else 0.0)
    goal_extra = float(cost.subpaths(last_node, goal)[0]) if goal_connector else 0.0
    offset = 0.0 if goal_connector else float(cost.nodes(last_node)[0])
    return MoveExtras(True, extra, waits, start_extra, goal_extra, offset)


def corridor_optimum(problem: Problem, expanded: SpaceTimeProblem, nodes: np.ndarray,
                     radius: int, stop: TerminationClock) -> tuple[np.ndarray, Path] | None:
    """The node sequence and timed path of the cheapest path on the time-expanded lattice
    ``expanded`` (:meth:`Optimal.space_time_problem` of ``problem``) whose nodes all lie in
    the corridor of ``radius`` steps around ``nodes`` (:func:`corridor_mask`): ``optimal``'s
    search with every node outside it unreachable, which re-optimises another planner's path
    around itself, waits included for a UAV that can hover. None when it finds none before
    ``stop``."""
    lattice = expanded.lattice
    inside = corridor_mask(lattice, nodes, radius)
    spec = expanded.spec._replace(cost_to_go=np.where(inside, expanded.spec.cost_to_go, np.inf))
    search = _run_search(spec, stop, None)
    incumbent = int(search.state.counters[INCUMBENT])
    if incumbent < 0:
        return None
    found = space_time_nodes(spec, search.state, incumbent)
    return found, lattice_path(lattice, found, problem.scenario, expanded.step_dt,
                               spec.wait_dt)
