"""The UAV and the mobile threats moving together: a GIF (Pillow) or MP4 (ffmpeg), and a
self-contained HTML viewer with a time slider."""

from __future__ import annotations

import base64
import io
import json
import re
from collections.abc import Callable, Sequence
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from uavplan.errors import OutputError
from uavplan.model.files import make_folder, write_text, writing
from uavplan.viz.flights import Flight, timeline
from uavplan.world.core import World
from uavplan.world.threats import ThreatTable

__all__ = ["ANIMATION_SUFFIXES", "MAX_FRAMES", "animate", "write_viewer"]

#: Frames an animation may have: about a minute and a half at 10 frames per second.
MAX_FRAMES = 1000
#: The animation formats by file suffix.
ANIMATION_SUFFIXES = (".gif", ".mp4")


def animate(world: World, flights: Sequence[Flight], file: FilePath, title: str = "",
            frames: int = 80, fps: int = 10,
            beliefs: list[tuple[float, ThreatTable]] | None = None) -> FilePath:
    """Write ``flights`` (:func:`~uavplan.viz.plot.solo_flight`, or a fleet's
    :func:`~uavplan.viz.plot.fleet_flights`) as a GIF (``.gif``) or MP4 (``.mp4``, needs
    ffmpeg) of ``frames`` frames (at most ``MAX_FRAMES``), titled with the scenario's name and
    ``title``.

    ``beliefs`` — (time from which it held, predicted threats) — draws where the UAV believed
    the mobile threats were, as dashed rings beside the true ones.
    """
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    from uavplan.viz.plot import figure_text, new_figure, plot_scenario

    if file.suffix.lower() not in ANIMATION_SUFFIXES:
        raise OutputError(str(file), "", "an animation is a .gif, or an .mp4 with ffmpeg",
                          file.suffix or file.name)
    if not 2 <= frames <= MAX_FRAMES:
        raise OutputError(str(file), "frames", f"must be between 2 and {MAX_FRAMES}", frames)
    if file.suffix.lower() == ".mp4" and not FFMpegWriter.isAvailable():
        raise OutputError(str(file), "", "MP4 needs ffmpeg on the PATH; write a .gif instead")
    make_folder(file.parent)  # before any drawing: a folder that cannot be made is one line
    samples = timeline(world, flights, frames)
    figure = new_figure(figsize=(5.5, 5.5))
    ax = figure.add_subplot()
    plot_scenario(world, ax, times=(), track_until=float(samples["t"][-1]))
    drawn = [*_threat_artists(ax, samples, beliefs),
             *_vehicle_artists(ax, flights, samples)]
    ax.set_title(figure_text(world.scenario.name) + (f": {figure_text(title)}" if title
                                                     else ""), fontsize=10)
    if len(flights) > 1:
        ax.legend(loc="upper right", fontsize=7)

    def draw(i: int) -> list[Any]:
        return [artist for update in drawn for artist in update(i)]

    movie = FuncAnimation(figure, draw, frames=frames, blit=False)
    writer = FFMpegWriter(fps=fps) if file.suffix.lower() == ".mp4" else PillowWriter(fps=fps)
    with writing(file, "animation"):
        movie.save(file, writer=writer, dpi=80)
    return file


def _vehicle_artists(ax: Any, flights: Sequence[Flight], samples: dict[str, np.ndarray]
                     ) -> list[Callable[[int], list[Any]]]:
    """For each flight, its planned path (dotted) and the updater of the path flown so far,
    the vehicle (filled while it flies, hollow before and after) and its separation ring."""
    from matplotlib.patches import Circle

    from uavplan.viz.plot import figure_text

    solo = len(flights) == 1
    updates: list[Callable[[int], list[Any]]] = []
    for n, flight in enumerate(flights):
        points = flight.path.waypoints
        ax.plot(points[:, 0], points[:, 1], color="0.6" if solo else flight.color, lw=1,
                ls=":", alpha=1.0 if solo else 0.6)
        if not solo:
            ax.plot(*points[0, :2], "^", color=flight.color, ms=6, mec="black", mew=0.5)
            ax.plot(*points[-1, :2], "*", color=flight.color, ms=9, mec="black", mew=0.5)
        flown, = ax.plot([], [], color=flight.color, lw=2, label=figure_text(flight.name))
        marker, = ax.plot([], [], "o", color="black" if solo else flight.color, ms=7,
                          mec="black")
        ring = ax.add_patch(Circle((0, 0), flight.ring, fill=False, ls="--", lw=0.8,
                                   color=flight.color, visible=False))

        def update(i: int, n: int = n, flight: Flight = flight, flown: Any = flown,
                   marker: Any = marker, ring: Any = ring) -> list[Any]:
            at = samples["uavs"][i, n]
            done = flight.path.times <= samples["t"][i]
            trail = np.vstack([flight.path.waypoints[done], at])
            flown.set_data(trail[:, 0], trail[:, 1])
            marker.set_data([at[0]], [at[1]])
            flying = bool(samples["airborne"][i, n])
            marker.set_markerfacecolor(marker.get_color() if flying else "none")
            ring.set_center(at[:2])
            ring.set_visible(flying and flight.ring > 0)
            return [flown, marker, ring]

        updates.append(update)
    return updates


