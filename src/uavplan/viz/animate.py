"""The UAV and the mobile threats moving together: a GIF (Pillow) or MP4 (ffmpeg), and a
self-contained HTML viewer with a time slider."""

from __future__ import annotations

import base64
import io
import json
import re
from pathlib import Path as FilePath

import numpy as np

from uavplan.errors import OutputError
from uavplan.model.files import make_folder, write_text, writing
from uavplan.result import Path
from uavplan.world.core import World
from uavplan.world.threats import ThreatTable

__all__ = ["ANIMATION_SUFFIXES", "MAX_FRAMES", "animate", "timeline", "write_viewer"]

#: Frames an animation may have: about a minute and a half at 10 frames per second.
MAX_FRAMES = 1000
#: The animation formats by file suffix.
ANIMATION_SUFFIXES = (".gif", ".mp4")


def timeline(world: World, path: Path, frames: int) -> dict[str, np.ndarray]:
    """Samples at ``frames`` evenly spaced times over the flight: the UAV's position, each
    mobile threat's position and radius, and its core radius (plus uav.radius; 0 while the
    threat is not in the airspace)."""
    t = np.linspace(float(path.times[0]), float(path.times[-1]), frames)
    uav = np.column_stack([np.interp(t, path.times, path.waypoints[:, 0]),
                           np.interp(t, path.times, path.waypoints[:, 1])])
    table = world.threats
    return {"t": t, "uav": uav, "threats": table.positions(t), "radii": table.radii(t),
            "cores": np.where(table.active_at(t), table.params[:, 2] + world.scenario.uav.radius,
                              0.0)}


def animate(world: World, path: Path, file: FilePath, planner: str = "",
            frames: int = 80, fps: int = 10,
            beliefs: list[tuple[float, ThreatTable]] | None = None) -> FilePath:
    """Write the flight as a GIF (``.gif``) or MP4 (``.mp4``, needs ffmpeg) of ``frames``
    frames (at most ``MAX_FRAMES``).

    ``beliefs`` — (time from which it held, predicted threats) — draws where the UAV believed
    the mobile threats were, as dashed rings beside the true ones.
    """
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    from uavplan.viz.plot import (
        MOBILE_COLORS,
        PLANNER_COLORS,
        figure_text,
        new_figure,
        plot_scenario,
    )

    if file.suffix.lower() not in ANIMATION_SUFFIXES:
        raise OutputError(str(file), "", "an animation is a .gif, or an .mp4 with ffmpeg",
                          file.suffix or file.name)
    if not 2 <= frames <= MAX_FRAMES:
        raise OutputError(str(file), "frames", f"must be between 2 and {MAX_FRAMES}", frames)
    if file.suffix.lower() == ".mp4" and not FFMpegWriter.isAvailable():
        raise OutputError(str(file), "", "MP4 needs ffmpeg on the PATH; write a .gif instead")
    make_folder(file.parent)  # before any drawing: a folder that cannot be made is one line
    scenario = world.scenario
    samples = timeline(world, path, frames)
    figure = new_figure(figsize=(5.5, 5.5))
    ax = figure.add_subplot()
    plot_scenario(world, ax, times=(), track_until=float(samples["t"][-1]))
    ax.plot(path.waypoints[:, 0], path.waypoints[:, 1], color="0.6", lw=1, ls=":")
    color = PLANNER_COLORS.get(planner, "tab:blue")
    flown, = ax.plot([], [], color=color, lw=2, label=figure_text(planner) or "path")
    uav, = ax.plot([], [], "o", color="black", ms=7)
    zones = [ax.add_patch(Circle((0, 0), 0, color=MOBILE_COLORS[k % len(MOBILE_COLORS)],
                                 alpha=0.3, lw=0)) for k in range(samples["radii"].shape[1])]
    cores = [ax.add_patch(Circle((0, 0), c, color=MOBILE_COLORS[k % len(MOBILE_COLORS)],
                                 alpha=0.8, lw=0)) for k, c in enumerate(samples["cores"][0])]
    ghosts = [ax.add_patch(Circle((0, 0), 0, fill=False, ls="--", lw=1.2,
                                  color=MOBILE_COLORS[k % len(MOBILE_COLORS)]))
              for k in range(samples["radii"].shape[1])] if beliefs else []
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=10,
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    ax.set_title(figure_text(scenario.name) + (f": {figure_text(planner)}" if planner else ""),
                 fontsize=10)

    def draw(i: int) -> list:
        done = path.times <= samples["t"][i]
        trail = np.vstack([path.waypoints[done], samples["uav"][i]])
        flown.set_data(trail[:, 0], trail[:, 1])
        uav.set_data([samples["uav"][i, 0]], [samples["uav"][i, 1]])
        for k, (zone, core) in enumerate(zip(zones, cores, strict=True)):
            zone.set_center(samples["threats"][i, k])
            zone.set_radius(samples["radii"][i, k])
            core.set_center(samples["threats"][i, k])
            core.set_radius(samples["cores"][i, k])
        if beliefs:
            t = samples["t"][i]
            held = [table for since, table in beliefs if since <= t]
            believed = (held[-1] if held else beliefs[0][1])
            for k, ghost in enumerate(ghosts):
                ghost.set_center(believed.positions(t)[k])
                ghost.set_radius(believed.radii(t)[k])
        clock.set_text(f"t = {samples['t'][i]:5.1f} s"
                       + ("  (dashed: belief)" if beliefs else ""))
        return [flown, uav, clock, *zones, *cores, *ghosts]

    movie = FuncAnimation(figure, draw, frames=frames, blit=False)
    writer = FFMpegWriter(fps=fps) if file.suffix.lower() == ".mp4" else PillowWriter(fps=fps)
    with writing(file, "animation"):
        movie.save(file, writer=writer, dpi=80)
    return file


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
  &nbsp; <span style="color:#999">- -</span> planned path &nbsp;
  <span style="color:__PATH__">&#9473;</span> flown so far &nbsp; x east, y north (m)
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
  for (const ring of data.zones) {
    ctx.beginPath();
    ring.forEach((p, j) => j ? ctx.lineTo(px(p[0]), py(p[1])) : ctx.moveTo(px(p[0]), py(p[1])));
    ctx.closePath(); ctx.fillStyle = "rgba(210,180,140,0.7)"; ctx.fill();
    ctx.strokeStyle = "#8b4513"; ctx.stroke();
  }
  data.threats[i].forEach((p, k) => {
    disc(p[0], p[1], data.radii[i][k], fills[k % 5]);
    if (data.cores[i][k] > 0) { disc(p[0], p[1], data.cores[i][k], colors[k % 5]); }
  });
  ctx.beginPath(); ctx.strokeStyle = "#999"; ctx.setLineDash([3, 3]);
  data.path.forEach((p, j) => j ? ctx.lineTo(px(p[0]), py(p[1])) : ctx.moveTo(px(p[0]), py(p[1])));
  ctx.stroke(); ctx.setLineDash([]);
  const t = data.t[i];
  ctx.beginPath(); ctx.strokeStyle = data.path_color; ctx.lineWidth = 2;
  ctx.moveTo(px(data.path[0][0]), py(data.path[0][1]));
  data.path.forEach((p, j) => { if (data.times[j] <= t) { ctx.lineTo(px(p[0]), py(p[1])); } });
  const u = data.uav[i];
  ctx.lineTo(px(u[0]), py(u[1])); ctx.stroke(); ctx.lineWidth = 1;
  ctx.fillStyle = "black"; ctx.font = "bold 14px sans-serif";
  ctx.fillText("S", px(data.start[0]) + 6, py(data.start[1]) - 6);
  ctx.fillText("D", px(data.goal[0]) + 6, py(data.goal[1]) - 6);
  dot(data.start[0], data.start[1], 3, "black");
  dot(data.goal[0], data.goal[1], 3, "black");
  dot(u[0], u[1], 5, "black");
  scaleBar();
  readout.textContent = "t = " + t.toFixed(2) + " s, UAV at (" + u[0].toFixed(3) + ", " +
    u[1].toFixed(3) + ")";
  document.body.dataset.uav = u[0].toFixed(6) + "," + u[1].toFixed(6);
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
_MARKER = re.compile(r"__(TITLE|LAST|MOBILE|PATH|DATA)__")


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


