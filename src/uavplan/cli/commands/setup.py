"""Getting ready to plan: prepare (numba's kernels compiled into its on-disk cache)."""

from __future__ import annotations

import click

from uavplan.cli.commands.common import EXIT_OK
from uavplan.cli.terminal import warnings_as_lines

__all__ = ["prepare_command"]


@click.command("prepare")
def prepare_command() -> int:
    """Compile every planner's kernels for every kind of scenario into numba's on-disk cache
    (once after installing; scripts/setup-venv.sh does it), so that a first plan only loads
    them, and remove the caches of earlier states of the sources unchanged for a day.
    Planners whose optional extra is missing are skipped, each named with the extra."""
    from uavplan.jit import PACKAGE, SourceTreeLocator, remove_stale_caches
    from uavplan.planners.base import prepare_planners

    with warnings_as_lines():
        seconds = prepare_planners()
    removed = remove_stale_caches(PACKAGE, SourceTreeLocator._tree)
    click.echo(f"kernels ready for every installed planner and kind of scenario in {seconds:.1f} s"
               + (f"; {len(removed)} stale cache folder{'s' * (len(removed) > 1)} removed"
                  if removed else ""))
    return EXIT_OK
