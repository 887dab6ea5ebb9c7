"""The ``uavplan`` command line (INTERFACE.md): a thin layer over the library.

Exit codes: 0 success; 1 the planner ran but found no valid path (or, for ``evaluate``, the
path is infeasible); 2 bad input, reported as one line on stderr with no traceback.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path as FilePath
from typing import Any

import click

from uavplan import bundled_scenario, bundled_scenarios
from uavplan.evaluate import PathError, evaluate
from uavplan.result import read_path
from uavplan.scenario import ScenarioError, load_scenario, scenario_json_schema

__all__ = ["cli", "main"]

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2


def _scenario_file(argument: str) -> FilePath:
    """A scenario argument is a file, or the name of a bundled scenario."""
    path = FilePath(argument)
    if not path.exists() and argument in bundled_scenarios():
        return bundled_scenario(argument)
    return path


def _print_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=1, allow_nan=False))


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    return "-" if value is None else str(value)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="uavplan")
def cli() -> None:
    """Plan UAV paths through static and moving threats (ACO, ACO + APF, exact optima)."""


@cli.command()
@click.argument("scenario")
def validate(scenario: str) -> int:
    """Check a scenario file; print ``ok: NAME`` or one error line."""
    loaded = load_scenario(_scenario_file(scenario))
    click.echo(f"ok: {loaded.name}")
    return EXIT_OK


@cli.command()
def schema() -> int:
    """Print the JSON Schema of scenario files."""
    _print_json(scenario_json_schema())
    return EXIT_OK


@cli.command("evaluate")
@click.argument("scenario")
@click.argument("path", type=click.Path(path_type=FilePath))
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON.")
def evaluate_command(scenario: str, path: FilePath, as_json: bool) -> int:
    """Score any path (JSON or CSV) with the one evaluator (MODEL.md §5).

    SCENARIO is a file or the name of a bundled scenario. Exits 0 when the path is feasible and
    1 when it is not.
    """
    loaded = load_scenario(_scenario_file(scenario))
    waypoints, times = read_path(path)
    try:
        metrics = evaluate(loaded, waypoints, times)
    except PathError as exc:
        raise PathError(str(path), exc.field, exc.problem, exc.value) from None
    if as_json:
        _print_json({"scenario": loaded.name, "path": str(path), "metrics": metrics.to_dict()})
    else:
        for key, value in metrics.to_dict().items():
            click.echo(f"{key:>22}  {_format_value(value)}")
    return EXIT_OK if metrics.feasible else EXIT_NO_PATH


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI and turn every bad input into one line and exit code 2."""
    try:
        code = cli.main(args=argv, prog_name="uavplan", standalone_mode=False)
    except ScenarioError as exc:
        click.echo(str(exc), err=True)
        sys.exit(EXIT_BAD_INPUT)
    except click.exceptions.Abort:
        click.echo("uavplan: aborted", err=True)
        sys.exit(130)
    except click.ClickException as exc:
        click.echo(f"uavplan: {exc.format_message()}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    sys.exit(code if isinstance(code, int) else EXIT_OK)


if __name__ == "__main__":
    main()
