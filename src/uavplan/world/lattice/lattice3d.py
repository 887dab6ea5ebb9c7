"""The 3-D planning lattice: the 2-D lattice (docs/model.md §3) stacked on altitude levels, as flat
arrays for compiled kernels (docs/model.md, "3-D").

The horizontal layout and frame are exactly :func:`uavplan.world.lattice.grid.build_lattice`'s on
the
scenario's plan view (the aligned frame rotates about the vertical axis: z is never
transformed). Levels are z_k = altitude.min + k · altitude.resolution, k = 0 … L − 1, the top
level at most altitude.max (for a band above the ground, from the lowest ground plus
altitude.min to the highest plus altitude.max; a node outside the band over its ground is
not free). Node ``k = level * n2 + k2``, where ``k2 = row * ncols + col`` is
the node of the 2-D layout (n2 nodes per level).

Moves are a table (``offsets``, rows ``(dcol, drow, dlevel)``): the 8 horizontal moves of
:data:`uavplan.world.lattice.grid.OFFSETS` on each level first (move d < 8 is 2-D move d), then the
climbs
(straight up, then up with each horizontal step) and the descents in the same order, keeping
only those the climb and descent angle limits allow; ``opposite[m]`` is the move back, or −1
when that one is not in the table (asymmetric limits). ``neighbors[k, m]`` is the node move m
reaches from node k, or −1 when the move is not allowed (it leaves the map or the band, or
enters a volume, a no-fly column or the terrain clearance).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np

from uavplan.model.scenario import Scenario, ScenarioError
from uavplan.world.lattice.grid import (
    _BLOCK_NODES,
    GRID_MARGIN,
    OFFSETS,
    Frame,
    LatticeTooLargeError,
    connect_node,
    memory_budget,
    plane_layout,
    waypoints_through,
)
from uavplan.world.validity.volumes import StaticVolumes, climb_allowed

__all__ = ["ALL_MOVES", "Lattice3D", "build_lattice3d",
           "node_bytes_3d"]


def _all_moves() -> np.ndarray:
    """The 26 candidate moves (dcol, drow, dlevel): the 8 of ``grid.OFFSETS`` on a level
    first, then up and down alone, then up and down with each horizontal step."""
    moves = [(int(c), int(r), 0) for c, r in OFFSETS]
    for level in (1, -1):
        moves.append((0, 0, level))
        moves.extend((int(c), int(r), level) for c, r in OFFSETS)
    return np.array(moves, dtype=np.int64)


#: Every move of a 26-connected lattice in table order (before the angle limits).
ALL_MOVES = _all_moves()
#: Level-matching tolerance (relative to the vertical spacing): a start or goal this close to
#: a level is on it.
LEVEL_TOLERANCE = 1e-9
#: Nearest free nodes tried as the end of a start or goal connector.
CONNECT_CANDIDATES = 64


def node_bytes_3d(moves: int) -> int:
    """The memory model of a planner on a 3-D lattice, bytes per node (grid.NODE_BYTES with
    ``moves`` moves in place of 8): the lattice kept (``moves`` int64 neighbours, 3 float64
    coordinates, a free flag) plus the colony's working set at its peak (pheromone and
    heuristic table, ``moves`` float64 each; an int64 tabu stamp per compiled thread; the
    goal-distance CSR, 12 bytes per move, and its distances)."""
    kept = moves * 8 + 3 * 8 + 1
    working = 2 * moves * 8 + 8 * numba.config.NUMBA_NUM_THREADS + (moves * 12 + 8)
    return kept + working


@dataclass(frozen=True)
class Lattice3D:
    """A 3-D planning lattice in map coordinates.

    Attributes
    ----------
    frame : "aligned" or "map" (of the horizontal layout)
    spacing : horizontal node spacing h; vertical_spacing : dz between levels
    ncols, nrows : the layout of one level; nlevels : number of levels
    levels : (nlevels,) z of each level
    positions : (n, 3) node positions; free : (n,) node is free
    offsets : (M, 3) int64 move table (dcol, drow, dlevel); opposite : (M,) int64
    neighbors : (n, M) int64, target node of each move, −1 when not allowed
    step_length : (M,) 3-D length of each move
    start_node, goal_node : nodes the path starts and ends at (−1 when none is usable)
    start, goal : (3,) S and D; a path is S, [connector], nodes..., [connector], D
    """

    frame: Frame
    spacing: float
    vertical_spacing: float
    ncols: int
    nrows: int
    nlevels: int
    levels: np.ndarray
    positions: np.ndarray
    free: np.ndarray
    offsets: np.ndarray
    opposite: np.ndarray
    neighbors: np.ndarray
    step_length: np.ndarray
    start_node: int
    goal_node: int
    start: np.ndarray
    goal: np.ndarray

    @property
    def size(self) -> int:
        """Number of nodes."""
        return self.ncols * self.nrows * self.nlevels

    @property
    def level_size(self) -> int:
        """Nodes per level (n2)."""
        return self.ncols * self.nrows

    @property
    def shape(self) -> tuple[int, ...]:
        """(columns, rows, levels): the ``lattice`` of a run's stats."""
        return (self.ncols, self.nrows, self.nlevels)

    @functools.cached_property
    def xy(self) -> np.ndarray:
        """(n, 2) horizontal node positions (contiguous and read-only, as the compiled
        searches read a 2-D lattice's)."""
        return _read_only(self.positions[:, :2])

    @property
    def move_table(self) -> np.ndarray:
        """(moves, 3) int64 (dcol, drow, dlevel) of each move: ``offsets``."""
        return self.offsets

    @property
    def node_bytes(self) -> int:
        """Bytes per node of a planner on this lattice (:func:`node_bytes_3d`)."""
        return node_bytes_3d(len(self.offsets))

    @property
    def connect_candidates(self) -> int:
        """Nearest free nodes tried as the end of a start or goal connector
        (:data:`CONNECT_CANDIDATES`: more than on a plane, as levels stack them)."""
        return CONNECT_CANDIDATES

    @property
    def symmetric(self) -> bool:
        """Every move has its way back (no −1 in ``opposite``)."""
        return bool((self.opposite >= 0).all())

    @property
    def node_z(self) -> np.ndarray:
        """(n,) node altitudes (contiguous and read-only, like ``xy``)."""
        return _read_only(self.positions[:, 2])

    @property
    def move_rise(self) -> np.ndarray:
        """Height each move climbs (0 for a level or descending move)."""
        return np.maximum(0.0, self.offsets[:, 2] * self.vertical_spacing)

    def move_directions(self, nodes: np.ndarray) -> np.ndarray:
        """Index into ``offsets`` of each move of a node sequence (−1 for a step that is not
        a move of the table)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        flat = nodes % self.level_size
        dcol = np.diff(flat % self.ncols)
        drow = np.diff(flat // self.ncols)
        dlevel = np.diff(nodes // self.level_size)
        near = (np.abs(dcol) <= 1) & (np.abs(drow) <= 1) & (np.abs(dlevel) <= 1)
        code = np.where(near, (dcol + 1) * 9 + (drow + 1) * 3 + dlevel + 1, 13)
        table = np.full(27, -1, dtype=np.int64)
        o = self.offsets
        table[(o[:, 0] + 1) * 9 + (o[:, 1] + 1) * 3 + o[:, 2] + 1] = np.arange(len(o))
        return table[code]

    def node_path_to_waypoints(self, nodes: np.ndarray) -> np.ndarray:
        """(N, 3) waypoints S, node positions, D, without zero-length connectors."""
        return waypoints_through(self.start, self.positions[np.asarray(nodes, dtype=np.int64)],
                                 self.goal)

    def move_fuel(self, fuel_weight: float, climb_weight: float) -> np.ndarray:
        """Fuel cost of each move, w_F (L_m + climb_weight · max(0, Δz_m)) (eq. 10 in 3-D)."""
        return fuel_weight * (self.step_length + climb_weight * self.move_rise)


def _read_only(array: np.ndarray) -> np.ndarray:
    """A contiguous, read-only copy of ``array``."""
    copy = np.ascontiguousarray(array)
    copy.setflags(write=False)
    return copy


def _move_table(spacing: float, dz: float, climb: float, descent: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The moves the angle limits allow, their opposites and their lengths."""
    horizontal = spacing * ALL_MOVES[:, :2].astype(float)
    vectors = np.column_stack([horizontal, ALL_MOVES[:, 2] * dz])
    allowed = climb_allowed(np.zeros_like(vectors), vectors, climb, descent)
    offsets = ALL_MOVES[allowed]
    index = {tuple(o): m for m, o in enumerate(offsets.tolist())}
    opposite = np.array([index.get(tuple(-v for v in o), -1) for o in offsets.tolist()],
                        dtype=np.int64)
    length = np.linalg.norm(vectors[allowed], axis=1)
    return offsets, opposite, length


