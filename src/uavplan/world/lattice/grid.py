"""The planning lattice (docs/model.md §3) as flat arrays for compiled kernels.

Nodes are indexed ``k = row * ncols + col`` (the paper's "compress the vertical coordinate into a
one-dimensional array", Step 2). ``neighbors[k, d]`` is the node reached by move ``d`` of
:data:`OFFSETS` from node ``k``, or −1 when that move is not allowed.
"""

from __future__ import annotations

import functools
import math
import os
import resource
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from uavplan.model.scenario import Scenario, ScenarioError
from uavplan.world.geometry import (
    AlignedFrame,
    nearest_first,
    squared_distances,
    vector_length,
)
from uavplan.world.validity import StaticValidity
from uavplan.world.validity.obstacles import StaticObstacles

__all__ = [
    "CONNECTOR_MIN",
    "GRID_MARGIN",
    "NODE_BYTES",
    "OFFSETS",
    "OPPOSITE",
    "Lattice",
    "LatticeTooLargeError",
    "PlaneLayout",
    "aligned_spacing",
    "aligned_steps",
    "build_plane_lattice",
    "connect_node",
    "goal_distance_field",
    "lattice_step_times",
    "memory_budget",
    "plane_layout",
    "waypoints_through",
]

#: The 8 moves (dcol, drow): E, NE, N, NW, W, SW, S, SE.
OFFSETS = np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)],
                   dtype=np.int64)
#: OPPOSITE[d]: the move that undoes move d (the lattice's neighbour table is symmetric).
OPPOSITE = np.array([np.flatnonzero((OFFSETS + offset == 0).all(axis=1))[0] for offset in OFFSETS],
                    dtype=np.int64)
_DIRECTION_OF_CODE = np.full(9, -1, dtype=np.int64)
_DIRECTION_OF_CODE[(OFFSETS[:, 0] + 1) * 3 + OFFSETS[:, 1] + 1] = np.arange(len(OFFSETS))
#: Safety margin of the grid's validity tests, so the evaluator accepts every allowed move.
GRID_MARGIN = 1e-9
#: A connector (S to its first node, the last node to D) shorter than this (m) is none: the
#: start or goal is that node, and a path leaves it out (:func:`waypoints_through`).
CONNECTOR_MIN = 1e-12
#: The memory model of a lattice planner, bytes per lattice node (measured against peak RSS
#: by benchmarks/bench_memory_model.py and tests/test_hostile.py, within 1.5×):
#: the lattice it keeps — a neighbour per move (8 × int64), position 2 × float64, free flag, and
#: the altitude 1 × float64 (zero on a plane, so that the compiled searches read one layout) — ...
LATTICE_KEPT_BYTES = 8 * 8 + 3 * 8 + 1
#: ... plus the colony's working set at its peak, when it holds together its pheromone and its
#: table of static heuristic values (8 × float64 each), one int64 tabu stamp per node for each
#: compiled thread, and the goal distance
#: field under construction (a CSR copy of the 8 moves, 12 bytes each, and the distances).
#: Every other planner needs less (astar about half: the lattice and its construction).
PLANNER_WORKING_BYTES = 2 * 8 * 8 + 8 * numba.config.NUMBA_NUM_THREADS + (8 * 12 + 8)
NODE_BYTES = LATTICE_KEPT_BYTES + PLANNER_WORKING_BYTES
#: Share of the machine's physical memory a lattice may claim.
MEMORY_SHARE = 0.5
#: Nodes per block of the neighbour-table construction.
_BLOCK_NODES = 1 << 18

Frame = Literal["aligned", "map"]


class LatticeTooLargeError(ScenarioError):
    """The lattice would not fit in memory: refused before it is built."""


