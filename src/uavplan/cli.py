"""The ``uavplan`` command line (INTERFACE.md): a thin layer over the library.

Exit codes: 0 success; 1 the planner ran but found no valid path (or, for ``evaluate``, the
path is infeasible); 2 bad input, reported as one line on stderr with no traceback.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path as FilePath
from typing import Any

import click
import numpy as np
import yaml

from uavplan import bundled_scenario, bundled_scenarios
from uavplan.evaluate import PathError, evaluate
from uavplan.planners.base import IterationInfo, get_planner, planner_names
from uavplan.result import Path, Result, path_from_document, read_path, write_path
from uavplan.scenario import Scenario, ScenarioError, load_scenario, scenario_json_schema

__all__ = ["cli", "main"]

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2


def _scenario_file(argument: str) -> FilePath:
    """A scenario argument is a file, or the name of a bundled scenario."""
    path = FilePath(argument)
    if not path.exists() and argument in bundled_scenarios():
        return bundled_scenario(argument)
    return path


def _scenario_reference(argument: str) -> str:
    """How a result file names its scenario: a bundled name as such, a file by absolute path."""
    if not FilePath(argument).exists() and argument in bundled_scenarios():
        return argument
    return str(FilePath(argument).resolve())


def _relative_to(reference: str, folder: FilePath) -> str:
    """A scenario file reference as written into ``folder``: relative to it, so the folder can
    move with the scenario (a bundled name stays a name)."""
    if not FilePath(reference).is_absolute():
        return reference
    return os.path.relpath(reference, folder.resolve())


def _print_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=1, allow_nan=False))


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    return "-" if value is None else str(value)


@click.group(context_settings={"help_option_names": ["-h", "--help"]},
             epilog="Planners: " + ", ".join(planner_names()))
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


def _parse_settings(settings: tuple[str, ...]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs, each value read as YAML (``3``, ``0.5``, ``die``, ``[1, 2]``)."""
    params: dict[str, Any] = {}
    for item in settings:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ScenarioError("--set", key or item, "expected KEY=VALUE", item)
        try:
            params[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ScenarioError("--set", key, "value is not readable", value) from None
    return params


def _progress(enabled: bool, total: int) -> tuple[Any, Any]:
    """A stderr progress bar and the callback that advances it (a no-op when disabled)."""
    if not enabled:
        return None, None
    bar = click.progressbar(length=total, file=sys.stderr, label="planning",
                            show_eta=True, show_pos=True)
    bar.__enter__()

    def advance(info: IterationInfo) -> None:
        bar.update(1)

    return bar, advance


def write_outputs(result: Result, scenario: Scenario, scenario_ref: str, out: FilePath) -> None:
    """``result.json``, ``path.csv`` and ``plot.png`` of one planning run."""
    from uavplan.plot import (
        legend_beside,
        plot_path,
        plot_scenario,
        plot_threat_profile,
        plot_uav_positions,
        save_figure,
    )

    out.mkdir(parents=True, exist_ok=True)
    document = result.to_dict() | {"scenario_file": _relative_to(scenario_ref, out)}
    (out / "result.json").write_text(json.dumps(document, indent=1) + "\n")
    if result.path is None:
        return
    write_path(result.path, out / "path.csv")
    times = result.path.times
    moments = np.linspace(times[0], times[-1], 4).tolist()
    ax = plot_scenario(scenario, times=moments, track_until=float(times[-1]))
    plot_path(result.path.waypoints, ax, label=result.planner)
    plot_uav_positions(result.path.waypoints, times, moments, ax)
    ax.set_title(f"{scenario.name}: {result.planner}, I = {result.metrics.total_cost:.3f}")
    legend_beside(ax)
    save_figure(ax, out / "plot.png")
    profile = plot_threat_profile(scenario, result.path.waypoints, times, label=result.planner)
    profile.set_title(f"{scenario.name}: I_T = {result.metrics.threat_cost:.3f}")
    save_figure(profile, out / "threat.png")


@cli.command()
@click.argument("scenario")
@click.option("--planner", "planner_name", required=True, help="Planner name (see --help).")
@click.option("--seed", type=int, default=None, help="Random seed (reproducible runs).")
@click.option("--ants", type=int, default=None, help="Ants per iteration (colony planners).")
@click.option("--iterations", type=int, default=None, help="Iterations.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="Any planner parameter, repeatable.")
@click.option("--time-limit", type=float, default=None, help="Seconds before stopping.")
@click.option("--out", type=click.Path(path_type=FilePath), default=None,
              help="Folder for result.json, path.csv, plot.png and threat.png.")
@click.option("--smooth", is_flag=True,
              help="Shortcut and spline-smooth the path, keeping every step that stays "
                   "feasible and no costlier.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def plan(scenario: str, planner_name: str, seed: int | None, ants: int | None,
         iterations: int | None, settings: tuple[str, ...], time_limit: float | None,
         out: FilePath | None, smooth: bool, as_json: bool) -> int:
    """Plan a path for SCENARIO (a file or a bundled name) with one planner.

    Exits 0 on success and 1 when the planner found no valid path (the status says why).
    """
    loaded = load_scenario(_scenario_file(scenario))
    params = _parse_settings(settings)
    for key, value in (("ants", ants), ("iterations", iterations)):
        if value is not None:
            params[key] = value
    planner = get_planner(planner_name, **params)
    total = getattr(planner.params, "iterations", 0)
    bar, callback = _progress(not as_json and sys.stderr.isatty() and total > 0, total)
    try:
        result = planner.plan(loaded, seed=seed, time_limit=time_limit, callback=callback)
    finally:
        if bar is not None:
            bar.__exit__(None, None, None)
    if smooth:
        from uavplan.smoothing import smooth_result

        result = smooth_result(loaded, result)
    if out is not None:
        write_outputs(result, loaded, _scenario_reference(scenario), out)
    if as_json:
        _print_json(result.to_dict() | {"scenario_file": _scenario_reference(scenario)})
    else:
        _print_summary(result)
    return EXIT_OK if result.ok else EXIT_NO_PATH


def _print_summary(result: Result) -> None:
    click.echo(f"{result.planner} on {result.scenario}: {result.status.value}"
               + (f" ({result.message})" if result.message else ""))
    if result.metrics is not None:
        for key, value in result.metrics.to_dict().items():
            click.echo(f"{key:>22}  {_format_value(value)}")
    if "plan_time_s" in result.stats:
        click.echo(f"{'plan_time_s':>22}  {result.stats['plan_time_s']:.3f}")


def _planner_settings(names: list[str], settings: tuple[str, ...]) -> list[tuple[str, dict]]:
    """``--set NAME.KEY=VALUE`` for one planner, ``--set KEY=VALUE`` for every listed planner
    whose parameters have KEY; each planner validated before anything runs."""
    chosen: dict[str, dict[str, Any]] = {name: {} for name in names}
    for key, value in _parse_settings(settings).items():
        name, dot, field = key.rpartition(".")
        if dot and name not in chosen:
            raise ScenarioError("--set", key, f"{name} is not among --planners")
        targets = [name] if dot else [n for n in names
                                      if field in type(get_planner(n).params).model_fields]
        if not targets:
            raise ScenarioError("--set", key, "no listed planner has this parameter")
        for target in targets:
            chosen[target][field] = value
    for name, params in chosen.items():
        get_planner(name, **params)
    return list(chosen.items())


def _write_table_outputs(rows: list[dict[str, Any]], out: FilePath) -> None:
    from uavplan.experiments import paired_tests, summarize, table_csv, table_markdown

    out.mkdir(parents=True, exist_ok=True)
    summaries = summarize(rows)
    (out / "table.md").write_text(table_markdown(summaries, paired_tests(rows)))
    (out / "table.csv").write_text(table_csv(summaries))
    with (out / "rows.jsonl").open("w") as handle:
        for row in rows:
            handle.write(json.dumps(row) + "\n")


@cli.command("compare")
@click.argument("scenarios", nargs=-1, required=True)
@click.option("--planners", required=True, help="Comma-separated planner names.")
@click.option("--seeds", type=click.IntRange(min=1), default=10, show_default=True,
              help="Seeds 0 … N−1 per scenario and planner.")
@click.option("--set", "settings", multiple=True, metavar="[PLANNER.]KEY=VALUE",
              help="Planner parameter, repeatable.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes (default: every core).")
@click.option("--out", type=click.Path(path_type=FilePath), default=None,
              help="Folder for table.md, table.csv and rows.jsonl.")
@click.option("--json", "as_json", is_flag=True, help="Print the list of result objects.")
def compare_command(scenarios: tuple[str, ...], planners: str, seeds: int,
                    settings: tuple[str, ...], workers: int | None, out: FilePath | None,
                    as_json: bool) -> int:
    """Every SCENARIO × planner × seed: a table of mean ± std like the paper's Table 1, the
    gap to ``optimal`` when it is listed, and Wilcoxon p-values for planner pairs."""
    from uavplan.experiments import compare, paired_tests, summarize, table_markdown

    files = [str(_scenario_file(s)) for s in scenarios]
    for file in files:
        load_scenario(file)
    names = [n.strip() for n in planners.split(",") if n.strip()]
    rows = compare(files, _planner_settings(names, settings), range(seeds), workers)
    if out is not None:
        _write_table_outputs(rows, out)
    if as_json:
        _print_json(rows)
    else:
        click.echo(table_markdown(summarize(rows), paired_tests(rows)), nl=False)
    return EXIT_OK


@cli.command("reproduce")
@click.option("--quick", is_flag=True, help="Fewer seeds: every table and figure quickly.")
@click.option("--seeds", type=click.IntRange(min=1), default=None,
              help="Seeds per case (default 30, or 6 with --quick).")
@click.option("--iterations", type=click.IntRange(min=1), default=None,
              help="Colony iterations (default 400).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes (default: every core).")
@click.option("--out", type=click.Path(path_type=FilePath), default=FilePath("out/reproduce"),
              show_default=True, help="Folder for the tables and figures.")
@click.option("--planners", default="aco,aco-apf", show_default=True,
              help="Planners beside the optimum (the paper's two, and any other).")
@click.option("--json", "as_json", is_flag=True, help="Print the list of every run's result.")
def reproduce_command(quick: bool, seeds: int | None, iterations: int | None,
                      workers: int | None, out: FilePath, planners: str, as_json: bool) -> int:
    """The paper's experiments on the six bundled scenarios: Table 1 beside the paper's
    numbers and the optimum, convergence curves (Figs. 6–7) and path panels (Figs. 8–15)."""
    from dataclasses import replace

    from uavplan.reproduce import ReproduceConfig, reproduce

    config = ReproduceConfig.quick() if quick else ReproduceConfig()
    names = tuple(n.strip() for n in planners.split(",") if n.strip())
    for name in names:
        get_planner(name)
    changes = {k: v for k, v in (("seeds", seeds), ("iterations", iterations),
                                 ("workers", workers), ("planners", names)) if v is not None}
    rows = reproduce(out, replace(config, **changes))
    if as_json:
        _print_json(rows)
    else:
        click.echo((out / "table1.md").read_text(), nl=False)
        click.echo(f"tables and figures written to {out}/")
    return EXIT_OK


def _load_result(result_file: FilePath, scenario: str | None) -> tuple[Scenario, Path, str]:
    """The scenario, path and planner of a result.json (its ``scenario_file``, or SCENARIO)."""
    from uavplan.evaluate import path_times
    from uavplan.scenario import read_text

    try:
        document = json.loads(read_text(result_file, "result file"))
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"{result_file}:{exc.lineno}:{exc.colno}", "",
                            f"JSON syntax: {exc.msg}") from None
    if not isinstance(document, dict):
        raise ScenarioError(str(result_file), "", "a result file is a JSON object")
    source = scenario or document.get("scenario_file")
    if not source:
        raise ScenarioError(str(result_file), "scenario_file",
                            "not in the file: give the scenario with --scenario")
    beside = result_file.parent / str(source)
    if scenario is None and not FilePath(source).is_absolute() and beside.exists():
        source = str(beside)
    loaded = load_scenario(_scenario_file(str(source)))
    if not isinstance(document.get("path"), dict):
        raise ScenarioError(str(result_file), "path", "has no path to use",
                            document.get("status"))
    waypoints, times = path_from_document(document, str(result_file))
    if len(waypoints) < 2:
        raise ScenarioError(str(result_file), "path", "has no path to use",
                            document.get("status"))
    times = path_times(waypoints, loaded.uav.speed) if times is None else times
    return loaded, Path(waypoints, np.asarray(times, dtype=float)), str(document.get("planner", ""))


@cli.command("export")
@click.argument("result", type=click.Path(path_type=FilePath))
@click.option("--format", "fmt", required=True,
              type=click.Choice(["plan", "wpl", "geojson", "kml", "csv"]))
@click.option("--altitude", type=float, default=30.0, show_default=True,
              help="Cruise altitude above home (m), above 0 and at most 10000.")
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
@click.option("-o", "--output", type=click.Path(path_type=FilePath), required=True)
def export_command(result: FilePath, fmt: str, altitude: float, autopilot: str, vehicle: str,
                   acceptance_radius: float | None, departure_utc: str | None,
                   scenario: str | None, output: FilePath) -> int:
    """Write RESULT's path as a flyable mission (QGroundControl .plan or MAVLink WPL: takeoff,
    planned speed, merged waypoints, landing or return; beside it OUTPUT.schedule.json with the
    planned time of every waypoint), or as GeoJSON, KML or CSV. Map x = east, y = north,
    placed at the scenario's geo_origin; altitudes above home."""
    import json

    from uavplan.export import export_mission, export_path
    from uavplan.mission import build_mission

    loaded, path, planner = _load_result(result, scenario)
    if fmt not in ("plan", "wpl"):
        output.write_text(export_path(loaded, path, fmt, altitude, planner))
        click.echo(f"wrote {output}")
        return EXIT_OK
    mission = build_mission(loaded, path, autopilot=autopilot, vehicle=vehicle,
                            altitude=altitude, acceptance_radius=acceptance_radius,
                            departure_utc=departure_utc)
    output.write_text(export_mission(loaded, mission, fmt))
    schedule = output.with_name(output.name + ".schedule.json")
    schedule.write_text(json.dumps(mission.schedule(), indent=1) + "\n")
    click.echo(f"wrote {output} and {schedule}")
    return EXIT_OK


@cli.command("animate")
@click.argument("result", type=click.Path(path_type=FilePath))
@click.option("-o", "--output", type=click.Path(path_type=FilePath), default=None,
              help="GIF, or MP4 with ffmpeg (default: RESULT with .gif).")
@click.option("--frames", type=click.IntRange(min=2), default=80, show_default=True)
@click.option("--fps", type=click.IntRange(min=1), default=10, show_default=True)
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
def animate_command(result: FilePath, output: FilePath | None, frames: int, fps: int,
                    scenario: str | None) -> int:
    """The UAV and the mobile threats moving together, with the path flown so far."""
    from uavplan.animate import animate

    loaded, path, planner = _load_result(result, scenario)
    target = output or result.with_suffix(".gif")
    animate(loaded, path, target, planner, frames, fps)
    click.echo(f"wrote {target}")
    return EXIT_OK


@cli.command("view")
@click.argument("result", type=click.Path(path_type=FilePath))
@click.option("-o", "--output", type=click.Path(path_type=FilePath), default=None,
              help="HTML file (default: RESULT with .html).")
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
def view_command(result: FilePath, output: FilePath | None, scenario: str | None) -> int:
    """One self-contained HTML page: threats and UAV at time t, a slider and a play button."""
    from uavplan.animate import write_viewer

    loaded, path, planner = _load_result(result, scenario)
    target = output or result.with_suffix(".html")
    write_viewer(loaded, path, target, planner)
    click.echo(f"wrote {target}")
    return EXIT_OK


@cli.command("simulate")
@click.argument("belief")
@click.option("--truth", required=True, help="The same world as it really moves.")
@click.option("--planner", "planner_name", required=True, help="Planner name.")
@click.option("--seed", type=int, default=None, help="Random seed.")
@click.option("--sensing-range", type=click.FloatRange(min=0), default=5.0, show_default=True,
              help="Mobile threats within this distance are observed (m).")
@click.option("--replan-every", type=click.FloatRange(min=0, min_open=True), default=2.0,
              show_default=True, help="Seconds between observations.")
@click.option("--deviation", type=click.FloatRange(min=0), default=0.5, show_default=True,
              help="A sensed threat this far from its prediction triggers a replan (m).")
@click.option("--warm-start", is_flag=True,
              help="Seed each replan of a colony planner with the last plan's pheromone.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="Planner parameter, repeatable.")
@click.option("--out", type=click.Path(path_type=FilePath), default=None,
              help="Folder for flown.csv, result.json, plot.png and flight.gif.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def simulate_command(belief: str, truth: str, planner_name: str, seed: int | None,
                     sensing_range: float, replan_every: float, deviation: float,
                     warm_start: bool, settings: tuple[str, ...], out: FilePath | None,
                     as_json: bool) -> int:
    """Fly the plan for BELIEF through TRUTH, sensing and replanning. Exits 0 when the UAV
    arrives and 1 otherwise (collided, stuck, timeout)."""
    from uavplan.simulate import simulate

    believed = load_scenario(_scenario_file(belief))
    real = load_scenario(_scenario_file(truth))
    planner = get_planner(planner_name, **_parse_settings(settings))
    outcome = simulate(believed, real, planner, seed=seed, sensing_range=sensing_range,
                       replan_every=replan_every, deviation=deviation, warm_start=warm_start)
    document = outcome.to_dict() | {"planner": planner_name, "seed": seed,
                                    "scenario_file": _scenario_reference(truth)}
    if out is not None:
        _write_flight(outcome, real, document, out)
    if as_json:
        _print_json(document)
    else:
        click.echo(f"{planner_name}: {outcome.status} after {outcome.replans} replans"
                   + (f" ({outcome.message})" if outcome.message else ""))
        if outcome.metrics is not None:
            for key, value in outcome.metrics.to_dict().items():
                click.echo(f"{key:>22}  {_format_value(value)}")
    return EXIT_OK if outcome.status == "arrived" else EXIT_NO_PATH


def _write_flight(outcome: Any, truth: Scenario, document: dict[str, Any], out: FilePath
                  ) -> None:
    """The flown path, its result, a plot and an animation of the whole flight: the true
    threats, and dashed where the UAV believed them."""
    from uavplan.animate import animate
    from uavplan.plot import (
        legend_beside,
        plot_path,
        plot_scenario,
        plot_uav_positions,
        save_figure,
    )

    out.mkdir(parents=True, exist_ok=True)
    flown = Path(outcome.waypoints, outcome.times)
    write_path(flown, out / "flown.csv")
    (out / "result.json").write_text(json.dumps(document | {"path": flown.to_dict()}, indent=1)
                                     + "\n")
    moments = np.linspace(flown.times[0], flown.times[-1], 4).tolist()
    ax = plot_scenario(truth, times=moments, track_until=float(flown.times[-1]))
    plot_path(flown.waypoints, ax, label=f"flown ({outcome.replans} replans)")
    plot_uav_positions(flown.waypoints, flown.times, moments, ax)
    ax.set_title(f"{truth.name}: {outcome.status}")
    legend_beside(ax)
    save_figure(ax, out / "plot.png")
    from uavplan.scenario import MobileThreat
    from uavplan.threats import ThreatTable

    beliefs = [(b["t"], ThreatTable.from_threats([MobileThreat(**t) for t in b["mobile_threats"]]))
               for b in outcome.beliefs]
    animate(truth, flown, out / "flight.gif", document["planner"], frames=60, beliefs=beliefs)


@cli.command("generate")
@click.option("--count", type=click.IntRange(min=1), help="How many random scenarios.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--size", type=click.FloatRange(min=0, min_open=True), default=20.0,
              show_default=True, help="Map side (m).")
@click.option("--n-static", type=click.IntRange(min=0), default=6, show_default=True)
@click.option("--n-mobile", type=click.IntRange(min=0), default=2, show_default=True)
@click.option("--suite", type=click.Choice(["scale"]),
              help="Write a fixed suite instead: 'scale' is the scaling benchmarks' problems.")
@click.option("--movingai", type=click.Path(path_type=FilePath, file_okay=False, exists=True),
              help="With --suite scale: a folder with Boston_0_256.map and den520d.map (and "
                   "their .scen files) to add the two city-map cases.")
@click.option("-o", "--output", type=click.Path(path_type=FilePath), required=True,
              help="Folder for the scenario files.")
def generate_command(count: int | None, seed: int, size: float, n_static: int, n_mobile: int,
                     suite: str | None, movingai: FilePath | None, output: FilePath) -> int:
    """Random scenarios: non-overlapping static threats, mobile threats crossing the
    start–destination corridor when the UAV passes, free start and goal; reproducible.
    With --suite scale, the scale suite (20–160 m maps at 0.5 m, 9–200 static and 2–20
    mobile threats with cores; with --movingai, two city maps with 10 moving threats)."""
    from uavplan.generate import generate_scenarios, scale_suite, write_scenarios

    if suite is None and count is None:
        raise click.UsageError("give --count (or --suite)")
    scenarios = (scale_suite(movingai, seed) if suite == "scale"
                 else generate_scenarios(count, seed, size, n_static, n_mobile))
    files = write_scenarios(scenarios, output)
    click.echo(f"wrote {len(files)} scenarios to {output}")
    return EXIT_OK


@cli.command("bench")
@click.argument("arguments", nargs=-1, required=True)
@click.option("--scheduler", default="local", show_default=True,
              help="'local' (a LocalCluster sized to this machine) or a scheduler address.")
@click.option("-o", "--output", type=click.Path(path_type=FilePath),
              default=FilePath("rows.jsonl"), show_default=True, help="Rows, appended.")
def bench_command(arguments: tuple[str, ...], scheduler: str, output: FilePath) -> int:
    """``bench CONFIG``: every scenario × planner × seed of CONFIG on dask.distributed, each
    finished row appended to the output at once (a rerun skips the rows there).
    ``bench summarize ROWS.jsonl``: the tables of ``compare`` from those rows."""
    from uavplan.bench import load_config, read_rows, run_bench
    from uavplan.experiments import paired_tests, summarize, table_markdown

    if arguments[0] == "summarize":
        if len(arguments) != 2:
            raise click.UsageError("bench summarize takes one ROWS.jsonl")
        rows = list(read_rows(FilePath(arguments[1])))
        click.echo(table_markdown(summarize(rows), paired_tests(rows)), nl=False)
        return EXIT_OK
    if len(arguments) != 1:
        raise click.UsageError("bench takes one CONFIG")
    config, files = load_config(FilePath(arguments[0]))
    bar = None
    if sys.stderr.isatty():
        bar = click.progressbar(length=1, file=sys.stderr, label="bench")
        bar.__enter__()

    def advance(done: int, total: int) -> None:
        if bar is not None:
            bar.length = total
            bar.update(1)

    try:
        written, skipped = run_bench(config, files, output, scheduler, advance)
    finally:
        if bar is not None:
            bar.__exit__(None, None, None)
    click.echo(f"{written} rows written to {output}, {skipped} already there")
    return EXIT_OK


@cli.command("upload")
@click.argument("mission", type=click.Path(path_type=FilePath))
@click.option("--connect", required=True, metavar="ADDRESS",
              help="pymavlink address of the vehicle, e.g. udpout:127.0.0.1:14550 (SITL) or "
                   "/dev/ttyACM0.")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), default=None,
              help="Whose numbering to use (default: the .plan's firmware; ArduPilot for WPL).")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=1.5,
              show_default=True, help="Seconds to wait for each answer before sending again.")
