"""The vehicles a figure, an animation or a viewer draws (one UAV, or every vehicle of a
fleet; built by :func:`~uavplan.viz.plot.solo_flight` and
:func:`~uavplan.viz.plot.fleet_flights`), and where each of them and each mobile threat is at
evenly spaced times."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from uavplan.result import Path
    from uavplan.world.core import World

__all__ = ["Flight", "timeline", "vehicle_color"]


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


def vehicle_color(index: int) -> str:
    """The colour (hex) of a fleet's vehicle ``index`` in every figure, animation and viewer:
    matplotlib's ten categorical colours in turn."""
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    colors = colormaps["tab10"].colors
    return to_hex(colors[index % len(colors)])


def timeline(world: World, flights: Sequence[Flight], frames: int) -> dict[str, np.ndarray]:
    """Samples at ``frames`` evenly spaced times from the first departure to the last
    arrival: ``uavs`` (frames, vehicles, dims), each vehicle's position (at its start before
    it leaves and at its goal once it has arrived), ``airborne`` (frames, vehicles), and each
    mobile threat's position in the paths' dimensions (``threats``, z 0 for a column), its
    radius and its core radius plus uav.radius (``cores``; 0 while the threat is not in the
    airspace)."""
    from uavplan.world.threats import P_CORE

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
