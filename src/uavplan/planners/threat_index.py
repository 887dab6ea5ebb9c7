"""Which mobile threats can matter to a lattice move, by time slice and region: the index the
colony's walk and the exact search share, built once per run, so that a step or an expansion
looks at the few threats near it and not at every threat (docs/model.md §4)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from uavplan.jit import njit, step_kernel
from uavplan.planners.lattice_search import CORE_MARGIN
from uavplan.world.threats import (
    P_CORE,
    first_knot_after,
    knot_scan_start,
    threat_position,
    threat_radius,
    threat_speeds,
)

__all__ = ["INDEX_SLACK", "MAX_INDEX_CELLS", "ThreatIndex", "build_threat_index", "index_cell"]


class ThreatIndex(NamedTuple):
    """Which mobile threats can matter to a move, by time slice and region (built once per run).

    Time from ``t0`` is cut into ``slices`` slices of ``dt``; the lattice's extent into
    ``buckets`` square buckets, node k lying in ``node_bucket[k]``. Cell ``s·buckets + b`` lists,
    in increasing k, ``ids[offsets[c]:offsets[c+1]]``: every threat whose influence disk or core
    (plus uav.radius) can come within one move of a node of bucket b while a move that starts in
    slice s lasts, and ``knots_from[i]`` the knot of threat ``ids[i]`` from which its knots are
    scanned for a clock in the slice (:func:`~uavplan.world.threats.knot_scan_start` at the
    slice's start: a long track is not read from its first knot at every step). The cell
    after the last lists every threat, for clocks outside the slices, each scanned from its
    first knot. A threat absent from a move's cell adds exactly nothing to its field or threat
    cost and cannot block it, so the index changes no walk and no search; with no slices it is
    the plain loop over all threats.
    """

    node_bucket: np.ndarray
    offsets: np.ndarray
    ids: np.ndarray
    knots_from: np.ndarray
    buckets: int
    t0: float
    dt: float
    slices: int
    speed: float
    move_time: float
    move_travel: float


#: Most (slice, bucket) cells a threat index may hold; slices lengthen to stay under it.
MAX_INDEX_CELLS = 1 << 22
#: Slack added to every reach and time window of the index, against rounding.
INDEX_SLACK = 1e-6


def build_threat_index(xy: np.ndarray, step_len: np.ndarray, step_dt: np.ndarray,
                       t_start: float, horizon: float, uav_radius: float,
                       knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray,
                       enabled: bool = True) -> ThreatIndex:
    """The :class:`ThreatIndex` of a run whose ant clocks lie in [t_start, horizon].

    Buckets are about one threat reach wide (largest influence or core radius plus one move),
    and a slice lasts as long as the fastest threat takes to cross a bucket, so each threat is
    listed in a few buckets per slice; ``speed`` is that top speed, ``move_time`` the longest
    move's duration and ``move_travel`` the longest move plus what the fastest threat covers
    while it lasts. ``enabled=False`` gives the index with no slices, where every move checks
    every threat.
    """
    count = len(params)
    step = float(step_len.max())
    move_time = float(step_dt.max())
    speed = float(threat_speeds(knot_start, knots, params).max(initial=0.0))
    span = max(horizon - t_start, move_time)
    travel = step + speed * move_time + INDEX_SLACK
    if not enabled or count == 0:
        return _unsliced(len(xy), t_start, span, speed, move_time, travel, uav_radius,
                         knot_start, knots, params)
    reach = float(np.maximum(params[:, 0], params[:, P_CORE] + uav_radius).max(initial=0.0))
    size = max(reach + step, 2 * step)
    x0, y0 = xy.min(axis=0)
    cols, rows = (np.floor((xy.max(axis=0) - (x0, y0)) / size).astype(np.int64) + 1)
    if cols * rows > MAX_INDEX_CELLS:
        return _unsliced(len(xy), t_start, span, speed, move_time, travel, uav_radius,
                         knot_start, knots, params)
    dt = span if speed == 0.0 else max(size / speed, move_time)
    slices = math.ceil(span / dt) + 1
    if slices * cols * rows > MAX_INDEX_CELLS:
        slices = max(1, MAX_INDEX_CELLS // int(cols * rows))
        dt = span / (slices - 1) if slices > 1 else span * 2
    node_bucket = (np.floor((xy[:, 1] - y0) / size).astype(np.int64) * cols
                   + np.floor((xy[:, 0] - x0) / size).astype(np.int64))
    offsets, ids, knots_from = _fill_threat_index(x0, y0, size, int(cols), int(rows), t_start,
                                                  dt, slices, move_time, step, uav_radius,
                                                  knot_start, knots, params)
    return ThreatIndex(node_bucket, offsets, ids, knots_from, int(cols * rows), t_start, dt,
                       slices, speed, move_time, travel)


def _unsliced(nodes: int, t_start: float, span: float, speed: float, move_time: float,
              travel: float, uav_radius: float, knot_start: np.ndarray, knots: np.ndarray,
              params: np.ndarray) -> ThreatIndex:
    """The index with no slices, whose one cell lists every threat (each scanned from its
    first knot): for a run without the index, without mobile threats, or on a lattice too wide
    for its buckets. Built without reading the nodes' positions."""
    offsets, ids, knots_from = _fill_threat_index(0.0, 0.0, 1.0, 1, 1, t_start, span, 0,
                                                  move_time, 0.0, uav_radius, knot_start,
                                                  knots, params)
    return ThreatIndex(np.zeros(nodes, dtype=np.int64), offsets, ids, knots_from, 1, t_start,
                       span, 0, speed, move_time, travel)


@njit(cache=True)
def _threat_box(k: int, ta: float, tb: float, knot_start: np.ndarray, knots: np.ndarray,
                params: np.ndarray) -> tuple[float, float, float, float, float]:
    """(xmin, xmax, ymin, ymax, largest R_k) of threat k over the times [ta, tb]: its positions
    at both ends and at every knot between (motion is linear between knots). Heights are left
    out: the index lists a threat with a height wherever its column would be listed."""
    xa, ya, _ = threat_position(k, ta, knot_start, knots, params)
    xb, yb, _ = threat_position(k, tb, knot_start, knots, params)
    xmin, xmax, ymin, ymax = min(xa, xb), max(xa, xb), min(ya, yb), max(ya, yb)
    i = first_knot_after(ta, k, knot_start, knots)
    while i < knot_start[k + 1] and knots[i, 0] < tb:
        xmin, xmax = min(xmin, knots[i, 1]), max(xmax, knots[i, 1])
        ymin, ymax = min(ymin, knots[i, 2]), max(ymax, knots[i, 2])
        i += 1
    radius = max(threat_radius(k, ta, params), threat_radius(k, tb, params))
    return xmin, xmax, ymin, ymax, radius


@njit(cache=True)
def _fill_threat_index(x0: float, y0: float, size: float, cols: int, rows: int, t0: float,
                       dt: float, slices: int, move_time: float, move_length: float,
                       uav_radius: float, knot_start: np.ndarray, knots: np.ndarray,
                       params: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(offsets, ids, knots_from) of :class:`ThreatIndex`: two passes over slices × threats ×
    covered buckets, the first counting, the second listing (threats in increasing k per
    cell)."""
    buckets = cols * rows
    cells = slices * buckets + 1
    count = params.shape[0]
    offsets = np.zeros(cells + 1, dtype=np.int64)
    ids = np.zeros(0, dtype=np.int64)
    knots_from = np.zeros(0, dtype=np.int64)
    cursor = np.zeros(cells, dtype=np.int64)
    for fill in range(2):
        if fill:
            offsets[1:] = np.cumsum(offsets[1:])
            ids = np.empty(offsets[-1], dtype=np.int64)
            knots_from = np.empty(offsets[-1], dtype=np.int64)
            cursor[:] = offsets[:-1]
        for s in range(slices):
            ta = t0 + s * dt - INDEX_SLACK * (1.0 + abs(t0 + s * dt))
            tb = t0 + (s + 1) * dt + move_time + INDEX_SLACK * (1.0 + abs(t0 + (s + 1) * dt))
            for k in range(count):
                xmin, xmax, ymin, ymax, radius = _threat_box(k, ta, tb, knot_start, knots, params)
                core = params[k, P_CORE] + uav_radius
                if radius <= 0.0 and core <= 0.0:
                    continue
                reach = max(radius, core + CORE_MARGIN) + move_length + INDEX_SLACK
                c0 = max(0.0, math.floor((xmin - reach - x0) / size))
                c1 = min(cols - 1.0, math.floor((xmax + reach - x0) / size))
                r0 = max(0.0, math.floor((ymin - reach - y0) / size))
                r1 = min(rows - 1.0, math.floor((ymax + reach - y0) / size))
                scan_from = knot_scan_start(k, ta, knot_start, knots)
                for r in range(int(r0), int(r1) + 1):
                    for c in range(int(c0), int(c1) + 1):
                        cell = s * buckets + r * cols + c
                        if fill:
                            ids[cursor[cell]] = k
                            knots_from[cursor[cell]] = scan_from
                            cursor[cell] += 1
                        else:
                            offsets[cell + 1] += 1
        for k in range(count):  # the last cell: every threat
            if fill:
                ids[cursor[cells - 1]] = k
                knots_from[cursor[cells - 1]] = knot_start[k]
                cursor[cells - 1] += 1
            else:
                offsets[cells] += 1
    return offsets, ids, knots_from


@step_kernel(inline="always")
def index_cell(node_bucket: np.ndarray, offsets: np.ndarray, buckets: int, t0: float,
               dt: float, slices: int, node: int, clock: float) -> tuple[int, int]:
    """Bounds in the index's ``ids`` of the threats that can matter to a move from ``node``
    starting at ``clock``: its cell (the last one, every threat, for a clock outside the
    slices)."""
    s = (clock - t0) / dt
    cell = slices * buckets
    if 0.0 <= s < slices:
        cell = int(s) * buckets + node_bucket[node]
    return offsets[cell], offsets[cell + 1]