@click.option("--retries", type=click.IntRange(min=0, max=100), default=5, show_default=True)
@click.option("--wait", type=click.FloatRange(min=0, min_open=True), default=10.0,
              show_default=True, help="Seconds to wait for the vehicle's first heartbeat.")
def upload_command(mission: FilePath, connect: str, autopilot: str | None, timeout: float,
                   retries: int, wait: float) -> int:
    """Upload a mission file written by ``export`` (.plan or WPL) to a vehicle over MAVLink."""
    from uavplan.link import LinkError, read_mission_file, upload_mission

    items, chosen = read_mission_file(mission, autopilot)
    try:
        count = upload_mission(items, connect, timeout=timeout, retries=retries,
                               heartbeat_timeout=wait)
    except LinkError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"uploaded {count} items ({chosen} numbering) to {connect}")
    return EXIT_OK


@cli.command("download")
@click.option("--connect", required=True, metavar="ADDRESS", help="As for upload.")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=1.5,
              show_default=True)
@click.option("--retries", type=click.IntRange(min=0, max=100), default=5, show_default=True)
@click.option("--wait", type=click.FloatRange(min=0, min_open=True), default=10.0,
              show_default=True, help="Seconds to wait for the vehicle's first heartbeat.")
@click.option("-o", "--output", type=click.Path(path_type=FilePath), required=True,
              help="QGC WPL 110 file to write.")
def download_command(connect: str, timeout: float, retries: int, wait: float,
                     output: FilePath) -> int:
    """Download the vehicle's mission over MAVLink into a QGC WPL 110 file."""
    from uavplan.link import LinkError, download_mission, write_wpl

    try:
        items = download_mission(connect, timeout=timeout, retries=retries,
                                 heartbeat_timeout=wait)
    except LinkError as exc:
        raise click.ClickException(str(exc)) from None
    output.write_text(write_wpl(items))
    click.echo(f"downloaded {len(items)} items to {output}")
    return EXIT_OK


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
