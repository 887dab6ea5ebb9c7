"""Compiled exact searches: A* on the lattice and A* on the time-expanded lattice
(docs/model.md §9).

Both use one binary heap keyed by (f, tie), lowest f first and then the lower tie, with lazy
deletion of stale entries: the lattice A* ties on h, the space-time search on −g (both prefer
the deeper label; its terminal labels and then its labels at the goal node before those, each
the earliest arrival first).

The space-time search stores only the states it reaches. A state (node, time bucket, corner
state) is a row of flat arrays (:class:`SpaceTimeState`), found through an open-addressing hash
table of its key ``(node × buckets + bucket) × corner states + corner state``, so memory grows
with the search and not with nodes × buckets. It
runs in chunks of expansions (:func:`space_time_chunk`): between chunks the caller watches the
clock, calls back, takes a KeyboardInterrupt and grows the arrays when a chunk reports them full
(:func:`grow_space_time_state`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from uavplan.evaluation.evaluate import hover_threat_cost, subpath_threat_cost
from uavplan.jit import njit
from uavplan.planners.lattice_search import CORE_MARGIN
from uavplan.planners.threat_index import ThreatIndex, index_cell
from uavplan.world.threats import (
    P_CORE,
    first_core_entered,
    height_offset,
    knot_scan_start,
    knot_window_end,
    norm3,
    threat_position_from,
    threat_radius,
)

__all__ = [
    "EXHAUSTED",
    "EXPANDED",
    "FOUND",
    "FULL",
    "HEAP_SIZE",
    "INCUMBENT",
    "PAUSED",
    "STATE_LIMIT",
    "STORED",
    "SpaceTimeSpec",
    "SpaceTimeState",
    "astar_lattice",
    "begin_space_time_search",
    "grow_space_time_state",
    "move_cost",
    "new_space_time_state",
    "octile_heuristic",
    "open_bound",
    "parent_chain",
    "pop_open",
    "push_open",
    "resized",
    "sift_down",
    "sift_up",
    "space_time_chunk",
    "space_time_nodes",
    "wait_cost",
]


@njit(cache=True)
def resized(array: np.ndarray, size: int, used: int) -> np.ndarray:
    """A new array of ``size`` elements holding the first ``used`` of ``array``."""
    bigger = np.empty(size, dtype=array.dtype)
    bigger[:used] = array[:used]
    return bigger


@njit(cache=True, inline="always")
def sift_up(keys: np.ndarray, ties: np.ndarray, items: np.ndarray, i: int, key: float,
             tie: float, item: int) -> None:
    """Place (key, tie, item) at heap slot ``i`` (the new last slot) and move it up."""
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] < key or (keys[parent] == key and ties[parent] <= tie):
            break
        keys[i] = keys[parent]
        ties[i] = ties[parent]
        items[i] = items[parent]
        i = parent
    keys[i] = key
    ties[i] = tie
    items[i] = item


@njit(cache=True, inline="always")
def sift_down(keys: np.ndarray, ties: np.ndarray, items: np.ndarray, size: int) -> None:
    """After the top was taken, move the entry at slot ``size`` (the old last) down from the top
    of a heap of ``size`` entries."""
    key, tie, item = keys[size], ties[size], items[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        right = child + 1
        if right < size and (keys[right] < keys[child]
                             or (keys[right] == keys[child] and ties[right] < ties[child])):
            child = right
        if key < keys[child] or (key == keys[child] and tie <= ties[child]):
            break
        keys[i] = keys[child]
        ties[i] = ties[child]
        items[i] = items[child]
        i = child
    keys[i] = key
    ties[i] = tie
    items[i] = item


@njit(cache=True, inline="always")
def octile_heuristic(node: int, goal: int, ncols: int, spacing: float, level_size: int,
                     vertical_spacing: float) -> float:
    """A lower bound on the lattice distance between two nodes: the octile distance h (max +
    (√2 − 1) min) of |Δcol|, |Δrow| on a level, or the height between their levels (``node //
    level_size``, ``vertical_spacing`` apart) if that is larger. Consistent, so A* closes
    each node once; on a 2-D lattice (one level) it is the octile distance."""
    flat, flat_goal = node % level_size, goal % level_size
    dx = abs(flat % ncols - flat_goal % ncols)
    dy = abs(flat // ncols - flat_goal // ncols)
    octile = spacing * (max(dx, dy) + (math.sqrt(2.0) - 1.0) * min(dx, dy))
    return max(octile, vertical_spacing * abs(node // level_size - goal // level_size))


@njit(cache=True)
def parent_chain(parent: np.ndarray, last: int) -> np.ndarray:
    """The items from the root (the one whose parent is −1) to ``last`` along ``parent``: how
    both searches read their path back."""
    count = 1
    item = last
    while parent[item] >= 0:
        item = parent[item]
        count += 1
    chain = np.empty(count, dtype=np.int64)
    item = last
    for i in range(count - 1, -1, -1):
        chain[i] = item
        item = parent[item]
    return chain


@njit(cache=True)
def astar_lattice(neighbors: np.ndarray, step_len: np.ndarray, ncols: int, spacing: float,
                  level_size: int, vertical_spacing: float, start: int, goal: int
                  ) -> tuple[float, np.ndarray, int]:
    """Shortest lattice path start → goal with :func:`octile_heuristic` (``level_size`` =
    nodes per altitude level: all of them on a 2-D lattice).

    Returns (length, node path, nodes expanded); length is inf and the path empty when the goal
    cannot be reached.
    """
    n = neighbors.shape[0]
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    keys = np.empty(1024)
    ties = np.empty(1024)
    items = np.empty(1024, dtype=np.int64)
    g[start] = 0.0
    h0 = octile_heuristic(start, goal, ncols, spacing, level_size, vertical_spacing)
    keys[0], ties[0], items[0] = h0, h0, start
    size = 1
    expanded = 0
    while size > 0:
        node = items[0]
        size -= 1
        if size > 0:
            sift_down(keys, ties, items, size)
        if closed[node]:
            continue
        closed[node] = True
        expanded += 1
        if node == goal:
            break
        for d in range(neighbors.shape[1]):
            j = neighbors[node, d]
            if j < 0 or closed[j]:
                continue
            cost = g[node] + step_len[d]
            if cost < g[j]:
                g[j] = cost
                parent[j] = node
                h = octile_heuristic(j, goal, ncols, spacing, level_size, vertical_spacing)
                if size == keys.shape[0]:
                    keys, ties, items = (resized(keys, 2 * size, size),
                                         resized(ties, 2 * size, size),
                                         resized(items, 2 * size, size))
                sift_up(keys, ties, items, size, cost + h, h, j)
                size += 1
    if not closed[goal]:
        return np.inf, np.zeros(0, dtype=np.int64), expanded
    return g[goal], parent_chain(parent, goal), expanded


@njit(cache=True, inline="always")
def move_cost(x0: float, y0: float, z0: float, t0: float, x1: float, y1: float, z1: float,
              t1: float, fuel_weight: float, climb_weight: float, check_cores: bool,
              uav_radius: float, knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray
              ) -> float:
    """I_T + I_F of one straight move at its times (eqs. 8–10; in 3-D the fuel counts each
    metre climbed ``climb_weight`` times more), inf when it enters a core."""
    if check_cores and first_core_entered(x0, y0, z0, t0, x1, y1, z1, t1, uav_radius,
                                          CORE_MARGIN, knot_start, knots, params) >= 0:
        return np.inf
    return (fuel_weight * (norm3(x1 - x0, y1 - y0, z1 - z0) + climb_weight * max(0.0, z1 - z0))
            + subpath_threat_cost(x0, y0, z0, t0, x1, y1, z1, t1, knot_start, knot_start, knots,
                                  params))


@njit(cache=True, inline="always")
def wait_cost(x: float, y: float, z: float, t0: float, t1: float, speed: float,
              check_cores: bool, uav_radius: float, knot_start: np.ndarray, knots: np.ndarray,
              params: np.ndarray) -> float:
    """I_T of a wait in place from t0 to t1 (:func:`hover_threat_cost
    <uavplan.evaluation.evaluate.hover_threat_cost>`), inf when a core reaches the UAV."""
    if check_cores and first_core_entered(x, y, z, t0, x, y, z, t1, uav_radius, CORE_MARGIN,
                                          knot_start, knots, params) >= 0:
        return np.inf
    return hover_threat_cost(x, y, z, t0, t1, speed, knot_start, knot_start, knots, params)


#: What :func:`space_time_chunk` returns: the optimum is on top of the heap; the heap ran empty
#: (no path within the horizon); the expansion budget is used up; the arrays must grow first;
#: the next expansion could store more than ``max_states`` states.
FOUND, EXHAUSTED, PAUSED, FULL, STATE_LIMIT = range(5)
#: Slots of :attr:`SpaceTimeState.counters`.
STORED, HEAP_SIZE, EXPANDED, INCUMBENT = range(4)
#: Hash table slots per state of capacity (load factor at most 1/2).
SLOTS_PER_STATE = 2
#: The corner table's moves after the lattice's (:mod:`uavplan.planners.exact.corners`),
#: and how many there are.
CORNER_WAIT, CORNER_START, CORNER_GOAL = 0, 1, 2
CORNER_EXTRA = 3


class SpaceTimeSpec(NamedTuple):
    """The time-expanded problem, fixed for one search (docs/model.md §9).

    ``cost_to_go`` is the heuristic per node (inf where the goal cannot be reached);
    ``threat_speed``, ``move_reach`` and ``move_time`` bound how far a threat and the UAV get
    during one lattice move, so an expansion far from every threat skips the threat terms
    (they are exactly zero there); ``threat_index`` lists the threats that can reach a move
    by region and time slice, so an expansion looks only at those. ``node_z`` holds the nodes'
    altitudes (0 on a plane), and ``start`` and ``goal`` are [x, y, z] (z 0 on a plane), so
    the search never asks which dimension it is on. ``wait_dt`` is how long a wait in place
    lasts (0: the UAV cannot hover), charged ``hover_weight`` per second and eq. 9's exposure
    at ``speed``.
    With ``with_extras``, an objective's subpath and waypoint terms are added to the moves:
    ``move_extra[node, d]`` to lattice move d from ``node`` (its subpath and the waypoint it
    arrives at), ``wait_extra[node]`` to a wait there, ``start_extra`` to the start connector
    and ``goal_extra`` to the goal connector. All are ≥ 0 but ``goal_extra``, which may take
    off a constant every complete path pays (``cost_to_go`` is lowered by the same), so
    ``cost_to_go`` stays a lower bound. ``corner_*`` is the automaton of an objective's corner
    terms (:class:`~uavplan.planners.exact.corners.CornerTable`: a state is then (node,
    bucket, corner state), each move charging its corner); with one corner state, the search
    without them. ``branching`` bounds the labels one expansion stores. A ``timeless``
    search keeps every label in bucket 0, with no horizon: exact where no cost or constraint
    depends on time (no mobile threats, no waits).
    """

    neighbors: np.ndarray
    xy: np.ndarray
    node_z: np.ndarray
    step_dt: np.ndarray
    cost_to_go: np.ndarray
    start_node: int
    goal_node: int
    start: np.ndarray
    goal: np.ndarray
    t_origin: float
    t_start: float
    t_goal: float
    fuel_weight: float
    climb_weight: float
    check_cores: bool
    uav_radius: float
    knot_start: np.ndarray
    knots: np.ndarray
    threat_params: np.ndarray
    threat_speed: np.ndarray
    move_reach: float
    move_time: float
    threat_index: ThreatIndex
    bucket: float
    buckets: int
    max_states: int
    wait_dt: float
    hover_weight: float
    speed: float
    with_extras: bool
    move_extra: np.ndarray
    wait_extra: np.ndarray
    start_extra: float
    goal_extra: float
    corner_states: int
    corner_moves: int
    corner_first: np.ndarray
    corner_next: np.ndarray
    corner_cost: np.ndarray
    corner_terminal: np.ndarray
    branching: int
    timeless: bool


class SpaceTimeState(NamedTuple):
    """The stored states and the open list of one search.

    State ``s`` is (node, bucket, corner state), ``key[s]`` = (node × buckets + bucket) ×
    corner states + corner state (:func:`space_time_nodes` reads the nodes back), with its
    best cost ``g``, the exact ``time`` of that label, its ``parent`` state (−1 for the
    first) and ``closed`` flag. ``table`` maps a key's hash slot to its state (−1 empty;
    linear probing, size a power of two). Heap items are states, or −1 − s for the terminal
    label of goal state s. ``counters`` holds [stored states, heap entries, expansions,
    incumbent state (−1: none)], ``incumbent`` the cost of the best terminal label pushed so
    far. ``near_*`` is room for a threat table of the threats near the state being expanded
    (:func:`_near_threats`).
    """

    key: np.ndarray
    g: np.ndarray
    time: np.ndarray
    parent: np.ndarray
    closed: np.ndarray
    table: np.ndarray
    heap_f: np.ndarray
    heap_tie: np.ndarray
    heap_item: np.ndarray
    counters: np.ndarray
    incumbent: np.ndarray
    near_knot_start: np.ndarray
    near_knots: np.ndarray
    near_params: np.ndarray


def new_space_time_state(spec: SpaceTimeSpec, capacity: int, heap_capacity: int
                         ) -> SpaceTimeState:
    """Empty storage for ``capacity`` states and ``heap_capacity`` open-list entries."""
    return SpaceTimeState(
        key=np.empty(capacity, dtype=np.int64), g=np.empty(capacity), time=np.empty(capacity),
        parent=np.empty(capacity, dtype=np.int32), closed=np.empty(capacity, dtype=np.bool_),
        table=np.full(_table_slots(capacity), -1, dtype=np.int32),
        heap_f=np.empty(heap_capacity), heap_tie=np.empty(heap_capacity),
        heap_item=np.empty(heap_capacity, dtype=np.int32),
        counters=np.array([0, 0, 0, -1], dtype=np.int64), incumbent=np.array([np.inf]),
        near_knot_start=np.zeros_like(spec.knot_start), near_knots=np.empty_like(spec.knots),
        near_params=np.empty_like(spec.threat_params))


def _table_slots(capacity: int) -> int:
    return 1 << max(4, math.ceil(math.log2(SLOTS_PER_STATE * capacity)))


def grow_space_time_state(state: SpaceTimeState, spec: SpaceTimeSpec) -> SpaceTimeState:
    """``state`` with room for twice its states (at most ``spec.max_states``) and twice its
    heap entries, whichever :func:`space_time_chunk` found short; the table is rebuilt."""
    stored, heap_size = int(state.counters[STORED]), int(state.counters[HEAP_SIZE])
    capacity, heap_capacity = state.key.shape[0], state.heap_f.shape[0]
    moves = spec.branching
    if stored + moves > capacity:
        capacity = min(2 * capacity, spec.max_states)
        key = resized(state.key, capacity, stored)
        state = state._replace(key=key, g=resized(state.g, capacity, stored),
                               time=resized(state.time, capacity, stored),
                               parent=resized(state.parent, capacity, stored),
                               closed=resized(state.closed, capacity, stored),
                               table=_rebuilt_table(key, stored, _table_slots(capacity)))
    if heap_size + moves + 1 > heap_capacity:
        heap_capacity *= 2
        state = state._replace(heap_f=resized(state.heap_f, heap_capacity, heap_size),
                               heap_tie=resized(state.heap_tie, heap_capacity, heap_size),
                               heap_item=resized(state.heap_item, heap_capacity, heap_size))
    return state


@njit(cache=True, inline="always")
def _hash_slot(key: int, mask: int) -> int:
    mixed = np.uint64(key) * np.uint64(0x9E3779B97F4A7C15)
    mixed ^= mixed >> np.uint64(31)
    return np.int64(mixed & np.uint64(mask))


@njit(cache=True, inline="always")
def _find(table: np.ndarray, keys: np.ndarray, key: int) -> int:
    """The state with ``key``, or −1 − (the empty slot where it would go)."""
    mask = table.shape[0] - 1
    slot = _hash_slot(key, mask)
    while True:
        state = table[slot]
        if state < 0:
            return -1 - slot
        if keys[state] == key:
            return state
        slot = (slot + 1) & mask


@njit(cache=True)
def _rebuilt_table(keys: np.ndarray, count: int, slots: int) -> np.ndarray:
    table = np.full(slots, -1, dtype=np.int32)
    for state in range(count):
        table[-1 - _find(table, keys, keys[state])] = state
    return table


@njit(cache=True, inline="always")
def push_open(st: SpaceTimeState, f: float, tie: float, item: int) -> None:
    """Queue ``item`` by (f, tie) on a search state's open list (its ``heap_*`` arrays, its
    size in ``counters[HEAP_SIZE]``; the safe-interval search's state has the same)."""
    size = st.counters[HEAP_SIZE]
    sift_up(st.heap_f, st.heap_tie, st.heap_item, size, f, tie, item)
    st.counters[HEAP_SIZE] = size + 1


