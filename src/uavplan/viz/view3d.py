"""An interactive 3-D view of a 3-D result: the terrain surface, the static threat volumes as
meshes, the planned path, the mobile threats and the UAV moving with a time slider, in one
self-contained HTML file (plotly, with plotly.js inlined: no network needed to open it).

``?frame=N`` in the address opens it at frame N; the page's ``body`` carries the first vehicle's
position at the shown frame in ``data-uav`` (``x,y,z``), and every vehicle's in ``data-uavs``
(``x,y,z;x,y,z;…``), for tests and scripts.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from uavplan.errors import OutputError, import_extra
from uavplan.model.files import write_text
from uavplan.model.scenario import Scenario
from uavplan.model.terrain import band_z_span, terrain_from_scenario
from uavplan.viz.flights import Flight, timeline
from uavplan.world.core import World

__all__ = ["MAX_VIEW_FRAMES", "figure3d", "write_viewer3d"]

#: Most slider frames of a 3-D view.
MAX_VIEW_FRAMES = 1000
#: Sides of the polygon a cylinder is drawn with, and rings and sides of a dome.
_SIDES = 40
_RINGS = 12
#: Most terrain cells drawn per side (the heightmap is subsampled beyond it).
_TERRAIN_SIDE = 160

_POST_SCRIPT = """
const gd = document.getElementById('{plot_id}');
const uavs = __UAVS__;
const uav = uavs[0];
function mark(i) {
  const at = (positions) => positions[i].map((v) => v.toFixed(6)).join(",");
  document.body.dataset.uav = at(uav);
  document.body.dataset.uavs = uavs.map(at).join(";");
  document.body.dataset.frame = String(i);
}
gd.on('plotly_sliderchange', (e) => mark(e.step._index));
gd.on('plotly_animatingframe', (e) => mark(Number(e.name)));
const start = new URLSearchParams(window.location.search).get('frame');
const first = start === null ? 0 : Math.max(0, Math.min(uav.length - 1, Number(start)));
mark(first);
if (first > 0) {
  Plotly.animate(gd, [String(first)], {mode: 'immediate', transition: {duration: 0},
                                      frame: {duration: 0, redraw: true}});
}
"""


def _cylinder(x: float, y: float, r: float, z0: float, z1: float) -> dict[str, Any]:
    angles = np.linspace(0, 2 * math.pi, _SIDES, endpoint=False)
    ring_x, ring_y = x + r * np.cos(angles), y + r * np.sin(angles)
    return {"x": np.concatenate([ring_x, ring_x]), "y": np.concatenate([ring_y, ring_y]),
            "z": np.concatenate([np.full(_SIDES, z0), np.full(_SIDES, z1)])}


def _dome(x: float, y: float, z: float, r: float) -> dict[str, Any]:
    polar = np.linspace(0, math.pi / 2, _RINGS)
    angles = np.linspace(0, 2 * math.pi, _SIDES, endpoint=False)
    P, A = np.meshgrid(polar, angles)
    return {"x": (x + r * np.sin(P) * np.cos(A)).ravel(),
            "y": (y + r * np.sin(P) * np.sin(A)).ravel(), "z": (z + r * np.cos(P)).ravel()}


def _spheres(centers: np.ndarray, radii: np.ndarray) -> dict[str, Any]:
    """One triangle mesh of a sphere per centre (x, y, z) and radius: vertices and the
    triangles' corner indices (``i``, ``j``, ``k``), the same for every frame."""
    polar = np.linspace(0, math.pi, _RINGS + 1)
    angles = np.linspace(0, 2 * math.pi, _SIDES, endpoint=False)
    P, A = np.meshgrid(polar, angles, indexing="ij")
    unit = np.stack([np.sin(P) * np.cos(A), np.sin(P) * np.sin(A), np.cos(P)], -1).reshape(-1, 3)
    ring, side = np.meshgrid(np.arange(_RINGS), np.arange(_SIDES), indexing="ij")
    a, b = ring * _SIDES + side, ring * _SIDES + (side + 1) % _SIDES
    quads = np.concatenate([np.stack([a, b, a + _SIDES], -1).reshape(-1, 3),
                            np.stack([b, b + _SIDES, a + _SIDES], -1).reshape(-1, 3)])
    points = (centers[:, None, :] + radii[:, None, None] * unit[None]).reshape(-1, 3)
    corners = (quads[None] + len(unit) * np.arange(len(centers))[:, None, None]).reshape(-1, 3)
    return {"x": points[:, 0], "y": points[:, 1], "z": points[:, 2],
            "i": corners[:, 0], "j": corners[:, 1], "k": corners[:, 2]}