@dataclass(frozen=True)
class Lattice:
    """A planning lattice in map coordinates.

    Attributes
    ----------
    frame : "aligned" or "map"
    spacing : node spacing h (h' = |SD| / n in the aligned frame)
    ncols, nrows : lattice shape; node ``k`` is (col, row) = (k % ncols, k // ncols)
    xy : (n, 2) node positions in the original map frame
    free : (n,) node is free
    neighbors : (n, moves) int64, target node of each move of OFFSETS, −1 when not allowed
    step_length : (moves,) length of each move
    start_node, goal_node : lattice nodes the path starts and ends at (−1 when none is usable)
    start, goal : S and D; a path is S, [connector], nodes..., [connector], D
    """

    frame: Frame
    spacing: float
    ncols: int
    nrows: int
    xy: np.ndarray
    free: np.ndarray
    neighbors: np.ndarray
    step_length: np.ndarray
    start_node: int
    goal_node: int
    start: np.ndarray
    goal: np.ndarray

    @property
    def size(self) -> int:
        """Number of nodes."""
        return self.ncols * self.nrows

    @property
    def level_size(self) -> int:
        """Nodes per altitude level: all of them on this 2-D lattice."""
        return self.size

    @property
    def vertical_spacing(self) -> float:
        """Spacing of the altitude levels: 0 on this 2-D lattice (one level)."""
        return 0.0

    @functools.cached_property
    def node_z(self) -> np.ndarray:
        """(n,) node altitudes, all 0 on this plane: read-only and contiguous like a 3-D
        lattice's, so that the compiled searches read a node's z the same way on both and never
        ask which dimension they search (compiled once, not once per dimension)."""
        heights = np.zeros(self.size)
        heights.setflags(write=False)
        return heights

    @property
    def move_table(self) -> np.ndarray:
        """(moves, 3) int64 (dcol, drow, dlevel) of each move: OFFSETS on the one level."""
        return np.column_stack([OFFSETS, np.zeros(len(OFFSETS), dtype=np.int64)])

    @property
    def node_bytes(self) -> int:
        """Bytes per node of a planner on this lattice (:data:`NODE_BYTES`)."""
        return NODE_BYTES

    @property
    def connect_candidates(self) -> int:
        """Nearest free nodes tried as the end of a start or goal connector
        (:data:`CONNECT_CANDIDATES`)."""
        return CONNECT_CANDIDATES

    @property
    def symmetric(self) -> bool:
        """Every move has its way back (:data:`OPPOSITE`): true of every 2-D lattice."""
        return True

    @property
    def nlevels(self) -> int:
        """Altitude levels: one."""
        return 1

    @property
    def shape(self) -> tuple[int, ...]:
        """(columns, rows): the ``lattice`` of a run's stats."""
        return (self.ncols, self.nrows)

    @property
    def positions(self) -> np.ndarray:
        """Node positions as the lattice's points: (n, 2) here, (n, 3) on a 3-D lattice."""
        return self.xy

    @property
    def move_rise(self) -> np.ndarray:
        """Height each move climbs (0 for a level or descending move): none here."""
        return np.zeros(len(self.step_length))

    def move_directions(self, nodes: np.ndarray) -> np.ndarray:
        """Index into OFFSETS of each move of a node sequence (−1 for a non-neighbour step)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        dcol = np.diff(nodes % self.ncols)
        drow = np.diff(nodes // self.ncols)
        code = np.where((np.abs(dcol) <= 1) & (np.abs(drow) <= 1), (dcol + 1) * 3 + drow + 1, 4)
        return _DIRECTION_OF_CODE[code]

    def node_path_to_waypoints(self, nodes: np.ndarray) -> np.ndarray:
        """Waypoints S, node positions, D, without zero-length connectors."""
        return waypoints_through(self.start, self.xy[np.asarray(nodes, dtype=np.int64)],
                                 self.goal)


def waypoints_through(start: np.ndarray, points: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The polyline S, ``points``, D without a zero-length connector (a first node at S or a
    last one at D is no connector): how a lattice path, 2-D or 3-D, becomes waypoints. A node
    repeated in ``points`` is a wait in place and is kept."""
    waypoints = np.concatenate([start[None, :], points, goal[None, :]])
    keep = np.ones(len(waypoints), dtype=bool)
    keep[1] = vector_length(waypoints[1] - waypoints[0]) > CONNECTOR_MIN
    keep[-1] = vector_length(waypoints[-1] - waypoints[-2]) > CONNECTOR_MIN
    return waypoints[keep]


