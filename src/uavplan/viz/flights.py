"""The vehicles an animation or a viewer draws (one UAV, or every vehicle of a fleet), and
where each of them and each mobile threat is at evenly spaced times."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uavplan.model.scenario import Scenario
from uavplan.result import Path
from uavplan.world.core import World
from uavplan.world.threats import P_CORE

__all__ = ["Flight", "fleet_flights", "solo_flight", "timeline"]


@dataclass(frozen=True)
class Flight:
    """One vehicle's timed path as it is drawn: its legend ``name`` (raw text, escaped by each
    drawer), its ``color`` (a hex
    string) and the ``ring`` drawn around it while it flies, its radius plus half the fleet's
    separation, so that two rings touch exactly when two vehicles are at the separation
    (0 draws none)."""

    name: str
    path: Path
    color: str
    ring: float = 0.0


def solo_flight(path: Path, planner: str) -> list[Flight]:
    """A single UAV's flight, in its planner's colour and named by the planner."""
    from matplotlib.colors import to_hex

    from uavplan.viz.plot import PLANNER_COLORS

    return [Flight(planner or "path", path,
                   to_hex(PLANNER_COLORS.get(planner, "tab:blue")))]


def fleet_flights(scenario: Scenario, flights: Sequence[tuple[str, Path]]) -> list[Flight]:
    """The vehicles of ``scenario``'s fleet given as (name, path) pairs, each in its colour
    (:func:`~uavplan.viz.plot.vehicle_color`, by its place in the fleet, as in the plan's
    figure) with its separation ring."""
    from uavplan.viz.plot import vehicle_color

    assert scenario.fleet is not None
    order = list(scenario.fleet.names)
    half = scenario.fleet.separation / 2
    return [Flight(name, path, vehicle_color(order.index(name)),
                   scenario.vehicle(order.index(name)).uav.radius + half)
            for name, path in flights]


def timeline(world: World, flights: Sequence[Flight], frames: int) -> dict[str, np.ndarray]:
    """Samples at ``frames`` evenly spaced times from the first departure to the last
    arrival: ``uavs`` (frames, vehicles, dims), each vehicle's position (at its start before
    it leaves and at its goal once it has arrived), ``airborne`` (frames, vehicles), and each
    mobile threat's position in the paths' dimensions (``threats``, z 0 for a column), its
    radius and its core radius plus uav.radius (``cores``; 0 while the threat is not in the
    airspace)."""
    paths = [flight.path for flight in flights]
    t = np.linspace(min(float(p.times[0]) for p in paths),
                    max(float(p.times[-1]) for p in paths), frames)
    dims = paths[0].dims
    uavs = np.stack([np.column_stack([np.interp(t, p.times, p.waypoints[:, i])
                                      for i in range(dims)]) for p in paths], axis=1)
    airborne = np.column_stack([(p.times[0] <= t) & (t <= p.times[-1]) for p in paths])
    table = world.threats
    cores = np.where(table.active_at(t), table.params[:, P_CORE] + world.scenario.uav.radius, 0.0)
    return {"t": t, "uavs": uavs, "airborne": airborne,
            "threats": table.positions_3d(t)[..., :dims], "radii": table.radii(t),
            "cores": cores}