def _threat_artists(ax: Any, samples: dict[str, np.ndarray],
                    beliefs: list[tuple[float, ThreatTable]] | None
                    ) -> list[Callable[[int], list[Any]]]:
    """The updater of the mobile threats (influence and core) and the clock, and of the
    believed threats (dashed) when ``beliefs`` are given."""
    from matplotlib.patches import Circle

    from uavplan.viz.plot import MOBILE_COLORS

    count = samples["radii"].shape[1]
    color = [MOBILE_COLORS[k % len(MOBILE_COLORS)] for k in range(count)]
    zones = [ax.add_patch(Circle((0, 0), 0, color=color[k], alpha=0.3, lw=0))
             for k in range(count)]
    cores = [ax.add_patch(Circle((0, 0), c, color=color[k], alpha=0.8, lw=0))
             for k, c in enumerate(samples["cores"][0])]
    ghosts = [ax.add_patch(Circle((0, 0), 0, fill=False, ls="--", lw=1.2, color=color[k]))
              for k in range(count)] if beliefs else []
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=10,
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})

    def update(i: int) -> list[Any]:
        for k, (zone, core) in enumerate(zip(zones, cores, strict=True)):
            zone.set_center(samples["threats"][i, k, :2])
            zone.set_radius(samples["radii"][i, k])
            core.set_center(samples["threats"][i, k, :2])
            core.set_radius(samples["cores"][i, k])
        t = samples["t"][i]
        if beliefs:
            held = [table for since, table in beliefs if since <= t]
            believed = (held[-1] if held else beliefs[0][1])
            for k, ghost in enumerate(ghosts):
                ghost.set_center(believed.positions(t)[k])
                ghost.set_radius(believed.radii(t)[k])
        clock.set_text(f"t = {t:5.1f} s" + ("  (dashed: belief)" if beliefs else ""))
        return [clock, *zones, *cores, *ghosts]

    return [update]


