"""What the commands share: exit codes, option types, the planner names of the help, and
the few lines every command prints the same way."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any, TypeVar

import click

from uavplan.cli.terminal import echo, warnings_as_lines
from uavplan.errors import UavplanError
from uavplan.model.files import CONFINE_ENV, STDOUT, standard_output
from uavplan.planners.registry import planner_names

if TYPE_CHECKING:
    from uavplan.model.scenario import Scenario

__all__ = ["EXIT_BAD_INPUT", "EXIT_NO_PATH", "EXIT_OK", "PLANNERS_HELP", "SEED",
           "Seconds", "batch_exit", "confine_paths_option", "echo", "echo_json",
           "forget_arguments", "load_argument", "remember_source", "reported", "written"]

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2
#: Seeds are non-negative integers (numpy's SeedSequence entropy).
SEED = click.IntRange(min=0)
#: The planners, from the one registry (listing them imports no planner).
PLANNERS_HELP = "one of: " + ", ".join(planner_names())


class Seconds(click.ParamType):
    """A positive, finite number of seconds."""

    name = "seconds"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None
                ) -> float:
        try:
            seconds = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number of seconds", param, ctx)
        if not (math.isfinite(seconds) and seconds > 0):
            self.fail(f"must be a positive, finite number of seconds (got {value})", param, ctx)
        return seconds


class FileName(click.Path):
    """A file or folder name, never empty: ``--out ''`` would otherwise be the current
    folder, written into unasked."""

    def __init__(self) -> None:
        super().__init__(path_type=FilePath)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None
                ) -> Any:
        if isinstance(value, str) and not value:
            self.fail("is empty: give a file or folder name", param, ctx)
        return super().convert(value, param, ctx)


#: Every file or folder a command names.
FILE = FileName()

_Command = TypeVar("_Command", bound=Callable[..., Any])


def confine_paths_option(command: _Command) -> _Command:
    """``--confine-paths``: the files every scenario of the command names (occupancy, terrain,
    zones, tracks) must lie within that scenario's folder. It sets
    :data:`uavplan.model.files.CONFINE_ENV` for the command's run, so that worker processes
    follow it too, and restores it afterwards."""
    return click.option(
        "--confine-paths", is_flag=True, expose_value=False, callback=_confine,
        help="Refuse any file a scenario names outside the scenario's folder (for scenarios "
             "from others).")(command)


def _confine(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    if not value:
        return
    before = os.environ.get(CONFINE_ENV)
    os.environ[CONFINE_ENV] = "1"

    def restore() -> None:
        if before is None:
            os.environ.pop(CONFINE_ENV, None)
        else:
            os.environ[CONFINE_ENV] = before

    ctx.call_on_close(restore)


def load_argument(argument: str) -> Scenario:
    """The scenario a command's argument names (a file or a bundled scenario's name), with
    the warnings of its loading (a climb limit that leaves no climb) as one line each."""
    from uavplan import scenario_path
    from uavplan.model.scenario import load_scenario

    with warnings_as_lines():
        scenario = load_scenario(scenario_path(argument))
    remember_source(scenario.name, argument)
    return scenario


#: The argument each scenario this command loaded was named by, by the scenario's ``name``
#: (None where two arguments gave one name): what :func:`reported` names instead.
_ARGUMENTS: dict[str, str | None] = {}


def forget_arguments() -> None:
    """Start a command with no scenario loaded (:func:`reported`'s names are its own)."""
    _ARGUMENTS.clear()


def remember_source(name: str, source: str) -> None:
    """Report errors that name the scenario ``name`` from ``source`` (:func:`reported`): the
    argument or file it was loaded from (two sources for one name: neither)."""
    _ARGUMENTS[name] = source if _ARGUMENTS.get(name, source) == source else None


def reported(error: UavplanError) -> UavplanError:
    """``error`` as the command reports it: an error raised once a scenario was loaded (its
    lattice too large, say) names the scenario by its ``name``, a fleet vehicle's by
    ``name/vehicle``; it is reported from the file (or bundled name) the command was given
    for it instead, ``FILE (vehicle a)`` for a vehicle's."""
    argument = _ARGUMENTS.get(error.source)
    if argument is not None:
        return error.with_source(argument)
    name, _, vehicle = error.source.rpartition("/")
    owner = _ARGUMENTS.get(name) if name else None
    return error if owner is None else error.with_source(f"{owner} (vehicle {vehicle})")


def echo_json(document: Any) -> None:
    """Print ``document`` as the commands print JSON."""
    from uavplan.outputs.report import json_text

    click.echo(json_text(document), standard_output(), nl=False)


def written(*files: FilePath) -> None:
    """Say which files were written (standard output is not a file)."""
    for file in files:
        if str(file) != STDOUT:
            echo(f"wrote {file}")


def batch_exit(rows: list[dict[str, Any]]) -> int:
    """0 when every run of a batch succeeded, else 1; why runs could not run, on stderr."""
    from uavplan.outputs.report import batch_failures

    for reason in batch_failures(rows):
        echo(f"uavplan: could not run {reason}", err=True)
    return EXIT_OK if rows and all(r["status"] == "success" for r in rows) else EXIT_NO_PATH