@njit(cache=True, inline="always")
def pop_open(st: SpaceTimeState) -> None:
    """Drop the top of a search state's open list (:func:`push_open`)."""
    size = st.counters[HEAP_SIZE] - 1
    st.counters[HEAP_SIZE] = size
    if size > 0:
        sift_down(st.heap_f, st.heap_tie, st.heap_item, size)


@njit(cache=True)
def _store(st: SpaceTimeState, slot: int, key: int, g: float, t: float, parent: int) -> int:
    """A new open state in the empty table ``slot``; returns its index."""
    state = st.counters[STORED]
    st.key[state] = key
    st.g[state] = g
    st.time[state] = t
    st.parent[state] = parent
    st.closed[state] = False
    st.table[slot] = state
    st.counters[STORED] = state + 1
    return state


@njit(cache=True, inline="always")
def _corner_moves(spec: SpaceTimeSpec, corner: int, move: int) -> tuple[int, int]:
    """Bounds in ``spec.corner_next`` / ``corner_cost`` of the corner states table move
    ``move`` leads to from corner state ``corner``."""
    at = corner * spec.corner_moves + move
    return spec.corner_first[at], spec.corner_first[at + 1]


@njit(cache=True)
def begin_space_time_search(spec: SpaceTimeSpec, st: SpaceTimeState) -> bool:
    """Store and open the first states: the start node at bucket 0, reached at ``t_start``
    after the start connector, in each corner state the connector leads to. False when that
    connector enters a core."""
    node = spec.start_node
    x, y, z = spec.xy[node, 0], spec.xy[node, 1], spec.node_z[node]
    g = (move_cost(spec.start[0], spec.start[1], spec.start[2], spec.t_origin, x, y,
                   z, spec.t_start, spec.fuel_weight, spec.climb_weight, spec.check_cores,
                   spec.uav_radius, spec.knot_start, spec.knots, spec.threat_params)
         if spec.t_start > spec.t_origin else 0.0) + spec.start_extra
    if not np.isfinite(g):
        return False
    lo, hi = _corner_moves(spec, 0, spec.neighbors.shape[1] + CORNER_START)
    for e in range(lo, hi):  # distinct corner states: each key is new
        key = node * spec.buckets * spec.corner_states + spec.corner_next[e]
        state = _store(st, -1 - _find(st.table, st.key, key), key, g, spec.t_start, -1)
        push_open(st, g + spec.cost_to_go[node], -g, state)
    return True


