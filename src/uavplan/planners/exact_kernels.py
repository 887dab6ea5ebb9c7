"""Compiled exact searches: A* on the lattice and A* on the time-expanded lattice (MODEL.md §9).

Both use one binary heap keyed by (f, h): lowest f first, ties to the lower h (the deeper
label), with lazy deletion of stale entries.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uavplan.evaluate import subpath_threat_cost
from uavplan.planners.kernels import CORE_MARGIN
from uavplan.threats import first_core_entered

__all__ = ["astar_lattice", "octile_heuristic", "space_time_astar"]


@njit(cache=True)
def _grow(array: np.ndarray) -> np.ndarray:
    bigger = np.empty(2 * array.shape[0], dtype=array.dtype)
    bigger[: array.shape[0]] = array
    return bigger


@njit(cache=True, inline="always")
def _sift_up(keys: np.ndarray, ties: np.ndarray, items: np.ndarray, i: int, key: float,
             tie: float, item: int) -> None:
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
def _sift_down(keys: np.ndarray, ties: np.ndarray, items: np.ndarray, size: int) -> None:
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
def octile_heuristic(node: int, goal: int, ncols: int, spacing: float) -> float:
    """Octile distance between two lattice nodes: h (max + (√2 − 1) min) of |Δcol|, |Δrow|."""
    dx = abs(node % ncols - goal % ncols)
    dy = abs(node // ncols - goal // ncols)
    return spacing * (max(dx, dy) + (math.sqrt(2.0) - 1.0) * min(dx, dy))


@njit(cache=True)
def astar_lattice(neighbors: np.ndarray, step_len: np.ndarray, ncols: int, spacing: float,
                  start: int, goal: int) -> tuple[float, np.ndarray, int]:
    """Shortest lattice path start → goal with the octile heuristic.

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
    h0 = octile_heuristic(start, goal, ncols, spacing)
    keys[0], ties[0], items[0] = h0, h0, start
    size = 1
    expanded = 0
    while size > 0:
        node = items[0]
        size -= 1
        if size > 0:
            _sift_down(keys, ties, items, size)
        if closed[node]:
            continue
        closed[node] = True
        expanded += 1
        if node == goal:
            break
        for d in range(8):
            j = neighbors[node, d]
            if j < 0 or closed[j]:
                continue
            cost = g[node] + step_len[d]
            if cost < g[j]:
                g[j] = cost
                parent[j] = node
                h = octile_heuristic(j, goal, ncols, spacing)
                if size == keys.shape[0]:
                    keys, ties, items = _grow(keys), _grow(ties), _grow(items)
                _sift_up(keys, ties, items, size, cost + h, h, j)
                size += 1
    if not closed[goal]:
        return np.inf, np.zeros(0, dtype=np.int64), expanded
    count = 1
    node = goal
    while node != start:
        node = parent[node]
        count += 1
    path = np.empty(count, dtype=np.int64)
    node = goal
    for i in range(count - 1, -1, -1):
        path[i] = node
        node = parent[node]
    return g[goal], path, expanded


@njit(cache=True, inline="always")
def _move_cost(x0: float, y0: float, t0: float, x1: float, y1: float, t1: float,
               fuel_weight: float, check_cores: bool, uav_radius: float, knot_start: np.ndarray,
               knots: np.ndarray, params: np.ndarray) -> float:
    """I_T + I_F of one straight move at its times (eqs. 8–10), inf when it enters a core."""
    if check_cores and first_core_entered(x0, y0, t0, x1, y1, t1, uav_radius, CORE_MARGIN,
                                          knot_start, knots, params) >= 0:
        return np.inf
    return (fuel_weight * math.hypot(x1 - x0, y1 - y0)
            + subpath_threat_cost(x0, y0, t0, x1, y1, t1, knot_start, knots, params))


