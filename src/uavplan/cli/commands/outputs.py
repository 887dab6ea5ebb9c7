"""A result's files: export (missions, GIS files), animate and view."""

from __future__ import annotations

from pathlib import Path as FilePath
from typing import TYPE_CHECKING

import click

from uavplan.cli.commands.common import (
    EXIT_OK,
    FILE,
    confine_paths_option,
    remember_source,
    written,
)
from uavplan.model.files import STDOUT, refuse_input

if TYPE_CHECKING:
    from uavplan.viz.flights import Flight
    from uavplan.world.core import World

__all__ = ["animate_command", "export_command", "view_command"]

#: ``--uav``: which vehicle of a fleet's result a command reads.
uav_option = click.option("--uav", default=None, metavar="NAME",
                          help="Of a fleet's result, the vehicle to use.")


@click.command("export")
@click.argument("result", type=FILE)
@click.option("--format", "fmt", default=None,
              type=click.Choice(["plan", "wpl", "geojson", "kml", "csv"]),
              help="Default: from the output's suffix (.plan, .waypoints, .wpl, .geojson, "
                   ".kml, .csv).")
@click.option("--altitude", type=float, default=None,
              help="Cruise altitude above home (m), above 0 and at most 10000; default 30. "
                   "Not for a 3-D path, which flies at its own altitudes.")
@click.option("--altitude-frame", type=click.Choice(["relative", "terrain"]),
              default="relative", show_default=True,
              help="3-D missions: altitudes above home, or above the ground under each "
                   "waypoint (terrain scenarios; MAV_FRAME_GLOBAL_TERRAIN_ALT).")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), default="px4",
              show_default=True, help="Mission rules to follow (plan and wpl).")
@click.option("--vehicle", type=click.Choice(["multirotor", "fixed-wing", "vtol"]),
              default="multirotor", show_default=True,
              help="Takeoff and landing commands and the smallest acceptance radius.")
@click.option("--acceptance-radius", type=float, default=None,
              help="Waypoint acceptance radius (m); default: the largest the path allows.")
@click.option("--departure-utc", default=None, metavar="HH:MM:SS",
              help="Leave the start at this time of day (ArduPilot: NAV_DELAY after takeoff).")
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
@click.option("-o", "--output", type=FILE, required=True,
              help="The file to write, or - for standard output.")
@uav_option
@confine_paths_option
def export_command(result: FilePath, fmt: str | None, altitude: float | None,
                   altitude_frame: str, autopilot: str, vehicle: str,
                   acceptance_radius: float | None, departure_utc: str | None,
                   scenario: str | None, output: FilePath, uav: str | None) -> int:
    """Write RESULT's path as a flyable mission (QGroundControl .plan or MAVLink WPL: takeoff,
    planned speed, merged waypoints, landing or return; beside it OUTPUT.schedule.json with the
    planned time of every waypoint), or as GeoJSON, KML or CSV. Map x = east, y = north,
    placed at the scenario's geo_origin; altitudes above home. RESULT is the result.json or
    --json output of plan or simulate. Of a fleet's result, one file per vehicle, its name
    added to OUTPUT's (mission.plan: mission-a.plan, ...), or the one vehicle --uav names."""
    from uavplan.outputs.export import format_of, write_export
    from uavplan.outputs.report import (
        fleet_missions,
        fleet_names,
        read_result,
        result_inputs,
        result_scenario_file,
    )

    if fmt is None and str(output) == STDOUT:
        raise click.UsageError("writing to standard output: give --format")
    fmt = fmt or format_of(str(output))
    fleet = bool(fleet_names(result))
    if not fleet:
        vehicles = [(None, *read_result(result, scenario, uav))]
    elif uav is None and str(output) == STDOUT:
        raise click.UsageError("a fleet's missions go to one file each: give -o a file name "
                               "or --uav NAME")
    else:
        missions, planner = fleet_missions(result, scenario, uav)
        vehicles = [(name, loaded, path, planner) for name, loaded, path in missions]
    inputs = result_inputs(result, scenario)
    first = vehicles[0][1].name  # a fleet vehicle's scenario is named FLEET/VEHICLE
    remember_source(first.rpartition("/")[0] if fleet else first,
                    str(result_scenario_file(result, scenario)))
    for name, loaded, path, planner in vehicles:
        target = output if name is None or uav is not None else output.with_name(
            f"{output.stem}-{name}{output.suffix}")
        written(*write_export(loaded, path, target, fmt, altitude, planner,
                               autopilot=autopilot, vehicle=vehicle,
                               acceptance_radius=acceptance_radius,
                               departure_utc=departure_utc, altitude_frame=altitude_frame,
                               inputs=inputs))
    return EXIT_OK


@click.command("animate")
@click.argument("result", type=FILE)
@click.option("-o", "--output", type=FILE, default=None,
              help="A .gif, or an .mp4 with ffmpeg (default: RESULT with .gif).")
@click.option("--frames", type=click.IntRange(min=2, max=1000), default=80, show_default=True)
@click.option("--fps", type=click.IntRange(min=1, max=60), default=10, show_default=True)
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
@uav_option
@confine_paths_option
def animate_command(result: FilePath, output: FilePath | None, frames: int, fps: int,
                    scenario: str | None, uav: str | None) -> int:
    """The UAV and the mobile threats moving together, with the path flown so far; of a
    fleet's result every vehicle, each with its separation ring (one with --uav)."""
    from uavplan.outputs.report import result_inputs
    from uavplan.viz.animate import animate

    world, flights, title = _result_flights(result, scenario, uav)
    target = output or result.with_suffix(".gif")
    refuse_input(target, result_inputs(result, scenario))
    animate(world, flights, target, title, frames, fps)
    written(target)
    return EXIT_OK


def _result_flights(result: FilePath, scenario: str | None, uav: str | None
                    ) -> tuple[World, list[Flight], str]:
    """The world, the flights and the title a figure of ``result`` draws (one vehicle, or
    every vehicle of a fleet's result with a path)."""
    from uavplan.outputs.report import read_flights, result_scenario_file
    from uavplan.viz.plot import fleet_flights, solo_flight
    from uavplan.world.core import World

    loaded, flights, planner = read_flights(result, scenario, uav)
    remember_source(loaded.name, str(result_scenario_file(result, scenario)))
    if loaded.fleet is None:
        return World.from_scenario(loaded), solo_flight(flights[0][1], planner), planner
    title = (f"{planner}, vehicle {uav}" if uav is not None else
             f"{planner}, {len(flights)} of {len(loaded.fleet.uavs)} vehicles")
    return World.from_scenario(loaded), fleet_flights(loaded, flights), title


@click.command("view")
@click.argument("result", type=FILE)
@click.option("-o", "--output", type=FILE, default=None,
              help="HTML file, or - for standard output (default: RESULT with .html).")
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
@uav_option
@confine_paths_option
def view_command(result: FilePath, output: FilePath | None, scenario: str | None,
                 uav: str | None) -> int:
    """One self-contained HTML page: threats and UAV at time t, a slider and a play button
    (for a 3-D result an interactive 3-D view: terrain, threat volumes, the path); of a
    fleet's result every vehicle (one with --uav)."""
    from uavplan.outputs.report import result_inputs
    from uavplan.viz import write_view

    world, flights, title = _result_flights(result, scenario, uav)
    target = output or result.with_suffix(".html")
    if str(target) != STDOUT:
        refuse_input(target, result_inputs(result, scenario))
    write_view(world, flights, target, title)
    written(target)
    return EXIT_OK