@njit(cache=True)
def _near_threats(spec: SpaceTimeSpec, st: SpaceTimeState, node: int, x: float, y: float,
                  z: float, t: float) -> int:
    """Copy the threats whose influence or core a move from ``node`` at (x, y, z) and ``t``
    may reach, in their order, into the state's ``near_*`` table; return how many. Only the
    threats the threat index lists for the node and time are looked at. A threat left out
    adds exactly zero to every such move's cost and cannot be entered (docs/model.md §4–5),
    so the costs on the smaller table are the same numbers. Of a near threat's knots only
    those that place it over such a move's times are copied (from
    :func:`~uavplan.world.threats.knot_scan_start` to
    :func:`~uavplan.world.threats.knot_window_end`)."""
    params = spec.threat_params
    index = spec.threat_index
    lo, hi = index_cell(index.node_bucket, index.offsets, index.buckets, index.t0, index.dt,
                        index.slices, node, t)
    count = 0
    st.near_knot_start[0] = 0
    for i in range(lo, hi):
        k = index.ids[i]
        scan = knot_scan_start(k, t, spec.knot_start, spec.knots)
        px, py, pz = threat_position_from(k, t, scan, spec.knot_start, spec.knots, params)
        radius = max(threat_radius(k, t, params), threat_radius(k, t + spec.move_time, params),
                     params[k, P_CORE] + spec.uav_radius + CORE_MARGIN)
        reach = radius + spec.move_reach + spec.threat_speed[k] * spec.move_time
        if norm3(x - px, y - py, height_offset(k, z, pz, params)) > reach * (1.0 + 1e-9) + 1e-9:
            continue
        stop = knot_window_end(k, t + spec.move_time, spec.knot_start, spec.knots)
        start = st.near_knot_start[count]
        st.near_knots[start:start + stop - scan] = spec.knots[scan:stop]
        st.near_params[count] = params[k]
        count += 1
        st.near_knot_start[count] = start + stop - scan
    return count