def aligned_steps(scenario: Scenario) -> int:
    """n = round(|SD| / h), at least 1 (docs/model.md §3): the aligned lattice's steps from S to D
    (|SD| in plan in 3-D), its spacing h' = |SD| / n so that S and D are both nodes."""
    return max(1, round(math.dist(scenario.start_xy, scenario.goal_xy)
                        / scenario.grid.resolution))


def aligned_spacing(scenario: Scenario) -> float:
    """h' = |SD| / n (:func:`aligned_steps`), the aligned lattice's spacing."""
    return math.dist(scenario.start_xy, scenario.goal_xy) / aligned_steps(scenario)


@dataclass(frozen=True)
class PlaneLayout:
    """Where a lattice's nodes lie in plan, before anything is tested against obstacles.

    ``xy`` are the (ncols × nrows) node positions in the map frame; in the aligned frame S and
    D are the nodes ``start_node`` and ``goal_node`` (exactly at S and D), in the map frame
    both are −1 (S and D are joined to the grid by connectors).
    """

    frame: Frame
    spacing: float
    ncols: int
    nrows: int
    xy: np.ndarray
    start_node: int
    goal_node: int


def plane_layout(scenario: Scenario, frame: Frame) -> PlaneLayout:
    """The plan layout of ``scenario``'s lattice on ``frame`` (S and D in plan; the 3-D
    lattice stacks it on its levels)."""
    if frame == "aligned":
        return _aligned_layout(scenario)
    return _map_layout(scenario)


def _aligned_layout(scenario: Scenario) -> PlaneLayout:
    """Node positions of the aligned lattice: S + R(θ)ᵀ (i h', j h') over the map's extent."""
    start, goal = scenario.start_xy, scenario.goal_xy
    frame = AlignedFrame.from_endpoints(start, goal)
    length = math.dist(start, goal)
    resolution = scenario.grid.resolution
    if length < resolution / 2:
        raise ScenarioError(scenario.name, "grid.resolution",
                            f"start and goal are {length:.3g} apart in plan, under half the "
                            "resolution: the aligned lattice needs both as nodes (plan on the "
                            "map frame: grid.frame map, or the planner's frame map)",
                            resolution)
    steps = aligned_steps(scenario)
    spacing = length / steps
    b = scenario.bounds
    corners = frame.to_aligned([[b.xmin, b.ymin], [b.xmax, b.ymin], [b.xmin, b.ymax],
                                [b.xmax, b.ymax]]) / spacing
    i0, i1 = math.floor(corners[:, 0].min()), math.ceil(corners[:, 0].max())
    j0, j1 = math.floor(corners[:, 1].min()), math.ceil(corners[:, 1].max())
    i0, i1 = min(i0, 0), max(i1, steps)
    j0, j1 = min(j0, 0), max(j1, 0)
    ncols, nrows = i1 - i0 + 1, j1 - j0 + 1
    _guard(ncols * nrows, scenario, resolution)
    cols, rows = np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1))
    aligned = np.stack([cols.ravel(), rows.ravel()], axis=1) * spacing
    xy = frame.to_map(aligned)
    start_node = (0 - j0) * ncols + (0 - i0)
    goal_node = (0 - j0) * ncols + (steps - i0)
    xy[start_node] = start
    xy[goal_node] = goal
    return PlaneLayout("aligned", spacing, ncols, nrows, xy, start_node, goal_node)


