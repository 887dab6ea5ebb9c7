"""Plane geometry: the paper's coordinate transform (eq. 1) and segment distances.

Everything here is vectorised over arrays of points with a trailing axis of size 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SAMPLE_FRACTIONS", "AlignedFrame", "in_space", "nearest_first", "polyline_lengths",
           "same_everywhere_atan2", "squared_distances", "turn_angles", "vector_length"]

#: The five-point rule of eq. 9: the fractions of each subpath where a cost along it is
#: sampled (the threat cost, and an objective's altitude deviation per metre).
SAMPLE_FRACTIONS = (0.1, 0.3, 0.5, 0.7, 0.9)


@dataclass(frozen=True)
class AlignedFrame:
    """The frame x'o'y' of eq. 1: origin at S, x' axis along SD.

    ``to_aligned`` is eq. 1, ``[x_t, y_t] = R(θ) (p − S)`` with
    ``R(θ) = [[cos θ, sin θ], [−sin θ, cos θ]]``; ``to_map`` is its inverse. cos θ and sin θ
    are the components of the unit vector SD/|SD| (no trigonometric call, whose last bit the
    C library may compute differently on another CPU), and every rotation is the two products
    and one sum of eq. 1 per coordinate, never a BLAS product (OpenBLAS's kernel, with or
    without fused multiply-adds, is chosen by CPU).

    Examples
    --------
    >>> frame = AlignedFrame.from_endpoints((1.0, 1.0), (4.0, 5.0))
    >>> frame.to_aligned([4.0, 5.0]).round(12).tolist()
    [5.0, -0.0]
    """

    origin: tuple[float, float]
    #: (cos θ, sin θ).
    direction: tuple[float, float]

    @classmethod
    def from_endpoints(cls, start: tuple[float, float] | np.ndarray,
                       goal: tuple[float, float] | np.ndarray) -> AlignedFrame:
        """The frame with origin ``start`` and x' axis towards ``goal`` (θ = atan2(ΔY, ΔX);
        along x when they coincide)."""
        sx, sy = float(start[0]), float(start[1])
        dx, dy = float(goal[0]) - sx, float(goal[1]) - sy
        length = math.sqrt(dx * dx + dy * dy)
        direction = (dx / length, dy / length) if length > 0.0 else (1.0, 0.0)
        return cls((sx, sy), direction)

    @property
    def theta(self) -> float:
        """θ, the heading of SD (radians)."""
        return math.atan2(self.direction[1], self.direction[0])

    @property
    def rotation(self) -> np.ndarray:
        """R(θ) of eq. 1: maps original-frame vectors to aligned-frame vectors."""
        c, s = self.direction
        return np.array([[c, s], [-s, c]])

    def rotate_to_aligned(self, vectors: np.ndarray | list[float]) -> np.ndarray:
        """Rotate free vectors (such as threat velocities) into the aligned frame."""
        c, s = self.direction
        return _rotated(vectors, c, s)

    def rotate_to_map(self, vectors: np.ndarray | list[float]) -> np.ndarray:
        """Rotate free vectors from the aligned frame back into the original frame."""
        c, s = self.direction
        return _rotated(vectors, c, -s)

    def to_aligned(self, points: np.ndarray | list[float]) -> np.ndarray:
        """Eq. 1: original-frame points to aligned-frame points."""
        return self.rotate_to_aligned(np.asarray(points, dtype=float) - np.asarray(self.origin))

    def to_map(self, points: np.ndarray | list[float]) -> np.ndarray:
        """Inverse of eq. 1: aligned-frame points to original-frame points."""
        return self.rotate_to_map(points) + np.asarray(self.origin)


def _rotated(vectors: np.ndarray | list[float], c: float, s: float) -> np.ndarray:
    """[x c + y s, −x s + y c] for each row [x, y] of ``vectors``: R(θ) v with (c, s) =
    (cos θ, sin θ), each coordinate two correctly rounded products and their sum."""
    v = np.asarray(vectors, dtype=float)
    x, y = v[..., 0], v[..., 1]
    return np.stack([x * c + y * s, y * c - x * s], axis=-1)


def vector_length(vector: np.ndarray) -> float:
    """‖v‖ as the square root of :func:`squared_distances` from the origin: ``np.linalg.norm``
    of a vector is BLAS's dot product, whose kernel (and its rounding) is chosen by CPU."""
    v = np.asarray(vector, dtype=float)
    return math.sqrt(float(squared_distances(v[None, :], np.zeros_like(v))[0]))


