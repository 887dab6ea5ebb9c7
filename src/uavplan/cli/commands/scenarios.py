"""Scenario and path files: scenarios, validate, schema, evaluate, generate."""

from __future__ import annotations

from pathlib import Path as FilePath
from typing import TYPE_CHECKING

import click

from uavplan.cli.commands.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    FILE,
    SEED,
    confine_paths_option,
    echo,
    echo_json,
    load_argument,
)
from uavplan.cli.terminal import warnings_as_lines
from uavplan.errors import count_text
from uavplan.experiments.limits import (
    MAX_COUNT,
    MAX_GENERATED_MOBILE,
    MAX_GENERATED_STATIC,
    MAX_SIZE,
    MIN_SIZE,
)
from uavplan.model.files import writing

if TYPE_CHECKING:
    from uavplan.model.scenario import Scenario

__all__ = ["evaluate_command", "generate_command", "scenarios_command", "schema", "validate"]


@click.command("scenarios")
@click.option("--json", "as_json", is_flag=True, help="Print them as JSON.")
def scenarios_command(as_json: bool) -> int:
    """List the bundled scenarios, which every command takes by name: each one's name, its
    dimension, its map and its threats."""
    from uavplan import bundled_scenario, bundled_scenarios
    from uavplan.model.scenario import load_scenario

    rows = [_scenario_summary(name, load_scenario(bundled_scenario(name)))
            for name in bundled_scenarios()]
    if as_json:
        echo_json(rows)
        return EXIT_OK
    for row in rows:
        xmin, xmax, ymin, ymax = row["map"]
        echo(f"{row['name']:<22} {row['dimensions']}-D  {xmax - xmin:g} × {ymax - ymin:g} m  "
             f"{row['static_threats']} static, "
             f"{count_text(row['mobile_threats'], 'mobile threat')}")
    return EXIT_OK


def _scenario_summary(name: str, scenario: Scenario) -> dict[str, object]:
    bounds = scenario.map
    return {"name": name, "dimensions": len(scenario.start),
            "map": [bounds.xmin, bounds.xmax, bounds.ymin, bounds.ymax],
            "static_threats": len(scenario.static_threats),
            "mobile_threats": len(scenario.mobile_threats)}


@click.command()
@click.argument("scenario")
@confine_paths_option
def validate(scenario: str) -> int:
    """Check a scenario file (or a bundled scenario's name); print 'ok: NAME' or one error
    line."""
    loaded = load_argument(scenario)
    echo(f"ok: {loaded.name}")
    return EXIT_OK


@click.command()
def schema() -> int:
    """Print the JSON Schema of scenario files."""
    from uavplan.model.scenario import scenario_json_schema

    echo_json(scenario_json_schema())
    return EXIT_OK


@click.command("evaluate")
@click.argument("scenario")
@click.argument("path", type=FILE)
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON.")
@confine_paths_option
def evaluate_command(scenario: str, path: FilePath, as_json: bool) -> int:
    """Score any path (JSON or CSV) with the paper's cost: threat cost, fuel cost, total,
    length, turns, clearances and feasibility.

    SCENARIO is a file or the name of a bundled scenario. Exits 0 when the path is feasible and
    1 when it is not.
    """
    from uavplan.outputs.report import metrics_text, score_path_file

    loaded = load_argument(scenario)
    if loaded.fleet is not None:
        return _evaluate_fleet(loaded, path, as_json)
    metrics = score_path_file(loaded, path)
    if as_json:
        echo_json({"scenario": loaded.name, "path": str(path), "metrics": metrics.to_dict()})
    else:
        echo(metrics_text(metrics), nl=False)
    return EXIT_OK if metrics.feasible else EXIT_NO_PATH


def _evaluate_fleet(loaded: Scenario, path: FilePath, as_json: bool) -> int:
    """``evaluate`` of a fleet scenario: PATH is a fleet's result; every vehicle is scored and
    every pair's separation checked."""
    from uavplan.outputs.report import metrics_text, score_fleet_file

    own, fleet = score_fleet_file(loaded, path)
    assert loaded.fleet is not None
    names = loaded.fleet.names
    if as_json:
        echo_json({"scenario": loaded.name, "path": str(path), "fleet": [
            {"name": name, "metrics": None if m is None else m.to_dict()}
            for name, m in zip(names, own, strict=True)], "fleet_metrics": fleet.to_dict()})
    else:
        text = "".join(f"{name}:\n" + ("  no path\n" if m is None else metrics_text(m))
                       for name, m in zip(names, own, strict=True))
        conflicts = ", ".join(f"{c.first}-{c.second} {c.clearance:.4f}" for c in fleet.conflicts)
        echo(text + f"fleet: feasible {fleet.feasible}, total_cost {fleet.total_cost}, "
             f"conflicts {conflicts or 'none'}\n", nl=False)
    return EXIT_OK if fleet.feasible else EXIT_NO_PATH


@click.command("generate")
@click.option("--count", type=click.IntRange(min=1, max=MAX_COUNT),
              help="How many random scenarios.")
@click.option("--seed", type=SEED, default=0, show_default=True)
@click.option("--size", type=click.FloatRange(min=MIN_SIZE, max=MAX_SIZE), default=20.0,
              show_default=True, help="Map side (m).")
@click.option("--n-static", type=click.IntRange(min=0, max=MAX_GENERATED_STATIC), default=6,
              show_default=True)
@click.option("--n-mobile", type=click.IntRange(min=0, max=MAX_GENERATED_MOBILE), default=2,
              show_default=True)
@click.option("--suite", type=click.Choice(["scale"]),
              help="Write a fixed suite instead: 'scale' is the scaling benchmarks' problems.")
@click.option("--movingai", type=click.Path(path_type=FilePath, file_okay=False, exists=True),
              help="With --suite scale: a folder with Boston_0_256.map and den520d.map (and "
                   "their .scen files) to add the two city-map cases.")
@click.option("--out", type=FILE, default=None,
              help="Folder for the scenario files.")
@click.option("-o", "--output", "old_out", type=FILE, default=None,
              hidden=True)
def generate_command(count: int | None, seed: int, size: float, n_static: int, n_mobile: int,
                     suite: str | None, movingai: FilePath | None, out: FilePath | None,
                     old_out: FilePath | None) -> int:
    """Random scenarios: non-overlapping static threats, mobile threats crossing the
    start–destination corridor when the UAV passes, free start and goal; reproducible.
    With --suite scale, the scale suite (20–160 m maps at 0.5 m, 9–200 static and 2–20
    mobile threats with cores; with --movingai, two city maps with 10 moving threats)."""
    from uavplan.experiments.generate import generate_scenarios, scale_suite, write_scenarios

    folder = out or old_out
    if folder is None:
        raise click.UsageError("give --out FOLDER")
    if suite is None and count is None:
        raise click.UsageError("give --count (or --suite)")
    with warnings_as_lines():
        scenarios = (scale_suite(movingai, seed) if suite == "scale"
                     else generate_scenarios(count, seed, size, n_static, n_mobile))
    with writing(folder, "scenarios"):
        files = write_scenarios(scenarios, folder)
    echo(f"wrote {count_text(len(files), 'scenario')} to {folder}")
    return EXIT_OK