def _guard(nodes: int, moves: int, scenario: Scenario) -> None:
    """Refuse, before building, a lattice whose planner would exceed the memory budget."""
    per_node = node_bytes_3d(moves)
    budget = memory_budget()
    if nodes * per_node <= budget:
        return
    factor = nodes * per_node / budget
    raise LatticeTooLargeError(
        scenario.name, "altitude.resolution",
        f"the 3-D lattice would have {nodes:,} nodes, needing about "
        f"{nodes * per_node / 2**30:.1f} GiB ({per_node} bytes per node, {moves} moves) of a "
        f"{budget / 2**30:.1f} GiB budget: make grid.resolution or altitude.resolution "
        f"coarser (about {factor:.3g}× fewer nodes)", scenario.altitude.resolution
        if scenario.altitude else None)


def _neighbor_table(positions: np.ndarray, free: np.ndarray, ncols: int, nrows: int,
                    nlevels: int, offsets: np.ndarray, opposite: np.ndarray,
                    volumes: StaticVolumes) -> np.ndarray:
    """Allowed moves: both nodes free and the straight move free (volumes.segments_free with
    the grid margin), built in blocks; a move and its opposite are tested once."""
    n2 = ncols * nrows
    n = n2 * nlevels
    neighbors = np.full((n, len(offsets)), -1, dtype=np.int64)
    for first in range(0, n, _BLOCK_NODES):
        nodes = np.arange(first, min(n, first + _BLOCK_NODES))
        nodes = nodes[free[nodes]]
        level, flat = nodes // n2, nodes % n2
        col, row = flat % ncols, flat // ncols
        for m, (dc, dr, dl) in enumerate(offsets.tolist()):
            back = int(opposite[m])
            if 0 <= back < m:
                continue  # filled with its opposite
            tc, tr, tl = col + dc, row + dr, level + dl
            inside = ((tc >= 0) & (tc < ncols) & (tr >= 0) & (tr < nrows) & (tl >= 0)
                      & (tl < nlevels))
            source = nodes[inside]
            target = (tl * n2 + tr * ncols + tc)[inside]
            ok = free[target]
            source, target = source[ok], target[ok]
            ok = volumes.segments_free(positions[source], positions[target], GRID_MARGIN)
            neighbors[source[ok], m] = target[ok]
            if back >= 0:
                neighbors[target[ok], back] = source[ok]
    return neighbors