def _zone_walls(scenario: Scenario, low: float, high: float) -> list[Any]:
    """The no-fly polygons (outer rings and holes) as walls from ``low`` to ``high``: in the
    3-D model a no-fly zone holds at every altitude."""
    import plotly.graph_objects as go

    traces: list[Any] = []
    for n, ring in enumerate(r for z in scenario.no_fly_zones for r in (z.polygon, *z.holes)):
        xy = np.asarray(ring, dtype=float)[:, :2]
        m = len(xy)
        bottom, top = np.arange(m), np.arange(m) + m
        after = (np.arange(m) + 1) % m
        traces.append(go.Mesh3d(
            x=np.tile(xy[:, 0], 2), y=np.tile(xy[:, 1], 2),
            z=np.concatenate([np.full(m, low), np.full(m, high)]),
            i=np.concatenate([bottom, after]), j=np.concatenate([after, top[after]]),
            k=np.concatenate([top, top]), color="tan", opacity=0.5, name="no-fly zone",
            showlegend=n == 0, legendgroup="zones", hoverinfo="skip"))
    return traces


def figure3d(world: World, flights: Sequence[Flight], title: str = "", frames: int = 100
             ) -> Any:
    """The plotly figure of :func:`write_viewer3d` (frames named "0", "1", …)."""
    go = import_extra("plotly.graph_objects", "viz", "the 3-D viewer")

    from uavplan.viz.plot import altitude_band, figure_text

    scenario = world.scenario
    altitude_band(scenario, np.vstack([f.path.waypoints for f in flights]), "a 3-D view")
    if not 2 <= frames <= MAX_VIEW_FRAMES:
        raise OutputError("view", "frames", f"must be between 2 and {MAX_VIEW_FRAMES}", frames)
    samples = timeline(world, flights, frames)
    traces: list[Any] = []
    ground = terrain_from_scenario(scenario)
    low, high = band_z_span(scenario)
    if ground is not None:
        b = scenario.bounds
        nx = min(_TERRAIN_SIDE, ground.heights.shape[1])
        ny = min(_TERRAIN_SIDE, ground.heights.shape[0])
        xs, ys = np.linspace(b.xmin, b.xmax, nx), np.linspace(b.ymin, b.ymax, ny)
        X, Y = np.meshgrid(xs, ys)
        heights = ground.height_at(X, Y)
        low = min(low, float(heights.min()))
        traces.append(go.Surface(x=xs, y=ys, z=heights, colorscale="Earth", opacity=0.9,
                                 showscale=False, name="terrain", hoverinfo="skip"))
    pad = scenario.uav.radius
    for i, threat in enumerate(scenario.static_threats):
        r = threat.radius + pad
        if threat.shape == "dome":
            mesh = _dome(*threat.center, threat.z_min, r)
            color = "orange"
        else:
            z0 = low if threat.z_min is None else max(low, threat.z_min - pad)
            z1 = high if threat.z_max is None else threat.z_max + pad
            mesh = _cylinder(*threat.center, r, z0, z1)
            color = "gold"
        traces.append(go.Mesh3d(**mesh, alphahull=0, color=color, opacity=0.45,
                                name=f"static threat {i}", showlegend=i == 0,
                                legendgroup="static"))
    traces += _zone_walls(scenario, low, high)
    solo = len(flights) == 1
    for flight in flights:
        points = flight.path.waypoints
        traces.append(go.Scatter3d(x=points[:, 0], y=points[:, 1], z=points[:, 2], mode="lines",
                                   line={"color": "gray" if solo else flight.color, "width": 3,
                                         "dash": "dash"},
                                   name="planned path" if solo else
                                   f"{figure_text(flight.name, html=True)} planned"))
    threats = samples["threats"]
    spheres = world.threats.has_height
    columns = np.flatnonzero(~spheres)

    def vehicle(i: int, n: int, flight: Flight) -> list[Any]:
        u = samples["uavs"][i, n]
        done = flight.path.times <= samples["t"][i]
        trail = np.vstack([flight.path.waypoints[done], u])
        name = figure_text(flight.name, html=True)
        marker = {"size": 6, "color": "black" if solo else flight.color,
                  "symbol": "circle" if samples["airborne"][i, n] else "circle-open"}
        return [go.Scatter3d(x=trail[:, 0], y=trail[:, 1], z=trail[:, 2], mode="lines",
                             line={"color": "royalblue" if solo else flight.color, "width": 6},
                             name=name or "flown"),
                go.Scatter3d(x=[u[0]], y=[u[1]], z=[u[2]], mode="markers", marker=marker,
                             name="UAV" if solo else name)]

    def moving(i: int) -> list[Any]:
        xs = [v for k in columns for v in (threats[i, k, 0], threats[i, k, 0], None)]
        ys = [v for k in columns for v in (threats[i, k, 1], threats[i, k, 1], None)]
        zs = [low, high, None] * len(columns)
        shown = [trace for n, flight in enumerate(flights) for trace in vehicle(i, n, flight)]
        shown.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines",
                                  line={"color": "crimson", "width": 10},
                                  name="mobile threats (columns)"))
        if spheres.any():
            shown.append(go.Mesh3d(**_spheres(threats[i, spheres], samples["radii"][i, spheres]),
                                   color="crimson", opacity=0.35,
                                   name="mobile threats (spheres)", showlegend=True))
        return shown

    first = len(traces)
    traces += moving(0)
    figure = go.Figure(data=traces)
    moving_indices = list(range(first, len(traces)))
    figure.frames = [go.Frame(data=moving(i), traces=moving_indices, name=str(i))
                     for i in range(frames)]
    steps = [{"method": "animate", "label": f"{samples['t'][i]:.1f}",
              "args": [[str(i)], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                  "transition": {"duration": 0}}]} for i in range(frames)]
    figure.update_layout(
        title=figure_text(scenario.name, html=True) + (
            f": {figure_text(title, html=True)}" if title else ""),
        scene={"xaxis_title": "x (m), east", "yaxis_title": "y (m), north",
               "zaxis_title": "z (m)", "aspectmode": "manual",
               "aspectratio": _aspect(scenario, low, high)},
        sliders=[{"steps": steps, "currentvalue": {"prefix": "t (s) = "}, "pad": {"t": 30}}],
        updatemenus=[{"type": "buttons", "showactive": False, "x": 0.0, "y": 0.0,
                      "buttons": [{"label": "play", "method": "animate",
                                   "args": [None, {"frame": {"duration": 80, "redraw": True},
                                                   "fromcurrent": True,
                                                   "transition": {"duration": 0}}]}]}],
        margin={"l": 0, "r": 0, "t": 40, "b": 0})
    return figure


def _aspect(scenario: Scenario, low: float, high: float) -> dict[str, float]:
    b = scenario.bounds
    width, depth = b.xmax - b.xmin, b.ymax - b.ymin
    side = max(width, depth)
    return {"x": width / side, "y": depth / side,
            "z": max(0.15, min(1.0, 2 * (high - low) / side))}


def write_viewer3d(world: World, flights: Sequence[Flight], file: FilePath, title: str = "",
                   frames: int = 100) -> FilePath:
    """Write the 3-D view of ``flights`` (one UAV or a fleet) in ``world`` as one
    self-contained HTML file (``-``: standard output)."""
    figure = figure3d(world, flights, title, frames)
    uavs = timeline(world, flights, frames)["uavs"].round(6).transpose(1, 0, 2).tolist()
    html = figure.to_html(include_plotlyjs=True, full_html=True, auto_play=False,
                          post_script=_POST_SCRIPT.replace("__UAVS__", json.dumps(uavs)),
                          config={"displaylogo": False})
    write_text(file, html, "viewer")
    return file
