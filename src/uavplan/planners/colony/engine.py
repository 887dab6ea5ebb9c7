"""The ant-colony engine (docs/model.md §7–8): parameters, the search loop on the compiled
kernels, history, snapshots, pheromone carried between runs, and the Result.

A variant (:mod:`uavplan.planners.colony.aco`) subclasses :class:`Colony` and supplies only
the parts plugged into :class:`ColonySetup`: heuristic, deposit and clocks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property, partial
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import evaluate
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
from uavplan.planners.colony.corners import CornerWalk, corner_walk
from uavplan.planners.colony.kernels import (
    BEST_COST,
    BEST_LENGTH,
    BEST_NODES,
    HISTORY_FIELDS,
    ColonyState,
    WalkSpec,
    heuristic_table,
    iteration_best,
    move_classes,
    new_colony_state,
    offer_best,
    run_iterations,
)
from uavplan.planners.exact.corners import CornerTable
from uavplan.planners.exact.search import (
    STATE_BYTES,
    MoveExtras,
    Optimal,
    OptimalParams,
    SpaceTimeProblem,
    corridor_optimum,
    no_extras,
)
from uavplan.planners.parallel import numba_threads
from uavplan.planners.threat_index import ThreatIndex, build_threat_index
from uavplan.result import Path, Result, RunStats, Status, WarmState
from uavplan.world.core import Problem
from uavplan.world.geometry import in_space
from uavplan.world.lattice import LatticeLike, step_limit
from uavplan.world.lattice.grid import Frame, memory_budget
from uavplan.world.portable import portable_power

__all__ = ["PAPER_PRESET", "ZERO_FUEL_WEIGHT", "ACOParams", "Colony", "ColonySetup",
           "PheromoneMap", "colony_fuel_weight", "transfer_pheromone"]

_EPS = 1e-6
#: Headings (rad) and distances (in spacings) this close count as equal when pheromone is
#: carried onto a new lattice: ties go to the lowest index, on every machine.
ANGLE_TIE = 1e-9
DISTANCE_TIE = 1e-9
#: The weight a colony puts on length when the scenario's w_F is 0: the objective is then the
#: threat cost alone (eq. 8 with I_F = 0); this keeps the ants' pull to the goal (h_j) and the
#: deposit Q / I finite and breaks ties between paths equally clear of threats by length.
ZERO_FUEL_WEIGHT = 1e-3
#: Most corridor searches that may improve the colony's best path in one run (``corridor``).
MAX_CORRIDOR_ROUNDS = 8


#: ``preset: paper``: the paper's eqs. 11–15 alone (docs/model.md §7–8): η = 1/(ε + cost to go), an
#: ant dies at a dead end, no elitist deposit, no pheromone bounds, ‖j − D‖ as the distance,
#: no corridor search after the run.
PAPER_PRESET: dict[str, object] = {"eta": "cost_to_go", "heuristic": "euclidean",
                                   "dead_end": "die", "elitist": 0.0, "tau_ratio": 0.0,
                                   "corridor": 0}


class ACOParams(PlannerParams):
    """Parameters of ``aco``, shared by both colony planners (the paper uses one setting for
    both); ``aco-apf`` adds the weights of its potential field (:class:`ACOAPFParams`)."""

    ants: Annotated[int, Field(ge=1, le=10_000, description="ants per iteration (m)")] = 50
    iterations: Annotated[int, Field(ge=1, le=1_000_000, description="iterations (K)")] = 400
    alpha: Annotated[float, Field(ge=0, description="pheromone exponent α (eq. 11)")] = 1.0
    beta: Annotated[float, Field(ge=0, description="heuristic exponent β (eq. 11)")] = 7.0
    rho: Annotated[float, Field(gt=0, lt=1, description="evaporation ρ ∈ (0, 1) (eq. 14)")] = 0.05
    q: Annotated[float, Field(gt=0, description="pheromone intensity Q (eq. 15)")] = 1.0
    tau0: Annotated[float, Field(gt=0, description="initial pheromone τ0")] = 1.0
    max_steps: Annotated[int, Field(ge=0, le=100_000, description="moves before an ant dies; "
                                                      "0 = 4 × (columns + rows + levels − 1)")] = 0
    stagnation: Annotated[int, Field(ge=0, description="stop after this many iterations "
                                                       "without improvement; 0 = off")] = 0
    elitist: Annotated[float, Field(ge=0, description="extra deposit e·Q/quality_best on the "
                                                      "best-so-far path each iteration (Elitist "
                                                      "Ant System); 0 = the paper's eqs. 14–15")
                       ] = 3.0
    frame: Annotated[FrameChoice, Field(description=FRAME_HELP)] = "default"
    preset: Annotated[Literal["default", "paper"],
                      Field(description="paper: the parameters of PAPER_PRESET not given set to "
                                        "the paper's eqs. 11–15")] = "default"
    dead_end: Annotated[Literal["die", "backtrack"],
                        Field(description="an ant with no allowed move steps back (its dead end "
                                          "stays tabu) or dies, the paper's")] = "backtrack"
    heuristic: Annotated[Literal["euclidean", "geodesic"],
                         Field(description="distance to D in η: along the lattice around the "
                                           "obstacles, or the paper's straight ‖j − D‖")
                         ] = "geodesic"
    eta: Annotated[Literal["cost_to_go", "detour"],
                   Field(description="heuristic η: 1/(ε + cost to go), the paper's, or the "
                                     "detour form scaled by detour_unit")] = "detour"
    detour_unit: Annotated[float, Field(gt=0, description="unit u of the detour form of η, "
                                                          "in axis moves' fuel cost")] = 4.0
    tau_ratio: Annotated[float, Field(ge=0, description="MAX–MIN bounds: τ kept in "
                                                        "[τ_max / ratio, τ_max], τ_max = "
                                                        "(1 + e) Q / (ρ quality_best); 0 = off")
                         ] = 0.0
    threat_index: Annotated[bool, Field(description="skip the mobile threats that cannot "
                                                    "reach a move (exact: no walk changes); "
                                                    "off = check every threat at every step")
                            ] = True
    threads: Annotated[int, Field(ge=0, description="threads walking the ants; 0 = all "
                                                    "cores")] = 1
    corridor: Annotated[int, Field(ge=0, le=1_000,
                                   description="when the run ends, re-optimise the best path "
                                               "by the exact space-time search within this "
                                               "many lattice steps of it (waits included for "
                                               "a UAV that can hover), chosen on maps the "
                                               "ants were not tuned on and checked on held-out "
                                               "ones; 0 = off, but for a UAV that can hover, "
                                               "whose route is re-timed with the waits that "
                                               "pay")] = 3
    local_search: Annotated[int, Field(ge=0, le=1_000_000,
                                       description="every this many iterations, the "
                                                   "iteration's best ant is re-optimised by "
                                                   "the exact search within `corridor` steps "
                                                   "of its path (without waits) and becomes "
                                                   "the best-so-far when it beats it (the "
                                                   "elitist deposit then reinforces it); 0 = "
                                                   "off; needs corridor > 0")] = 0
    snapshots: Annotated[tuple[int, ...],
                         Field(description="iterations whose best path the result keeps "
                                           "(the paper's Figs. 8–15)")] = (100, 200, 300, 400)

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data: object) -> object:
        """``preset: paper`` sets every parameter of :data:`PAPER_PRESET` not given
        explicitly."""
        if isinstance(data, dict) and data.get("preset") == "paper":
            return {**PAPER_PRESET, **data}
        return data

    @model_validator(mode="after")
    def _local_search_needs_a_corridor(self) -> ACOParams:
        """``local_search`` searches a corridor, so it needs ``corridor`` > 0."""
        if self.local_search and not self.corridor:
            raise ValueError("local_search needs corridor > 0 (the corridor's width in "
                             "lattice steps; preset: paper sets it to 0)")
        return self

    @field_validator("snapshots")
    @classmethod
    def _positive(cls, value: tuple[int, ...]) -> tuple[int, ...]:
        if any(i < 1 for i in value):
            raise ValueError("snapshot iterations must be ≥ 1")
        return value


@dataclass(frozen=True)
class ColonySetup:
    """The plugged-in parts that make a colony planner one of the paper's two."""

    lattice: LatticeLike
    node_cost: np.ndarray
    move_weight: float
    lambda_t: float
    optimise_cost: bool
    fuel_weight: float
    detour_unit: float
    step_dt: np.ndarray
    t_start: float
    t_goal: float
    #: What an objective's danger bands and altitude deviations add to each move (none by
    #: default: :func:`no_extras`); the corridor search takes them too, when present.
    extras: MoveExtras = field(default_factory=no_extras)
    #: What its turns and climb-angle changes charge at each corner (None: no such terms);
    #: the corridor search takes it too.
    corner_table: CornerTable | None = None

    @cached_property
    def corners(self) -> CornerWalk | None:
        """The corner table as the colony's kernels read it (None: no corner terms)."""
        if self.corner_table is None:
            return None
        return corner_walk(self.corner_table, self.lattice.neighbors.shape[1])


