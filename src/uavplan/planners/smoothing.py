"""Path smoothing that stays feasible: shortcutting, then a B-spline re-sampled to waypoints.

Every step is kept only if the evaluator finds the new path feasible and neither its total cost
nor its total heading change is higher than before, so smoothing can only help. The path is
flown at uav.speed from its start time (times follow from length), so a path that waits in
place is left as it is.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.interpolate import make_splprep

from uavplan.evaluation.evaluate import Metrics, evaluate, path_times
from uavplan.result import Path, Result
from uavplan.world.core import Problem

__all__ = ["SAMPLES", "smooth_path", "smooth_result"]

#: Waypoints the spline is re-sampled to.
SAMPLES = 60


def _timed(problem: Problem, waypoints: np.ndarray, start_time: float) -> Path:
    """``waypoints`` flown at uav.speed from ``start_time``."""
    return Path(waypoints, path_times(waypoints, problem.scenario.uav.speed, start_time))


def _no_worse(candidate: Metrics, current: Metrics) -> bool:
    return (candidate.feasible and candidate.total_cost <= current.total_cost + 1e-12
            and candidate.total_turn_deg <= current.total_turn_deg + 1e-9)


def _past(deadline: float | None) -> bool:
    """Whether the ``time.perf_counter()`` deadline (None: none) has passed."""
    return deadline is not None and time.perf_counter() > deadline


def _shortcut(problem: Problem, path: Path, metrics: Metrics, deadline: float | None = None
              ) -> tuple[Path, Metrics]:
    """Greedy shortcutting: from each kept waypoint, jump to the farthest later one whose
    straight join keeps the whole path feasible and no worse. A join that is not free itself
    (:meth:`World.motion_free <uavplan.world.core.World.motion_free>`) cannot make a feasible path,
    so only the others are scored whole; a join back to the same point (a path that loops, as
    one that cannot hover may, to let a threat pass) has no length and is no join. At the
    ``deadline`` it stops with the shortcuts taken so far."""
    points = path.waypoints
    start = float(path.times[0])
    i = 0
    while i < len(points) - 2 and not _past(deadline):
        for j in range(len(points) - 1, i + 1, -1):
            if _past(deadline):
                break
            if np.array_equal(points[i], points[j]):
                continue
            candidate = _timed(problem, np.vstack([points[: i + 1], points[j:]]), start)
            if not problem.motion_free(candidate.waypoints[i:i + 2], candidate.times[i:i + 2])[0]:
                continue
            scored = evaluate(problem, candidate.waypoints, candidate.times)
            if _no_worse(scored, metrics):
                points, path, metrics = candidate.waypoints, candidate, scored
                break
        i += 1
    return path, metrics


def _spline(problem: Problem, path: Path, metrics: Metrics, samples: int
            ) -> tuple[Path, Metrics]:
    """An interpolating-to-smoothing B-spline through the waypoints, re-sampled evenly by
    arc length; the smoothest accepted one wins."""
    points = path.waypoints
    if len(points) < 3:
        return path, metrics
    start = float(path.times[0])
    scale = float(np.ptp(points, axis=0).max()) or 1.0
    degree = min(3, len(points) - 1)
    for smoothing in (0.02, 0.005, 0.001, 0.0):
        try:
            spline, u = make_splprep(points.T, k=degree, s=smoothing * scale**2 * len(points))
        except ValueError:
            continue
        curve = np.asarray(spline(np.linspace(u[0], u[-1], samples))).T
        curve[0], curve[-1] = points[0], points[-1]
        candidate = _timed(problem, curve, start)
        scored = evaluate(problem, candidate.waypoints, candidate.times)
        if _no_worse(scored, metrics):
            return candidate, scored
    return path, metrics


def smooth_path(problem: Problem, path: Path, samples: int = SAMPLES,
                deadline: float | None = None) -> tuple[Path, Metrics]:
    """Shortcut, then spline-smooth ``path``, relative to the map as planners plan
    (:attr:`Problem.local <uavplan.world.core.Problem.local>`); returns the smoothed path and
    its metrics. A path that is infeasible to begin with, that waits in place (its candidates
    are timed from their lengths, which would drop the waits), or whose smoothing the map's own
    coordinates would make worse, is returned as it is. At the ``time.perf_counter()``
    ``deadline`` the shortcutting stops with what it has and the spline is not tried."""
    smoothed, metrics, _ = _smoothed(problem, path, samples, deadline)
    return smoothed, metrics


def _smoothed(problem: Problem, path: Path, samples: int, deadline: float | None
              ) -> tuple[Path, Metrics, bool]:
    """:func:`smooth_path`, and whether its ``deadline`` cut it short (before the spline)."""
    metrics = evaluate(problem, path.waypoints, path.times)
    if not metrics.feasible or metrics.hover_time:
        return path, metrics, False
    local = problem.local
    # the candidates are timed from their lengths in the local frame; the path itself keeps
    # the metrics of its map coordinates, whose rounding the local frame cannot judge
    moved = Path(problem.world.to_local(path.waypoints), path.times)
    moved, local_metrics = _shortcut(local, moved, metrics, deadline)
    cut_short = _past(deadline)
    if not cut_short:
        moved, _ = _spline(local, moved, local_metrics, samples)
    smoothed = Path(problem.path_to_map(moved.waypoints), moved.times)
    scored = evaluate(problem, smoothed.waypoints, smoothed.times)
    if _no_worse(scored, metrics):
        return smoothed, scored, cut_short
    return path, metrics, cut_short


def smooth_result(problem: Problem, result: Result, deadline: float | None = None) -> Result:
    """``result`` with its path smoothed and re-scored (a planner-independent option), within
    the ``time.perf_counter()`` ``deadline`` if one is given (``smoothing_cut_short`` in its
    stats says whether it stopped there)."""
    if result.path is None or result.metrics is None or not result.metrics.feasible:
        return result
    path, metrics, cut_short = _smoothed(problem, result.path, SAMPLES, deadline)
    extras = {**result.stats.extras, "smoothed": True,
              "unsmoothed_total_cost": result.metrics.total_cost,
              "unsmoothed_total_turn_deg": result.metrics.total_turn_deg}
    if deadline is not None:
        extras["smoothing_cut_short"] = cut_short
    return replace(result, path=path, metrics=metrics, stats=replace(result.stats,
                                                                     extras=extras))
