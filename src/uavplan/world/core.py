"""The static world a scenario describes, and the problem one plan solves in it.

A :class:`World` is built once from a :class:`~uavplan.model.scenario.Scenario`: its mobile
threats as a :class:`~uavplan.world.threats.ThreatTable`, its static obstacles (the plane's
:class:`~uavplan.world.validity.obstacles.StaticObstacles`) and, in 3-D, its static volumes
(:class:`~uavplan.world.validity.volumes.StaticVolumes`); whichever decides what is free is
its ``validity`` (:func:`~uavplan.world.validity.static_validity`). It is the one place that
says whether a point or a timed move is free (OMPL's SpaceInformation: the
StateValidityChecker and MotionValidator), so the evaluator and every planner ask the same
questions of the same tables.

A :class:`Query` is what changes from plan to plan — start, goal and the time the UAV is at
the start — and a :class:`Problem` is a world with a query (OMPL's ProblemDefinition): the
planning lattice of each frame with its goal distance field, built on first use and kept for
that query. Replanning asks the same world a new query (:meth:`World.problem`), and a new
belief about the mobile threats shares the static tables (:meth:`World.with_threats`), so
nothing static is built twice.

Planning and scoring happen relative to the map (:attr:`World.local`: the same world with the
map's lower-left corner at (0, 0)), so a map far from the origin is planned exactly as the same
map near it: every decision is taken on the same numbers, and only the path handed back in map
coordinates carries their rounding.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from uavplan.model.objective import LinearForm, ObjectiveTerm
from uavplan.model.scenario import MobileThreat, Scenario, checked_query
from uavplan.world.geometry import in_space
from uavplan.world.lattice import (
    LatticeLike,
    build_lattice,
    goal_distance_field,
    lattice_step_times,
)
from uavplan.world.lattice.grid import Frame, connect_node, memory_budget
from uavplan.world.threats import P_CORE, ThreatTable, mobile_clearance
from uavplan.world.validity import StaticObstacles, StaticValidity, static_validity
from uavplan.world.validity.obstacles import MAP_TOLERANCE

__all__ = ["EndpointProblem", "Problem", "Query", "World"]

#: Why planning cannot start: the status (``invalid_start`` or ``invalid_goal``) and why.
EndpointProblem = tuple[Literal["invalid_start", "invalid_goal"], str]


@dataclass(frozen=True)
class Query:
    """What one plan is asked: from ``start`` to ``goal``, leaving at ``start_time`` (the
    points have the scenario's dimension)."""

    start: tuple[float, ...]
    goal: tuple[float, ...]
    start_time: float = 0.0

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Query:
        """The query a scenario file states."""
        return cls(tuple(scenario.start), tuple(scenario.goal), scenario.start_time)


#: How many queries' lattices and goal distances a world keeps (:meth:`World.query_tables`).
KEPT_QUERIES = 8
#: The share of :func:`~uavplan.world.lattice.grid.memory_budget` the kept queries' tables
#: may hold together (:attr:`_QueryTables.held_bytes`); the newest is always kept.
KEPT_SHARE = 0.25
#: Guards every world's kept queries (derived worlds share them): threads that plan on one
#: world with their own queries look them up, add and evict them one at a time, while the
#: lattices themselves are built outside it.
_QUERIES_LOCK = threading.Lock()


@dataclass
class _QueryTables:
    """One query's lattice and, computed on first use, its goal distances; ``owned``: the
    bytes of the lattice's arrays that are its own (0 for a map-frame query, which shares the
    world's map lattice)."""

    lattice: LatticeLike
    owned: int
    _distance: np.ndarray | None = None

    @property
    def held_bytes(self) -> int:
        """What keeping this query holds: its own arrays and its goal distances (a float64 a
        node, counted before they are computed)."""
        return self.owned + 8 * self.lattice.size

    @property
    def goal_distance(self) -> np.ndarray:
        """The lattice distance from every node to the goal node (inf where unreachable)."""
        if self._distance is None:
            self._distance = goal_distance_field(self.lattice)
            self._distance.setflags(write=False)
        return self._distance


@dataclass(frozen=True, eq=False)
class World:
    """A scenario's static tables: threat table, obstacles, and what decides what is free
    (``validity``: the obstacles in 2-D, the static volumes in 3-D).

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> world = World.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    >>> problem = world.problem()
    >>> problem.lattice("map") is problem.lattice("map"), world.threats.count
    (True, 2)

    In 3-D, ``obstacles`` still reads every static threat as an infinite column (the 2-D
    picture: what plots and the colony's static repulsion of the columns use); what is free is
    decided by ``validity``, the volumes.
    """

    scenario: Scenario
    threats: ThreatTable
    obstacles: StaticObstacles
    validity: StaticValidity
    _local: World | None = field(default=None, init=False, repr=False)
    _of_radius: dict[float, World] = field(default_factory=dict, init=False, repr=False)
    _map_lattice: dict[str, LatticeLike] = field(default_factory=dict, init=False, repr=False)
    _queries: OrderedDict[tuple[object, ...], _QueryTables] = field(
        default_factory=OrderedDict, init=False, repr=False)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> World:
        """Build the threat table and the static obstacles of ``scenario`` (once), and in
        3-D its static volumes."""
        obstacles = StaticObstacles.from_scenario(scenario)
        return cls(scenario, ThreatTable.from_scenario(scenario), obstacles,
                   static_validity(scenario, obstacles))

    def with_threats(self, threats: Sequence[MobileThreat]) -> World:
        """This world with another belief about its mobile threats, sharing every static
        table (the closed loop's replans)."""
        dx, dy = self.origin
        return self._with_scenario(
            self.scenario.model_copy(update={"mobile_threats": tuple(threats)}),
            lambda local: local.with_threats([threat.moved(-dx, -dy) for threat in threats]))

    def vehicle_problem(self, index: int, others: Sequence[MobileThreat] = (),
                        query: Query | None = None) -> Problem:
        """Fleet vehicle ``index``'s problem (:meth:`Scenario.vehicle
        <uavplan.model.scenario.Scenario.vehicle>`) among the scenario's mobile threats and
        ``others`` (the vehicles planned before it), sharing the static tables with every
        vehicle of the same radius, which inflates them; ``query`` (default: the vehicle's
        own start, goal and start time) is a replan's."""
        world = self._vehicle_world(index, tuple(others))
        return world.problem(query or Query.from_scenario(world.scenario))

    def _vehicle_world(self, index: int, others: tuple[MobileThreat, ...]) -> World:
        vehicle = self.scenario.vehicle(index)
        dx, dy = self.origin
        return self._of_vehicle_radius(vehicle.uav.radius)._with_scenario(
            vehicle.model_copy(update={"mobile_threats": (*vehicle.mobile_threats, *others)}),
            lambda local: local._vehicle_world(index, tuple(t.moved(-dx, -dy) for t in others)))

    def _of_vehicle_radius(self, radius: float) -> World:
        """This world, or the one of the same scenario for a UAV of ``radius`` (built once)."""
        if radius == self.scenario.uav.radius:
            return self
        if radius not in self._of_radius:
            uav = self.scenario.uav.model_copy(update={"radius": radius})
            self._of_radius[radius] = World.from_scenario(
                self.scenario.model_copy(update={"uav": uav}))
        return self._of_radius[radius]

    def with_paper_cost(self, form: LinearForm, edge_terms: tuple[ObjectiveTerm, ...] = ()
                        ) -> World:
        """This world with its scenario's cost stated as the paper's (eq. 8) weighted by
        ``form``, plus ``edge_terms`` (:meth:`Scenario.with_paper_cost
        <uavplan.model.scenario.Scenario.with_paper_cost>`), sharing every static table."""
        return self._with_scenario(self.scenario.with_paper_cost(form, edge_terms),
                                   lambda local: local.with_paper_cost(form, edge_terms))

    def _with_scenario(self, scenario: Scenario, local: Callable[[World], World]) -> World:
        """A world of ``scenario`` (this one with other mobile threats or costs) with a new
        threat table and this world's static tables, those of its vehicles' radii and its
        map-frame lattice included (they depend on the map alone); its :attr:`local` is
        ``local`` applied to this world's, when that is another world."""
        world = World(scenario, ThreatTable.from_scenario(scenario), self.obstacles,
                      self.validity)
        object.__setattr__(world, "_of_radius", self._of_radius)
        object.__setattr__(world, "_map_lattice", self._map_lattice)
        object.__setattr__(world, "_queries", self._queries)
        if self.local is not self:
            object.__setattr__(world, "_local", local(self.local))
        return world

    @property
    def origin(self) -> tuple[float, float]:
        """The map point that is (0, 0) in :attr:`local`: the map's lower-left corner, or
        (0, 0) itself on an occupancy grid, whose cells are anchored there."""
        if self.scenario.occupancy is not None:
            return (0.0, 0.0)
        bounds = self.scenario.bounds
        return (bounds.xmin, bounds.ymin)

    @property
    def local(self) -> World:
        """This world with :attr:`origin` moved to (0, 0), built on first use and kept (the
        world itself when the origin is (0, 0)): what planners plan in and the evaluator
        scores in, so that a translated map gives the same decisions."""
        if self.origin == (0.0, 0.0):
            return self
        if self._local is None:
            dx, dy = self.origin
            object.__setattr__(self, "_local", World.from_scenario(self.scenario.moved(-dx, -dy)))
        assert self._local is not None
        return self._local

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """Map points (rows of x, y[, z]) in :attr:`local`'s coordinates."""
        return _moved_points(points, self.origin, -1.0)

    def to_map(self, points: np.ndarray) -> np.ndarray:
        """Points of :attr:`local` (rows of x, y[, z]) in map coordinates."""
        return _moved_points(points, self.origin, 1.0)

    def query_tables(self, scenario: Scenario, frame: Frame) -> _QueryTables:
        """The lattice and goal distances of ``scenario``'s start and goal on ``frame``
        (this world's scenario, a query of it or one of its fleet's vehicles): they depend
        on the static world and the endpoints alone, so the worlds derived from this one
        (other mobile threats or costs, a fleet's vehicles around others or around a search's
        constraints) share them. The last :data:`KEPT_QUERIES` are kept, fewer when they
        would together hold more than :data:`KEPT_SHARE` of the memory budget (a closed loop
        on a large 3-D map replans on a new aligned lattice each time)."""
        key = (frame, tuple(scenario.start), tuple(scenario.goal))
        with _QUERIES_LOCK:
            tables = self._queries.get(key)
            if tables is not None:
                self._queries.move_to_end(key)
                return tables
        if frame == "map":
            tables = _QueryTables(self.map_lattice(scenario), 0)
        else:
            lattice = build_lattice(scenario, frame, self.validity)
            tables = _QueryTables(lattice, sum(
                a.nbytes for a in vars(lattice).values() if isinstance(a, np.ndarray)))
        room = KEPT_SHARE * memory_budget()
        with _QUERIES_LOCK:
            tables = self._queries.setdefault(key, tables)
            self._queries.move_to_end(key)
            while len(self._queries) > 1 and (len(self._queries) > KEPT_QUERIES or sum(
                    t.held_bytes for t in self._queries.values()) > room):
                self._queries.popitem(last=False)
        return tables

    def map_lattice(self, scenario: Scenario) -> LatticeLike:
        """The map-frame lattice with ``scenario``'s start and goal (this world's scenario or
        a query of it): its nodes and moves depend on the map alone, so they are built once
        per world and each query only joins its own S and D to them, as the build does
        (:func:`~uavplan.world.lattice.grid.connect_node`)."""
        base = self._map_lattice.get("map")
        if base is None:
            base = self._map_lattice["map"] = build_lattice(scenario, "map", self.validity)
            return base
        start = np.asarray(scenario.start, dtype=float)
        goal = np.asarray(scenario.goal, dtype=float)
        if np.array_equal(start, base.start) and np.array_equal(goal, base.goal):
            return base
        ends = [connect_node(point, base.positions, base.free, self.validity,
                             base.connect_candidates, arriving=arriving)
                for point, arriving in ((start, False), (goal, True))]
        return replace(base, start=start, goal=goal, start_node=ends[0], goal_node=ends[1])

    def problem(self, query: Query | None = None) -> Problem:
        """The problem of flying ``query`` (default: the scenario's own) in this world."""
        return Problem(self, query or Query.from_scenario(self.scenario))

    def frame(self, frame: Frame | None = None) -> Frame:
        """The lattice frame a request for ``frame`` gets: the scenario's grid.frame when
        None, and always ``map`` on an occupancy grid (docs/model.md §3)."""
        if self.scenario.occupancy is not None:
            return "map"
        return frame or self.scenario.grid.frame

    def step_times(self, lattice: LatticeLike) -> np.ndarray:
        """Duration of each move of ``lattice`` under the time model (docs/model.md §4)."""
        return lattice_step_times(lattice, self.scenario)

    @property
    def cores_block(self) -> bool:
        """True when some mobile core (plus uav.radius) has room to be entered."""
        return self.threats.count > 0 and bool(
            ((self.threats.params[:, P_CORE] + self.scenario.uav.radius) > 0).any())

    def static_clearance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per segment of the polyline ``points``: the clearance to the static threats and
        the no-fly polygons (negative: entering one), and whether it comes within uav.radius
        of a blocked cell."""
        return self.validity.segment_clearance(points[:-1], points[1:])

    def vertical_problems(self, points: np.ndarray) -> list[str | None]:
        """Per segment of the polyline: why it leaves the altitude band, comes too near the
        ground or climbs or descends too steeply (the first of these), or None; all None in
        2-D."""
        return self.validity.vertical_violations(points[:-1], points[1:])

    def mobile_clearance(self, points: np.ndarray, times: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """Per segment of the timed polyline: the least distance to a mobile core less
        core_radius and uav.radius (negative: entering it), and the first threat entered
        (else the nearest; −1 without threats)."""
        return mobile_clearance(in_space(points), times, self.scenario.uav.radius,
                                *self.threats.arrays())

    def outside_map(self, points: np.ndarray) -> np.ndarray:
        """True for each point outside the map by more than :data:`MAP_TOLERANCE`."""
        return ~self.obstacles.points_in_map(points, MAP_TOLERANCE)

    def motion_free(self, points: np.ndarray, times: np.ndarray) -> np.ndarray:
        """True for each timed segment of the polyline that stays in the map and clear of
        every static obstacle and every mobile core: the evaluator's feasibility per segment
        (apart from beginning at S and ending at D)."""
        points = np.asarray(points, dtype=float)
        mobile_gap, _ = self.mobile_clearance(points, np.asarray(times, dtype=float))
        return self.moves_free(points[:-1], points[1:]) & (mobile_gap >= 0)

    def moves_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """True for each straight move a_i → b_i that stays in the map, clear of every static
        obstacle and blocked cell, and in the altitude band, ground clearance and climb
        limits: the evaluator's static feasibility, move by move."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        static_gap, blocked = self.validity.segment_clearance(a, b)
        vertical = np.array([p is None for p in self.validity.vertical_violations(a, b)],
                            dtype=bool)
        return (~self.outside_map(a) & ~self.outside_map(b) & (static_gap >= 0) & ~blocked
                & vertical)


def _moved_points(points: np.ndarray, origin: tuple[float, float], sign: float) -> np.ndarray:
    """A copy of ``points`` moved by ``sign`` times ``origin`` horizontally."""
    out = np.array(points, dtype=float)
    if origin != (0.0, 0.0):
        out[..., 0] += sign * origin[0]
        out[..., 1] += sign * origin[1]
    return out


@dataclass(frozen=True, eq=False)
class Problem:
    """A :class:`World` with a :class:`Query`: what a planner solves and the evaluator
    scores. ``scenario`` is the world's scenario with the query's start, goal and start time.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    >>> later = problem.world.problem(Query((4.0, 4.0), problem.query.goal, 2.0))
    >>> later.world is problem.world, later.scenario.start, later.scenario.start_time
    (True, (4.0, 4.0), 2.0)
    """

    world: World
    query: Query
    _lattices: dict[str, LatticeLike] = field(default_factory=dict, repr=False)
    _distances: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    _local: Problem | None = field(default=None, init=False, repr=False)
    scenario: Scenario = field(init=False, repr=False)

    def __post_init__(self) -> None:
        own = self.world.scenario
        if Query.from_scenario(own) == self.query:
            object.__setattr__(self, "scenario", own)
            return
        query = Query(*checked_query(own, self.query.start, self.query.goal,
                                     self.query.start_time))
        object.__setattr__(self, "query", query)
        object.__setattr__(self, "scenario", own.model_copy(update={
            "start": query.start, "goal": query.goal, "start_time": query.start_time}))

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Problem:
        """The scenario's world, built once, with the scenario's own query."""
        return World.from_scenario(scenario).problem()

    def with_paper_cost(self, form: LinearForm, edge_terms: tuple[ObjectiveTerm, ...] = ()
                        ) -> Problem:
        """This problem with its cost stated as the paper's weighted by ``form``, plus
        ``edge_terms`` (:meth:`World.with_paper_cost`), sharing its lattices and distance
        fields, which do not depend on the cost."""
        return Problem(self.world.with_paper_cost(form, edge_terms), self.query,
                       self._lattices, self._distances)

    @property
    def local(self) -> Problem:
        """This problem in :attr:`World.local` (itself when the world's origin is (0, 0)),
        built on first use and kept with its lattices: what a planner solves."""
        if self.world.local is self.world:
            return self
        if self._local is None:
            start, goal = self.world.to_local(np.array([self.query.start, self.query.goal]))
            query = Query(tuple(map(float, start)), tuple(map(float, goal)),
                          self.query.start_time)
            object.__setattr__(self, "_local", self.world.local.problem(query))
        assert self._local is not None
        return self._local

    def path_to_map(self, waypoints: np.ndarray) -> np.ndarray:
        """Waypoints of a path in :attr:`local` in map coordinates, every point that is the
        local start (goal) made the start (goal) itself: moving it back rounds, far from the
        origin by more than the evaluator's 1e-6 m, and a wait at the start (a repeated first
        point) must stay a wait, of length exactly 0."""
        out = self.world.to_map(waypoints)
        local = self.local.query
        points = np.asarray(waypoints, dtype=float)
        for point, exact in ((local.start, self.query.start), (local.goal, self.query.goal)):
            if points.ndim == 2 and points.shape[1] == len(point):
                out[np.all(points == np.asarray(point), axis=1)] = exact
        return out

    @property
    def threats(self) -> ThreatTable:
        """The world's mobile threats."""
        return self.world.threats

    @property
    def obstacles(self) -> StaticObstacles:
        """The world's static obstacles in plan (2-D picture)."""
        return self.world.obstacles

    @property
    def validity(self) -> StaticValidity:
        """What decides whether a point or move is free (:attr:`World.validity`)."""
        return self.world.validity

    def frame(self, frame: Frame | None = None) -> Frame:
        """The frame a request for ``frame`` gets (:meth:`World.frame`)."""
        return self.world.frame(frame)

    def lattice(self, frame: Frame | None = None) -> LatticeLike:
        """The lattice on ``frame`` (see :meth:`frame`) for this query, built on first use and
        kept: the stacked 3-D lattice of a scenario with an altitude block."""
        key = self.frame(frame)
        if key not in self._lattices:
            self._lattices[key] = self.world.query_tables(self.scenario, key).lattice
        return self._lattices[key]

    def goal_distance(self, frame: Frame | None = None) -> np.ndarray:
        """The lattice distance from every node of :meth:`lattice` to the goal node (inf
        where unreachable), computed on first use and kept."""
        key = self.frame(frame)
        if key not in self._distances:
            self._distances[key] = self.world.query_tables(self.scenario, key).goal_distance
        return self._distances[key]

    def step_times(self, lattice: LatticeLike) -> np.ndarray:
        """Duration of each move of ``lattice`` under the time model (docs/model.md §4)."""
        return self.world.step_times(lattice)

    @property
    def cores_block(self) -> bool:
        """True when some mobile core (plus uav.radius) has room to be entered."""
        return self.world.cores_block

    def endpoint_problem(self, lattice: LatticeLike | None = None) -> EndpointProblem | None:
        """Why planning cannot start, or None: S or D not free — on ``lattice`` when given
        (inside a static obstacle, or with no free connector to it), else as points — or S
        inside a mobile core (plus uav.radius) at the start time."""
        if lattice is not None:
            start_free, goal_free = lattice.start_node >= 0, lattice.goal_node >= 0
            where = "a static threat, a blocked cell, or with no free connector to the grid"
        else:
            endpoints = np.array([self.query.start, self.query.goal], dtype=float)
            start_free, goal_free = self.validity.points_free(endpoints)
            where = self.validity.not_free_where
        if not start_free:
            return "invalid_start", f"the start is not free (inside {where})"
        if not goal_free:
            return "invalid_goal", f"the goal is not free (inside {where})"
        return self._start_in_core()

    def _start_in_core(self) -> EndpointProblem | None:
        """``invalid_start`` when S lies inside a mobile core (plus uav.radius) at the start
        time (3-D distance to a threat with a height), else None."""
        threats = self.world.threats
        if not threats.count:
            return None
        limits = threats.params[:, P_CORE] + self.scenario.uav.radius
        offsets = threats.offsets_from(self.query.start_time, self.query.start)
        distance = np.linalg.norm(offsets, axis=1)
        present = threats.active_at(self.query.start_time)
        inside = np.flatnonzero(present & (limits > 0) & (distance <= limits))
        if not len(inside):
            return None
        return "invalid_start", (f"the start is inside the core of mobile threat {inside[0]} "
                                 f"at t={self.query.start_time:g}")

    def static_clearance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`World.static_clearance`."""
        return self.world.static_clearance(points)

    def vertical_problems(self, points: np.ndarray) -> list[str | None]:
        """:meth:`World.vertical_problems`."""
        return self.world.vertical_problems(points)

    def mobile_clearance(self, points: np.ndarray, times: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`World.mobile_clearance`."""
        return self.world.mobile_clearance(points, times)

    def outside_map(self, points: np.ndarray) -> np.ndarray:
        """:meth:`World.outside_map`."""
        return self.world.outside_map(points)

    def moves_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """:meth:`World.moves_free`."""
        return self.world.moves_free(a, b)

    def motion_free(self, points: np.ndarray, times: np.ndarray) -> np.ndarray:
        """:meth:`World.motion_free`."""
        return self.world.motion_free(points, times)
