"""The ground under a straight move, exactly: the lowest clearance above a
:class:`~uavplan.model.terrain.Heightmap` and the highest ground beneath (compiled; the
heightmap itself, in :mod:`uavplan.model.terrain`, is numpy only, so reading a scenario needs no
compiler).

Along a straight move the bilinear ground is a quadratic in the move's parameter within each
cell, so the move is cut at every cell edge it crosses and each piece's minimum is found in
closed form: no sampling can miss a peak.
"""

from __future__ import annotations

import math

import numpy as np

from uavplan.jit import njit
from uavplan.model.terrain import Heightmap

__all__ = ["max_height_under", "segment_ground_gap"]


def max_height_under(ground: Heightmap, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The highest ground under each straight move a → b (only x and y are read; exact)."""
    a, b = _pairs(a, b)
    flat = np.zeros((len(a), 3))
    flat[:, :2] = a[:, :2]
    flat_b = np.zeros((len(b), 3))
    flat_b[:, :2] = b[:, :2]
    return -_segment_ground_gap(flat, flat_b, _grid(ground), ground.cell_size, *ground.origin)


def segment_ground_gap(ground: Heightmap, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """min over each 3-D move a → b of (z − ground height below it) (exact)."""
    a, b = _pairs(a, b)
    return _segment_ground_gap(a, b, _grid(ground), ground.cell_size, *ground.origin)


def _grid(ground: Heightmap) -> np.ndarray:
    return np.ascontiguousarray(ground.heights, dtype=np.float64)


def _pairs(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return (np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=float))),
            np.ascontiguousarray(np.atleast_2d(np.asarray(b, dtype=float))))


@njit(cache=True)
def _bilinear(h: np.ndarray, u: float, v: float) -> float:
    """Height at post coordinates (u, v), clamped to the posts."""
    rows, cols = h.shape
    u = min(max(u, 0.0), cols - 1.0)
    v = min(max(v, 0.0), rows - 1.0)
    i = min(int(np.floor(u)), cols - 2)
    j = min(int(np.floor(v)), rows - 2)
    fu, fv = u - i, v - j
    return ((1 - fu) * (1 - fv) * h[j, i] + fu * (1 - fv) * h[j, i + 1]
            + (1 - fu) * fv * h[j + 1, i] + fu * fv * h[j + 1, i + 1])


@njit(cache=True)
def _crossings(p: float, d: float, top: int, out: np.ndarray, count: int) -> int:
    """Append to ``out`` the parameters t in (0, 1) where p + t d crosses an integer in
    [0, top] (cell edges of the post grid, the clamp lines included); return the new count."""
    if d == 0.0:
        return count
    lo, hi = min(p, p + d), max(p, p + d)
    first = max(0, int(np.floor(lo)) + 1)
    last = min(top, int(np.ceil(hi)) - 1)
    for k in range(first, last + 1):
        t = (k - p) / d
        if 0.0 < t < 1.0:
            out[count] = t
            count += 1
    return count


@njit(cache=True)
def _segment_ground_gap(a: np.ndarray, b: np.ndarray, h: np.ndarray, cell: float, ox: float,
                        oy: float) -> np.ndarray:
    """For each move a → b (x, y, z): min over t of z(t) − ground(x(t), y(t)).

    Cut at every cell edge the move crosses: on each piece the clamped post coordinates are
    linear in t, so the gap is a quadratic whose minimum is at an end of the piece or at its
    vertex."""
    rows, cols = h.shape
    out = np.empty(a.shape[0])
    for s in range(a.shape[0]):
        u0 = (a[s, 0] - ox) / cell - 0.5
        v0 = (a[s, 1] - oy) / cell - 0.5
        du = (b[s, 0] - ox) / cell - 0.5 - u0
        dv = (b[s, 1] - oy) / cell - 0.5 - v0
        z0, dz = a[s, 2], b[s, 2] - a[s, 2]
        cuts = np.empty(int(abs(du)) + int(abs(dv)) + 6)
        n = _crossings(u0, du, cols - 1, cuts, 0)
        n = _crossings(v0, dv, rows - 1, cuts, n)
        ts = np.empty(n + 2)
        ts[0] = 0.0
        ts[1:n + 1] = np.sort(cuts[:n])
        ts[n + 1] = 1.0
        best = math.inf
        for k in range(n + 2):
            t = ts[k]
            best = min(best, z0 + t * dz - _bilinear(h, u0 + t * du, v0 + t * dv))
        for k in range(n + 1):
            ta, tb = ts[k], ts[k + 1]
            if tb - ta <= 0.0:
                continue
            tm = 0.5 * (ta + tb)
            um, vm = u0 + tm * du, v0 + tm * dv
            # the piece's cell and whether each coordinate is clamped on it
            eu = du if 0.0 < um < cols - 1.0 else 0.0
            ev = dv if 0.0 < vm < rows - 1.0 else 0.0
            uc = min(max(um, 0.0), cols - 1.0)
            vc = min(max(vm, 0.0), rows - 1.0)
            i = min(int(np.floor(uc)), cols - 2)
            j = min(int(np.floor(vc)), rows - 2)
            fu, fv = uc - i, vc - j
            h00, h10, h01, h11 = h[j, i], h[j, i + 1], h[j + 1, i], h[j + 1, i + 1]
            cross = h00 - h10 - h01 + h11
            # ground(t) = g(tm) + g1 (t - tm) + g2 (t - tm)^2
            g1 = eu * ((h10 - h00) + fv * cross) + ev * ((h01 - h00) + fu * cross)
            g2 = eu * ev * cross
            # gap(t) = z(t) - ground(t) is convex when g2 < 0: its vertex may be the minimum
            if g2 < 0.0:
                tv = tm + (dz - g1) / (2.0 * g2)
                if ta < tv < tb:
                    best = min(best, z0 + tv * dz - _bilinear(h, u0 + tv * du, v0 + tv * dv))
        out[s] = best
    return out