def _map_layout(scenario: Scenario) -> PlaneLayout:
    """Cell centres of the map-frame lattice (h = cell_size for occupancy grids)."""
    b = scenario.bounds
    if scenario.occupancy is not None:
        spacing = scenario.occupancy.cell_size
        x0 = math.floor(b.xmin / spacing + 1e-9) * spacing
        y0 = math.floor(b.ymin / spacing + 1e-9) * spacing
    else:
        spacing = scenario.grid.resolution
        x0, y0 = b.xmin, b.ymin
    ncols = max(1, math.floor((b.xmax - x0) / spacing + 1e-9))
    nrows = max(1, math.floor((b.ymax - y0) / spacing + 1e-9))
    _guard(ncols * nrows, scenario, spacing)
    cols, rows = np.meshgrid(np.arange(ncols), np.arange(nrows))
    xy = np.stack([x0 + (cols.ravel() + 0.5) * spacing, y0 + (rows.ravel() + 0.5) * spacing],
                  axis=1)
    return PlaneLayout("map", spacing, ncols, nrows, xy, -1, -1)


def memory_budget() -> int:
    """Bytes a lattice may claim: MEMORY_SHARE of physical memory, and no more than what the
    process's address-space limit (RLIMIT_AS) leaves beyond what it already maps."""
    budget = int(MEMORY_SHARE * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    if limit != resource.RLIM_INFINITY:
        with open("/proc/self/statm") as statm:
            mapped = int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        budget = min(budget, max(0, limit - mapped))
    return budget


def _guard(nodes: int, scenario: Scenario, resolution: float) -> None:
    """Refuse, before allocating, a lattice whose planner would need more than
    :func:`memory_budget` by the memory model (NODE_BYTES per node)."""
    budget = memory_budget()
    if nodes * NODE_BYTES <= budget:
        return
    factor = math.sqrt(nodes * NODE_BYTES / budget)
    raise LatticeTooLargeError(
        scenario.name, "grid.resolution",
        f"the lattice would have {nodes:,} nodes, needing about "
        f"{nodes * NODE_BYTES / 2**30:.1f} GiB ({NODE_BYTES} bytes per node) of a "
        f"{budget / 2**30:.1f} GiB budget: use a resolution of at least {resolution * factor:.3g}",
        resolution)


def _neighbor_table(xy: np.ndarray, free: np.ndarray, ncols: int, nrows: int,
                    obstacles: StaticObstacles) -> np.ndarray:
    """Allowed moves: both nodes free and the straight move clears every obstacle.

    Built in blocks of rows so that the temporaries stay small beside the table itself; each
    move and its :data:`OPPOSITE` are filled from one test.
    """
    n = ncols * nrows
    neighbors = np.full((n, len(OFFSETS)), -1, dtype=np.int64)
    forward = [d for d in range(len(OFFSETS)) if d < OPPOSITE[d]]
    block = max(1, _BLOCK_NODES // ncols) * ncols
    for first in range(0, n, block):
        nodes = np.arange(first, min(n, first + block))
        col, row = nodes % ncols, nodes // ncols
        for d in forward:
            dc, dr = OFFSETS[d]
            target_col, target_row = col + dc, row + dr
            inside = ((target_col >= 0) & (target_col < ncols) & (target_row >= 0)
                      & (target_row < nrows))
            keep = np.flatnonzero(inside & free[nodes])
            source = nodes[keep]
            target = target_row[keep] * ncols + target_col[keep]
            ok = free[target]
            source, target = source[ok], target[ok]
            ok = obstacles.segments_free(xy[source], xy[target], margin=GRID_MARGIN)
            neighbors[source[ok], d] = target[ok]
            neighbors[target[ok], OPPOSITE[d]] = source[ok]
    return neighbors


#: Nearest free nodes a plane lattice tries as the end of a start or goal connector.
CONNECT_CANDIDATES = 16


def connect_node(point: np.ndarray, positions: np.ndarray, free: np.ndarray,
                 validity: StaticValidity, count: int = CONNECT_CANDIDATES, *,
                 arriving: bool = False) -> int:
    """The nearest of the ``count`` nearest free nodes whose straight connector with
    ``point`` is free (within the climb limits on a 3-D lattice), or −1: how S and D join a
    lattice they are not nodes of, in 2-D and 3-D alike. The connector is tested the way it
    is flown: from ``point`` to the node (S's), or, ``arriving``, from the node to ``point``
    (D's: a climb into D is a descent the other way, under another limit)."""
    if not validity.points_free(point[None, :])[0]:
        return -1
    candidates = np.flatnonzero(free)
    if len(candidates) == 0:
        return -1
    order = candidates[nearest_first(squared_distances(positions[candidates], point), count)]
    ends = (np.repeat(point[None, :], len(order), axis=0), positions[order])
    ok = validity.segments_free(*(ends[::-1] if arriving else ends), GRID_MARGIN)
    return int(order[np.argmax(ok)]) if ok.any() else -1


def build_plane_lattice(scenario: Scenario, frame: Frame, obstacles: StaticObstacles
                        ) -> Lattice:
    """Build the 2-D lattice of ``scenario`` on ``frame``, testing nodes and moves against
    ``obstacles`` (:func:`uavplan.world.lattice.build_lattice` picks the frame and the
    dimension).

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    >>> lattice = build_plane_lattice(scenario, "aligned", StaticObstacles.from_scenario(scenario))
    >>> lattice.frame, bool(lattice.free[lattice.start_node])
    ('aligned', True)
    """
    start = np.asarray(scenario.start, dtype=float)
    goal = np.asarray(scenario.goal, dtype=float)
    layout = plane_layout(scenario, frame)
    xy = layout.xy
    free = obstacles.points_free(xy, margin=GRID_MARGIN)
    neighbors = _neighbor_table(xy, free, layout.ncols, layout.nrows, obstacles)
    if layout.frame == "aligned":
        start_node = layout.start_node if free[layout.start_node] else -1
        goal_node = layout.goal_node if free[layout.goal_node] else -1
    else:
        start_node = connect_node(start, xy, free, obstacles)
        goal_node = connect_node(goal, xy, free, obstacles, arriving=True)
    step = layout.spacing * np.sqrt((OFFSETS * OFFSETS).sum(axis=1).astype(float))
    for array in (xy, free, neighbors, step):
        array.setflags(write=False)
    return Lattice(layout.frame, layout.spacing, layout.ncols, layout.nrows, xy, free, neighbors,
                   step, int(start_node), int(goal_node), start, goal)


def lattice_step_times(lattice: Lattice, scenario: Scenario) -> np.ndarray:
    """Duration of each move of a 2-D or 3-D lattice: L / v (``distance``: v along the 3-D
    path) or h / v for every move, climbs included (``step``: each move is one step)
    (docs/model.md §4)."""
    speed = scenario.uav.speed
    if scenario.time_model == "step":
        return np.full(len(lattice.step_length), lattice.spacing / speed)
    return lattice.step_length / speed


def goal_distance_field(lattice: Lattice) -> np.ndarray:
    """Shortest lattice distance from every node to the goal node (inf where unreachable).

    The graph is handed to scipy's Dijkstra in CSR form built straight from the neighbour
    table (its rows are already in node order), without a COO intermediate; on a lattice
    whose moves are not all reversible (3-D with unequal climb and descent limits) the search
    from the goal runs on the reversed graph.
    """
    allowed = lattice.neighbors >= 0
    indptr = np.zeros(lattice.size + 1, dtype=np.int32 if allowed.size < 2**31 else np.int64)
    np.cumsum(allowed.sum(axis=1), out=indptr[1:])
    indices = lattice.neighbors[allowed].astype(indptr.dtype)
    lengths = np.broadcast_to(lattice.step_length, allowed.shape)[allowed]
    del allowed
    graph = csr_matrix((lengths, indices, indptr), shape=(lattice.size, lattice.size))
    if not lattice.symmetric:  # from the goal along reversed moves: each node's way to it
        graph = graph.T.tocsr()
    return dijkstra(graph, directed=True, indices=lattice.goal_node)
