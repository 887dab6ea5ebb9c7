"""The one evaluator (docs/model.md §5; paper eqs. 6–10): every path of every planner is scored
here.

It takes any polyline with optional times and the scenario, and returns :class:`Metrics`:
costs, length, duration, smoothness, clearances, and feasibility with the first violation
named. It knows nothing of how the path was found. Given times must agree with the scenario's
time model and uav.speed (docs/model.md §4), or the path is refused as inconsistent, not scored.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from uavplan.evaluation.objective import (
    PathScores,
    hover_seconds,
    objective_values,
    weighted_total,
)
from uavplan.jit import njit, step_kernel
from uavplan.model.scenario import (
    AXES,
    POINT_TOLERANCE,
    Scenario,
    ScenarioError,
    finite_or_none,
)
from uavplan.world.core import Problem
from uavplan.world.geometry import (
    SAMPLE_FRACTIONS,
    in_space,
    polyline_lengths,
    turn_angles,
    vector_length,
)
from uavplan.world.lattice.grid import aligned_spacing
from uavplan.world.portable import scalar_hypot
from uavplan.world.threats import (
    P_CORE,
    P_WEIGHT,
    active_radius,
    height_offset,
    norm3,
    threat_position_from,
)

__all__ = ["SAMPLE_FRACTIONS", "TIME_TOLERANCE", "Metrics", "PathError", "evaluate",
           "path_times", "subpath_threat_cost", "subpath_threat_costs", "subpath_threat_term"]

#: Relative tolerance of a given subpath duration against the time model (docs/model.md §4); the
#: rounding of the timestamps themselves (a few ulps of the clock) and of the waypoints (a few
#: ulps of the largest coordinate, which far from the map's origin is what limits a length:
#: near x = 1e12 a double keeps a position to 1.2e-4 m) is allowed on top.
TIME_TOLERANCE = 1e-6
_CLOCK_ULPS = 16 * np.finfo(float).eps
#: A rounded waypoint is off by at most eps·|x| per coordinate, so a subpath's length by at
#: most 2√3 eps·max|x|: allowed as 4 eps·max|x| of flight.
_POSITION_ULPS = 4 * np.finfo(float).eps
#: Farthest a waypoint may lie from the map's origin (m): a thousand times the 1e12 m above,
#: where lengths and turn angles still square without overflow.
MAX_COORDINATE = 1e15


class PathError(ScenarioError):
    """A path that cannot be scored at all (bad shape, NaN, times not increasing)."""


@dataclass(frozen=True)
class Metrics:
    """Scores of one path (``metrics`` of a ``--json`` result)."""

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
    #: Each objective term's value by its name, for a scenario with an ``objective`` block
    #: (``total_cost`` is then their weighted sum); None for the paper's cost.
    terms: dict[str, float] | None = None
    #: Seconds spent hovering, for a UAV that can hover (``uav.can_hover``); else None.
    hover_time: float | None = None

    def to_dict(self) -> dict[str, object]:
        """JSON-ready mapping with the ``--json`` result's field names (``terms`` only when there
        is an objective, ``hover_time`` only for a UAV that can hover)."""
        out = asdict(self)
        for optional in ("terms", "hover_time"):
            if out[optional] is None:
                del out[optional]
        return out


@step_kernel
def subpath_threat_cost(x0: float, y0: float, z0: float, t0: float, x1: float, y1: float,
                        z1: float, t1: float, scan: np.ndarray, knot_start: np.ndarray,
                        knots: np.ndarray, params: np.ndarray) -> float:
    """I_T(i) = L_i Σ_k T_k mean_s c_{k,s} over the five points of eq. 9 (docs/model.md §5), L_i
    the subpath's 3-D length (its length when z0 = z1, as in 2-D); threat k's knots are
    scanned from ``scan[k]`` (``knot_start`` itself, or a later knot no later than the last
    before t0: :func:`~uavplan.world.threats.threat_position_from`).

    c_{k,s} = 1 / max(d, d_min,k)² when the sample point is within R_k(t) of threat k, with
    d_min,k = max(core_radius_k, 0.1 R_k) (:func:`subpath_threat_term`).
    """
    length = norm3(x1 - x0, y1 - y0, z1 - z0)
    if length == 0.0:
        return 0.0
    total = 0.0
    for k in range(params.shape[0]):
        total += subpath_threat_term(k, x0, y0, z0, t0, x1, y1, z1, t1, scan[k], knot_start,
                                     knots, params)
    return length * total


@step_kernel
def subpath_threat_term(k: int, x0: float, y0: float, z0: float, t0: float, x1: float,
                        y1: float, z1: float, t1: float, scan_from: int, knot_start: np.ndarray,
                        knots: np.ndarray, params: np.ndarray) -> float:
    """Threat k's part of eq. 9 per unit length, T_k mean_s c_{k,s}: exactly 0 when no sample
    point is within R_k(t), so a planner may skip threats that cannot reach the subpath. The
    distance is 3-D to a threat with a height, horizontal to a column. Its knots are scanned
    from ``scan_from``, ``knot_start[k]`` or a knot no later than the last before t0.

    c_{k,s} = 1 / max(d², d_min,k²) is read from the squared distance, with no root: the
    sample is within R_k when d² ≤ R_k², and the square is what eq. 9 divides by (the
    colony's inner loop computes this for every threat near each move it takes). Squares of
    coordinates within :data:`MAX_COORDINATE` neither overflow nor lose the floor."""
    acc = 0.0
    for s in (0.1, 0.3, 0.5, 0.7, 0.9):
        t = t0 + s * (t1 - t0)
        radius = active_radius(k, t, params)
        if radius <= 0.0:
            continue
        px, py, pz = threat_position_from(k, t, scan_from, knot_start, knots, params)
        dx, dy = x0 + s * (x1 - x0) - px, y0 + s * (y1 - y0) - py
        dz = height_offset(k, z0 + s * (z1 - z0), pz, params)
        square = dx * dx + dy * dy + dz * dz
        if square <= radius * radius:
            floor = max(params[k, P_CORE], 0.1 * radius)
            acc += 1.0 / max(square, floor * floor)
    return params[k, P_WEIGHT] * acc / 5.0


@step_kernel
def hover_threat_cost(x: float, y: float, z: float, t0: float, t1: float, speed: float,
                      scan: np.ndarray, knot_start: np.ndarray, knots: np.ndarray,
                      params: np.ndarray) -> float:
    """Eq. 9 for a wait at (x, y, z) from t0 to t1: the five points sampled in time, charged
    for v · (t1 − t0), the distance the UAV would fly meanwhile, so that a second in a threat's
    field costs the same hovering as flying (docs/model.md, "Waiting")."""
    total = 0.0
    for k in range(params.shape[0]):
        total += subpath_threat_term(k, x, y, z, t0, x, y, z, t1, scan[k], knot_start, knots,
                                     params)
    return speed * (t1 - t0) * total


@njit(cache=True)
def _threat_costs(points: np.ndarray, times: np.ndarray, speed: float, knot_start: np.ndarray,
                  knots: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Eq. 9 of every subpath. The path's times never decrease (:func:`check_path`), so each
    threat's knots are scanned on from where the subpath before left them: a long track is
    read once along the path."""
    out = np.empty(points.shape[0] - 1)
    scan = knot_start[:-1].copy()
    for i in range(points.shape[0] - 1):
        x0, y0, z0 = points[i, 0], points[i, 1], points[i, 2]
        x1, y1, z1 = points[i + 1, 0], points[i + 1, 1], points[i + 1, 2]
        for k in range(scan.shape[0]):
            while scan[k] + 1 < knot_start[k + 1] and knots[scan[k] + 1, 0] < times[i]:
                scan[k] += 1
        if x0 == x1 and y0 == y1 and z0 == z1:
            out[i] = hover_threat_cost(x0, y0, z0, times[i], times[i + 1], speed, scan,
                                       knot_start, knots, params)
        else:
            out[i] = subpath_threat_cost(x0, y0, z0, times[i], x1, y1, z1, times[i + 1], scan,
                                         knot_start, knots, params)
    return out


def subpath_threat_costs(problem: Problem, waypoints: np.ndarray,
                         times: np.ndarray | None = None) -> np.ndarray:
    """I_T(i) of every subpath (eq. 9), the terms that eq. 6 sums."""
    points, stamps = check_path(problem.scenario, waypoints, times)
    local = in_space(problem.world.to_local(points))
    return _threat_costs(local, stamps, problem.scenario.uav.speed,
                         *problem.local.threats.arrays())


def path_times(waypoints: np.ndarray, speed: float, start_time: float = 0.0) -> np.ndarray:
    """Times at each waypoint when flying the polyline at constant ``speed``."""
    return start_time + np.concatenate([[0.0], np.cumsum(polyline_lengths(waypoints))]) / speed


def check_path(scenario: Scenario, waypoints: np.ndarray, times: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints and their times (derived from length and speed when not given), or a
    PathError for a path that cannot be scored: bad shape, NaN or coordinates too far out to
    square, or times that disagree with the time model."""
    dims = scenario.dims
    shape = f"must be [{', '.join(AXES[:dims])}] points: the scenario is {dims}-D"
    try:
        points = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError):  # ragged, or not numbers
        raise PathError("path", "waypoints", shape) from None
    if points.ndim != 2 or points.shape[1] != dims:
        raise PathError("path", "waypoints", shape, list(points.shape))
    if len(points) < 2:
        raise PathError("path", "waypoints", "need at least two points", len(points))
    if not np.isfinite(points).all():
        raise PathError("path", "waypoints", "must be finite numbers")
    farthest = float(np.abs(points).max())
    if farthest > MAX_COORDINATE:
        raise PathError("path", "waypoints", f"must lie within {MAX_COORDINATE:g} m of the "
                        "map's origin", farthest)
    if times is None:
        return points, path_times(points, scenario.uav.speed, scenario.start_time)
    stamps = np.asarray(times, dtype=float).reshape(-1)
    if len(stamps) != len(points):
        raise PathError("path", "times", f"need one time per waypoint ({len(points)})",
                        len(stamps))
    if not np.isfinite(stamps).all():
        raise PathError("path", "times", "must be finite numbers")
    durations = np.diff(stamps)
    repeated = (points[1:] == points[:-1]).all(axis=1)
    backwards = (durations < 0) | ((durations == 0) & ~repeated)
    if backwards.any():
        raise PathError("path", "times", "must increase strictly (two may be equal only at a "
                        "repeated waypoint, as the derived times are)",
                        int(np.argmax(backwards)) + 1)
    _check_time_model(scenario, points, stamps)
    return points, stamps


def _check_time_model(scenario: Scenario, points: np.ndarray, stamps: np.ndarray) -> None:
    """Given times must be the UAV's (docs/model.md §4): the first is ``start_time`` and subpath i
    lasts L_i / v, to TIME_TOLERANCE relative plus the rounding of the clock and of the
    waypoints' coordinates.

    Under ``time_model: step`` every lattice move takes h / v, so a diagonal move is flown at
    √2 v; subpath i may then last L_i / v or L_i / (√2 v) (a connector, a continuous path or a
    piece of an axis move at v, a diagonal move or a piece of one at √2 v). On a 3-D lattice a
    move of length L in one step is flown at L / h · v: the climbs (Δz = dz, straight up, or
    with an axis or diagonal step) add the ratios dz / h, √(1 + (dz / h)²) and
    √(2 + (dz / h)²).

    A UAV that can hover (``uav.can_hover``) may also stay in place: a subpath of length 0
    may then last any time (a wait).
    """
    speed = scenario.uav.speed
    clock = _CLOCK_ULPS * max(abs(float(stamps[0])), abs(float(stamps[-1])), 1.0)
    if abs(stamps[0] - scenario.start_time) > clock:
        raise PathError("path", "times[0]", f"must be the scenario's start_time "
                        f"{scenario.start_time:g} s", float(stamps[0]))
    rounding = clock + _POSITION_ULPS * max(float(np.abs(points).max()), 1.0) / speed
    durations = np.diff(stamps)
    flight = polyline_lengths(points) / speed
    allowed = [flight]
    if scenario.time_model == "step":
        allowed += [flight / ratio for ratio in _step_speed_ratios(scenario)]
    consistent = (flight == 0.0) & scenario.uav.can_hover
    for expected in allowed:
        consistent |= np.abs(durations - expected) <= TIME_TOLERANCE * expected + rounding
    if consistent.all():
        return
    i = int(np.argmax(~consistent))
    rule = ("L / v" if scenario.time_model == "distance"
            else "L / v or, on a diagonal step, L / (√2 v)")
    raise PathError("path", f"times[{i + 1}]",
                    f"subpath {i} lasts {durations[i]:.6g} s but its {flight[i] * speed:.6g} m "
                    f"at uav.speed {speed:g} take {rule} = {flight[i]:.6g} s (time model "
                    f"{scenario.time_model}, tolerance {TIME_TOLERANCE:g} relative): the times "
                    "disagree with the UAV's speed", float(stamps[i + 1]))


def _step_speed_ratios(scenario: Scenario) -> list[float]:
    """The speeds, in units of v, at which the lattice moves other than an axis step are
    flown under ``time_model: step`` (a move of length L takes h / v). A start straight
    below or above the goal has no aligned frame, so no aligned spacing."""
    ratios = [math.sqrt(2.0)]
    if scenario.altitude is not None:
        spacings = {scenario.map_spacing, aligned_spacing(scenario)} - {0.0}  # both frames
        for spacing in spacings:
            q = scenario.altitude.resolution / spacing
            ratios += [q, scalar_hypot(1.0, q), math.sqrt(2.0 + q * q)]
    return ratios


def _endpoint_violation(scenario: Scenario, points: np.ndarray) -> str | None:
    """Why a path in map coordinates does not join the scenario's start and goal, or None."""
    if vector_length(points[0] - scenario.start) > POINT_TOLERANCE:
        return f"the path does not begin at the start {list(scenario.start)}"
    if vector_length(points[-1] - scenario.goal) > POINT_TOLERANCE:
        return f"the path does not end at the goal {list(scenario.goal)}"
    return None


def _first_violation(problem: Problem, points: np.ndarray, static_gap: np.ndarray,
                     touches_blocked: np.ndarray, mobile: tuple[np.ndarray, np.ndarray],
                     times: np.ndarray) -> str | None:
    """The violation met first along the path (a waypoint outside the map counts on the
    subpath that reaches it); on one subpath the first in the order map edge, static threat or
    zone, blocked cell, mobile core, then the band, terrain and climb limits; None if none."""
    scenario = problem.scenario
    outside = problem.outside_map(points)
    candidates = []
    if outside.any():
        i = int(np.argmax(outside))
        candidates.append((max(i - 1, 0), 0, f"waypoint {i} lies outside the map"))
    if (static_gap < 0).any():
        i = int(np.argmax(static_gap < 0))
        candidates.append((i, 1, f"subpath {i} enters a static threat or no-fly zone "
                              f"(clearance {static_gap[i]:.4g})"))
    if touches_blocked.any():
        i = int(np.argmax(touches_blocked))
        near = ("touches" if scenario.uav.radius == 0
                else f"comes within uav.radius {scenario.uav.radius:g} of")
        candidates.append((i, 2, f"subpath {i} {near} a blocked cell"))
    mobile_gap, entered = mobile
    if (mobile_gap < 0).any():
        i = int(np.argmax(mobile_gap < 0))
        candidates.append((i, 3, f"subpath {i} enters the core of mobile threat {entered[i]} "
                              f"between t={times[i]:.4g} and t={times[i + 1]:.4g}"))
    vertical = problem.vertical_problems(points)
    candidates += [(i, 4, f"subpath {i} {why}") for i, why in enumerate(vertical)
                   if why is not None][:1]
    return min(candidates)[2] if candidates else None


def evaluate(problem: Problem, waypoints: np.ndarray,
             times: np.ndarray | None = None) -> Metrics:
    """Score a polyline for a :class:`~uavplan.world.core.Problem` (eqs. 6–10).

    The problem's world — threat table and static obstacles, built once — is used as it is,
    so a planner scoring many candidates and the report scoring the result share it. The
    path is scored relative to the map (:attr:`Problem.local
    <uavplan.world.core.Problem.local>`), where its planner planned it.

    ``times`` (one per waypoint, strictly increasing but at a repeated waypoint) are used when
    given and must agree with
    the time model (the first is ``scenario.start_time``, each subpath lasts L / v; see
    ``_check_time_model``), else :class:`PathError`; without them they follow from length and
    ``uav.speed`` starting at ``scenario.start_time``.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> scenario = load_scenario(bundled_scenario("paper-set1-mobile"))
    >>> problem = Problem.from_scenario(scenario)
    >>> m = evaluate(problem, [scenario.start, scenario.goal])
    >>> round(m.length, 3), m.feasible
    (15.62, True)
    """
    points, stamps = check_path(problem.scenario, waypoints, times)
    endpoints = _endpoint_violation(problem.scenario, points)
    points, problem = problem.world.to_local(points), problem.local
    scenario = problem.scenario
    lengths = polyline_lengths(points)
    threat = float(_threat_costs(in_space(points), stamps, scenario.uav.speed,
                                 *problem.threats.arrays()).sum())
    fuel = float(scenario.costs.fuel_weight * lengths.sum())
    if scenario.climb_weight > 0:
        ascent = float(np.maximum(0.0, np.diff(points[:, 2])).sum())
        fuel += scenario.costs.fuel_weight * scenario.climb_weight * ascent
    static_gap, blocked = problem.static_clearance(points)
    mobile = problem.mobile_clearance(points, stamps)
    turns = np.degrees(turn_angles(points))
    violation = endpoints or _first_violation(problem, points, static_gap, blocked, mobile,
                                              stamps)
    hover = hover_seconds(lengths, stamps)
    terms, total = _objective(problem, points, stamps, lengths, threat, fuel, hover)
    return Metrics(
        threat_cost=threat,
        fuel_cost=fuel,
        total_cost=total,
        length=float(lengths.sum()),
        duration=float(stamps[-1] - stamps[0]),
        waypoints=len(points),
        total_turn_deg=float(turns.sum()),
        max_turn_deg=float(turns.max(initial=0.0)),
        min_static_clearance=finite_or_none(float(static_gap.min(initial=math.inf))),
        min_mobile_clearance=finite_or_none(float(mobile[0].min(initial=math.inf))),
        feasible=violation is None,
        violation=violation,
        terms=terms,
        hover_time=hover if scenario.uav.can_hover else None,
    )


def _objective(problem: Problem, points: np.ndarray, times: np.ndarray, lengths: np.ndarray,
               threat: float, fuel: float, hover: float
               ) -> tuple[dict[str, float] | None, float]:
    """The scenario objective's term values and total, or (None, I_T + I_F) for the paper's
    cost (eq. 8), plus ``costs.hover_weight`` per second of hover."""
    objective = problem.scenario.objective
    if objective is None:
        return None, threat + fuel + problem.scenario.costs.hover_weight * hover
    values = objective_values(objective, PathScores(problem, points, times, lengths, threat,
                                                    fuel, hover))
    return values, weighted_total(objective, values)
