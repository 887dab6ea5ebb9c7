"""What the commands share: exit codes, option types, the planner names of the help, and
the few lines every command prints the same way."""

from __future__ import annotations

import math
from pathlib import Path as FilePath
from typing import Any

import click

from uavplan.errors import printable
from uavplan.model.files import STDOUT, standard_output
from uavplan.outputs.report import json_text

__all__ = ["EXIT_BAD_INPUT", "EXIT_NO_PATH", "EXIT_OK", "PLANNERS_HELP", "PLANNER_NAMES", "SEED",
           "Seconds", "batch_exit", "echo", "echo_json", "written"]

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2
#: Seeds are non-negative integers (numpy's SeedSequence entropy).
SEED = click.IntRange(min=0)
#: The registered planners, named here so that the help does not import them all (pymoo is
#: slow to import); tests/test_cli.py checks this against the registry.
PLANNER_NAMES = ("aco", "aco-apf", "astar", "cmaes", "de", "fa", "ga", "optimal", "pso")
PLANNERS_HELP = "one of: " + ", ".join(PLANNER_NAMES)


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


def echo(text: str, err: bool = False, nl: bool = True) -> None:
    """Print ``text`` (which may hold names from input files) with its control characters
    but newlines escaped, so that no input can send escape sequences to the terminal."""
    click.echo(printable(text, keep="\n"), None if err else standard_output(), nl, err)


def echo_json(document: Any) -> None:
    """Print ``document`` as the commands print JSON."""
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