def in_space(points: np.ndarray) -> np.ndarray:
    """``points`` (a point or rows of points) with three coordinates: a plane's [x, y] at
    z 0, 3-D points as they are, so that compiled kernels read one layout and never ask which
    dimension they hold.

    Examples
    --------
    >>> in_space(np.array([[1.0, 2.0]])).tolist(), in_space(np.array([1.0, 2.0])).tolist()
    ([[1.0, 2.0, 0.0]], [1.0, 2.0, 0.0])
    """
    points = np.asarray(points, dtype=float)
    return np.concatenate([points, np.zeros((*points.shape[:-1], 3 - points.shape[-1]))], -1)


def polyline_lengths(waypoints: np.ndarray) -> np.ndarray:
    """Length L_i of each subpath of a polyline ``(N, 2) → (N − 1,)``."""
    return np.linalg.norm(np.diff(np.asarray(waypoints, dtype=float), axis=0), axis=1)


def same_everywhere_atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """atan2(y, x) in radians, whatever SIMD kernels numpy picks: its float64 ``arctan2`` is
    a SIMD kernel chosen at run time, whose last bit differs between AVX2 and AVX-512, so the
    angle is taken in extended precision (the C library's ``atan2l``, never vectorised) and
    rounded once. That is the same double wherever the C library's ``atan2l`` is (on x86-64
    Linux the x87 ``fpatan``; where long double is double, the library's ``atan2``), and the
    correctly rounded one but in rare cases of double rounding (docs/model.md, "Same answer
    on every machine")."""
    wide = np.arctan2(np.asarray(y, dtype=np.longdouble), np.asarray(x, dtype=np.longdouble))
    return wide.astype(np.float64)


def turn_angles(waypoints: np.ndarray) -> np.ndarray:
    """The angle in radians between successive steps at each interior waypoint, ignoring
    zero-length subpaths: atan2(|u × v|, u · v), the heading change on a plane and in 3-D the
    turn in space (a climb or a pitch change turns too)."""
    steps = in_space(np.diff(np.asarray(waypoints, dtype=float), axis=0))
    steps = steps[np.linalg.norm(steps, axis=1) > 1e-12]
    if len(steps) < 2:
        return np.zeros(0)
    u, v = steps[:-1], steps[1:]
    cross = np.cross(u, v)
    sine = np.sqrt(cross[:, 0] * cross[:, 0] + cross[:, 1] * cross[:, 1]
                   + cross[:, 2] * cross[:, 2])
    cosine = u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]
    return same_everywhere_atan2(sine, cosine)


def squared_distances(points: np.ndarray, point: np.ndarray) -> np.ndarray:
    """|p − q|² of each row p of ``points`` from ``point``, summed coordinate by coordinate.

    Each operation is one correctly rounded IEEE multiply or add, so the result is the same
    bits on every CPU and SIMD path (no reduction whose order a vector kernel may change).
    """
    diff = np.asarray(points, dtype=float) - np.asarray(point, dtype=float)
    total = diff[:, 0] * diff[:, 0]
    for axis in range(1, diff.shape[1]):
        total = total + diff[:, axis] * diff[:, axis]
    return total


def nearest_first(distance: np.ndarray, count: int) -> np.ndarray:
    """Indices of the ``count`` smallest values of ``distance``, nearest first, ties to the
    lower index: the one order every machine agrees on (docs/model.md, "Same answer
    everywhere").

    The cut is made at the count-th smallest value, which is unique, and everything up to it
    is sorted stably, so no tie is broken by the sorting kernel a CPU happens to run.

    Examples
    --------
    >>> nearest_first(np.array([2.0, 1.0, 1.0, 0.5, 1.0]), 3).tolist()
    [3, 1, 2]
    """
    count = min(count, len(distance))
    if count <= 0:
        return np.zeros(0, dtype=np.int64)
    if count < len(distance):
        cut = np.partition(distance, count - 1)[count - 1]
        near = np.flatnonzero(distance <= cut)
    else:
        near = np.arange(len(distance))
    return near[np.argsort(distance[near], kind="stable")][:count]
