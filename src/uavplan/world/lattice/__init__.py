"""Planning lattices (docs/model.md §3) as flat arrays for compiled kernels: the plane
(:mod:`.grid`) and the plane stacked on altitude levels (:mod:`.lattice3d`), behind one
protocol (:class:`LatticeLike`) and one builder (:func:`build_lattice`), so that planners,
the exact searches and the path readers never ask which one they hold."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from uavplan.model.scenario import Scenario
from uavplan.world.geometry import vector_length
from uavplan.world.lattice.grid import (
    Frame,
    Lattice,
    build_plane_lattice,
    goal_distance_field,
    lattice_step_times,
)
from uavplan.world.lattice.lattice3d import Lattice3D, build_lattice3d
from uavplan.world.validity import StaticObstacles, StaticValidity, StaticVolumes

__all__ = ["Lattice", "Lattice3D", "LatticeLike", "build_lattice", "connector_lengths",
           "connector_times", "goal_distance_field", "lattice_step_times", "step_limit"]


class LatticeLike(Protocol):
    """What every lattice offers: nodes ``k = (level · nrows + row) · ncols + col`` with
    their ``positions`` ((n, d), d the dimension), a ``free`` flag, a neighbour per move of
    ``move_table`` (−1 where not allowed), each move's length and rise, and S and D with the
    nodes they join (−1 when none is usable)."""

    frame: Frame
    spacing: float
    ncols: int
    nrows: int
    free: np.ndarray
    neighbors: np.ndarray
    step_length: np.ndarray
    start_node: int
    goal_node: int
    start: np.ndarray
    goal: np.ndarray

    size: int
    level_size: int
    nlevels: int
    shape: tuple[int, ...]
    vertical_spacing: float
    positions: np.ndarray
    xy: np.ndarray
    node_z: np.ndarray
    move_table: np.ndarray
    move_rise: np.ndarray
    node_bytes: int
    symmetric: bool
    connect_candidates: int

    def move_directions(self, nodes: np.ndarray) -> np.ndarray:
        """Index into the move table of each step of a node sequence (−1: not a move)."""
        ...

    def node_path_to_waypoints(self, nodes: np.ndarray) -> np.ndarray:
        """Waypoints S, node positions, D, without zero-length connectors."""
        ...


def connector_lengths(lattice: LatticeLike) -> tuple[float, float]:
    """The lengths of the start connector (S to the start node) and of the goal connector
    (the goal node to D), 0 where S or D is a node: what every path flies off the lattice."""
    return (vector_length(lattice.positions[lattice.start_node] - lattice.start),
            vector_length(lattice.goal - lattice.positions[lattice.goal_node]))


def connector_times(lattice: LatticeLike, scenario: Scenario) -> tuple[float, float]:
    """(clock at the start node, duration of the goal connector): the connectors of
    :func:`connector_lengths` flown at the UAV's speed from the scenario's start time."""
    speed = scenario.uav.speed
    start_gap, goal_gap = connector_lengths(lattice)
    return scenario.start_time + start_gap / speed, goal_gap / speed


def step_limit(lattice: LatticeLike, max_steps: int = 0) -> int:
    """``max_steps``, or when it is 0 the default 4 × (columns + rows + levels − 1) of
    ``lattice``: the colony's step limit per ant and the time searches' horizon in moves."""
    return max_steps or 4 * (lattice.ncols + lattice.nrows + lattice.nlevels - 1)


def build_lattice(scenario: Scenario, frame: Frame | None = None,
                  validity: StaticValidity | None = None) -> LatticeLike:
    """The lattice of ``scenario`` on ``frame`` (default: its grid.frame; always ``map`` on
    an occupancy grid), its nodes and moves tested against ``validity`` (default: the
    scenario's, built here): the stacked 3-D lattice when the scenario has an altitude block.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> lattice = build_lattice(load_scenario(bundled_scenario("paper-set1-mixed")))
    >>> lattice.frame, bool(lattice.free[lattice.start_node])
    ('aligned', True)
    """
    frame = "map" if scenario.occupancy is not None else frame or scenario.grid.frame
    if scenario.is_3d:
        volumes = validity if isinstance(validity, StaticVolumes) else None
        return build_lattice3d(scenario, frame, volumes or StaticVolumes.from_scenario(scenario))
    obstacles = validity if isinstance(validity, StaticObstacles) else None
    return build_plane_lattice(scenario, frame,
                               obstacles or StaticObstacles.from_scenario(scenario))