@njit(cache=True)
def _expand(spec: SpaceTimeSpec, st: SpaceTimeState, state: int) -> None:
    """Close ``state``, push its terminal label if it is the goal node, and relax its moves."""
    st.closed[state] = True
    st.counters[EXPANDED] += 1
    cell = st.key[state] // spec.corner_states
    corner = st.key[state] - cell * spec.corner_states
    node = cell // spec.buckets
    k = cell - node * spec.buckets
    t0, g0 = st.time[state], st.g[state]
    x0, y0, z0 = spec.xy[node, 0], spec.xy[node, 1], spec.node_z[node]
    params = spec.threat_params
    moves = spec.neighbors.shape[1]
    if node == spec.goal_node:
        end = g0 + (move_cost(x0, y0, z0, t0, spec.goal[0], spec.goal[1],
                              spec.goal[2], t0 + spec.t_goal, spec.fuel_weight,
                              spec.climb_weight, spec.check_cores, spec.uav_radius,
                              spec.knot_start, spec.knots, params)
                    if spec.t_goal > 0.0 else 0.0) + spec.goal_extra
        end += _goal_corner(spec, corner)
        if np.isfinite(end):
            push_open(st, end, _arrival_tie(spec, t0 + spec.t_goal, 3.0), -1 - state)
            if end < st.incumbent[0]:
                st.incumbent[0] = end
                st.counters[INCUMBENT] = state
    near = _near_threats(spec, st, node, x0, y0, z0, t0)
    knot_start = st.near_knot_start[:near + 1]
    knots = st.near_knots[:knot_start[near]]
    near_params = st.near_params[:near]
    for d in range(moves + (1 if spec.wait_dt > 0.0 else 0)):
        j = node if d == moves else spec.neighbors[node, d]
        if j < 0 or not np.isfinite(spec.cost_to_go[j]):
            continue
        t1 = t0 + (spec.wait_dt if d == moves else spec.step_dt[d])
        k1 = _bucket_after(spec, k, t1)
        if k1 < 0:
            continue
        lo, hi = _corner_moves(spec, corner, moves + CORNER_WAIT if d == moves else d)
        first_key = (j * spec.buckets + k1) * spec.corner_states
        cost = np.inf
        priced = False
        for e in range(lo, hi):
            key = first_key + spec.corner_next[e]
            found = _find(st.table, st.key, key)
            if found >= 0 and st.closed[found]:
                continue
            if not priced:
                cost = _step_cost(spec, node, d, j, t0, t1, g0, near, knot_start, knots,
                                  near_params)
                priced = True
            _relax(spec, st, state, found, key, j, cost + spec.corner_cost[e], t1)


