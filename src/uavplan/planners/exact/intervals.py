"""Compiled safe-interval search (SIPP; Phillips & Likhachev 2011) on the planning lattice.

A node's safe intervals are the maximal times in which a UAV standing there is outside every
mobile core (plus uav.radius and the search's margin), found in closed form: each threat moves
linearly between its knots (and at its velocities before the first and after the last), so on
each piece the squared distance to the node is a quadratic in t, and the times it is at most
the core's are one interval per piece. The search state is (node, interval) with its earliest
arrival time; from one it departs as early as the move allows: at the arrival, or later by
waiting in place (a UAV that can hover) within the interval, in steps of ``departure_step``
until the exact move check (:func:`~uavplan.world.threats.first_core_entered`) passes and the
arrival falls in an interval of the next node, then back by bisection to the first clear
departure after the last blocked one. Intervals are computed the first time a node is
reached, into flat arrays that grow between chunks of expansions, as the space-time search's do.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from uavplan.jit import njit
from uavplan.planners.exact.kernels import (
    EXPANDED,
    FOUND,
    HEAP_SIZE,
    pop_open,
    push_open,
    resized,
)
from uavplan.planners.lattice_search import CORE_MARGIN
from uavplan.world.threats import (
    P_CORE,
    P_FROM,
    P_HAS_Z,
    P_UNTIL,
    P_VAX,
    P_VAY,
    P_VAZ,
    P_VBX,
    P_VBY,
    P_VBZ,
    segment_comes_within,
)

__all__ = ["EXHAUSTED", "FULL", "GOAL", "PAUSED", "IntervalSpec", "IntervalState",
           "begin_interval_search", "grow_interval_state", "interval_chunk",
           "new_interval_state", "safe_intervals", "threat_boxes", "unsafe_windows"]

#: What :func:`interval_chunk` returns besides FOUND: the open list ran empty; the expansion
#: budget is used up; the arrays must grow before the next expansion.
EXHAUSTED, PAUSED, FULL = 1, 2, 3
#: Slots of :attr:`IntervalState.counters` besides EXPANDED and HEAP_SIZE: intervals stored,
#: the goal state found, and the room the next expansion needs when the arrays are full.
STORED, GOAL, NEEDED = 3, 4, 5
#: Room kept for the labels an expansion adds besides a neighbour's intervals: the state
#: queued again, the goal's terminal label and a last interval.
_RESERVE = 4
#: Seconds by which every unsafe window is widened on both sides, far above the rounding of
#: its roots: a wait the intervals allow never touches a core the exact checks would find.
_WIDEN = 1e-9


class IntervalSpec(NamedTuple):
    """The safe-interval problem, fixed for one search. ``cost_to_go`` is a lower bound on
    the seconds from each node to the goal point (inf where it cannot be reached); ``start``
    and ``goal`` are [x, y, z] and ``node_z`` the nodes' altitudes (0 on a plane);
    ``t_first`` is when the UAV reaches the start node and ``t_goal`` the connector's
    duration from the goal node; ``t_end`` closes the last interval. ``can_wait`` is whether
    the UAV may hover, ``departure_step`` how far a blocked departure is put off each try."""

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
    t_first: float
    t_goal: float
    t_end: float
    uav_radius: float
    knot_start: np.ndarray
    knots: np.ndarray
    threat_params: np.ndarray
    threat_boxes: np.ndarray
    can_wait: bool
    departure_step: float


class IntervalState(NamedTuple):
    """The intervals met so far and the open list. Interval ``s`` belongs to ``node[s]`` and
    spans [``lo[s]``, ``hi[s]``]; ``arrival[s]`` is its earliest arrival (inf before one),
    ``departure[s]`` when the UAV left its ``parent`` interval to reach it, ``closed`` its
    flag. ``first[n]`` is node n's first interval and ``count[n]`` how many it has (−1: not
    computed). ``window`` is room for one node's unsafe windows. ``goal_departure[0]`` is when
    the UAV leaves the goal node for the goal point."""

    node: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    arrival: np.ndarray
    departure: np.ndarray
    parent: np.ndarray
    closed: np.ndarray
    first: np.ndarray
    count: np.ndarray
    heap_f: np.ndarray
    heap_tie: np.ndarray
    heap_item: np.ndarray
    counters: np.ndarray
    window: np.ndarray
    goal_departure: np.ndarray


@njit(cache=True)
def _piece_window(rx: float, ry: float, rz: float, vx: float, vy: float, vz: float,
                  length: float, reach: float) -> tuple[float, float]:
    """The part [s0, s1] of s ∈ [0, length] in which |r + v s| ≤ reach (s0 > s1: none)."""
    a = vx * vx + vy * vy + vz * vz
    b = 2.0 * (rx * vx + ry * vy + rz * vz)
    c = rx * rx + ry * ry + rz * rz - reach * reach
    if a <= 0.0:
        return (0.0, length) if c <= 0.0 else (1.0, 0.0)
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return 1.0, 0.0
    root = math.sqrt(disc)
    return max(0.0, (-b - root) / (2.0 * a)), min(length, (-b + root) / (2.0 * a))


def threat_boxes(knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray
                 ) -> np.ndarray:
    """(n, 6): the box (x, y, z minimum, then maximum) each threat never leaves, its knots'
    when it holds still before the first and after the last, unbounded when it moves on (a
    column's z is unbounded: distances to it are horizontal)."""
    boxes = np.empty((params.shape[0], 6))
    for k in range(params.shape[0]):
        rows = knots[knot_start[k]:knot_start[k + 1], 1:]
        boxes[k, :3], boxes[k, 3:] = rows.min(axis=0), rows.max(axis=0)
        if np.any(params[k, [P_VBX, P_VBY, P_VBZ, P_VAX, P_VAY, P_VAZ]] != 0.0):
            boxes[k] = [-np.inf] * 3 + [np.inf] * 3
        if params[k, P_HAS_Z] == 0.0:
            boxes[k, 2], boxes[k, 5] = -np.inf, np.inf
    return boxes


@njit(cache=True, inline="always")
def _outside_box(x: float, y: float, z: float, box: np.ndarray, reach: float) -> bool:
    """Whether (x, y, z) is farther than ``reach`` from the box along some axis."""
    return (x < box[0] - reach or x > box[3] + reach or y < box[1] - reach
            or y > box[4] + reach or z < box[2] - reach or z > box[5] + reach)


@njit(cache=True)
def unsafe_windows(x: float, y: float, z: float, lo: float, hi: float, uav_radius: float,
                   knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray,
                   boxes: np.ndarray, out: np.ndarray) -> int:
    """Write into ``out`` the windows of [lo, hi] in which a UAV standing at (x, y, z) is
    within some core plus ``uav_radius`` and the margin (each piece of each threat's motion
    in its active window: before its first knot, between knots, after its last knot; a threat
    whose box, :func:`threat_boxes`, is out of reach is skipped whole); return how many
    (unsorted, possibly overlapping)."""
    count = 0
    for k in range(params.shape[0]):
        reach = params[k, P_CORE] + uav_radius
        if reach <= 0.0:
            continue
        reach += CORE_MARGIN
        if _outside_box(x, y, z, boxes[k], reach):
            continue
        start, stop = max(lo, params[k, P_FROM]), min(hi, params[k, P_UNTIL])
        first, last = knot_start[k], knot_start[k + 1] - 1
        height = params[k, P_HAS_Z]
        for piece in range(last - first + 2):
            if piece == 0:
                a, b = -math.inf, knots[first, 0]
                px, py, pz, pt = knots[first, 1], knots[first, 2], knots[first, 3], b
                vx, vy, vz = params[k, P_VBX], params[k, P_VBY], params[k, P_VBZ]
            elif piece == last - first + 1:
                a, b = knots[last, 0], math.inf
                px, py, pz, pt = knots[last, 1], knots[last, 2], knots[last, 3], a
                vx, vy, vz = params[k, P_VAX], params[k, P_VAY], params[k, P_VAZ]
            else:
                i = first + piece - 1
                a, b = knots[i, 0], knots[i + 1, 0]
                span = b - a
                px, py, pz, pt = knots[i, 1], knots[i, 2], knots[i, 3], a
                vx = (knots[i + 1, 1] - px) / span
                vy = (knots[i + 1, 2] - py) / span
                vz = (knots[i + 1, 3] - pz) / span
            a, b = max(a, start), min(b, stop)
            if a > b:
                continue
            rx = px + vx * (a - pt) - x
            ry = py + vy * (a - pt) - y
            rz = (pz + vz * (a - pt) - z) * height
            s0, s1 = _piece_window(rx, ry, rz, vx, vy, vz * height, b - a, reach)
            if s0 <= s1:
                out[count, 0] = a + s0 - _WIDEN
                out[count, 1] = a + s1 + _WIDEN
                count += 1
    return count


@njit(cache=True)
def safe_intervals(windows: np.ndarray, count: int, lo: float, hi: float) -> np.ndarray:
    """The maximal intervals of [lo, hi] outside the first ``count`` ``windows``, in time
    order, as rows (start, end)."""
    order = np.argsort(windows[:count, 0])
    out = np.empty((count + 1, 2))
    found = 0
    free_from = lo
    for j in order:
        a, b = windows[j, 0], windows[j, 1]
        if b < free_from:
            continue
        if a > free_from:
            out[found, 0] = free_from
            out[found, 1] = min(a, hi)
            found += 1
        free_from = max(free_from, b)
        if free_from > hi:
            break
    if free_from <= hi:
        out[found, 0] = free_from
        out[found, 1] = hi
        found += 1
    return out[:found]


def new_interval_state(spec: IntervalSpec, capacity: int = 1 << 14) -> IntervalState:
    """Empty arrays for ``capacity`` intervals and heap entries, no node's intervals known
    (they grow as the search needs, :func:`grow_interval_state`)."""
    nodes = spec.neighbors.shape[0]
    windows = spec.threat_params.shape[0] + spec.knots.shape[0] + 1
    return IntervalState(
        node=np.empty(capacity, np.int64), lo=np.empty(capacity), hi=np.empty(capacity),
        arrival=np.empty(capacity), departure=np.empty(capacity),
        parent=np.empty(capacity, np.int64), closed=np.empty(capacity, np.bool_),
        first=np.full(nodes, -1, np.int64), count=np.full(nodes, -1, np.int64),
        heap_f=np.empty(capacity), heap_tie=np.empty(capacity),
        heap_item=np.empty(capacity, np.int64), counters=np.zeros(6, np.int64),
        window=np.empty((windows, 2)), goal_departure=np.full(1, np.inf))


def grow_interval_state(state: IntervalState) -> IntervalState:
    """``state`` with twice the room, and at least the room the next expansion needs."""
    size = 2 * state.node.shape[0] + int(state.counters[NEEDED])
    stored = int(state.counters[STORED])
    queued = int(state.counters[HEAP_SIZE])
    return state._replace(
        node=resized(state.node, size, stored), lo=resized(state.lo, size, stored),
        hi=resized(state.hi, size, stored), arrival=resized(state.arrival, size, stored),
        departure=resized(state.departure, size, stored),
        parent=resized(state.parent, size, stored), closed=resized(state.closed, size, stored),
        heap_f=resized(state.heap_f, size, queued), heap_tie=resized(state.heap_tie, size, queued),
        heap_item=resized(state.heap_item, size, queued))


@njit(cache=True)
def _intervals_of(spec: IntervalSpec, st: IntervalState, node: int) -> tuple[int, int]:
    """Node ``node``'s intervals (first index, count), computed on first use; count −1 when
    the arrays have no room for them (``counters[NEEDED]`` says how much room)."""
    if st.count[node] < 0:
        count = unsafe_windows(spec.xy[node, 0], spec.xy[node, 1], spec.node_z[node],
                               spec.t_first, spec.t_end, spec.uav_radius, spec.knot_start,
                               spec.knots, spec.threat_params, spec.threat_boxes, st.window)
        need = count + _RESERVE
        if st.node.shape[0] - st.counters[STORED] < need:
            st.counters[NEEDED] = need
            return 0, -1
        free = safe_intervals(st.window, count, spec.t_first, spec.t_end)
        first = st.counters[STORED]
        for j in range(free.shape[0]):
            s = first + j
            st.node[s] = node
            st.lo[s] = free[j, 0]
            st.hi[s] = free[j, 1]
            st.arrival[s] = np.inf
            st.departure[s] = np.inf
            st.parent[s] = -1
            st.closed[s] = False
        st.counters[STORED] = first + free.shape[0]
        st.first[node] = first
        st.count[node] = free.shape[0]
    return st.first[node], st.count[node]


@njit(cache=True)
def _move_is_clear(spec: IntervalSpec, x0: float, y0: float, z0: float, t0: float, x1: float,
                   y1: float, z1: float, t1: float) -> bool:
    """Whether the straight move enters no core (plus uav.radius and the margin): the test
    of :func:`~uavplan.world.threats.first_core_entered`, on the threats whose box
    (:func:`threat_boxes`) the move's comes within reach of."""
    params = spec.threat_params
    for k in range(params.shape[0]):
        reach = params[k, P_CORE] + spec.uav_radius
        if reach <= 0.0:
            continue
        reach += CORE_MARGIN
        box = spec.threat_boxes[k]
        if (max(x0, x1) < box[0] - reach or min(x0, x1) > box[3] + reach
                or max(y0, y1) < box[1] - reach or min(y0, y1) > box[4] + reach
                or max(z0, z1) < box[2] - reach or min(z0, z1) > box[5] + reach):
            continue
        if segment_comes_within(x0, y0, z0, t0, x1, y1, z1, t1, k, spec.knot_start,
                                spec.knots, params, reach):
            return False
    return True


@njit(cache=True)
def begin_interval_search(spec: IntervalSpec, st: IntervalState) -> bool:
    """Open the start node's interval that holds the arrival there (False: none does, or the
    connector from the start point enters a core)."""
    if not _move_is_clear(spec, spec.start[0], spec.start[1], spec.start[2], spec.t_origin,
                          spec.xy[spec.start_node, 0], spec.xy[spec.start_node, 1],
                          spec.node_z[spec.start_node], spec.t_first):
        return False
    first, count = _intervals_of(spec, st, spec.start_node)
    for s in range(first, first + count):
        if st.lo[s] <= spec.t_first <= st.hi[s]:
            st.arrival[s] = spec.t_first
            push_open(st, spec.t_first + spec.cost_to_go[spec.start_node], -spec.t_first, s)
            return True
    return False


@njit(cache=True)
def _earliest_departure(spec: IntervalSpec, x0: float, y0: float, z0: float, ready: float,
                        leave_by: float, x1: float, y1: float, z1: float, duration: float,
                        arrive_from: float, arrive_by: float) -> float:
    """The earliest departure t ≥ ``ready`` (= ``ready`` without waiting) at most
    ``leave_by`` whose move of ``duration`` is clear of every core and arrives within
    [``arrive_from``, ``arrive_by``]; inf when none."""
    earliest = max(ready, arrive_from - duration) if spec.can_wait else ready
    depart, step, tries = earliest, spec.departure_step, 0
    while depart <= leave_by and depart + duration <= arrive_by:
        if depart + duration >= arrive_from and _move_is_clear(
                spec, x0, y0, z0, depart, x1, y1, z1, depart + duration):
            if depart == earliest:
                return depart
            return _first_clear(spec, x0, y0, z0, x1, y1, z1, duration,
                                max(earliest, depart - step), depart)
        if not spec.can_wait:
            break
        tries += 1
        if tries > _FINE_TRIES:
            step *= 2.0
        depart += step
    return np.inf


#: Departures tried ``departure_step`` apart before the steps double: a move blocked for good
#: (a threat parked across it) costs a few dozen checks, not one per step to the horizon.
_FINE_TRIES = 64


#: Halvings of a departure step in :func:`_first_clear`: a step of 1 s to about 1e-12 s.
_HALVINGS = 40


@njit(cache=True)
def _first_clear(spec: IntervalSpec, x0: float, y0: float, z0: float, x1: float, y1: float,
                 z1: float, duration: float, blocked: float, clear: float) -> float:
    """The first clear departure between ``blocked`` (a core blocks the move then) and
    ``clear`` (it does not), by bisection: the exact time a threat's passage opens the move,
    to about 1e-12 of a departure step."""
    for _ in range(_HALVINGS):
        middle = 0.5 * (blocked + clear)
        if middle <= blocked or middle >= clear:
            break
        if _move_is_clear(spec, x0, y0, z0, middle, x1, y1, z1, middle + duration):
            clear = middle
        else:
            blocked = middle
    return clear


@njit(cache=True)
def _expand(spec: IntervalSpec, st: IntervalState, s: int) -> bool:
    """Close interval ``s``; queue the goal point from the goal node, and the earliest
    arrival in every interval of every neighbour. False, with ``s`` open and queued again,
    when a neighbour's intervals do not fit: the arrays grow and ``s`` is expanded again
    (what it had queued stays right)."""
    st.closed[s] = True
    st.counters[EXPANDED] += 1
    node, ready, leave_by = st.node[s], st.arrival[s], st.hi[s]
    x0, y0, z0 = spec.xy[node, 0], spec.xy[node, 1], spec.node_z[node]
    if node == spec.goal_node:
        depart = _earliest_departure(spec, x0, y0, z0, ready, leave_by, spec.goal[0],
                                     spec.goal[1], spec.goal[2], spec.t_goal, -np.inf, np.inf)
        if np.isfinite(depart) and depart < st.goal_departure[0]:
            st.goal_departure[0] = depart
            st.counters[GOAL] = s
            push_open(st, depart + spec.t_goal, -np.inf, -1 - s)
    for d in range(spec.neighbors.shape[1]):
        j = spec.neighbors[node, d]
        if j < 0 or not np.isfinite(spec.cost_to_go[j]):
            continue
        duration = spec.step_dt[d]
        x1, y1, z1 = spec.xy[j, 0], spec.xy[j, 1], spec.node_z[j]
        first, count = _intervals_of(spec, st, j)
        if count >= 0 and st.heap_f.shape[0] - st.counters[HEAP_SIZE] < count + _RESERVE:
            st.counters[NEEDED] = count + _RESERVE
            count = -1
        if count < 0:
            st.closed[s] = False
            st.counters[EXPANDED] -= 1
            push_open(st, ready + spec.cost_to_go[node], -ready, s)
            return False
        for u in range(first, first + count):
            if st.lo[u] > leave_by + duration:
                break
            if st.closed[u] or st.hi[u] < ready + duration:
                continue
            depart = _earliest_departure(spec, x0, y0, z0, ready, leave_by, x1, y1, z1,
                                         duration, st.lo[u], st.hi[u])
            arrive = depart + duration
            if arrive < st.arrival[u]:
                st.arrival[u] = arrive
                st.departure[u] = depart
                st.parent[u] = s
                push_open(st, arrive + spec.cost_to_go[j], -arrive, u)
    return True


@njit(cache=True)
def interval_chunk(spec: IntervalSpec, st: IntervalState, budget: int) -> int:
    """Run up to ``budget`` expansions: FOUND when the earliest arrival at the goal point is
    on top of the open list, EXHAUSTED when the list runs empty, PAUSED when the budget is
    used, FULL when the arrays need room for the next expansion."""
    for _ in range(budget):
        while st.counters[HEAP_SIZE] > 0:
            item = st.heap_item[0]
            if item < 0:
                return FOUND
            if not st.closed[item] and -st.heap_tie[0] == st.arrival[item]:
                break
            pop_open(st)  # a stale or closed entry
        if st.counters[HEAP_SIZE] == 0:
            return EXHAUSTED
        if st.heap_f.shape[0] - st.counters[HEAP_SIZE] < _RESERVE:
            st.counters[NEEDED] = _RESERVE
            return FULL
        item = st.heap_item[0]
        pop_open(st)
        if not _expand(spec, st, item):
            return FULL
    return PAUSED
