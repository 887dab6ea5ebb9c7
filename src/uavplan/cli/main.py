"""The ``uavplan`` command line (README.md): one group of the commands in
:mod:`uavplan.cli.commands`, and every error turned into one line and an exit code.

Exit codes: 0 success; 1 the planner ran but found no valid path (or, for ``evaluate``, the
path is infeasible; for ``compare`` and ``reproduce``, some run did not succeed);
2 bad input, reported as one line on stderr with no traceback; 130 on Ctrl-C and 143 on
SIGTERM, after the finished rows are written.

Names of options: ``-o/--output`` is a file (``-`` for standard output where the output is
text), ``--out`` a folder.
"""

from __future__ import annotations

import importlib
import sys
from typing import Any

import click

from uavplan.cli.commands.common import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    echo,
    forget_arguments,
    reported,
)
from uavplan.errors import UavplanError
from uavplan.experiments import interrupts
from uavplan.planners.registry import planner_names

__all__ = ["cli", "main"]

#: Each command's name and where it is defined (``module:attribute`` under
#: :mod:`uavplan.cli.commands`).
COMMANDS = {
    "scenarios": "scenarios:scenarios_command",
    "validate": "scenarios:validate", "schema": "scenarios:schema",
    "evaluate": "scenarios:evaluate_command", "generate": "scenarios:generate_command",
    "plan": "planning:plan", "simulate": "planning:simulate_command",
    "planners": "planning:planners_command",
    "compare": "batch:compare_command", "reproduce": "batch:reproduce_command",
    "bench": "batch:bench_group",
    "export": "outputs:export_command", "animate": "outputs:animate_command",
    "view": "outputs:view_command",
    "upload": "vehicle:upload_command", "download": "vehicle:download_command",
    "prepare": "setup:prepare_command",
}


class _LazyGroup(click.Group):
    """A group whose commands are imported when one is called or the help lists them, so
    ``uavplan validate`` loads only the scenario's modules (click's "lazily loading
    subcommands")."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def invoke(self, ctx: click.Context) -> Any:
        """Run the command; an EOFError of a reader (a file cut short that no reader of its
        own named) is bad input, where click would report it as an abort, that is Ctrl-C."""
        try:
            return super().invoke(ctx)
        except EOFError as exc:
            raise UavplanError("uavplan", "", "an input ended unexpectedly: "
                               f"{str(exc) or 'no data left'}") from None

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        module, attribute = COMMANDS[cmd_name].split(":")
        command = getattr(importlib.import_module(f"uavplan.cli.commands.{module}"), attribute)
        assert isinstance(command, click.Command) and command.name == cmd_name
        return command


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]},
             epilog="Planners: " + ", ".join(planner_names()))
@click.version_option(package_name="uavplan")
def cli() -> None:
    """Plan UAV paths through static and moving threats (ACO, ACO + APF, exact optima)."""


def _exit_code_of(exc: BaseException) -> int:
    """The exit code of an interrupt: 143 for SIGTERM, 130 for Ctrl-C."""
    return getattr(exc, "code", None) or interrupts.requested() or 130


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI; every bad input is one line and exit code 2, an interrupt
    exits 130 (143 for SIGTERM) with the worker processes stopped."""
    interrupts.install()
    forget_arguments()
    try:
        code = cli.main(args=argv, prog_name="uavplan", standalone_mode=False)
    except UavplanError as exc:
        echo(str(reported(exc)), err=True)
        sys.exit(EXIT_BAD_INPUT)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        echo(f"uavplan: {where}{exc.strerror or exc}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except (KeyboardInterrupt, click.exceptions.Abort) as exc:
        cause = exc.__cause__ if isinstance(exc, click.exceptions.Abort) else exc
        interrupts.exit_now(_exit_code_of(cause or exc))
    except click.ClickException as exc:
        echo(f"uavplan: {exc.format_message()}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    finally:
        interrupts.restore()
    sys.exit(code if isinstance(code, int) else EXIT_OK)


if __name__ == "__main__":
    main()
