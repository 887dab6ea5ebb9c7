"""The problem instance every planner, the evaluator, smoothing and the closed loop share.

A :class:`World` is built once from a :class:`~uavplan.model.scenario.Scenario`: its mobile threats
as a :class:`~uavplan.world.threats.ThreatTable`, its static obstacles as
:class:`~uavplan.world.validity.obstacles.StaticObstacles`, and, on demand and kept, the planning
lattice of
each frame with its goal distance field. It is also the one place that says whether a timed
move is free (OMPL's StateValidityChecker and MotionValidator): the evaluator scores paths
with these answers, and planners ask the same questions, so a scenario's threats, obstacles
(an occupancy grid is read once) and lattices are built once per plan, not once per question.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from uavplan.model.scenario import Scenario
from uavplan.world.lattice.grid import (
    Frame,
    Lattice,
    build_lattice,
    goal_distance_field,
    lattice_step_times,
)
from uavplan.world.lattice.lattice3d import Lattice3D, build_lattice3d
from uavplan.world.threats import P_CORE, ThreatTable, mobile_clearance
from uavplan.world.validity.obstacles import StaticObstacles
from uavplan.world.validity.volumes import StaticVolumes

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

    In 3-D, ``obstacles`` still reads every static threat as an infinite column (the 2-D
    picture: what plots and the colony's static repulsion of the columns use); what is free is
    decided by ``volumes``.
    """

    scenario: Scenario
    threats: ThreatTable
    obstacles: StaticObstacles
    volumes: StaticVolumes | None = None
    _lattices: dict[str, Lattice | Lattice3D] = field(default_factory=dict, repr=False)
    _distances: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> World:
        """Build the threat table and the static obstacles of ``scenario`` (once): in 3-D
        also its static volumes (:class:`~uavplan.world.validity.volumes.StaticVolumes`), which
        then decide
        what is free."""
        volumes = StaticVolumes.from_scenario(scenario) if scenario.is_3d else None
        return cls(scenario, ThreatTable.from_scenario(scenario),
                   StaticObstacles.from_scenario(scenario), volumes)

    def frame(self, frame: Frame | None = None) -> Frame:
        """The lattice frame a request for ``frame`` gets: the scenario's grid.frame when
        None, and always ``map`` on an occupancy grid (MODEL.md §3)."""
        if self.scenario.occupancy is not None:
            return "map"
        return frame or self.scenario.grid.frame

    def lattice(self, frame: Frame | None = None) -> Lattice | Lattice3D:
        """The lattice on ``frame`` (see :meth:`frame`), built on first use and kept: the
        stacked 3-D lattice of a scenario with an altitude block."""
        key = self.frame(frame)
        if key not in self._lattices:
            self._lattices[key] = (build_lattice3d(self.scenario, key) if self.scenario.is_3d
                                   else build_lattice(self.scenario, key, self.obstacles))
        return self._lattices[key]

    def goal_distance(self, frame: Frame | None = None) -> np.ndarray:
        """The lattice distance from every node of :meth:`lattice` to the goal node (inf
        where unreachable), computed on first use and kept."""
        key = self.frame(frame)
        if key not in self._distances:
            self._distances[key] = goal_distance_field(self.lattice(key))
        return self._distances[key]

    def step_times(self, lattice: Lattice | Lattice3D) -> np.ndarray:
        """Duration of each move of ``lattice`` under the time model (MODEL §4)."""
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
            start_free, goal_free = (self.obstacles.points_free(endpoints) if self.volumes is None
                                     else self.volumes.points_free(endpoints))
            where = "a static threat, a no-fly zone or a blocked cell"
            if self.volumes is not None:
                where += ", outside the altitude band or too near the ground"
        if not start_free:
            return "invalid_start", f"the start is not free (inside {where})"
        if not goal_free:
            return "invalid_goal", f"the goal is not free (inside {where})"
        return self._start_in_core()

    def _start_in_core(self) -> EndpointProblem | None:
        """``invalid_start`` when S lies inside a mobile core (plus uav.radius) at the start
        time (3-D distance to a threat with a height), else None."""
        s = self.scenario
        if not self.threats.count:
            return None
        limits = self.threats.params[:, P_CORE] + s.uav.radius
        distance = np.linalg.norm(self.threats.offsets_from(s.start_time, s.start), axis=1)
        inside = np.flatnonzero((limits > 0) & (distance <= limits))
        if not len(inside):
            return None
        return "invalid_start", (f"the start is inside the core of mobile threat {inside[0]} "
                                 f"at t={s.start_time:g}")

    def static_clearance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per segment of the polyline ``points``: the clearance to the inflated static
        circles (in 3-D the cylinders and domes) and the no-fly polygons (negative: entering
        one), and whether it comes within uav.radius of a blocked cell."""
        a, b = points[:-1], points[1:]
        if self.volumes is None:
            gap = np.minimum(self.obstacles.segment_circle_clearance(a, b),
                             self.obstacles.segment_polygon_clearance(a, b))
            return gap, self.obstacles.segments_touch_blocked(a, b)
        columns = self.volumes.columns
        gap = np.minimum(self.volumes.segment_volume_clearance(a, b)[0],
                         columns.segment_polygon_clearance(a[:, :2], b[:, :2]))
        return gap, columns.segments_touch_blocked(a[:, :2], b[:, :2])

    def vertical_problems(self, points: np.ndarray) -> list[str | None]:
        """Per segment of a 3-D polyline: why it leaves the altitude band, comes too near the
        ground or climbs or descends too steeply (the first of these), or None; all None in
        2-D."""
        if self.volumes is None:
            return [None] * (len(points) - 1)
        return self.volumes.vertical_violations(points[:-1], points[1:])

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
        vertical = np.array([p is None for p in self.vertical_problems(points)], dtype=bool)
        return (~outside[:-1] & ~outside[1:] & (static_gap >= 0) & ~blocked
                & (mobile_gap >= 0) & vertical)


def as_world(problem: Scenario | World) -> World:
    """``problem`` as a :class:`World`: itself, or built once from a scenario."""
    return problem if isinstance(problem, World) else World.from_scenario(problem)