@njit(cache=True, inline="always")
def _step_cost(spec: SpaceTimeSpec, node: int, d: int, j: int, t0: float, t1: float,
               g0: float, near: int, knot_start: np.ndarray, knots: np.ndarray,
               near_params: np.ndarray) -> float:
    """The cost of a label reached from ``node`` (cost ``g0`` at ``t0``) by lattice move
    ``d`` to ``j`` at ``t1``, or by a wait in place (``d`` = the lattice's move count): the
    move's or wait's cost (inf into a core), its extras, the threats of the ``near`` table
    only (none near: the fuel alone, or nothing for a wait)."""
    x0, y0, z0 = spec.xy[node, 0], spec.xy[node, 1], spec.node_z[node]
    if d == spec.neighbors.shape[1]:
        cost = g0 + (wait_cost(x0, y0, z0, t0, t1, spec.speed, spec.check_cores,
                               spec.uav_radius, knot_start, knots, near_params)
                     if near else 0.0) + spec.hover_weight * spec.wait_dt
        return cost + spec.wait_extra[node] if spec.with_extras else cost
    x1, y1, z1 = spec.xy[j, 0], spec.xy[j, 1], spec.node_z[j]
    cost = g0 + (move_cost(x0, y0, z0, t0, x1, y1, z1, t1, spec.fuel_weight,
                           spec.climb_weight, spec.check_cores, spec.uav_radius, knot_start,
                           knots, near_params)
                 if near else spec.fuel_weight * (norm3(x1 - x0, y1 - y0, z1 - z0)
                                                  + spec.climb_weight * max(0.0, z1 - z0)))
    return cost + spec.move_extra[node, d] if spec.with_extras else cost


