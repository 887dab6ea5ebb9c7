"""The one evaluator (MODEL.md §5; paper eqs. 6–10): every path of every planner is scored here.

It takes any polyline with optional times and the scenario, and returns :class:`Metrics`:
costs, length, duration, smoothness, clearances, and feasibility with the first violation
named. It knows nothing of how the path was found.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from uavplan.geometry import polyline_lengths, turn_angles
from uavplan.obstacles import StaticObstacles
from uavplan.scenario import Scenario, ScenarioError, finite_or_none
from uavplan.threats import (
    P_CORE,
    P_WEIGHT,
    ThreatTable,
    segment_min_distance,
    threat_position,
    threat_radius,
)

__all__ = ["SAMPLE_FRACTIONS", "Metrics", "PathError", "evaluate", "path_times",
           "subpath_threat_cost", "subpath_threat_costs", "subpath_threat_term"]

#: The five-point rule of eq. 9: fractions of each subpath where threat cost is sampled.
SAMPLE_FRACTIONS = (0.1, 0.3, 0.5, 0.7, 0.9)
_ENDPOINT_TOL = 1e-6


class PathError(ScenarioError):
    """A path that cannot be scored at all (bad shape, NaN, times not increasing)."""


@dataclass(frozen=True)
class Metrics:
    """Scores of one path (INTERFACE.md ``metrics``)."""

    threat_cost: float
    fuel_cost: float
    total_cost: float
    length: float
    duration: float
    waypoints: int
    total_turn_deg: float
    max_turn_deg: float
    min_static_clearance: float | None
    min_mobile_clearance: float | None
    feasible: bool
    violation: str | None

    def to_dict(self) -> dict[str, object]:
        """JSON-ready mapping with the INTERFACE.md field names."""
        return asdict(self)


@njit(cache=True, nogil=True)
def subpath_threat_cost(x0: float, y0: float, t0: float, x1: float, y1: float, t1: float,
                        knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray) -> float:
    """I_T(i) = L_i Σ_k T_k mean_s c_{k,s} over the five points of eq. 9 (MODEL.md §5).

    c_{k,s} = 1 / max(d, d_min,k)² when the sample point is within R_k(t) of threat k, with
    d_min,k = max(core_radius_k, 0.1 R_k).
    """
    length = math.hypot(x1 - x0, y1 - y0)
    if length == 0.0:
        return 0.0
    total = 0.0
    for k in range(params.shape[0]):
        total += subpath_threat_term(k, x0, y0, t0, x1, y1, t1, knot_start, knots, params)
    return length * total


@njit(cache=True, nogil=True)
def subpath_threat_term(k: int, x0: float, y0: float, t0: float, x1: float, y1: float,
                        t1: float, knot_start: np.ndarray, knots: np.ndarray,
                        params: np.ndarray) -> float:
    """Threat k's part of eq. 9 per unit length, T_k mean_s c_{k,s}: exactly 0 when no sample
    point is within R_k(t), so a planner may skip threats that cannot reach the subpath."""
    acc = 0.0
    for s in (0.1, 0.3, 0.5, 0.7, 0.9):
        t = t0 + s * (t1 - t0)
        radius = threat_radius(k, t, params)
        if radius <= 0.0:
            continue
        px, py = threat_position(k, t, knot_start, knots, params)
        d = math.hypot(x0 + s * (x1 - x0) - px, y0 + s * (y1 - y0) - py)
        if d <= radius:
            acc += 1.0 / max(d, params[k, P_CORE], 0.1 * radius) ** 2
    return params[k, P_WEIGHT] * acc / 5.0


@njit(cache=True)
def _threat_costs(points: np.ndarray, times: np.ndarray, knot_start: np.ndarray,
                  knots: np.ndarray, params: np.ndarray) -> np.ndarray:
    out = np.empty(points.shape[0] - 1)
    for i in range(points.shape[0] - 1):
        out[i] = subpath_threat_cost(points[i, 0], points[i, 1], times[i], points[i + 1, 0],
                                     points[i + 1, 1], times[i + 1], knot_start, knots, params)
    return out


@njit(cache=True)
def _mobile_clearance(points: np.ndarray, times: np.ndarray, margin: float,
                      knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray
                      ) -> np.ndarray:
    """(segments, threats) distance to each core minus core_radius + uav.radius."""
    out = np.empty((points.shape[0] - 1, params.shape[0]))
    for i in range(points.shape[0] - 1):
        for k in range(params.shape[0]):
            d = segment_min_distance(points[i, 0], points[i, 1], times[i], points[i + 1, 0],
                                     points[i + 1, 1], times[i + 1], k, knot_start, knots, params)
            out[i, k] = d - params[k, P_CORE] - margin
    return out


def subpath_threat_costs(scenario: Scenario, waypoints: np.ndarray,
                         times: np.ndarray | None = None) -> np.ndarray:
    """I_T(i) of every subpath (eq. 9), the terms that eq. 6 sums."""
    points, stamps = _check_path(waypoints, times)
    if stamps is None:
        stamps = path_times(points, scenario.uav.speed, scenario.start_time)
    return _threat_costs(points, stamps, *ThreatTable.from_scenario(scenario).arrays())


def path_times(waypoints: np.ndarray, speed: float, start_time: float = 0.0) -> np.ndarray:
    """Times at each waypoint when flying the polyline at constant ``speed``."""
    return start_time + np.concatenate([[0.0], np.cumsum(polyline_lengths(waypoints))]) / speed


def _check_path(waypoints: np.ndarray, times: np.ndarray | None) -> tuple[np.ndarray,
                                                                          np.ndarray | None]:
    points = np.asarray(waypoints, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
        raise PathError("path", "waypoints", "need at least two [x, y] points", points.shape)
    if not np.isfinite(points).all():
        raise PathError("path", "waypoints", "must be finite numbers")
    if times is None:
        return points, None
    stamps = np.asarray(times, dtype=float).reshape(-1)
    if len(stamps) != len(points):
        raise PathError("path", "times", f"need one time per waypoint ({len(points)})",
                        len(stamps))
    if not np.isfinite(stamps).all():
        raise PathError("path", "times", "must be finite numbers")
    if (np.diff(stamps) <= 0).any():
        raise PathError("path", "times", "must increase strictly",
                        int(np.argmax(np.diff(stamps) <= 0)) + 1)
    return points, stamps


def _first_violation(scenario: Scenario, points: np.ndarray, static_gap: np.ndarray,
                     touches_blocked: np.ndarray, mobile_gap: np.ndarray,
                     times: np.ndarray) -> str | None:
    if np.linalg.norm(points[0] - scenario.start) > _ENDPOINT_TOL:
        return f"the path does not begin at the start {list(scenario.start)}"
    if np.linalg.norm(points[-1] - scenario.goal) > _ENDPOINT_TOL:
        return f"the path does not end at the goal {list(scenario.goal)}"
    b = scenario.bounds
    outside = ((points[:, 0] < b.xmin - 1e-9) | (points[:, 0] > b.xmax + 1e-9)
               | (points[:, 1] < b.ymin - 1e-9) | (points[:, 1] > b.ymax + 1e-9))
    candidates = []
    if outside.any():
        i = int(np.argmax(outside))
        candidates.append((max(i - 1, 0), f"waypoint {i} lies outside the map"))
    if (static_gap < 0).any():
        i = int(np.argmax(static_gap < 0))
        candidates.append((i, f"subpath {i} enters a static threat or no-fly zone "
                              f"(clearance {static_gap[i]:.4g})"))
    if touches_blocked.any():
        i = int(np.argmax(touches_blocked))
        candidates.append((i, f"subpath {i} touches a blocked cell"))
    if mobile_gap.size and (mobile_gap < 0).any():
        i, k = np.unravel_index(int(np.argmax(mobile_gap < 0)), mobile_gap.shape)
        candidates.append((int(i), f"subpath {i} enters the core of mobile threat {k} "
                                   f"between t={times[i]:.4g} and t={times[i + 1]:.4g}"))
    return min(candidates)[1] if candidates else None


def evaluate(scenario: Scenario, waypoints: np.ndarray, times: np.ndarray | None = None
             ) -> Metrics:
    """Score a polyline against ``scenario`` (eqs. 6–10).

    ``times`` (one per waypoint, strictly increasing) are used when given; otherwise they follow
    from length and ``uav.speed`` starting at ``scenario.start_time``.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> scenario = load_scenario(bundled_scenario("paper-set1-mobile"))
    >>> m = evaluate(scenario, [scenario.start, scenario.goal])
    >>> round(m.length, 3), m.feasible
    (15.62, True)
    """
    points, stamps = _check_path(waypoints, times)
    if stamps is None:
        stamps = path_times(points, scenario.uav.speed, scenario.start_time)
    lengths = polyline_lengths(points)
    table = ThreatTable.from_scenario(scenario)
    obstacles = StaticObstacles.from_scenario(scenario)
    threat = float(_threat_costs(points, stamps, *table.arrays()).sum())
    fuel = float(scenario.costs.fuel_weight * lengths.sum())
    static_gap = np.minimum(obstacles.segment_circle_clearance(points[:-1], points[1:]),
                            obstacles.segment_polygon_clearance(points[:-1], points[1:]))
    blocked = obstacles.segments_touch_blocked(points[:-1], points[1:])
    mobile_gap = _mobile_clearance(points, stamps, scenario.uav.radius, *table.arrays())
    turns = np.degrees(turn_angles(points))
    violation = _first_violation(scenario, points, static_gap, blocked, mobile_gap, stamps)
    return Metrics(
        threat_cost=threat,
        fuel_cost=fuel,
        total_cost=threat + fuel,
        length=float(lengths.sum()),
        duration=float(stamps[-1] - stamps[0]),
        waypoints=len(points),
        total_turn_deg=float(turns.sum()),
        max_turn_deg=float(turns.max(initial=0.0)),
        min_static_clearance=finite_or_none(float(static_gap.min(initial=math.inf))),
        min_mobile_clearance=finite_or_none(float(mobile_gap.min(initial=math.inf))),
        feasible=violation is None,
        violation=violation,
    )
