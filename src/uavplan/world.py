"""The problem instance every planner, the evaluator, smoothing and the closed loop share.

A :class:`World` is built once from a :class:`~uavplan.scenario.Scenario`: its mobile threats
as a :class:`~uavplan.threats.ThreatTable`, its static obstacles as
:class:`~uavplan.obstacles.StaticObstacles`, and, on demand and kept, the planning lattice of
each frame with its goal distance field. It is also the one place that says whether a timed
move is free (OMPL's StateValidityChecker and MotionValidator): the evaluator scores paths
with these answers, and planners ask the same questions, so a scenario's threats, obstacles
(an occupancy grid is read once) and lattices are built once per plan, not once per question.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from uavplan.grid import Frame, Lattice, build_lattice, goal_distance_field, lattice_step_times
from uavplan.obstacles import StaticObstacles
from uavplan.scenario import Scenario
from uavplan.threats import P_CORE, ThreatTable, mobile_clearance

__all__ = ["EndpointProblem", "World", "as_world"]

#: Why planning cannot start: the status (``invalid_start`` or ``invalid_goal``) and why.
EndpointProblem = tuple[Literal["invalid_start", "invalid_goal"], str]


@dataclass(frozen=True, eq=False)
class World:
    """A scenario with its threat table, static obstacles and (cached) lattices.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> world = World.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    >>> world.lattice("map") is world.lattice("map"), world.threats.count
    (True, 2)
    """

    scenario: Scenario
    threats: ThreatTable
    obstacles: StaticObstacles
    _lattices: dict[str, Lattice] = field(default_factory=dict, repr=False)
    _distances: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> World:
        """Build the threat table and the static obstacles of ``scenario`` (once)."""
        return cls(scenario, ThreatTable.from_scenario(scenario),
                   StaticObstacles.from_scenario(scenario))

    def frame(self, frame: Frame | None = None) -> Frame:
        """The lattice frame a request for ``frame`` gets: the scenario's grid.frame when
        None, and always ``map`` on an occupancy grid (MODEL.md §3)."""
        if self.scenario.occupancy is not None:
            return "map"
        return frame or self.scenario.grid.frame

    def lattice(self, frame: Frame | None = None) -> Lattice:
        """The lattice on ``frame`` (see :meth:`frame`), built on first use and kept."""
        key = self.frame(frame)
        if key not in self._lattices:
            self._lattices[key] = build_lattice(self.scenario, key, self.obstacles)
        return self._lattices[key]

    def goal_distance(self, frame: Frame | None = None) -> np.ndarray:
        """The lattice distance from every node of :meth:`lattice` to the goal node (inf
        where unreachable), computed on first use and kept."""
        key = self.frame(frame)
        if key not in self._distances:
            self._distances[key] = goal_distance_field(self.lattice(key))
        return self._distances[key]

    def step_times(self, lattice: Lattice) -> np.ndarray:
        """Duration of each of the 8 moves of ``lattice`` under the time model (MODEL §4)."""
        return lattice_step_times(lattice, self.scenario)

    @property
    def cores_block(self) -> bool:
        """True when some mobile core (plus uav.radius) has room to be entered."""
        return self.threats.count > 0 and bool(
            ((self.threats.params[:, P_CORE] + self.scenario.uav.radius) > 0).any())

    def endpoint_problem(self, lattice: Lattice | None = None) -> EndpointProblem | None:
        """Why planning cannot start, or None: S or D not free — on ``lattice`` when given
        (inside a static obstacle, or with no free connector to it), else as points — or S
        inside a mobile core (plus uav.radius) at the start time."""
        if lattice is not None:
            start_free, goal_free = lattice.start_node >= 0, lattice.goal_node >= 0
            where = "a static threat, a blocked cell, or with no free connector to the grid"
        else:
            endpoints = np.array([self.scenario.start, self.scenario.goal])
            start_free, goal_free = self.obstacles.points_free(endpoints)
            where = "a static threat, a no-fly zone or a blocked cell"
        if not start_free:
            return "invalid_start", f"the start is not free (inside {where})"
        if not goal_free:
            return "invalid_goal", f"the goal is not free (inside {where})"
        return self._start_in_core()

    def _start_in_core(self) -> EndpointProblem | None:
        s = self.scenario
        if not self.threats.count:
            return None
        limits = self.threats.params[:, P_CORE] + s.uav.radius
        distance = np.linalg.norm(self.threats.positions(s.start_time) - np.asarray(s.start),
                                  axis=1)
        inside = np.flatnonzero((limits > 0) & (distance <= limits))
        if not len(inside):
            return None
        return "invalid_start", (f"the start is inside the core of mobile threat {inside[0]} "
                                 f"at t={s.start_time:g}")

    def static_clearance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per segment of the polyline ``points``: the clearance to the inflated static
        circles and the no-fly polygons (negative: entering one), and whether it comes within
        uav.radius of a blocked cell."""
        a, b = points[:-1], points[1:]
        gap = np.minimum(self.obstacles.segment_circle_clearance(a, b),
                         self.obstacles.segment_polygon_clearance(a, b))
        return gap, self.obstacles.segments_touch_blocked(a, b)

    def mobile_clearance(self, points: np.ndarray, times: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """Per segment of the timed polyline: the least distance to a mobile core less
        core_radius and uav.radius (negative: entering it), and the first threat entered
        (else the nearest; −1 without threats)."""
        return mobile_clearance(points, times, self.scenario.uav.radius, *self.threats.arrays())

    def outside_map(self, points: np.ndarray) -> np.ndarray:
        """True for each point outside the map by more than the evaluator's 1e-9 m."""
        b = self.scenario.bounds
        return ((points[:, 0] < b.xmin - 1e-9) | (points[:, 0] > b.xmax + 1e-9)
                | (points[:, 1] < b.ymin - 1e-9) | (points[:, 1] > b.ymax + 1e-9))

    def motion_free(self, points: np.ndarray, times: np.ndarray) -> np.ndarray:
        """True for each timed segment of the polyline that stays in the map and clear of
        every static obstacle and every mobile core: the evaluator's feasibility per segment
        (apart from beginning at S and ending at D)."""
        points = np.asarray(points, dtype=float)
        static_gap, blocked = self.static_clearance(points)
        mobile_gap, _ = self.mobile_clearance(points, np.asarray(times, dtype=float))
        outside = self.outside_map(points)
        return (~outside[:-1] & ~outside[1:] & (static_gap >= 0) & ~blocked
                & (mobile_gap >= 0))


def as_world(problem: Scenario | World) -> World:
    """``problem`` as a :class:`World`: itself, or built once from a scenario."""
    return problem if isinstance(problem, World) else World.from_scenario(problem)