#: Scale of the open list's ties that put earlier arrivals first (:func:`_arrival_tie`): far
#: below every label's −g.
_ARRIVAL_TIE = -1e300


@njit(cache=True, inline="always")
def _arrival_tie(spec: SpaceTimeSpec, arrival: float, level: float) -> float:
    """The open list's tie of a label at the goal node (``level`` 1) or a terminal label at D
    (``level`` 3) arriving at ``arrival``: (level, level + 1] × :data:`_ARRIVAL_TIE`, so that
    terminal labels go before labels at the goal node, those before every other label of
    their f, and within each the earliest arrival (counted from the start, so that the order
    keeps its resolution at any start time) first. Ties reorder only labels of one f, so the
    search stays exact; but a UAV that may hover at no cost has many optimal paths, all but
    one waiting for nothing, and this takes the one that does not."""
    since = max(0.0, arrival - spec.t_origin)
    return _ARRIVAL_TIE * (level + 1.0 - since / (1.0 + since))


@njit(cache=True, inline="always")
def _goal_corner(spec: SpaceTimeSpec, corner: int) -> float:
    """What the goal connector's corner charges from corner state ``corner``, at the least
    over the corner states a path may end in (inf: none, a promise left unkept)."""
    lo, hi = _corner_moves(spec, corner, spec.neighbors.shape[1] + CORNER_GOAL)
    best = np.inf
    for e in range(lo, hi):
        if spec.corner_terminal[spec.corner_next[e]]:
            best = min(best, spec.corner_cost[e])
    return best