def colony_fuel_weight(scenario: Scenario) -> float:
    """w_F as the colony ranks, rewards and steers by it: the scenario's, or
    :data:`ZERO_FUEL_WEIGHT` when that is 0."""
    return scenario.costs.fuel_weight or ZERO_FUEL_WEIGHT


def _ant_bytes(ants: int, max_steps: int, threats: int, moves: int, classes: int) -> int:
    """Bytes of the colony's per-ant state: each ant's path, moves, clocks and move threat
    costs (4 × 8 bytes per step) and threatened flags (1 byte per step), its move weights (a
    float64 per move), threat work space (4 float64 per class of moves, 3 int64 and 3
    float64 per mobile threat), random state and counters (6 numbers)."""
    return ants * (33 * (max_steps + 1) + (32 * classes + 48) * threats + 8 * moves + 48)


def _check_ant_memory(planner: str, params: ACOParams, spec: WalkSpec, node_bytes: int
                      ) -> int:
    """Refuse, before allocating, ants × max_steps that would not fit beside the lattice
    (``node_bytes`` a node) and an objective's move extras (a float64 per node and move, which
    the corridor search shares) in :func:`~uavplan.world.lattice.grid.memory_budget`; else
    return the bytes of the budget they leave."""
    nodes, moves = spec.neighbors.shape
    max_steps = spec.max_steps
    fixed = nodes * node_bytes + spec.move_extra.nbytes
    need = fixed + _ant_bytes(params.ants, max_steps, spec.threat_params.shape[0], moves,
                              spec.class_dt.shape[0])
    budget = memory_budget()
    if fixed > budget:
        raise ParameterError(f"planner {planner}", "objective", f"the lattice of {nodes:,} "
                             f"nodes and the objective's move extras ({moves} float64 a node) "
                             f"need about {fixed / 2**30:.1f} GiB of a {budget / 2**30:.1f} GiB "
                             "budget: use a coarser grid.resolution")
    if need > budget:
        raise ParameterError(f"planner {planner}", "ants", f"{params.ants:,} ants of "
                             f"{max_steps:,} steps on {nodes:,} nodes need about "
                             f"{need / 2**30:.1f} GiB of a {budget / 2**30:.1f} GiB budget: "
                             f"use fewer ants or a smaller max_steps", params.ants)
    return budget - need


