"""At most n interior waypoints: the cheapest path whose waypoints are picked, in order, from
points along a given path, for objectives that charge per waypoint (SPSO's altitude and angle
terms) or planners whose encoding has n nodes.

The candidates are the path's turning vertices and points spaced evenly along it by arc length
(heights above the ground interpolated when the band is above it, so a candidate keeps the
path's clearance of the terrain). Over them, a dynamic programme minimises the problem's
piecewise cost (:class:`~uavplan.evaluation.objective.PiecewiseCost`) exactly: subpath and
waypoint terms with the last waypoint in the state, corner terms (turn, climb-angle change)
with the last two, the count of waypoints so far in both. Only moves the evaluator finds free
(:meth:`World.moves_free <uavplan.world.core.World.moves_free>`) are taken; the result is
scored by the evaluator and kept only when it is feasible.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import Metrics, evaluate, path_times
from uavplan.evaluation.objective import PiecewiseCost
from uavplan.jit import njit
from uavplan.model.scenario import Scenario
from uavplan.result import Path, Result
from uavplan.world.core import Problem
from uavplan.world.geometry import in_space

__all__ = ["CANDIDATES", "CANDIDATES_WITH_CORNERS", "limit_nodes", "path_of_at_most",
           "unsupported"]

#: How many candidates are spread along the path (besides its turning vertices): the search
#: is O(N² n) without corner terms, and when the cheapest chain without them turns by a
#: charged angle, O(N³ n) with them, on the same candidates.
CANDIDATES, CANDIDATES_WITH_CORNERS = 200, 120


def unsupported(scenario: Scenario) -> str | None:
    """Why no path of fewer waypoints can be chosen for ``scenario`` (a fleet: one vehicle's
    fewer waypoints would change when it meets the others; mobile threats: their cost and
    clearance depend on when each subpath is flown), or None."""
    if scenario.fleet is not None:
        return ("not for a fleet: one vehicle's fewer waypoints would change when it meets "
                "the others")
    if scenario.mobile_threats:
        return ("not for a scenario with mobile threats: their cost and clearance depend on "
                "when each subpath is flown")
    return None


def path_of_at_most(problem: Problem, path: Path, interior: int,
                    candidates: int | None = None) -> tuple[Path, Metrics] | None:
    """The cheapest feasible path with at most ``interior`` interior waypoints chosen along
    ``path`` (its turning vertices and :data:`CANDIDATES` points spread along it, or
    :data:`CANDIDATES_WITH_CORNERS` for an objective with corner terms), flown at uav.speed
    from the path's start time, with its metrics; None when no such path is feasible. Raises
    ValueError for a negative ``interior`` and for a problem with mobile threats (their cost
    and their cores' clearance depend on when each subpath is flown)."""
    if interior < 0:
        raise ValueError(f"must be at least 0, not {interior}")
    refused = unsupported(problem.scenario)
    if refused is not None:
        raise ValueError(refused)
    local = problem.local
    cost = PiecewiseCost(local)
    count = candidates or (CANDIDATES_WITH_CORNERS if cost.has_corners else CANDIDATES)
    points = _candidates(local, problem.world.to_local(path.waypoints), count)
    interior = min(interior, len(points) - 2)
    moves = _move_costs(local, cost, points)
    waypoint_costs = cost.nodes(points)
    chain = _cheapest(moves, waypoint_costs, interior)
    if cost.has_corners and _corner_total(cost, points[chain]) > 0:
        chain = _cheapest_with_corners(moves, waypoint_costs,
                                       _corner_costs(cost, points, moves), interior)
    if not len(chain):
        return None
    waypoints = problem.path_to_map(points[chain])
    waypoints[0], waypoints[-1] = path.waypoints[0], path.waypoints[-1]
    timed = Path(waypoints, path_times(waypoints, problem.scenario.uav.speed,
                                       float(path.times[0])))
    metrics = evaluate(problem, timed.waypoints, timed.times)
    return (timed, metrics) if metrics.feasible else None


#: Relative difference under which the planned path counts as no costlier than the one chosen
#: along it (a straight path and the same line through collinear waypoints differ by rounding).
SAME_COST = 1e-12


def limit_nodes(problem: Problem, result: Result, interior: int, *,
                field: str = "max_nodes") -> Result:
    """``result`` with its path replaced by the cheapest one of at most ``interior`` interior
    waypoints along it (:func:`path_of_at_most`), re-scored; the path itself is kept when it
    has so few and is no costlier. Either way its stats record the budget and the planned
    path's cost and waypoints. A result without a feasible path is returned as it is.
    Raises :class:`~uavplan.errors.ParameterError` naming ``field`` for a problem with
    mobile threats, a path that waits in place, or a path along which no path of so few
    waypoints is feasible."""
    if result.path is None or result.metrics is None or not result.metrics.feasible:
        return result
    name = problem.scenario.name
    if result.metrics.hover_time:
        raise ParameterError(name, field, "not for a path that waits in place: the "
                             "chosen path is flown without waits")
    try:
        found = path_of_at_most(problem, result.path, interior)
    except ValueError as error:
        raise ParameterError(name, field, str(error)) from None
    has_few = len(result.path.waypoints) - 2 <= interior
    if found is None or (has_few and found[1].total_cost
                         >= result.metrics.total_cost * (1.0 - SAME_COST)):
        if not has_few:
            raise ParameterError(name, field, f"no feasible path of at most {interior} "
                                 f"interior waypoints along the planned one")
        found = result.path, result.metrics
    path, metrics = found
    extras = {**result.stats.extras, "max_nodes": interior,
              "unlimited_total_cost": result.metrics.total_cost,
              "unlimited_interior_waypoints": len(result.path.waypoints) - 2}
    return replace(result, path=path, metrics=metrics,
                   stats=replace(result.stats, extras=extras))


def _corner_total(cost: PiecewiseCost, chosen: np.ndarray) -> float:
    """What the corners of the polyline ``chosen`` add."""
    if len(chosen) < 3:
        return 0.0
    return float(cost.corners(chosen[:-2], chosen[1:-1], chosen[2:]).sum())


def _candidates(problem: Problem, waypoints: np.ndarray, count: int) -> np.ndarray:
    """The path's start, goal and turning vertices (evenly thinned to ``count`` when there
    are more) and ``count`` points evenly spaced by arc length, in order along the path, no
    two neighbours at the same (x, y): a corner needs a horizontal move on each side."""
    waypoints = np.asarray(waypoints, dtype=float)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    turning = arc[_turning_vertices(waypoints)]
    if len(turning) > count:
        turning = turning[np.linspace(0, len(turning) - 1, count).round().astype(int)]
    stations = np.unique(np.concatenate([turning, np.linspace(0.0, arc[-1], count)]))
    points = np.column_stack([np.interp(stations, arc, column) for column in waypoints.T])
    ground = getattr(problem.validity, "band_ground", None)
    if ground is not None:
        above = waypoints[:, 2] - ground.height_at(waypoints[:, 0], waypoints[:, 1])
        points[:, 2] = np.interp(stations, arc, above) + ground.height_at(points[:, 0],
                                                                          points[:, 1])
    kept = [0]
    for i in range(1, len(points)):
        if (points[i, :2] != points[kept[-1], :2]).any():
            kept.append(i)
    last = len(points) - 1
    if kept[-1] != last:  # the goal shares the last kept point's (x, y): it takes its place
        if len(kept) > 1:
            kept[-1] = last
        else:
            kept.append(last)
    return points[kept]


def _turning_vertices(waypoints: np.ndarray) -> np.ndarray:
    """The indices of the start, the goal and the vertices where the path changes direction."""
    steps = np.diff(waypoints, axis=0)
    cross = np.abs(np.cross(in_space(steps[:-1]), in_space(steps[1:]))).sum(axis=1)
    bends = np.flatnonzero((cross > 1e-9) | ((steps[:-1] * steps[1:]).sum(axis=1) <= 0)) + 1
    return np.concatenate([[0], bends, [len(waypoints) - 1]])


def _move_costs(problem: Problem, cost: PiecewiseCost, points: np.ndarray) -> np.ndarray:
    """(N, N): the cost of the straight move from candidate i to a later candidate j, inf
    where it is not free or j ≤ i."""
    i, j = np.triu_indices(len(points), k=1)
    moves = np.full((len(points), len(points)), np.inf)
    free = problem.moves_free(points[i], points[j])
    i, j = i[free], j[free]
    moves[i, j] = cost.subpaths(points[i], points[j])
    return moves


def _corner_costs(cost: PiecewiseCost, points: np.ndarray, moves: np.ndarray) -> np.ndarray:
    """(N, N, N): what the corner h → i → j adds, for free moves h → i and i → j (inf
    elsewhere)."""
    n = len(points)
    corners = np.full((n, n, n), np.inf)
    into, out = np.nonzero(np.isfinite(moves))
    for middle in range(1, n - 1):
        before = into[out == middle]
        after = out[into == middle]
        if not len(before) or not len(after):
            continue
        h, j = np.repeat(before, len(after)), np.tile(after, len(before))
        corners[h, middle, j] = cost.corners(points[h], points[np.full(len(h), middle)],
                                             points[j])
    return corners


@njit(cache=True)
def _cheapest(moves: np.ndarray, waypoint_costs: np.ndarray, interior: int) -> np.ndarray:
    """Candidates 0 … N − 1 in order, at most ``interior`` between: the cheapest chain by
    Σ moves + Σ waypoint costs of its interior ones (ties to the fewest waypoints, then the
    earliest); empty when the goal cannot be reached."""
    n = len(moves)
    best = np.full((interior + 2, n), np.inf)
    parent = np.full((interior + 2, n), -1)
    best[0, 0] = 0.0
    for edges in range(1, interior + 2):
        for j in range(1, n):
            for i in range(j):
                if best[edges - 1, i] == np.inf or moves[i, j] == np.inf:
                    continue
                value = best[edges - 1, i] + moves[i, j] + (waypoint_costs[i] if i else 0.0)
                if value < best[edges, j]:
                    best[edges, j], parent[edges, j] = value, i
    edges = 1
    for k in range(2, interior + 2):
        if best[k, n - 1] < best[edges, n - 1]:
            edges = k
    if best[edges, n - 1] == np.inf:
        return np.zeros(0, dtype=np.int64)
    chain = np.zeros(edges + 1, dtype=np.int64)
    chain[edges] = n - 1
    for k in range(edges, 0, -1):
        chain[k - 1] = parent[k, chain[k]]
    return chain


@njit(cache=True)
def _cheapest_with_corners(moves: np.ndarray, waypoint_costs: np.ndarray,
                           corners: np.ndarray, interior: int) -> np.ndarray:
    """:func:`_cheapest` with ``corners[h, i, j]`` added at each interior waypoint i between
    h and j: the state is the last move (i, j)."""
    n = len(moves)
    best = np.full((interior + 2, n, n), np.inf)
    parent = np.full((interior + 2, n, n), -1)
    for j in range(1, n):
        best[1, 0, j] = moves[0, j]
    for edges in range(2, interior + 2):
        for i in range(1, n - 1):
            for j in range(i + 1, n):
                if moves[i, j] == np.inf:
                    continue
                for h in range(i):
                    if best[edges - 1, h, i] == np.inf:
                        continue
                    value = (best[edges - 1, h, i] + moves[i, j] + waypoint_costs[i]
                             + corners[h, i, j])
                    if value < best[edges, i, j]:
                        best[edges, i, j], parent[edges, i, j] = value, h
    edges, last = 1, 0
    for k in range(1, interior + 2):
        for i in range(n - 1):
            if best[k, i, n - 1] < best[edges, last, n - 1]:
                edges, last = k, i
    if best[edges, last, n - 1] == np.inf:
        return np.zeros(0, dtype=np.int64)
    chain = np.zeros(edges + 1, dtype=np.int64)
    chain[edges], chain[edges - 1] = n - 1, last
    for k in range(edges, 1, -1):
        chain[k - 2] = parent[k, chain[k - 1], chain[k]]
    return chain
