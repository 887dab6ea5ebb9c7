"""Figures: the scenario, paths, convergence curves. matplotlib is imported only inside the
functions; each takes ``ax=None`` and returns the axes it drew on.

Figures are :class:`matplotlib.figure.Figure` objects drawn by Agg (:func:`new_figure`), never
pyplot's: plotting from the library chooses no backend and registers no figure, so it changes
nothing in the caller's matplotlib session.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from html import escape
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan.errors import OutputError, printable
from uavplan.model.scenario import Altitude, Scenario
from uavplan.viz.flights import Flight, vehicle_color

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from uavplan.result import Path
    from uavplan.world.core import Problem, World

__all__ = [
    "MAX_FIGURE_NAME",
    "PLANNER_COLORS",
    "altitude_band",
    "figure_text",
    "fleet_flights",
    "legend_beside",
    "new_figure",
    "plot_altitude_profile",
    "plot_convergence",
    "plot_fleet",
    "plot_path",
    "plot_result_3d",
    "plot_scenario",
    "plot_threat_profile",
    "plot_uav_positions",
    "save_figure",
    "solo_flight",
]

PLANNER_COLORS = {"aco": "tab:orange", "aco-apf": "tab:blue", "astar": "tab:gray",
                  "optimal": "tab:green"}
#: Mobile threats' colours: none is a planner's, so a threat is never read as a path.
MOBILE_COLORS = ("tab:red", "tab:purple", "tab:pink", "tab:olive", "tab:cyan")
ZONE_STYLE = {"facecolor": "tan", "edgecolor": "saddlebrown", "alpha": 0.6, "lw": 0.8,
              "hatch": "//"}


#: Characters of a name drawn in a figure: a title is one line, and drawing costs grow with it.
MAX_FIGURE_NAME = 80


def figure_text(name: str, html: bool = False) -> str:
    """``name`` as a figure draws it: plain text of at most :data:`MAX_FIGURE_NAME` characters
    with its control characters escaped, and ``$`` escaped so that no math is typeset —
    for matplotlib (mathtext) by default, or for a web page (``html``: ``&``, ``<`` and ``>``
    as entities, ``$`` as ``&#36;``, which neither the browser nor plotly's MathJax reads)."""
    short = printable(name if len(name) <= MAX_FIGURE_NAME
                      else name[:MAX_FIGURE_NAME - 1] + "…")
    if html:
        return escape(short, quote=False).replace("$", "&#36;")
    return short.replace("$", r"\$")


def new_figure(**options: Any) -> Figure:
    """A figure of its own with an Agg canvas (``options`` as for ``Figure``): no pyplot, so no
    process-wide backend or figure registry is touched, and nothing needs closing."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(**options)
    FigureCanvasAgg(figure)
    return figure


def _axes(ax: Axes | None) -> Axes:
    return ax if ax is not None else new_figure(figsize=(6, 6)).add_subplot()


def plot_scenario(world: World, ax: Axes | None = None,
                  times: Sequence[float] = (0.0,), track_until: float | None = None) -> Axes:
    """Draw the world's map, static threats with influence rings, no-fly polygons, mobile
    threats at ``times`` with their tracks up to ``track_until``, S and D, with a legend entry
    for each kind and a scale bar (from the tables the world holds: nothing is rebuilt)."""
    from matplotlib.patches import Circle, PathPatch, Rectangle
    from matplotlib.path import Path as DrawPath

    ax = _axes(ax)
    scenario = world.scenario
    b = scenario.bounds
    if world.obstacles.blocked is not None:
        blocked = world.obstacles.blocked
        s = world.obstacles.cell_size
        ax.imshow(blocked, cmap="Greys", origin="lower", vmin=0, vmax=1.5,
                  extent=(0, blocked.shape[1] * s, 0, blocked.shape[0] * s))
        ax.add_patch(Rectangle((0, 0), 0, 0, color="dimgray", label="blocked cell"))
    influence_labelled = False
    for i, threat in enumerate(scenario.static_threats):
        color = ("gold", "yellowgreen")[i % 2]
        ax.add_patch(Circle(threat.center, threat.radius, color=color, alpha=0.8, lw=0,
                            label="static threat" if i == 0 else None))
        if threat.influence > 0:
            ax.add_patch(Circle(threat.center, threat.radius + threat.influence, fill=False,
                                ls=":", color=color, lw=0.8,
                                label=None if influence_labelled else "APF influence"))
            influence_labelled = True
    for i, zone in enumerate(scenario.no_fly_zones):
        rings = [zone.polygon, *zone.holes]
        outline = DrawPath.make_compound_path(*(DrawPath(np.vstack([r, r[:1]]), closed=True)
                                                for r in rings))
        ax.add_patch(PathPatch(outline, **ZONE_STYLE, label="no-fly zone" if i == 0 else None))
    table = world.threats
    horizon = track_until if track_until is not None else max(times, default=0.0)
    track_t = np.linspace(0.0, max(horizon, 1e-9), 100)
    tracks = table.positions(track_t)
    for k in range(table.count):
        color = MOBILE_COLORS[k % len(MOBILE_COLORS)]
        first = k == 0
        ax.plot(tracks[:, k, 0], tracks[:, k, 1], color=color, lw=0.8, ls="--",
                label="mobile track" if first else None)
        for j, t in enumerate(times):
            x, y = table.positions(t)[k]
            ax.add_patch(Circle((x, y), table.radii(t)[k], color=color,
                                alpha=0.10 + 0.25 * (j + 1) / len(times), lw=0,
                                label="mobile influence" if first and j == 0 else None))
            core = table.params[k, 2]
            if core > 0 and table.active_at(t)[k]:
                ax.add_patch(Circle((x, y), core, color=color, alpha=0.8, lw=0,
                                    label="mobile core" if first and j == 0 else None))
    if scenario.terrain is not None:
        _draw_terrain(scenario, ax)
    ax.plot(*scenario.start_xy, "k^", ms=8, label="S")
    ax.plot(*scenario.goal_xy, "k*", ms=11, label="D")
    ax.set_xlim(b.xmin, b.xmax)
    ax.set_ylim(b.ymin, b.ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m), east")
    ax.set_ylabel("y (m), north")
    _scale_bar(ax, b.xmax - b.xmin)
    return ax


def _draw_terrain(scenario: Scenario, ax: Axes) -> None:
    """Ground height contours under the top view of a terrain scenario."""
    from uavplan.model.terrain import terrain_from_scenario

    ground = terrain_from_scenario(scenario)
    assert ground is not None
    b = scenario.bounds
    xs, ys = np.linspace(b.xmin, b.xmax, 200), np.linspace(b.ymin, b.ymax, 200)
    X, Y = np.meshgrid(xs, ys)
    filled = ax.contourf(X, Y, ground.height_at(X, Y), levels=12, cmap="terrain", alpha=0.45,
                         zorder=0)
    ax.get_figure().colorbar(filled, ax=ax, shrink=0.7, label="ground height (m)",
                             orientation="horizontal", pad=0.1)


def _scale_bar(ax: Axes, width: float) -> None:
    """A bar of a round length (1, 2 or 5 × 10^k m, about a fifth of the map) in a corner."""
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    exponent = 10.0 ** np.floor(np.log10(width / 5))
    length = max(m * exponent for m in (1, 2, 5) if m * exponent <= width / 4)
    ax.add_artist(AnchoredSizeBar(ax.transData, length, f"{length:g} m", "lower right",
                                  pad=0.4, sep=3, frameon=False, size_vertical=width / 200))


def plot_path(waypoints: Any, ax: Axes | None = None, label: str | None = None,
              color: str | None = None, **style: Any) -> Axes:
    """Draw a polyline path."""
    ax = _axes(ax)
    points = np.asarray(waypoints, dtype=float)
    style.setdefault("lw", 1.8)
    ax.plot(points[:, 0], points[:, 1], label=label,
            color=color or PLANNER_COLORS.get(label or ""), **style)
    return ax


def plot_uav_positions(waypoints: Any, times: Any, moments: Sequence[float],
                       ax: Axes | None = None, color: str = "black") -> Axes:
    """Mark where the UAV is at each of ``moments`` (darker later, as the threats in
    :func:`plot_scenario` at the same times), so paths and threats can be read together."""
    ax = _axes(ax)
    points = np.asarray(waypoints, dtype=float)
    stamps = np.asarray(times, dtype=float)
    for j, t in enumerate(moments):
        x = np.interp(t, stamps, points[:, 0])
        y = np.interp(t, stamps, points[:, 1])
        ax.plot(x, y, "o", ms=5, color=color, alpha=0.25 + 0.75 * (j + 1) / len(moments),
                mec="white", mew=0.6)
    return ax


def solo_flight(path: Path, planner: str) -> list[Flight]:
    """A single UAV's flight, in its planner's colour and named by the planner."""
    from matplotlib.colors import to_hex

    return [Flight(planner or "path", path,
                   to_hex(PLANNER_COLORS.get(planner, "tab:blue")))]


def fleet_flights(scenario: Scenario, flights: Sequence[tuple[str, Path]]) -> list[Flight]:
    """The vehicles of ``scenario``'s fleet given as (name, path) pairs, each in its colour
    (:func:`~uavplan.viz.flights.vehicle_color`, by its place in the fleet, as in the plan's
    figure) with its separation ring."""
    assert scenario.fleet is not None
    order = list(scenario.fleet.names)
    half = scenario.fleet.separation / 2
    return [Flight(name, path, vehicle_color(order.index(name)),
                   scenario.vehicle(order.index(name)).uav.radius + half)
            for name, path in flights]


def plot_fleet(flights: Sequence[Flight], moments: Sequence[float],
               ax: Axes | None = None) -> Axes:
    """Draw each vehicle of a fleet (:func:`fleet_flights`): its path in
    its colour, its start and goal, and where it is at each of ``moments`` while it is in the
    air (as the threats in :func:`plot_scenario` at the same times)."""
    ax = _axes(ax)
    for flight in flights:
        points = np.asarray(flight.path.waypoints, dtype=float)
        plot_path(points, ax, label=flight.name, color=flight.color, lw=1.4)
        ax.plot(*points[0, :2], "^", color=flight.color, ms=6, mec="black", mew=0.5)
        ax.plot(*points[-1, :2], "*", color=flight.color, ms=9, mec="black", mew=0.5)
        times = flight.path.times
        airborne = [t for t in moments if times[0] <= t <= times[-1]]
        plot_uav_positions(points, times, airborne, ax, color=flight.color)
    return ax


def plot_threat_profile(problem: Problem, waypoints: Any, times: Any, ax: Axes | None = None,
                        label: str | None = None) -> Axes:
    """Mobile-threat cost per metre, I_T(i) / L_i (eq. 9), against distance flown."""
    from uavplan.evaluation.evaluate import subpath_threat_costs
    from uavplan.world.geometry import polyline_lengths

    ax = _axes(ax)
    points = np.asarray(waypoints, dtype=float)
    lengths = polyline_lengths(points)
    costs = subpath_threat_costs(problem, points, np.asarray(times, dtype=float))
    density = np.divide(costs, lengths, out=np.zeros_like(costs), where=lengths > 0)
    edges = np.concatenate([[0.0], np.cumsum(lengths)])
    ax.stairs(density, edges, label=label, color=PLANNER_COLORS.get(label or ""), lw=1.5)
    ax.set_xlabel("distance flown (m)")
    ax.set_ylabel("mobile-threat cost per metre")
    ax.grid(alpha=0.3)
    return ax


def altitude_band(scenario: Scenario, points: np.ndarray, what: str) -> Altitude:
    """The altitude band ``what`` (a 3-D figure) draws ``points`` against, refused with an
    :class:`~uavplan.errors.OutputError` for a 2-D scenario or path."""
    if scenario.altitude is None or points.shape[-1] != 3:
        raise OutputError(scenario.name, "path", f"{what} needs a 3-D scenario and path")
    return scenario.altitude


def plot_altitude_profile(scenario: Scenario, waypoints: Any, ax: Axes | None = None,
                          label: str | None = None, samples: int = 600) -> Axes:
    """A 3-D path's altitude against horizontal distance flown, with the ground and the
    required clearance under it, the altitude band, and the vertical extent of every static
    threat where the path passes over, under or through it (its section along the path)."""
    from uavplan.model.terrain import band_z_span, terrain_from_scenario

    ax = _axes(ax)
    points = np.asarray(waypoints, dtype=float)
    band = altitude_band(scenario, points, "an altitude profile")
    legs = np.hypot(*np.diff(points[:, :2], axis=0).T)
    edges = np.concatenate([[0.0], np.cumsum(legs)])
    s = np.linspace(0.0, edges[-1], samples)
    x, y = np.interp(s, edges, points[:, 0]), np.interp(s, edges, points[:, 1])
    low, high = band_z_span(scenario)
    ground = terrain_from_scenario(scenario)
    if ground is not None:
        height = ground.height_at(x, y)
        low = min(low, float(height.min()))
        ax.fill_between(s, low, height, color="peru", alpha=0.6, lw=0, label="ground")
        if ground.clearance > 0:
            ax.plot(s, height + ground.clearance, color="saddlebrown", lw=0.8, ls=":",
                    label="required clearance")
    pad = scenario.uav.radius
    labelled = False
    for threat in scenario.static_threats:
        d = np.hypot(x - threat.center[0], y - threat.center[1])
        r = threat.radius + pad
        if not (d <= r).any():
            continue
        if threat.shape == "dome":
            half = np.sqrt(np.clip(r * r - d * d, 0.0, None))
            bottom, top = threat.z_min - half, threat.z_min + half
        else:
            bottom = np.full(samples, low if threat.z_min is None else threat.z_min - pad)
            top = np.full(samples, high if threat.z_max is None else threat.z_max + pad)
        ax.fill_between(s, np.maximum(bottom, low), top, where=d <= r, color="gold", alpha=0.7,
                        lw=0, label=None if labelled else "static threat (section)")
        labelled = True
    for level, name in ((band.min, "altitude band"), (band.max, None)):
        if band.above == "ground":  # the band follows the ground under the path
            ax.plot(s, height + level, color="0.4", lw=0.8, ls="--", label=name)
        else:
            ax.axhline(level, color="0.4", lw=0.8, ls="--", label=name)
    ax.plot(edges, points[:, 2], marker=".", ms=3, label=label or "path",
            color=PLANNER_COLORS.get(label or "", "tab:blue"), lw=1.8)
    ax.set_xlabel("horizontal distance flown (m)")
    ax.set_ylabel("z (m)")
    ax.set_xlim(0.0, max(edges[-1], 1e-9))
    ax.grid(alpha=0.3)
    return ax


def plot_result_3d(world: World, waypoints: Any, label: str | None = None) -> Figure:
    """A 3-D path's figure: the top view (the world and path in plan) above its altitude
    profile."""
    figure = new_figure(figsize=(7, 10))
    top, profile = figure.subplots(2, 1, height_ratios=[2, 1])
    plot_scenario(world, top)
    scenario = world.scenario
    points = np.asarray(waypoints, dtype=float)
    plot_path(points[:, :2], top, label=label)
    legend_beside(top)
    plot_altitude_profile(scenario, points, profile, label=label)
    profile.legend(fontsize="small")
    return figure


def plot_convergence(series: Mapping[str, Sequence[Sequence[float | None]]],
                     ax: Axes | None = None, ylabel: str = "best path length (m)") -> Axes:
    """Draw, per label, the median over runs against iteration with the band between the
    quartiles (Figs. 6–7). Each label maps to one sequence per run."""
    ax = _axes(ax)
    for label, runs in series.items():
        y = np.array([[np.nan if v is None else v for v in run] for run in runs], dtype=float)
        if y.size == 0:
            continue
        x = np.arange(1, y.shape[1] + 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            low, mid, high = np.nanpercentile(y, [25, 50, 75], axis=0)
        line = ax.plot(x, mid, label=f"{label} (median of {len(y)})",
                       color=PLANNER_COLORS.get(label))[0]
        if len(y) > 1:
            ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel("iteration")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    return ax


def legend_beside(ax: Axes) -> None:
    """The legend to the right of the map, where it hides nothing."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", borderaxespad=0)


def save_figure(ax: Axes, file: Any, dpi: int = 120) -> None:
    """Save the figure holding ``ax``, trimmed to what is drawn (legend included)."""
    figure = ax.get_figure()
    figure.tight_layout()
    figure.savefig(file, dpi=dpi, bbox_inches="tight")