@njit(cache=True, inline="always")
def _bucket_after(spec: SpaceTimeSpec, k: int, t1: float) -> int:
    """The bucket of a label reached at ``t1`` from a state in bucket ``k`` (at least one
    more; 0 in a ``timeless`` search), −1 when it lies past the horizon."""
    if spec.timeless:
        return 0
    k1 = max(round((t1 - spec.t_start) / spec.bucket), k + 1)
    return -1 if k1 >= spec.buckets else k1


@njit(cache=True, inline="always")
def _relax(spec: SpaceTimeSpec, st: SpaceTimeState, state: int, found: int, key: int, j: int,
           cost: float, t1: float) -> None:
    """Store or improve the label (node ``j``, ``key``) reached from ``state`` at ``cost`` and
    time ``t1`` and open it (``found``: its slot, or −1 − the free hash slot where it is new);
    an infinite cost (a core entered) is no label."""
    if found < 0:
        if not np.isfinite(cost):
            return
        found = _store(st, -1 - found, key, cost, t1, state)
    elif cost < st.g[found]:
        st.g[found] = cost
        st.time[found] = t1
        st.parent[found] = state
    else:
        return
    push_open(st, cost + spec.cost_to_go[j],
              _arrival_tie(spec, t1, 1.0) if j == spec.goal_node else -cost, found)


