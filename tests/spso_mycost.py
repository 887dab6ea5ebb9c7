"""A line-by-line port of SPSO's MyCost.m and DistP2S.m (github.com/duongpm/SPSO at 30bcef2,
BSD-2-Clause: examples/spso/LICENSE-SPSO.txt): the benchmark's own cost, to check the
evaluator's objective against. Heights are added in double precision (MATLAB adds the single
terrain value in single precision, a difference of about 1e-5 m)."""

from __future__ import annotations

import math

import numpy as np

THREATS = [(400, 500, 100, 80), (600, 200, 150, 70), (500, 350, 150, 80),
           (350, 200, 150, 70), (700, 550, 150, 70), (650, 750, 150, 80)]
START, END = (200.0, 100.0, 150.0), (800.0, 800.0, 150.0)
ZMIN, ZMAX = 100.0, 200.0


def matlab_round(value: float) -> int:
    """MATLAB's round: halves away from zero."""
    return int(math.copysign(math.floor(abs(value) + 0.5), value))


def dist_p2s(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """DistP2S.m: the distance from point x to segment [a, b]."""
    d_ab, d_ax, d_bx = np.linalg.norm(a - b), np.linalg.norm(a - x), np.linalg.norm(b - x)
    if d_ab != 0:
        if np.dot(a - b, x - b) * np.dot(b - a, x - a) >= 0:
            return abs(np.linalg.det(np.array([b - a, x - a]))) / d_ab
        return min(d_ax, d_bx)
    return d_ax


def my_cost(x: list[float], y: list[float], z: list[float], heights: np.ndarray) -> float:
    """MyCost.m for nodes (x, y, z), z above the ground, with ``heights[row - 1, col - 1]``
    the terrain (H(row, col), row = y, col = x)."""
    x_all, y_all, z_all = [START[0], *x, END[0]], [START[1], *y, END[1]], [START[2], *z, END[2]]
    n_all = len(x_all)
    z_abs = [z_all[i] + float(heights[matlab_round(y_all[i]) - 1, matlab_round(x_all[i]) - 1])
             for i in range(n_all)]
    j1 = sum(math.sqrt((x_all[i + 1] - x_all[i]) ** 2 + (y_all[i + 1] - y_all[i]) ** 2
                       + (z_abs[i + 1] - z_abs[i]) ** 2) for i in range(n_all - 1))
    drone_size, danger_dist = 1.0, 10.0
    j2 = 0.0
    for tx, ty, _, radius in THREATS:
        for j in range(n_all - 1):
            d = dist_p2s(np.array([tx, ty], float), np.array([x_all[j], y_all[j]]),
                         np.array([x_all[j + 1], y_all[j + 1]]))
            if d > radius + drone_size + danger_dist:
                cost = 0.0
            elif d < radius + drone_size:
                cost = math.inf
            else:
                cost = (radius + drone_size + danger_dist) - d
            j2 += cost
    j3 = sum(math.inf if zi < 0 else abs(zi - (ZMAX + ZMIN) / 2) for zi in z)
    j4 = 0.0
    for i in range(n_all - 2):
        for j in range(i, -1, -1):
            segment1 = np.array([x_all[j + 1] - x_all[j], y_all[j + 1] - y_all[j], 0.0])
            if np.count_nonzero(segment1):
                break
        for j in range(i, n_all - 2):
            segment2 = np.array([x_all[j + 2] - x_all[j + 1], y_all[j + 2] - y_all[j + 1], 0.0])
            if np.count_nonzero(segment2):
                break
        climb1 = math.degrees(math.atan2(z_abs[i + 1] - z_abs[i], np.linalg.norm(segment1)))
        climb2 = math.degrees(math.atan2(z_abs[i + 2] - z_abs[i + 1], np.linalg.norm(segment2)))
        turning = math.degrees(math.atan2(np.linalg.norm(np.cross(segment1, segment2)),
                                          np.dot(segment1, segment2)))
        if abs(turning) > 45:
            j4 += abs(turning)
        if abs(climb2 - climb1) > 45:
            j4 += abs(climb2 - climb1)
    return 5 * j1 + 1 * j2 + 10 * j3 + 1 * j4
