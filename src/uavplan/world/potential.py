"""The artificial potential field (docs/model.md §6; paper eqs. 2–5 and 16–21), vectorised.

Positions ``X`` are arrays with a trailing axis of size 2 (or 3 with altitudes) in the original
map frame.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from uavplan.jit import njit, step_kernel
from uavplan.world.geometry import in_space
from uavplan.world.threats import (
    P_CORE,
    P_WEIGHT,
    ThreatTable,
    active_radius,
    height_offset,
    threat_position_from,
)

__all__ = [
    "attractive_force",
    "attractive_potential",
    "field_from_states",
    "mobile_cost",
    "mobile_field",
    "mobile_field_at",
    "repulsive_force",
    "repulsive_potential",
    "threat_states_at",
]


def attractive_potential(X: np.ndarray, goal: np.ndarray, k_a: float = 1.0) -> np.ndarray:
    """U_a = ½ k_a ‖X − X_d‖² (eq. 18)."""
    diff = np.asarray(X, dtype=float) - np.asarray(goal, dtype=float)
    return 0.5 * k_a * (diff * diff).sum(axis=-1)


def attractive_force(X: np.ndarray, goal: np.ndarray, k_a: float = 1.0) -> np.ndarray:
    """F_a = −∇U_a = k_a (X_d − X) (eq. 19)."""
    return k_a * (np.asarray(goal, dtype=float) - np.asarray(X, dtype=float))


def _rim_distance(X: np.ndarray, centers: np.ndarray, radii: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """ρ = ‖X − X_o‖ − r (distance to each rim) and the unit vectors from X_o towards X."""
    diff = np.asarray(X, dtype=float)[..., None, :] - np.asarray(centers, dtype=float)
    dist = np.linalg.norm(diff, axis=-1)
    unit = diff / np.where(dist > 0, dist, 1.0)[..., None]
    return dist - np.asarray(radii, dtype=float), unit


def repulsive_potential(X: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                        influence: np.ndarray, k_r: float = 1.0) -> np.ndarray:
    """U_r = Σ_o ½ k_r (1/ρ − 1/R_s)² for 0 < ρ ≤ R_s, else 0; inf inside a rim (eq. 20).

    ρ is read as the distance to the threat's rim, so that R_s is the range *beyond* it. Each
    threat is summed over the points within r + R_s of its centre only (a k-d tree finds them),
    so a whole lattice costs about its nodes near a threat, not nodes × threats.
    """
    points = np.asarray(X, dtype=float)
    flat = points.reshape(-1, 2)
    total = np.zeros(len(flat))
    influence = np.broadcast_to(np.asarray(influence, dtype=float), np.shape(radii))
    tree = cKDTree(flat)
    for centre, radius, reach in zip(np.asarray(centers, dtype=float).reshape(-1, 2),
                                     np.asarray(radii, dtype=float).reshape(-1), influence,
                                     strict=True):
        near = np.asarray(tree.query_ball_point(centre, radius + max(reach, 0.0)), dtype=int)
        rho = np.linalg.norm(flat[near] - centre, axis=1) - radius
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            term = 0.5 * k_r * (1 / rho - (1 / reach if reach > 0 else 0.0)) ** 2
        total[near] += np.where(rho <= 0, np.inf, np.where(rho <= reach, term, 0.0))
    return total.reshape(points.shape[:-1])


def repulsive_force(X: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                    influence: np.ndarray, k_r: float = 1.0) -> np.ndarray:
    """F_r = −∇U_r = Σ_o k_r (1/ρ − 1/R_s) (1/ρ²) ∇ρ, pointing away from the threat (eq. 21)."""
    rho, unit = _rim_distance(X, centers, radii)
    influence = np.asarray(influence, dtype=float)
    inside = (rho > 0) & (rho <= influence)
    safe = np.where(inside, rho, 1.0)
    magnitude = np.where(inside, k_r * (1 / safe - 1 / np.where(influence > 0, influence, 1))
                         / safe**2, 0.0)
    return (magnitude[..., None] * unit).sum(axis=-2)


@step_kernel
def threat_states_at(t: float, ids: np.ndarray, count: int, scan: np.ndarray,
                     knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray,
                     out: np.ndarray) -> None:
    """Fill ``out[i] = (x, y, z, R_k(t))`` for the mobile threats ``k = ids[i]``, i <
    ``count``, at time ``t``, threat k's knots scanned from ``scan[k]`` (``knot_start``, or
    knots no later than the last before t: :func:`~uavplan.world.threats.threat_position_from`)."""
    for i in range(count):
        k = ids[i]
        out[i, 0], out[i, 1], out[i, 2] = threat_position_from(k, t, scan[k], knot_start, knots,
                                                               params)
        out[i, 3] = active_radius(k, t, params)


@step_kernel
def field_from_states(x: float, y: float, z: float, states: np.ndarray, ids: np.ndarray,
                      count: int, params: np.ndarray) -> tuple[float, float, float]:
    """Σ_k c_k at (x, y, z), c_k = T_k (X − p_k) / d³ for d ≤ R_k (eqs. 2–5), over the threats
    ``k = ids[i]`` placed at ``states[i]`` (rows x, y, z, R_k as :func:`threat_states_at`
    writes them); X − p_k has no vertical part for a column (the 2-D field).

    A threat farther than R_k adds exactly nothing, so summing over a superset of the threats
    within reach, in increasing k, gives the same bits as summing over all of them. d is the
    plain square root of the squares (the field guides, it is not a cost: an overflow-safe
    hypot would cost a division and a correction more in the colony's inner loop). d is floored
    at max(core_radius, 0.1 R_k) as in the evaluator's eq. 9, so the field stays finite at a
    threat's centre: within the floor each c_k has the magnitude T_k / d_min², pointing away
    from the threat. At the centre itself, where X − p_k has no direction, that magnitude is
    taken along x, so that a point there is charged as every point near it (a move through a
    threat's centre read no field at all).
    """
    cx = cy = cz = 0.0
    for i in range(count):
        k = ids[i]
        radius = states[i, 3]
        dx, dy = x - states[i, 0], y - states[i, 1]
        dz = height_offset(k, z, states[i, 2], params)
        d2 = dx * dx + dy * dy + dz * dz
        if radius <= 0.0 or d2 > radius * radius:
            continue
        floor = max(params[k, P_CORE], 0.1 * radius)
        if d2 == 0.0:
            cx += params[k, P_WEIGHT] / floor ** 2
            continue
        d = math.sqrt(d2)
        scale = params[k, P_WEIGHT] / (d * max(d, floor) ** 2)
        cx += scale * dx
        cy += scale * dy
        cz += scale * dz
    return cx, cy, cz


@njit(cache=True, nogil=True)
def mobile_field_at(x: float, y: float, z: float, t: float, knot_start: np.ndarray,
                    knots: np.ndarray, params: np.ndarray) -> tuple[float, float, float]:
    """Σ_k c_k at (x, y, z) and time t (eqs. 2–5): every threat placed at ``t``, then
    :func:`field_from_states`."""
    count = params.shape[0]
    ids = np.arange(count)
    states = np.empty((count, 4))
    threat_states_at(t, ids, count, knot_start, knot_start, knots, params, states)
    return field_from_states(x, y, z, states, ids, count, params)


@njit(cache=True)
def _field_many(points: np.ndarray, times: np.ndarray, knot_start: np.ndarray,
                knots: np.ndarray, params: np.ndarray) -> np.ndarray:
    """The field vector at each of the (n, 3) ``points`` at its time."""
    out = np.empty((points.shape[0], 3))
    for i in range(points.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = mobile_field_at(points[i, 0], points[i, 1],
                                                          points[i, 2], times[i], knot_start,
                                                          knots, params)
    return out


def mobile_field(X: np.ndarray, t: float | np.ndarray, threats: ThreatTable) -> np.ndarray:
    """The mobile field vector Σ_k c_k at positions X ([x, y], or [x, y, z] with altitudes)
    and times t (eqs. 2–4), of X's shape."""
    X = np.asarray(X, dtype=float)
    flat = np.ascontiguousarray(in_space(X.reshape(-1, X.shape[-1])))
    times = np.broadcast_to(np.asarray(t, dtype=float), X.shape[:-1]).reshape(-1)
    field = _field_many(flat, np.ascontiguousarray(times), *threats.arrays())
    return field[:, :X.shape[-1]].reshape(X.shape)


def mobile_cost(X: np.ndarray, t: float | np.ndarray, threats: ThreatTable) -> np.ndarray:
    """c_mob = ‖Σ_k c_k‖, the scalar mobile cost of eq. 5."""
    return np.linalg.norm(mobile_field(X, t, threats), axis=-1)