@njit(cache=True)
def space_time_astar(neighbors: np.ndarray, xy: np.ndarray, step_dt: np.ndarray,
                     start_node: int, goal_node: int, start: np.ndarray, goal: np.ndarray,
                     t_origin: float, t_start: float, t_goal: float, fuel_weight: float,
                     check_cores: bool,
                     uav_radius: float, knot_start: np.ndarray, knots: np.ndarray,
                     params: np.ndarray, bucket: float, buckets: int
                     ) -> tuple[float, np.ndarray, int]:
    """Minimum total cost I (eq. 8) from S to D over the time-expanded lattice.

    The UAV leaves S at ``t_origin`` and reaches the start node at ``t_start``. A state is
    (node, time bucket), bucket = round((t − t_start) / ``bucket``) < ``buckets``;
    each state keeps the exact time of its best label. With durations that are multiples of
    ``bucket`` (``time_model: step``) the search is exact. The heuristic w_F ‖j − D‖ is
    admissible and consistent. Reaching D is a terminal label: the goal connector's cost is
    added before it enters the heap, so the first terminal popped is optimal.

    Returns (cost, node path, states expanded); cost inf and an empty path when no path exists
    within the horizon.
    """
    n = neighbors.shape[0]
    states = n * buckets
    g = np.full(states, np.inf)
    label_t = np.zeros(states)
    parent = np.full(states, -1, dtype=np.int64)
    closed = np.zeros(states, dtype=np.bool_)
    keys = np.empty(4096)
    ties = np.empty(4096)
    items = np.empty(4096, dtype=np.int64)
    sx, sy = start[0], start[1]
    first = start_node * buckets
    g[first] = (_move_cost(sx, sy, t_origin, xy[start_node, 0], xy[start_node, 1], t_start,
                           fuel_weight, check_cores, uav_radius, knot_start, knots, params)
                if t_start > t_origin else 0.0)
    if not np.isfinite(g[first]):
        return np.inf, np.zeros(0, dtype=np.int64), 0
    label_t[first] = t_start
    h0 = fuel_weight * math.hypot(xy[start_node, 0] - goal[0], xy[start_node, 1] - goal[1])
    keys[0], ties[0], items[0] = g[first] + h0, h0, first
    size = 1
    expanded = 0
    best_terminal = np.inf
    terminal = -1
    while size > 0:
        item = items[0]
        key = keys[0]
        size -= 1
        if size > 0:
            _sift_down(keys, ties, items, size)
        if item >= states:  # a terminal label: state item − states reached D
            terminal = item - states
            best_terminal = key
            break
        if closed[item]:
            continue
        closed[item] = True
        expanded += 1
        node = item // buckets
        k = item % buckets
        t0 = label_t[item]
        x0, y0 = xy[node, 0], xy[node, 1]
        if node == goal_node:
            end = g[item] + (_move_cost(x0, y0, t0, goal[0], goal[1], t0 + t_goal, fuel_weight,
                                        check_cores, uav_radius, knot_start, knots, params)
                             if t_goal > 0.0 else 0.0)
            if np.isfinite(end):
                if size == keys.shape[0]:
                    keys, ties, items = _grow(keys), _grow(ties), _grow(items)
                _sift_up(keys, ties, items, size, end, -1.0, states + item)
                size += 1
        for d in range(8):
            j = neighbors[node, d]
            if j < 0:
                continue
            t1 = t0 + step_dt[d]
            k1 = round((t1 - t_start) / bucket)
            if k1 >= buckets:
                continue
            k1 = max(k1, k + 1)
            if k1 >= buckets:
                continue
            target = j * buckets + k1
            if closed[target]:
                continue
            cost = g[item] + _move_cost(x0, y0, t0, xy[j, 0], xy[j, 1], t1, fuel_weight,
                                        check_cores, uav_radius, knot_start, knots, params)
            if cost < g[target]:
                g[target] = cost
                label_t[target] = t1
                parent[target] = item
                h = fuel_weight * math.hypot(xy[j, 0] - goal[0], xy[j, 1] - goal[1])
                if size == keys.shape[0]:
                    keys, ties, items = _grow(keys), _grow(ties), _grow(items)
                _sift_up(keys, ties, items, size, cost + h, h, target)
                size += 1
    if terminal < 0:
        return np.inf, np.zeros(0, dtype=np.int64), expanded
    count = 1
    item = terminal
    while parent[item] >= 0:
        item = parent[item]
        count += 1
    path = np.empty(count, dtype=np.int64)
    item = terminal
    for i in range(count - 1, -1, -1):
        path[i] = item // buckets
        item = parent[item]
    return best_terminal, path, expanded