def _corridor_states(room: int) -> int:
    """The most states a corridor search (at the end of the run, or the local search during
    it) may store in the ``room`` bytes the colony's lattice and ants leave of the memory
    budget: :data:`~uavplan.planners.exact.search.STATE_BYTES` a state, at least one, and no
    more than ``optimal``'s own default. A search that reaches it stops with the best
    complete path it found, if any, which replaces the colony's only when it is cheaper."""
    default = OptimalParams.model_fields["max_states"].default
    return max(1, min(default, room // STATE_BYTES))


def _walk_spec(setup: ColonySetup, problem: Problem, params: ACOParams, stagnation: int
               ) -> WalkSpec:
    """The compiled walk's input: the lattice, the plugged-in parts, the threats and their
    index, and the colony's parameters (``stagnation`` in force for this run)."""
    lattice = setup.lattice
    scenario = problem.scenario
    table = problem.threats
    check_cores = problem.cores_block
    max_steps = step_limit(lattice, params.max_steps)
    index = build_threat_index(lattice.xy, lattice.step_length, setup.step_dt, setup.t_start,
                               setup.t_start + max_steps * float(setup.step_dt.max()),
                               scenario.uav.radius, *table.arrays(),
                               enabled=params.threat_index)
    climb_weight = scenario.climb_weight
    move_class, class_dt = move_classes(setup.step_dt)
    knot_start, knots, threat_params = table.arrays()
    spec = WalkSpec(
        neighbors=lattice.neighbors, xy=lattice.xy, node_z=lattice.node_z,
        step_len=lattice.step_length,
        fuel_len=lattice.step_length + climb_weight * lattice.move_rise,
        step_dt=setup.step_dt, move_class=move_class, class_dt=class_dt,
        node_cost=setup.node_cost, static_eta=np.zeros((0, lattice.neighbors.shape[1])),
        move_weight=setup.move_weight, lambda_t=setup.lambda_t, eps=_EPS,
        start_node=lattice.start_node, goal_node=lattice.goal_node, start=in_space(lattice.start),
        goal=in_space(lattice.goal), t_origin=scenario.start_time, t_start=setup.t_start,
        t_goal=setup.t_goal, max_steps=max_steps, backtrack=params.dead_end == "backtrack",
        check_cores=check_cores, uav_radius=scenario.uav.radius,
        fuel_weight=setup.fuel_weight, climb_weight=climb_weight,
        optimise_cost=setup.optimise_cost, knot_start=knot_start, knots=knots,
        threat_params=threat_params, alpha=params.alpha, beta=params.beta, rho=params.rho,
        q=params.q, elitist=params.elitist, stagnation=stagnation, tau_ratio=params.tau_ratio,
        detour_unit=setup.detour_unit, with_extras=setup.extras.present,
        move_extra=setup.extras.moves, start_extra=setup.extras.start,
        goal_extra=setup.extras.goal - setup.extras.goal_offset, node_bucket=index.node_bucket,
        index_offsets=index.offsets, index_ids=index.ids, index_knots=index.knots_from,
        buckets=index.buckets,
        slice_t0=index.t0, slice_dt=index.dt, slices=index.slices, threat_speed=index.speed,
        move_time=index.move_time, move_travel=index.move_travel)
    eta_of_node = np.asarray(portable_power(1.0 / (_EPS + setup.node_cost), params.beta))
    return spec._replace(static_eta=heuristic_table(spec, eta_of_node))


class Colony(Planner):
    """The shared engine: the search loop, history, snapshots and the Result."""

    name: ClassVar[str]
    default_frame: ClassVar[Frame]
    params_type: ClassVar[type[ACOParams]]
    specs: ClassVar[PlannerSpecs] = PlannerSpecs(iterative=True, anytime=True,
                                                 supports_callback=True,
                                                 supports_warm_start=True)
    @property
    def prepare_budget(self) -> dict[str, Any]:
        """The budget of the tiny run that loads the kernels before the clock starts
        (:func:`~uavplan.planners.prepare.prepare_kernels`); with a local search, one at each
        of its iterations, so that the search and the offer load too."""
        budget: dict[str, Any] = {"ants": 2, "iterations": 2, "snapshots": (), "stagnation": 0}
        if self.params.local_search:
            budget["local_search"] = 1
        return budget

    def _prepare_kernels(self, twin: Problem) -> None:
        """A tiny run on ``twin``, and, when the run ends with a corridor search, what that
        tiny search does not reach: the exact search's growth of its stored states
        (:meth:`Optimal._prepare_kernels` on the colony's frame)."""
        self.plan(twin, seed=0)
        if _ends_with_a_corridor_search(self.params, twin):
            frame = lattice_frame(self.params.frame, self.default_frame)
            Optimal(frame=frame)._prepare_kernels(twin)

    def setup(self, problem: Problem, lattice: LatticeLike, to_goal: np.ndarray) -> ColonySetup:
        """The variant's heuristic, deposit and clocks on ``lattice``; ``to_goal`` is the
        lattice distance field to the goal (:meth:`~uavplan.world.core.Problem.goal_distance`)."""
        raise NotImplementedError

    def _distance_to_goal(self, lattice: LatticeLike, to_goal: np.ndarray) -> np.ndarray:
        """‖j − D‖, or with ``heuristic: geodesic`` the lattice distance to D (unreachable
        nodes far away)."""
        if self.params.heuristic == "geodesic":
            return np.where(np.isfinite(to_goal), to_goal, 1e6)
        return np.linalg.norm(lattice.positions - lattice.goal, axis=1)

    def _solve(self, problem: Problem, *, seed: int | None, stop: TerminationClock,
               callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Run the colony on ``problem``; see :class:`ACOParams` for the parameters.

        ``warm_start``, the ``warm_state`` of an earlier colony Result (say, the plan before a
        replan), seeds the pheromone from its final pheromone, carried node by nearest node
        and direction by nearest world heading onto this run's lattice
        (:func:`transfer_pheromone`).
        """
        if warm_start is not None and not isinstance(warm_start, PheromoneMap):
            raise ParameterError(f"planner {self.name}", "warm_start", "must be a colony "
                                 "planner's warm_state", warm_start)
        started = time.perf_counter()
        p = self.params
        frame = lattice_frame(p.frame, self.default_frame)
        lattice = problem.lattice(frame)
        refused = endpoint_result(self.name, problem, seed, p, lattice)
        if refused is not None:
            return refused
        to_goal = problem.goal_distance(frame)
        if not np.isfinite(to_goal[lattice.start_node]):
            return finish(self.name, problem, seed, p, None, Status.UNREACHABLE,
                          "no sequence of free grid moves joins the start to the goal")
        with numba_threads(p.threads):
            return self._search(problem, self.setup(problem, lattice, to_goal), seed, stop,
                                callback, started, warm_start)

    def _chunks(self, done: int, budget: int, seconds_per_iteration: float,
                callback: Callback | None) -> int:
        """How many iterations the next kernel call runs: about 50 ms of work, ending at the
        next snapshot, one at a time while a callback wants every iteration."""
        if callback is not None or seconds_per_iteration <= 0:
            return 1
        count = max(1, min(budget - done, int(0.05 / seconds_per_iteration)))
        upcoming = [s for s in self.params.snapshots if s > done]
        every = self.params.local_search
        if every:
            upcoming.append(every * (done // every + 1))
        return min(count, min(upcoming) - done) if upcoming else count

    def _search(self, problem: Problem, setup: ColonySetup, seed: int | None,
                stop: TerminationClock, callback: Callback | None, started: float,
                warm_start: PheromoneMap | None) -> Result:
        """Run the iterations until ``stop`` (the plan began at ``started``) and build the
        Result."""
        p = self.params
        lattice = setup.lattice
        budget = stop.budget(p.iterations)
        spec = _walk_spec(setup, problem, p, stop.stagnation(p.stagnation))
        corridor_states = _corridor_states(_check_ant_memory(self.name, p, spec,
                                                             lattice.node_bytes))
        state = new_colony_state(spec, p.ants, p.tau0, seed)
        if warm_start is not None:
            state.tau[:] = transfer_pheromone(warm_start, lattice, p.tau0)
        history = np.full((budget, len(HISTORY_FIELDS)), np.nan)
        snapshots: dict[int, list[list[float]]] = {}
        local = (LocalSearch.for_run(problem, setup, spec, corridor_states, p.corridor)
                 if p.local_search else None)
        done = 0
        search_started = time.perf_counter()
        search_cpu = time.process_time()
        per_iteration = 0.0
        try:
            while not stop.reason:
                count = self._chunks(done, budget, per_iteration, callback)
                tick = time.perf_counter()
                ran = run_iterations(spec, state, count, history[done:done + count],
                                     setup.corners)
                per_iteration = (time.perf_counter() - tick) / ran
                done += ran
                if (local is not None and done % p.local_search == 0
                        and not stop.out_of_time() and local.improve(spec, state, stop,
                                                              setup.corners)):
                    history[done - 1, :2] = state.best[BEST_COST], state.best[BEST_LENGTH]
                stagnant = spec.stagnation > 0 and state.counters[1] >= spec.stagnation
                best = self._best_nodes(state)
                if done in p.snapshots and best is not None:
                    snapshots[done] = lattice.node_path_to_waypoints(best).tolist()
                if callback is not None:
                    row = history[done - 1]
                    callback(IterationInfo(done, budget, float(row[0]), float(row[1]),
                                           float(row[3])))
                stop.update(done, budget)
                if stagnant:
                    stop.stagnated()
        except KeyboardInterrupt:
            stop.cancelled()
        search_s = time.perf_counter() - search_started
        search_cpu = time.process_time() - search_cpu
        best = self._best_nodes(state)
        path = (None if best is None
                else lattice_path(lattice, best, problem.scenario, setup.step_dt))
        polished: dict[str, object] = {} if local is None else local.stats()
        if (_ends_with_a_corridor_search(p, problem) and path is not None
                and not stop.cut_short):
            expand = (partial(_space_time, problem, setup, spec, corridor_states)
                      if local is None else lambda: local.full)
            path, corridor = _polished(problem, expand, best, path, p.corridor, stop)
            polished.update(corridor)
        if polished:
            polished["corridor_max_states"] = corridor_states
        status, message = stop_outcome(stop, path is not None,
                                       f"no ant reached the goal in {done} iterations")
        if status is Status.CANCELLED:
            message += f" after {done} iterations"
        stats = RunStats(plan_time_s=time.perf_counter() - started, setup_time_s=search_started
                         - started, search_time_s=search_s,
                         termination=stop.reason, iterations=done, frame=lattice.frame,
                         lattice=lattice.shape, spacing=lattice.spacing,
                         extras={"ants": p.ants, "ant_steps": int(state.counters[0]),
                                 "search_cpu_s": search_cpu, "max_steps": spec.max_steps,
                                 "warm_start": warm_start is not None, **polished})
        return finish(self.name, problem, seed, p, path, status, message,
                      history=_history_lists(history[:done]), snapshots=snapshots, stats=stats,
                      warm_state=PheromoneMap(lattice.positions, _orientation(lattice),
                                                lattice.move_table, state.tau.copy()))

    @staticmethod
    def _best_nodes(state: ColonyState) -> np.ndarray | None:
        count = int(state.best[BEST_NODES])
        return state.best_nodes[:count].copy() if count else None


def _space_time(problem: Problem, setup: ColonySetup, spec: WalkSpec, max_states: int
                ) -> SpaceTimeProblem | Result:
    """``optimal``'s time-expanded problem on the colony's lattice, within its moves
    (``spec.max_steps``) and storing at most ``max_states`` states, with the objective's move
    extras and corner table and the threat index (of the same moves over the same horizon)
    the colony already holds (or the Result that says why there is none)."""
    extras = setup.extras if setup.extras.present else None  # else the search's own
    index = ThreatIndex(spec.node_bucket, spec.index_offsets, spec.index_ids, spec.index_knots,
                        spec.buckets, spec.slice_t0, spec.slice_dt, spec.slices,
                        spec.threat_speed, spec.move_time, spec.move_travel)
    return Optimal(frame=setup.lattice.frame, max_steps=spec.max_steps,
                   max_states=max_states).space_time_problem(problem, extras=extras,
                                                             corners=setup.corner_table,
                                                             threat_index=index)


@dataclass
class LocalSearch:
    """The colony's local search during a run (``local_search``; Dorigo and Stützle's ACO with
    local search, MMAS-LS): the iteration's best ant re-optimised by the exact space-time search
    in the corridor of ``radius`` lattice steps around its path, on the colony's lattice and
    within its moves (``full``, with waits left out: the colony's paths have none), offered as
    the best-so-far (:func:`~uavplan.planners.colony.kernels.offer_best`), which the elitist
    deposit then reinforces. Deterministic: it runs at fixed iterations on the path the seed
    chose. Its stats: searches run, searches that gave a new best-so-far, seconds."""

    problem: Problem
    full: SpaceTimeProblem | Result
    radius: int
    runs: int = 0
    improved: int = 0
    seconds: float = 0.0

    @classmethod
    def for_run(cls, problem: Problem, setup: ColonySetup, spec: WalkSpec, max_states: int,
                radius: int) -> LocalSearch:
        """The local search of a colony run on ``setup``'s lattice within ``spec``'s moves
        and ``max_states`` stored states, ``full`` its space-time problem (the end-of-run
        corridor's too)."""
        return cls(problem, _space_time(problem, setup, spec, max_states), radius)

    @cached_property
    def flying(self) -> SpaceTimeProblem | None:
        """``full`` without waits, which the corridors search (None when there is no
        space-time problem)."""
        if not isinstance(self.full, SpaceTimeProblem):
            return None
        return replace(self.full, spec=self.full.spec._replace(wait_dt=0.0))

    def improve(self, spec: WalkSpec, state: ColonyState, stop: TerminationClock,
                corners: CornerWalk | None) -> bool:
        """Search the corridor of the last iteration's best ant; True if it gave a new
        best-so-far (scored with ``corners``, as the ants are)."""
        tick = time.perf_counter()
        ant = iteration_best(spec, state)
        better = False
        if ant >= 0 and self.flying is not None:
            found = corridor_optimum(self.problem, self.flying,
                                     state.paths[ant, :state.lengths[ant]], self.radius, stop)
            if found is not None:
                nodes = found[0]
                better = offer_best(spec, state, nodes,
                                    self.flying.lattice.move_directions(nodes), corners)
        self.runs += 1
        self.improved += better
        self.seconds += time.perf_counter() - tick
        return better

    def stats(self) -> dict[str, object]:
        """``local_search_runs``, ``local_search_improved`` and ``local_search_s``."""
        return {"local_search_runs": self.runs, "local_search_improved": self.improved,
                "local_search_s": self.seconds}


@dataclass(frozen=True)
class PheromoneMap(WarmState):
    """A colony run's warm state: its final pheromone on its lattice (node positions, 2-D or
    3-D, the lattice's heading, its move table (dcol, drow, dlevel) and τ[node, move])."""

    positions: np.ndarray
    heading: float
    moves: np.ndarray
    tau: np.ndarray

    def moved(self, dx: float, dy: float) -> PheromoneMap:
        """This pheromone with its node positions moved by (dx, dy)."""
        positions = self.positions.copy()
        positions[:, 0] += dx
        positions[:, 1] += dy
        return replace(self, positions=positions)


def _orientation(lattice: LatticeLike) -> float:
    """World heading of the lattice's column axis (0 for the map frame)."""
    if lattice.ncols < 2:
        return 0.0
    step = lattice.xy[1] - lattice.xy[0]
    return math.atan2(step[1], step[0])


def transfer_pheromone(old: PheromoneMap, lattice: LatticeLike, tau0: float) -> np.ndarray:
    """τ for ``lattice`` from an earlier run's: each node takes the pheromone of the nearest old
    node (τ0 when none lies within one spacing), each move that of the old move with the same
    change of level whose world heading is closest."""
    if old.positions.shape[1] != lattice.positions.shape[1]:
        raise ParameterError("warm_start", "positions", "an earlier run on a lattice of "
                             "another dimension cannot seed this one")
    distance, nearest = _nearest_old_nodes(old.positions, lattice.positions, lattice.spacing)
    new_moves, old_moves = lattice.move_table, old.moves
    new_world = _orientation(lattice) + np.array([math.atan2(dr, dc) for dc, dr, _ in new_moves])
    old_world = old.heading + np.array([math.atan2(dr, dc) for dc, dr, _ in old_moves])
    gap = np.abs((new_world[:, None] - old_world[None, :] + np.pi) % (2 * np.pi) - np.pi)
    gap[new_moves[:, 2][:, None] != old_moves[:, 2][None, :]] = np.inf
    closest = np.argmax(gap <= gap.min(axis=1, keepdims=True) + ANGLE_TIE, axis=1)
    tau = old.tau[nearest][:, closest]
    tau[distance > lattice.spacing * (1 + DISTANCE_TIE)] = tau0
    return tau


def _nearest_old_nodes(old: np.ndarray, new: np.ndarray, spacing: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """For each new node, the distance to the nearest old node and its index; nodes within
    ``DISTANCE_TIE`` · spacing of the nearest count as equally near and the lowest index wins,
    so that no choice hangs on the last bits of a distance (docs/model.md, "Same answer on
    every machine")."""
    from scipy.spatial import cKDTree

    k = min(2, len(old))
    distance, nearest = cKDTree(old).query(new, k=k)
    if k == 1:
        return distance, nearest
    tie = distance[:, 1] <= distance[:, 0] + DISTANCE_TIE * spacing
    return distance[:, 0], np.where(tie, nearest.min(axis=1), nearest[:, 0])


def _history_lists(history: np.ndarray) -> dict[str, list[float | None]]:
    """History columns as JSON-ready lists (None where no ant has succeeded yet)."""
    return {name: [float(v) if np.isfinite(v) else None for v in history[:, i]]
            for i, name in enumerate(HISTORY_FIELDS)}


def _ends_with_a_corridor_search(params: ACOParams, problem: Problem) -> bool:
    """Whether a run ends with :func:`_polished`: with a corridor, or for a UAV that can hover
    (its route re-timed on its own nodes)."""
    return params.corridor > 0 or problem.scenario.uav.can_hover


def _polished(problem: Problem, expand: Callable[[], SpaceTimeProblem | Result],
              nodes: np.ndarray, path: Path, radius: int, stop: TerminationClock
              ) -> tuple[Path, dict[str, object]]:
    """The colony's best ``path`` (through ``nodes``) after a descent by corridors: the exact
    search in the corridor of ``radius`` steps around the current path, on the colony's lattice
    and within its ``max_steps`` moves (the problem ``expand`` builds, waits included for a UAV
    that can hover; :func:`~uavplan.planners.exact.search.corridor_optimum`), replaces it while
    the evaluator scores its path lower, at most :data:`MAX_CORRIDOR_ROUNDS` times and until
    ``stop`` (none when ``expand`` gives the Result that says there is no such problem);
    Ctrl-C, while it builds or searches, keeps the path reached so far and marks the run
    cancelled. Deterministic: the colony's seed has chosen the first corridor. Its stats: the
    rounds that improved the path and the seconds."""
    started = time.perf_counter()
    current = evaluate(problem, path.waypoints, path.times)
    improved = 0
    try:
        expanded = expand()
        while (isinstance(expanded, SpaceTimeProblem) and improved < MAX_CORRIDOR_ROUNDS
               and not stop.out_of_time()):
            found = corridor_optimum(problem, expanded, nodes, radius, stop)
            if found is None:
                break
            metrics = evaluate(problem, found[1].waypoints, found[1].times)
            if not (metrics.feasible and (not current.feasible
                                          or metrics.total_cost < current.total_cost)):
                break
            (nodes, path), current, improved = found, metrics, improved + 1
    except KeyboardInterrupt:
        stop.cancelled()
    return path, {"corridor_rounds": improved, "corridor_s": time.perf_counter() - started}