_VIEWER = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>uavplan: __TITLE__</title>
<style>
body { font-family: sans-serif; margin: 1em; }
canvas { border: 1px solid #999; }
#controls { margin: 0.5em 0; display: flex; gap: 1em; align-items: center; }
#slider { width: 420px; }
</style></head>
<body>
<h3>__TITLE__</h3>
<canvas id="map" width="600" height="600"></canvas>
<div id="legend">
  <span style="color:#e6be00">&#9679;</span> static threat &nbsp;
  <span style="color:#d2b48c">&#9632;</span> no-fly zone &nbsp;
  <span style="color:#555">&#9632;</span> blocked cell &nbsp;
  <span style="color:__MOBILE__">&#9679;</span> mobile threat (faint: influence, solid: core)
  &nbsp; __FLOWN__ &nbsp; x east, y north (m)
</div>
<div id="controls">
  <button id="play" type="button">play</button>
  <input id="slider" type="range" min="0" max="__LAST__" value="0" step="1">
  <span id="readout"></span>
</div>
<script id="data" type="application/json">__DATA__</script>
<script>
"use strict";
const data = JSON.parse(document.getElementById("data").textContent);
const canvas = document.getElementById("map");
const ctx = canvas.getContext("2d");
const slider = document.getElementById("slider");
const readout = document.getElementById("readout");
const b = data.map;
canvas.height = Math.round(canvas.width * Math.min(1.5, (b.ymax - b.ymin) / (b.xmax - b.xmin)));
const scale = Math.min(canvas.width / (b.xmax - b.xmin), canvas.height / (b.ymax - b.ymin));
const px = (x) => (x - b.xmin) * scale;
const py = (y) => canvas.height - (y - b.ymin) * scale;
const colors = data.colors;
const fills = colors.map((c) => c + "40");
let blocked = null;
if (data.occupancy) {
  blocked = new Image();
  blocked.onload = () => draw(Number(slider.value));
  blocked.src = data.occupancy.png;
}
function scaleBar() {
  const width = b.xmax - b.xmin;
  const step = Math.pow(10, Math.floor(Math.log10(width / 5)));
  const length = [5, 2, 1].map((m) => m * step).find((l) => l <= width / 4);
  const x0 = canvas.width - 20 - length * scale, y0 = canvas.height - 14;
  ctx.strokeStyle = "black"; ctx.lineWidth = 3;
  ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x0 + length * scale, y0); ctx.stroke();
  ctx.lineWidth = 1; ctx.fillStyle = "black"; ctx.font = "12px sans-serif";
  ctx.fillText(length + " m", x0, y0 - 5);
}
function dot(x, y, pixels, style) {
  ctx.beginPath(); ctx.arc(px(x), py(y), pixels, 0, 2 * Math.PI);
  ctx.fillStyle = style; ctx.fill();
}
function disc(x, y, r, style) {
  ctx.beginPath(); ctx.arc(px(x), py(y), r * scale, 0, 2 * Math.PI);
  ctx.fillStyle = style; ctx.fill();
}
function draw(i) {
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  if (blocked && blocked.complete) {
    const e = data.occupancy.extent;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(blocked, px(e[0]), py(e[3]), (e[1] - e[0]) * scale, (e[3] - e[2]) * scale);
  }
  for (const s of data.static) { disc(s.x, s.y, s.r, "rgba(230,190,0,0.85)"); }
  for (const rings of data.zones) {  // the outline, then its holes: filled even-odd
    ctx.beginPath();
    for (const ring of rings) {
      ring.forEach((p, j) => j ? ctx.lineTo(px(p[0]), py(p[1])) : ctx.moveTo(px(p[0]), py(p[1])));
      ctx.closePath();
    }
    ctx.fillStyle = "rgba(210,180,140,0.7)"; ctx.fill("evenodd");
    ctx.strokeStyle = "#8b4513"; ctx.stroke();
  }
  data.threats[i].forEach((p, k) => {
    disc(p[0], p[1], data.radii[i][k], fills[k % 5]);
    if (data.cores[i][k] > 0) { disc(p[0], p[1], data.cores[i][k], colors[k % 5]); }
  });
  const t = data.t[i];
  const solo = data.flights.length === 1;
  for (const f of data.flights) {
    ctx.beginPath(); ctx.strokeStyle = solo ? "#999" : f.color + "99"; ctx.setLineDash([3, 3]);
    f.path.forEach((p, j) => j ? ctx.lineTo(px(p[0]), py(p[1])) : ctx.moveTo(px(p[0]), py(p[1])));
    ctx.stroke(); ctx.setLineDash([]);
  }
  let flying = 0;
  for (const f of data.flights) {
    const u = f.uav[i];
    ctx.beginPath(); ctx.strokeStyle = f.color; ctx.lineWidth = 2;
    ctx.moveTo(px(f.path[0][0]), py(f.path[0][1]));
    f.path.forEach((p, j) => { if (f.times[j] <= t) { ctx.lineTo(px(p[0]), py(p[1])); } });
    ctx.lineTo(px(u[0]), py(u[1])); ctx.stroke(); ctx.lineWidth = 1;
    const first = f.path[0], last = f.path[f.path.length - 1];
    ctx.fillStyle = solo ? "black" : f.color; ctx.font = "bold 14px sans-serif";
    ctx.fillText(solo ? "S" : f.name, px(first[0]) + 6, py(first[1]) - 6);
    if (solo) { ctx.fillText("D", px(last[0]) + 6, py(last[1]) - 6); }
    dot(first[0], first[1], 3, solo ? "black" : f.color);
    dot(last[0], last[1], 3, solo ? "black" : f.color);
    const marker = solo ? "black" : f.color;
    if (f.airborne[i]) {
      flying += 1;
      dot(u[0], u[1], 5, marker);
      if (f.ring > 0) {
        ctx.beginPath(); ctx.arc(px(u[0]), py(u[1]), f.ring * scale, 0, 2 * Math.PI);
        ctx.strokeStyle = f.color; ctx.setLineDash([4, 3]); ctx.stroke(); ctx.setLineDash([]);
      }
    } else {
      ctx.beginPath(); ctx.arc(px(u[0]), py(u[1]), 5, 0, 2 * Math.PI);
      ctx.strokeStyle = marker; ctx.lineWidth = 2; ctx.stroke(); ctx.lineWidth = 1;
    }
  }
  scaleBar();
  const u = data.flights[0].uav[i];
  readout.textContent = "t = " + t.toFixed(2) + " s, " + (solo ? "UAV at (" + u[0].toFixed(3) +
    ", " + u[1].toFixed(3) + ")" : flying + " of " + data.flights.length + " in the air");
  const at = (f) => f.uav[i][0].toFixed(6) + "," + f.uav[i][1].toFixed(6);
  document.body.dataset.uav = at(data.flights[0]);
  document.body.dataset.uavs = data.flights.map(at).join(";");
  document.body.dataset.frame = String(i);
}
let timer = null;
document.getElementById("play").addEventListener("click", () => {
  if (timer) { clearInterval(timer); timer = null; return; }
  timer = setInterval(() => {
    const next = (Number(slider.value) + 1) % data.t.length;
    slider.value = String(next); draw(next);
  }, 100);
});
slider.addEventListener("input", () => draw(Number(slider.value)));
const start = new URLSearchParams(window.location.search).get("frame");
if (start !== null) { slider.value = start; }
draw(Number(slider.value));
</script>
</body></html>
"""


#: The viewer template's markers, each replaced by its value in one pass.
_MARKER = re.compile(r"__(TITLE|LAST|MOBILE|FLOWN|DATA)__")


def _occupancy_image(world: World) -> dict[str, object] | None:
    """The blocked cells as a PNG data URI (grey on transparent, row 0 at the bottom) with its
    map extent, or None without an occupancy grid."""
    blocked = world.obstacles.blocked
    if blocked is None:
        return None
    from PIL import Image

    rgba = np.zeros((*blocked.shape, 4), dtype=np.uint8)
    rgba[blocked] = (85, 85, 85, 255)
    buffer = io.BytesIO()
    Image.fromarray(rgba[::-1]).save(buffer, format="PNG")
    size = world.obstacles.cell_size
    return {"png": "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode(),
            "extent": [0.0, blocked.shape[1] * size, 0.0, blocked.shape[0] * size]}


def write_viewer(world: World, flights: Sequence[Flight], file: FilePath, title: str = "",
                 frames: int = 200) -> FilePath:
    """One self-contained HTML file of ``flights`` (one UAV or a fleet, as for
    :func:`animate`): threats and vehicles at time t, a slider and a play button. ``?frame=N``
    in the address opens it at frame N; ``-`` writes it to standard output. The page's
    ``body`` carries the first vehicle's position at the shown frame in ``data-uav`` (``x,y``)
    and every vehicle's in ``data-uavs`` (``x,y;x,y;…``)."""
    from matplotlib.colors import to_hex

    from uavplan.viz.plot import MOBILE_COLORS, figure_text

    scenario = world.scenario
    samples = timeline(world, flights, frames)
    b = scenario.bounds
    data = {
        "map": {"xmin": b.xmin, "xmax": b.xmax, "ymin": b.ymin, "ymax": b.ymax},
        "static": [{"x": s.center[0], "y": s.center[1], "r": s.radius + scenario.uav.radius}
                   for s in scenario.static_threats],
        "zones": [[[list(p) for p in ring] for ring in (z.polygon, *z.holes)]
                  for z in scenario.no_fly_zones],
        "occupancy": _occupancy_image(world), "colors": [to_hex(c) for c in MOBILE_COLORS],
        "flights": [{"name": flight.name, "color": flight.color, "ring": flight.ring,
                     "path": flight.path.waypoints.round(6).tolist(),
                     "times": flight.path.times.round(6).tolist(),
                     "uav": samples["uavs"][:, n].round(6).tolist(),
                     "airborne": samples["airborne"][:, n].tolist()}
                    for n, flight in enumerate(flights)],
        "t": samples["t"].round(4).tolist(), "threats": samples["threats"].round(5).tolist(),
        "radii": samples["radii"].round(5).tolist(), "cores": samples["cores"].tolist(),
    }
    flown = " ".join(f'<span style="color:{flight.color}">&#9473;</span> '
                     f'{figure_text(flight.name, html=True)}' for flight in flights)
    solo = len(flights) == 1
    legend = (('<span style="color:#999">- -</span> planned path &nbsp; ' if solo else "")
              + flown + (" flown so far" if solo else " (dashed: planned; solid: flown so far)"))
    values = {"TITLE": figure_text(scenario.name, html=True) + (
                  f" — {figure_text(title, html=True)}" if title else ""),
              "LAST": str(frames - 1), "MOBILE": to_hex(MOBILE_COLORS[0]),
              "FLOWN": legend,
              "DATA": json.dumps(data, allow_nan=False).replace("</", "<\\/")}
    # One pass: text put in for a marker is never scanned again, so a name that holds
    # "__DATA__" stays that text.
    html = _MARKER.sub(lambda marker: values[marker.group(1)], _VIEWER)
    write_text(file, html, "viewer")
    return file