def _on_level(z: float, levels: np.ndarray, dz: float) -> int:
    """The level z lies on (within LEVEL_TOLERANCE · dz), or −1."""
    k = int(np.argmin(np.abs(levels - z)))
    return k if abs(levels[k] - z) <= LEVEL_TOLERANCE * max(dz, 1.0) else -1


def build_lattice3d(scenario: Scenario, frame: Frame, volumes: StaticVolumes) -> Lattice3D:
    """Build the 3-D lattice of a scenario with an ``altitude`` block on ``frame``, testing
    nodes and moves against ``volumes`` (:func:`uavplan.world.lattice.build_lattice` picks
    the frame and the dimension).

    In the aligned frame S and D are nodes when their z lies on a level (the default z,
    altitude.min, does in a band of z); otherwise, and always in the map frame, each is joined
    to the nearest free node whose straight connector is free and within the climb limits.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> scenario = load_scenario(bundled_scenario("paper-set1-mixed-3d"))
    >>> lattice = build_lattice3d(scenario, "aligned", StaticVolumes.from_scenario(scenario))
    >>> lattice.positions.shape[1], bool(lattice.free[lattice.start_node])
    (3, True)
    """
    band = scenario.altitude
    if band is None:
        raise ScenarioError(scenario.name, "altitude", "a 3-D lattice needs the scenario's "
                            "altitude block")
    plan = plane_layout(scenario, frame)
    dz = band.resolution
    low, high = volumes.z_span
    nlevels = math.floor((high - low) / dz + 1e-9) + 1
    levels = np.minimum(low + dz * np.arange(nlevels), high)
    offsets, opposite, step = _move_table(plan.spacing, dz, band.max_climb_angle,
                                          band.max_descent_angle)
    n2 = plan.ncols * plan.nrows
    _guard(n2 * nlevels, len(offsets), scenario)
    positions = np.empty((n2 * nlevels, 3))
    positions[:, :2] = np.tile(plan.xy, (nlevels, 1))
    positions[:, 2] = np.repeat(levels, n2)
    start = np.asarray(scenario.start, dtype=float)
    goal = np.asarray(scenario.goal, dtype=float)
    on_nodes: list[int] = []
    for point, flat in ((start, plan.start_node), (goal, plan.goal_node)):
        level = _on_level(point[2], levels, dz) if flat >= 0 else -1
        node = -1 if level < 0 else level * n2 + flat
        if node >= 0:
            positions[node] = point
        on_nodes.append(node)
    free = volumes.points_free(positions, margin=GRID_MARGIN)
    neighbors = _neighbor_table(positions, free, plan.ncols, plan.nrows, nlevels, offsets,
                                opposite, volumes)
    ends = []
    for point, node, arriving in zip((start, goal), on_nodes, (False, True), strict=True):
        if node >= 0:
            ends.append(node if free[node] else -1)
        else:
            ends.append(connect_node(point, positions, free, volumes, CONNECT_CANDIDATES,
                                     arriving=arriving))
    for array in (levels, positions, free, offsets, opposite, neighbors, step):
        array.setflags(write=False)
    return Lattice3D(plan.frame, plan.spacing, dz, plan.ncols, plan.nrows, nlevels, levels,
                     positions, free, offsets, opposite, neighbors, step, int(ends[0]),
                     int(ends[1]), start, goal)