def write_viewer(world: World, path: Path, file: FilePath, planner: str = "",
                 frames: int = 200) -> FilePath:
    """One self-contained HTML file: threats and UAV at time t, a slider and a play button.
    ``?frame=N`` in the address opens it at frame N; ``-`` writes it to standard output."""
    from matplotlib.colors import to_hex

    from uavplan.viz.plot import MOBILE_COLORS, PLANNER_COLORS, figure_text

    scenario = world.scenario
    samples = timeline(world, path, frames)
    b = scenario.bounds
    data = {
        "map": {"xmin": b.xmin, "xmax": b.xmax, "ymin": b.ymin, "ymax": b.ymax},
        "static": [{"x": s.center[0], "y": s.center[1], "r": s.radius + scenario.uav.radius}
                   for s in scenario.static_threats],
        "zones": [[list(p) for p in z.polygon] for z in scenario.no_fly_zones],
        "occupancy": _occupancy_image(world), "colors": [to_hex(c) for c in MOBILE_COLORS],
        "path_color": to_hex(PLANNER_COLORS.get(planner, "tab:blue")),
        "start": list(scenario.start), "goal": list(scenario.goal),
        "path": path.waypoints.round(6).tolist(), "times": path.times.round(6).tolist(),
        "t": samples["t"].round(4).tolist(), "uav": samples["uav"].round(6).tolist(),
        "threats": samples["threats"].round(5).tolist(),
        "radii": samples["radii"].round(5).tolist(), "cores": samples["cores"].tolist(),
    }
    title = figure_text(scenario.name, html=True) + (
        f" — {figure_text(planner, html=True)}" if planner else "")
    values = {"TITLE": title, "LAST": str(frames - 1), "MOBILE": to_hex(MOBILE_COLORS[0]),
              "PATH": to_hex(PLANNER_COLORS.get(planner, "tab:blue")),
              "DATA": json.dumps(data, allow_nan=False).replace("</", "<\\/")}
    # One pass: text put in for a marker is never scanned again, so a name that holds
    # "__DATA__" stays that text.
    html = _MARKER.sub(lambda marker: values[marker.group(1)], _VIEWER)
    write_text(file, html, "viewer")
    return file
