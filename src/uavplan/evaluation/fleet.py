"""A fleet's paths scored together (docs/model.md, "Fleets"): each vehicle's own metrics from
the one evaluator, and every pair's closest approach, exact between waypoints too.

Two vehicles both fly straight at constant speed between their waypoints, so on each piece of
time where neither turns their offset moves along a segment and its least length has a closed
form: the distance is that of one vehicle's move to the other read as a mobile threat
(:func:`~uavplan.world.threats.flight_threat`), the same code every core check uses. A vehicle
is in the air from its first waypoint's time to its last one's; outside that it counts for
nobody.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uavplan.evaluation.evaluate import Metrics, evaluate
from uavplan.model.scenario import finite_or_none
from uavplan.result import Path
from uavplan.world.core import World
from uavplan.world.geometry import in_space
from uavplan.world.threats import ThreatTable, flight_threat, mobile_clearance

__all__ = ["Approach", "FleetMetrics", "closest_approaches", "closest_instant", "evaluate_fleet"]

#: How much closer than the separation two vehicles may come before it counts as a conflict:
#: the rounding of the distance computation, far below any planner's margin.
SEPARATION_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Approach:
    """Vehicles ``first`` and ``second`` at their closest: ``clearance`` is the least centre
    distance less both radii (inf when they are never in the air together), reached during
    the first vehicle's move that lasts ``during`` (its start and end times)."""

    first: str
    second: str
    clearance: float
    during: tuple[float, float]

    def to_dict(self) -> dict[str, object]:
        """The approach as JSON."""
        return {"first": self.first, "second": self.second,
                "clearance": finite_or_none(self.clearance), "during": list(self.during)}


@dataclass(frozen=True)
class FleetMetrics:
    """What a fleet's plan scores as a whole.

    ``total_cost`` sums the vehicles' costs (None unless every vehicle has a path);
    ``makespan`` is the last arrival; ``closest`` is the pair that comes nearest (None with
    fewer than two paths); ``conflicts`` are the pairs closer than ``separation``; ``feasible``
    holds when every vehicle has a feasible path and there is no conflict.
    """

    feasible: bool
    total_cost: float | None
    makespan: float | None
    separation: float
    closest: Approach | None
    conflicts: tuple[Approach, ...]

    def to_dict(self) -> dict[str, object]:
        """The metrics as JSON."""
        return {"feasible": self.feasible, "total_cost": self.total_cost,
                "makespan": self.makespan, "separation": self.separation,
                "closest": None if self.closest is None else self.closest.to_dict(),
                "conflicts": [c.to_dict() for c in self.conflicts]}


def closest_approaches(names: Sequence[str], paths: Sequence[Path], radii: Sequence[float]
                       ) -> list[Approach]:
    """Every pair's closest approach, in pair order (i < j): the least clearance over the
    moves of vehicle i against vehicle j's flight, exactly (closed form per piece). The paths
    are best given relative to the map (:meth:`World.to_local
    <uavplan.world.core.World.to_local>`), as the planners planned them: far from (0, 0) a
    coordinate's rounding exceeds the separation's tolerance."""
    points = [in_space(np.asarray(p.waypoints, dtype=float)) for p in paths]
    times = [np.asarray(p.times, dtype=float) for p in paths]
    flights = [ThreatTable.from_threats([flight_threat(p.waypoints, p.times, 0.0)])
               for p in paths]
    out = []
    for i, j in itertools.combinations(range(len(paths)), 2):
        gaps, _ = mobile_clearance(points[i], times[i], radii[i] + radii[j],
                                   *flights[j].arrays())
        move = int(np.argmin(gaps))
        out.append(Approach(names[i], names[j], float(gaps[move]),
                            (float(paths[i].times[move]), float(paths[i].times[move + 1]))))
    return out


def closest_instant(first: Path, second: Path, during: tuple[float, float]
                    ) -> tuple[float, np.ndarray, np.ndarray]:
    """The instant within ``during`` (a window of ``first``'s flight, as an :class:`Approach`
    gives it) at which the two vehicles' centres are nearest while both are in the air, and
    both centres then (x, y, z; z 0 in a plane). Between the cuts at both flights' waypoint
    times both move linearly, so the nearest instant of each piece has a closed form."""
    lo, hi = max(during[0], float(second.times[0])), min(during[1], float(second.times[-1]))
    if lo > hi:
        raise ValueError(f"the vehicles are never in the air together within {list(during)}")
    knots = np.concatenate([first.times, second.times]).astype(float)
    cuts = np.unique(np.concatenate([[lo, hi], knots[(knots > lo) & (knots < hi)]]))
    here, there = _positions(first, cuts), _positions(second, cuts)
    if len(cuts) == 1:
        return lo, here[0], there[0]
    start, change = (here - there)[:-1], np.diff(here - there, axis=0)
    squared = (change * change).sum(axis=1)
    along = -(start * change).sum(axis=1)
    u = np.clip(np.divide(along, squared, out=np.zeros_like(along), where=squared > 0.0),
                0.0, 1.0)
    k = int(np.argmin(np.linalg.norm(start + u[:, None] * change, axis=1)))
    return (float(cuts[k] + u[k] * (cuts[k + 1] - cuts[k])),
            here[k] + u[k] * (here[k + 1] - here[k]), there[k] + u[k] * (there[k + 1] - there[k]))


def _positions(path: Path, times: np.ndarray) -> np.ndarray:
    """Where ``path`` is at each of ``times`` (rows x, y, z), straight and at constant speed
    between its waypoints."""
    points = in_space(np.asarray(path.waypoints, dtype=float))
    return np.stack([np.interp(times, path.times, points[:, axis]) for axis in range(3)], -1)


def evaluate_fleet(world: World, paths: Sequence[Path | None]
                   ) -> tuple[list[Metrics | None], FleetMetrics]:
    """Score the paths of the fleet of ``world``'s scenario, one per vehicle in fleet order
    (None for a vehicle without one): each vehicle's :class:`Metrics` in its own problem (the
    scenario's threats, not the other vehicles), and the fleet's :class:`FleetMetrics`."""
    fleet = world.scenario.fleet
    if fleet is None:
        raise ValueError(f"scenario {world.scenario.name!r} has no fleet")
    if len(paths) != len(fleet.uavs):
        raise ValueError(f"{len(paths)} paths for a fleet of {len(fleet.uavs)} vehicles")
    metrics: list[Metrics | None] = []
    for index, path in enumerate(paths):
        metrics.append(None if path is None else
                       evaluate(world.vehicle_problem(index), path.waypoints, path.times))
    flying = [i for i, path in enumerate(paths) if path is not None]
    local = [Path(world.to_local(np.asarray(p.waypoints, dtype=float)), p.times)
             for p in paths if p is not None]
    approaches = closest_approaches([fleet.uavs[i].name for i in flying], local,
                                    [world.scenario.vehicle(i).uav.radius for i in flying])
    complete = len(flying) == len(paths)
    conflicts = tuple(a for a in approaches
                      if a.clearance < fleet.separation - SEPARATION_TOLERANCE)
    feasible = complete and not conflicts and all(m is not None and m.feasible for m in metrics)
    return metrics, FleetMetrics(
        feasible=feasible,
        total_cost=sum(m.total_cost for m in metrics if m is not None) if complete else None,
        makespan=max(float(paths[i].times[-1]) for i in flying) if flying else None,
        separation=fleet.separation,
        closest=min(approaches, key=lambda a: a.clearance, default=None),
        conflicts=conflicts)
