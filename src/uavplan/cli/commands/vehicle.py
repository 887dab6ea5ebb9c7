"""A vehicle's mission over MAVLink: upload and download."""

from __future__ import annotations

from pathlib import Path as FilePath

import click

from uavplan.cli.commands.common import EXIT_OK, FILE, echo
from uavplan.errors import OutputError, count_text
from uavplan.model.files import write_text

__all__ = ["download_command", "link_failure", "upload_command"]


def link_failure(exc: Exception) -> OutputError:
    """A failed MAVLink transfer (its text ``ADDRESS: problem``) as the one-line error every
    command prints, in the ``source: problem`` form (no ``uavplan:`` prefix)."""
    source, _, problem = str(exc).partition(": ")
    return OutputError(source, "", problem)

#: Longest wait for the first heartbeat, and for one answer (s): the whole transfer then has
#: a deadline too (outputs.link.transfer_deadline).
MAX_WAIT_S = 3600.0
MAX_TIMEOUT_S = 60.0


@click.command("upload")
@click.argument("mission", type=FILE)
@click.option("--connect", required=True, metavar="ADDRESS",
              help="The vehicle: udp:, udpin:, udpout:, tcp: or tcpin:HOST:PORT (e.g. "
                   "udpout:127.0.0.1:14550 for SITL), or a serial port DEVICE[,BAUD] (e.g. "
                   "/dev/ttyACM0,57600; needs pyserial). Nothing else is accepted.")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), default=None,
              help="Whose numbering to use (default: the .plan's firmware; ArduPilot for WPL).")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True, max=MAX_TIMEOUT_S),
              default=1.5, show_default=True,
              help="Seconds to wait for each answer before sending again.")
@click.option("--retries", type=click.IntRange(min=0, max=100), default=5, show_default=True)
@click.option("--wait", type=click.FloatRange(min=0, min_open=True, max=MAX_WAIT_S),
              default=10.0, show_default=True,
              help="Seconds to wait for the vehicle's first heartbeat.")
def upload_command(mission: FilePath, connect: str, autopilot: str | None, timeout: float,
                   retries: int, wait: float) -> int:
    """Upload a mission file written by ``export`` (.plan or WPL) to a vehicle over MAVLink."""
    from uavplan.outputs.link import LinkError, read_mission_file, upload_mission

    items, chosen = read_mission_file(mission, autopilot)
    try:
        count = upload_mission(items, connect, timeout=timeout, retries=retries,
                               heartbeat_timeout=wait)
    except LinkError as exc:
        raise link_failure(exc) from None
    echo(f"uploaded {count_text(count, 'item')} ({chosen} numbering) to {connect}")
    return EXIT_OK


@click.command("download")
@click.option("--connect", required=True, metavar="ADDRESS", help="As for upload.")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True, max=MAX_TIMEOUT_S),
              default=1.5, show_default=True)
@click.option("--retries", type=click.IntRange(min=0, max=100), default=5, show_default=True)
@click.option("--wait", type=click.FloatRange(min=0, min_open=True, max=MAX_WAIT_S),
              default=10.0, show_default=True,
              help="Seconds to wait for the vehicle's first heartbeat.")
@click.option("-o", "--output", type=FILE, required=True,
              help="QGC WPL 110 file to write.")
def download_command(connect: str, timeout: float, retries: int, wait: float,
                     output: FilePath) -> int:
    """Download the vehicle's mission over MAVLink into a QGC WPL 110 file."""
    from uavplan.outputs.link import LinkError, download_mission
    from uavplan.outputs.mission import wpl_text

    try:
        items = download_mission(connect, timeout=timeout, retries=retries,
                                 heartbeat_timeout=wait)
    except LinkError as exc:
        raise link_failure(exc) from None
    write_text(output, wpl_text(items), "mission file")
    echo(f"downloaded {count_text(len(items), 'item')} to {output}")
    return EXIT_OK
