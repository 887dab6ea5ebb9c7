"""The dense space-time search, kept only as the oracle of ``optimal``'s sparse one.

It allocates the whole time-expanded lattice (nodes × time buckets) up front and uses the
straight-line heuristic w_F ‖j − D‖: a different heuristic and different storage over the same
states, moves, costs and bucket rule, so the two must find the same optimum.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uavplan.planners.exact.kernels import SpaceTimeSpec, move_cost, resized, sift_down, sift_up

__all__ = ["dense_optimum"]


def dense_optimum(spec: SpaceTimeSpec) -> float:
    """Minimum total cost I of ``spec``'s problem by the dense search (inf when none)."""
    return _dense_space_time_astar(
        spec.neighbors, spec.xy, spec.step_dt, spec.start_node, spec.goal_node, spec.start,
        spec.goal, spec.t_origin, spec.t_start, spec.t_goal, spec.fuel_weight, spec.check_cores,
        spec.uav_radius, spec.knot_start, spec.knots, spec.threat_params, spec.bucket,
        spec.buckets)


@njit(cache=True)
def _push(keys: np.ndarray, ties: np.ndarray, items: np.ndarray, size: int, key: float,
          tie: float, item: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if size == keys.shape[0]:
        keys, ties, items = (resized(keys, 2 * size, size), resized(ties, 2 * size, size),
                             resized(items, 2 * size, size))
    sift_up(keys, ties, items, size, key, tie, item)
    return keys, ties, items


@njit(cache=True)
def _dense_space_time_astar(neighbors: np.ndarray, xy: np.ndarray, step_dt: np.ndarray,
                            start_node: int, goal_node: int, start: np.ndarray,
                            goal: np.ndarray, t_origin: float, t_start: float, t_goal: float,
                            fuel_weight: float, check_cores: bool, uav_radius: float,
                            knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray,
                            bucket: float, buckets: int) -> float:
    """A* over every state (node, bucket), bucket = round((t − t_start) / ``bucket``), at least
    one more than the parent's; ties to the lower h; the goal connector's cost enters a
    terminal label."""
    n = neighbors.shape[0]
    states = n * buckets
    g = np.full(states, np.inf)
    label_t = np.zeros(states)
    closed = np.zeros(states, dtype=np.bool_)
    keys = np.empty(4096)
    ties = np.empty(4096)
    items = np.empty(4096, dtype=np.int64)
    first = start_node * buckets
    g[first] = (move_cost(start[0], start[1], 0.0, t_origin, xy[start_node, 0],
                          xy[start_node, 1], 0.0, t_start, fuel_weight, 0.0, check_cores,
                          uav_radius, knot_start, knots, params)
                if t_start > t_origin else 0.0)
    if not np.isfinite(g[first]):
        return np.inf
    label_t[first] = t_start
    h0 = fuel_weight * math.hypot(xy[start_node, 0] - goal[0], xy[start_node, 1] - goal[1])
    keys[0], ties[0], items[0] = g[first] + h0, h0, first
    size = 1
    while size > 0:
        item = items[0]
        key = keys[0]
        size -= 1
        if size > 0:
            sift_down(keys, ties, items, size)
        if item >= states:
            return key
        if closed[item]:
            continue
        closed[item] = True
        node = item // buckets
        k = item % buckets
        t0 = label_t[item]
        x0, y0 = xy[node, 0], xy[node, 1]
        if node == goal_node:
            end = g[item] + (move_cost(x0, y0, 0.0, t0, goal[0], goal[1], 0.0, t0 + t_goal,
                                       fuel_weight, 0.0, check_cores, uav_radius, knot_start,
                                       knots, params)
                             if t_goal > 0.0 else 0.0)
            if np.isfinite(end):
                keys, ties, items = _push(keys, ties, items, size, end, -1.0, states + item)
                size += 1
        for d in range(8):
            j = neighbors[node, d]
            if j < 0:
                continue
            t1 = t0 + step_dt[d]
            k1 = max(round((t1 - t_start) / bucket), k + 1)
            if k1 >= buckets:
                continue
            target = j * buckets + k1
            if closed[target]:
                continue
            cost = g[item] + move_cost(x0, y0, 0.0, t0, xy[j, 0], xy[j, 1], 0.0, t1,
                                       fuel_weight, 0.0, check_cores, uav_radius, knot_start,
                                       knots, params)
            if cost < g[target]:
                g[target] = cost
                label_t[target] = t1
                h = fuel_weight * math.hypot(xy[j, 0] - goal[0], xy[j, 1] - goal[1])
                keys, ties, items = _push(keys, ties, items, size, cost + h, h, target)
                size += 1
    return np.inf