@njit(cache=True)
def open_bound(st: SpaceTimeState) -> float:
    """The smallest f on the open list after dropping closed entries from its top: a lower
    bound on the optimum (inf when the list is empty)."""
    while st.counters[HEAP_SIZE] > 0:
        item = st.heap_item[0]
        if item < 0 or not st.closed[item]:
            return st.heap_f[0]
        pop_open(st)
    return np.inf


@njit(cache=True)
def space_time_chunk(spec: SpaceTimeSpec, st: SpaceTimeState, budget: int) -> int:
    """Up to ``budget`` expansions of the space-time A* (docs/model.md §9); returns why it stopped.

    A state (node, bucket, corner state) has bucket = round((t − t_start) / ``bucket``), at
    least one more than its parent's, below ``buckets`` (0 in a ``timeless`` search); it keeps
    the exact time of its best label. With durations that are multiples of ``bucket``
    (``time_model: step``), or timeless, the search is exact. The
    heuristic ``cost_to_go`` (w_F × the lattice distance to the goal) is consistent, so a state
    is closed with its best cost. Reaching D is a terminal label carrying the goal connector's
    cost, so the first terminal on top of the heap is optimal: ``FOUND`` leaves its state in
    ``counters[INCUMBENT]`` and its cost in ``incumbent``.
    """
    c = st.counters
    for _ in range(budget):
        if not np.isfinite(open_bound(st)):
            return EXHAUSTED
        item = st.heap_item[0]
        if item < 0:
            c[INCUMBENT] = -1 - item
            st.incumbent[0] = st.heap_f[0]
            return FOUND
        moves = spec.branching
        if c[STORED] + moves > spec.max_states:
            return STATE_LIMIT
        if c[STORED] + moves > st.key.shape[0] or c[HEAP_SIZE] + moves + 1 > st.heap_f.shape[0]:
            return FULL
        pop_open(st)
        _expand(spec, st, item)
    return PAUSED


@njit(cache=True)
def space_time_nodes(spec: SpaceTimeSpec, st: SpaceTimeState, state: int) -> np.ndarray:
    """Lattice nodes from the first state to ``state`` along the parents."""
    return st.key[parent_chain(st.parent, state)] // (spec.buckets * spec.corner_states)
