"""An interactive 3-D view of a 3-D result: the terrain surface, the static threat volumes as
meshes, the planned path, the mobile threats and the UAV moving with a time slider, in one
self-contained HTML file (plotly, with plotly.js inlined: no network needed to open it).

``?frame=N`` in the address opens it at frame N; the page's ``body`` carries the UAV's position
at the shown frame in ``data-uav`` (``x,y,z``) for tests and scripts.
"""

from __future__ import annotations

import json
import math
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from uavplan.errors import OutputError, import_extra
from uavplan.model.files import write_text
from uavplan.model.scenario import Scenario
from uavplan.result import Path
from uavplan.world.core import World

__all__ = ["MAX_VIEW_FRAMES", "figure3d", "timeline3d", "write_viewer3d"]

#: Most slider frames of a 3-D view.
MAX_VIEW_FRAMES = 1000
#: Sides of the polygon a cylinder is drawn with, and rings and sides of a dome.
_SIDES = 40
_RINGS = 12
#: Most terrain cells drawn per side (the heightmap is subsampled beyond it).
_TERRAIN_SIDE = 160

_POST_SCRIPT = """
const gd = document.getElementById('{plot_id}');
const uav = __UAV__;
function mark(i) {
  const p = uav[i];
  document.body.dataset.uav = p.map((v) => v.toFixed(6)).join(",");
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


def timeline3d(world: World, path: Path, frames: int) -> dict[str, np.ndarray]:
    """Samples at ``frames`` evenly spaced times: the UAV's (x, y, z) and each mobile threat's
    (x, y) position and radius."""
    t = np.linspace(float(path.times[0]), float(path.times[-1]), frames)
    uav = np.column_stack([np.interp(t, path.times, path.waypoints[:, i]) for i in range(3)])
    table = world.threats
    return {"t": t, "uav": uav, "threats": table.positions(t), "radii": table.radii(t)}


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


def figure3d(world: World, path: Path, planner: str = "", frames: int = 100) -> Any:
    """The plotly figure of :func:`write_viewer3d` (frames named "0", "1", …)."""
    go = import_extra("plotly.graph_objects", "viz", "the 3-D viewer")

    scenario = world.scenario
    if not path.is_3d or not scenario.is_3d:
        raise OutputError(scenario.name, "path", "a 3-D view needs a 3-D scenario and path")
    if not 2 <= frames <= MAX_VIEW_FRAMES:
        raise OutputError("view", "frames", f"must be between 2 and {MAX_VIEW_FRAMES}", frames)
    band = scenario.altitude
    assert band is not None
    samples = timeline3d(world, path, frames)
    traces: list[Any] = []
    ground = world.volumes.terrain if world.volumes is not None else None
    low, high = band.min, band.max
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
    traces.append(go.Scatter3d(x=path.waypoints[:, 0], y=path.waypoints[:, 1],
                               z=path.waypoints[:, 2], mode="lines",
                               line={"color": "gray", "width": 3, "dash": "dash"},
                               name="planned path"))
    threats = samples["threats"]
    count = threats.shape[1]

    def moving(i: int) -> list[Any]:
        u = samples["uav"][i]
        done = path.times <= samples["t"][i]
        trail = np.vstack([path.waypoints[done], u])
        column_z = [low, high, None]
        xs = [v for k in range(count) for v in (threats[i, k, 0], threats[i, k, 0], None)]
        ys = [v for k in range(count) for v in (threats[i, k, 1], threats[i, k, 1], None)]
        zs = column_z * count
        return [go.Scatter3d(x=trail[:, 0], y=trail[:, 1], z=trail[:, 2], mode="lines",
                             line={"color": "royalblue", "width": 6}, name=planner or "flown"),
                go.Scatter3d(x=[u[0]], y=[u[1]], z=[u[2]], mode="markers",
                             marker={"size": 6, "color": "black"}, name="UAV"),
                go.Scatter3d(x=xs, y=ys, z=zs, mode="lines",
                             line={"color": "crimson", "width": 10},
                             name="mobile threats (columns)")]

    first = len(traces)
    traces += moving(0)
    figure = go.Figure(data=traces)
    moving_indices = list(range(first, first + 3))
    figure.frames = [go.Frame(data=moving(i), traces=moving_indices, name=str(i))
                     for i in range(frames)]
    steps = [{"method": "animate", "label": f"{samples['t'][i]:.1f}",
              "args": [[str(i)], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                  "transition": {"duration": 0}}]} for i in range(frames)]
    figure.update_layout(
        title=f"{scenario.name}" + (f": {planner}" if planner else ""),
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


def write_viewer3d(world: World, path: Path, file: FilePath, planner: str = "",
                   frames: int = 100) -> FilePath:
    """Write the 3-D view of a path in ``world`` as one self-contained HTML file (``-``:
    standard output)."""
    figure = figure3d(world, path, planner, frames)
    uav = timeline3d(world, path, frames)["uav"].round(6).tolist()
    html = figure.to_html(include_plotlyjs=True, full_html=True, auto_play=False,
                          post_script=_POST_SCRIPT.replace("__UAV__", json.dumps(uav)),
                          config={"displaylogo": False})
    write_text(file, html, "viewer")
    return file
